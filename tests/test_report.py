"""The report: statistics with known answers, paper data consistency, and quick mode end to end."""

import importlib.util
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot.eval import paper, recon_scores, stats, tables, tracking

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------------- statistics
def test_bonferroni_multiplies_by_the_comparisons_and_caps_at_one():
    assert stats.bonferroni(0.01, 3) == pytest.approx(0.03)
    assert stats.bonferroni(0.4, 3) == 1.0
    assert stats.bonferroni(0.2, 1) == pytest.approx(0.2)


def test_rmse_on_synthetic_trajectories():
    steps, envs = 400, 3
    truth = np.random.default_rng(3).normal(0.0, 0.01, (steps, envs, 3))
    out = recon_scores.position_rmse_mm(truth + np.array([0.003, 0.004, 0.0]), truth)  # a constant 3-4-0 mm offset
    np.testing.assert_allclose(out["axis"], np.tile([3.0, 4.0, 0.0], (envs, 1)), atol=1e-9)
    np.testing.assert_allclose(out["total"], 5.0, atol=1e-9)
    t = np.arange(steps) / steps * 2 * np.pi * 4  # four whole periods of a 2 mm sine on x
    wobble = np.zeros((steps, envs, 3))
    wobble[..., 0] = 0.002 * np.sin(t)[:, None]
    out = recon_scores.position_rmse_mm(truth + wobble, truth)
    np.testing.assert_allclose(out["axis"][:, 0], 2.0 / np.sqrt(2), rtol=1e-9)
    np.testing.assert_allclose(recon_scores.rmse(np.array([[1.0], [-1.0], [1.0], [-1.0]])), [1.0])


def test_tracking_deviation_is_signed_and_in_degrees():
    cmd = np.linspace(0.0, 1.0, 50)
    dev = tracking.deviation_deg(cmd - np.deg2rad(2.0), cmd)
    assert dev["rmse_deg"] == pytest.approx(2.0) and dev["mean_signed_deg"] == pytest.approx(-2.0)


# ---------------------------------------------------------------------------------------------- paper data and text
def test_paper_tables_are_consistent_with_the_papers_own_summaries():
    assert paper.TABLE_I[55]["PT-Joint"]["rpm"] == (11.83, 0.52)
    assert round(paper.TABLE_I[55]["PT-Joint"]["rpm"][0] / paper.TABLE_I[55]["Proprio-PPO"]["rpm"][0], 1) == 3.1
    for sensor, by_w in paper.TABLE_II.items():  # the "Mean" rows are the means of the four windows
        for metric in paper.METRICS:
            assert np.mean([r[metric][0] for r in by_w.values()]) == pytest.approx(
                paper.TABLE_II_MEAN[sensor][metric], abs=0.006
            )
    assert paper.TABLE_III["Transformer"] == paper.TABLE_II["PT-Motor"][10]  # the same policy
    assert paper.RECON_RMSE_MM["Transformer"] == (13.70, 4.62)


def test_missing_policies_are_not_trained_rows(tmp_path):
    ev = tables.Evaluator(tables.EvalBudget(trials=1, seconds=0.1), progress=False)
    out = tables.table_iii({"pt_motor": tmp_path / "pt_motor"}, ev)  # nothing there, the rest unnamed
    md = out["markdown"][55]
    assert md.count("not trained") == 4 and "paper, real hand" in md and "9.33 ± 0.63" in md
    assert ev.cache == {} and tables.describe_table_iii(out) == []


# ---------------------------------------------------------------------------------------------- end to end
def _make_report():
    spec = importlib.util.spec_from_file_location("make_report", ROOT / "scripts" / "make_report.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_report"] = module  # its dataclasses resolve their module
    spec.loader.exec_module(module)
    return module


def _train_pt_run(run: Path, step: int, steps: int = 1500) -> Path:
    """The folder layout train-pt (lerobot-train) leaves, its last checkpoint at ``step`` of ``steps``."""
    ckpt = run / "checkpoints" / f"{step:06d}"
    (ckpt / "pretrained_model").mkdir(parents=True)
    (ckpt / "pretrained_model" / "config.json").write_text(json.dumps({"type": "pt"}))
    (ckpt / "pretrained_model" / "train_config.json").write_text(json.dumps({"steps": steps}))
    (ckpt / "training_state").mkdir()
    (ckpt / "training_state" / "training_step.json").write_text(json.dumps({"step": step}))
    (run / "checkpoints" / "last").symlink_to(ckpt.name)
    return run


