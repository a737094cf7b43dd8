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