def test_a_killed_training_is_not_a_seed_of_the_report(tmp_path, capsys):
    """A run killed at step 500 still has a loadable checkpoints/last; the report must not average it
    in as a trained seed (nor any table take it as the variant)."""
    root = tmp_path / "train"
    done = _train_pt_run(root / "pt_motor_s1", 1500)
    killed = _train_pt_run(root / "pt_motor_s2", 500)
    assert tables.resolve_policy(done) == done / "checkpoints" / "last" / "pretrained_model"
    assert tables.resolve_policy(killed) is None
    assert tables.resolve_policy(killed / "checkpoints" / "000500" / "pretrained_model") is not None  # named: yes
    empty = str(tmp_path / "none")
    args = _make_report().parse(["--policies", empty, "--students", empty, "--train-root", str(root)])
    seeds = _make_report().find_policies(args, tmp_path / "evals")["pt_motor"].seeds
    assert [name for name, _ in seeds] == ["pt_motor", "pt_motor_s1"]
    assert f"{killed} left out: its training did not finish" in capsys.readouterr().out


def test_a_fresh_clone_reports_the_extra_seeds_from_their_committed_records(tmp_path):
    """Seeds k >= 1 whose weights are not here (out of git) come from reports/evals/<name>_s<k>/, as
    seed 0 of an ablation does; a run folder here takes precedence over its records."""
    evals, root = tmp_path / "evals", tmp_path / "train"
    for rec in ("pt_joint_s1", "pt_joint_s2", "pt_joint_s10", "pt_joint_w1_s1", "pt_joint_sx"):
        (evals / rec).mkdir(parents=True)
    _train_pt_run(root / "pt_joint_s2", 1500)
    empty = str(tmp_path / "none")
    mr = _make_report()
    args = mr.parse(["--policies", empty, "--students", empty, "--train-root", str(root)])
    seeds = mr.find_policies(args, evals)
    assert seeds["pt_joint"].seeds == [
        ("pt_joint", None),
        ("pt_joint_s1", None),
        ("pt_joint_s2", str(root / "pt_joint_s2" / "checkpoints" / "last" / "pretrained_model")),
        ("pt_joint_s10", None),
    ]
    assert [n for n, _ in seeds["pt_joint_w1"].seeds] == ["pt_joint_w1", "pt_joint_w1_s1"]
    assert [n for n, _ in mr.find_policies(args, tmp_path / "absent")["pt_joint"].seeds] == ["pt_joint", "pt_joint_s2"]


def test_seeds_trained_on_another_dataset_than_seed_0_are_not_pooled_with_it(tmp_path, capsys):
    """A variant's seed 0 retrained on new data while seeds 1-2 are records of the old: pooling them
    would report two different students as one variant's spread."""
    evals = tmp_path / "evals"
    for rec, fingerprint in (
        ("pt_joint", "new"),
        ("pt_joint_s1", "old"),
        ("pt_joint_s2", "new"),
        ("pt_joint_s3", None),
    ):
        (evals / rec).mkdir(parents=True)
        training = {"dataset_fingerprint": fingerprint} if fingerprint else None
        (evals / rec / "nominal_sim_0.json").write_text(json.dumps({"training": training}))
    empty = str(tmp_path / "none")
    mr = _make_report()
    args = mr.parse(["--policies", empty, "--students", empty, "--train-root", empty])
    policy = mr.find_policies(args, evals)["pt_joint"]
    assert [n for n, _ in policy.seeds] == ["pt_joint", "pt_joint_s2", "pt_joint_s3"]  # s3 says nothing: kept
    assert policy.left_out == ["pt_joint_s1"]
    assert "pt_joint: pt_joint_s1 left out: trained on another dataset than seed 0" in capsys.readouterr().out


def test_quick_report_end_to_end(tmp_path, capsys):
    out = tmp_path / "report"
    empty = str(tmp_path / "none")
    argv = ["--mode", "quick", "--out", str(out), "--policies", empty, "--students", empty, "--train-root", empty]
    readme = _make_report().main([*argv, "--trials", "2", "--seconds", "1"])
    text = readme.read_text()
    for title in ("## The paper's claims", "## Table I", "## Table II", "## Table III", "## The robustness grid",
                  "## The reality proxy", "## Object-position reconstruction", "Joint command vs actual"):  # fmt: skip
        assert title in text, title
    assert "throwaway" in text and "not evaluated" not in text  # quick mode fills every missing policy
    assert re.search(r"\d+\.\d+ \[\d+\.\d+, \d+\.\d+\]", text)  # mean [95% interval]
    for png in ("recon_xyz", "recon_grid", "joint_heatmap", "tracking_joint_pos", "grid_compare", "grid_pt_joint"):
        assert (out / f"{png}.png").stat().st_size > 1000, png
        assert f"]({png}.png)" in text
    results = json.loads((out / "results.json").read_text())
    assert {r["claim"] for r in results["claims"]} == {1, 2, 3, 4, 5, 6}
    assert {"constant mean", "last known"} <= {t["b"] for t in results["reconstruction_tests"]}
    printed = capsys.readouterr().out
    assert "plan: " in printed and "wall time" in printed
