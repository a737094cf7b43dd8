"""The report's statistics, baselines, claims and cache, on numbers with known answers (no simulation)."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from orca_lerobot.eval import cache, claims, recon_scores, runner
from orca_lerobot.eval.stats import compare_paired, trend
from orca_lerobot.protocol import EvalProtocol


# ---------------------------------------------------------------------------------------------- statistics
def test_paired_comparison_sees_a_small_consistent_shift_and_not_noise():
    rng = np.random.default_rng(0)
    b = rng.normal(15.0, 4.0, 40)
    c = compare_paired(b - 1.0 + rng.normal(0, 0.2, 40), b)  # every pair 1 mm lower
    assert c.p < 1e-6 and c.effect < -0.95 and c.diff.hi < 0
    c0 = compare_paired(b + rng.normal(0, 0.2, 40), b)
    assert c0.p > 0.01 and abs(c0.effect) < 0.5
    same = compare_paired(b, b)
    assert same.p == 1.0 and same.effect == 0.0


def test_trend_test_rises_only_for_an_ordered_increase():
    rng = np.random.default_rng(1)
    rising = np.arange(4)[None, :] * 0.5 + rng.normal(0, 0.1, (8, 4))  # 8 envs x 4 cube sizes
    t = trend(rising)
    assert t.rho > 0.9 and t.p < 1e-3 and t.n_blocks == 8
    assert trend(rising[:, ::-1]).rho < -0.9  # the reverse order: a negative effect
    assert trend(rising[:, ::-1]).p > 0.5  # Page's test is one-sided (rising)
    flat = rng.normal(0, 1, (8, 4))
    assert trend(flat).p > 0.01


# ---------------------------------------------------------------------------------------------- baselines
def test_the_constant_mean_baseline_scores_the_spread_of_the_truth():
    rng = np.random.default_rng(2)
    truth = np.array([0.0, 0.0, 0.1]) + rng.normal(0, 0.004, (200, 6, 3))  # 4 mm per axis about a point
    const = recon_scores.constant_mean(truth)
    assert const.shape == truth.shape and np.allclose(const[0, 0], truth.reshape(-1, 3).mean(0))
    total = recon_scores.position_rmse_mm(const, truth)["total"]
    expected = np.sqrt(np.mean(np.sum((truth - truth.reshape(-1, 3).mean(0)) ** 2, -1), 0)) * 1000
    np.testing.assert_allclose(total, expected)
    assert 6.0 < total.mean() < 8.0  # sqrt(3) x 4 mm: an RMSE a model must beat to carry information


def test_last_known_holds_the_placement_and_updates_on_a_replacement():
    truth = np.zeros((6, 1, 3))
    truth[:, 0, 0] = [0.0, 0.001, 0.002, 0.003, 0.050, 0.051]  # drifts 1 mm a step, then re-placed (+47 mm)
    held = recon_scores.last_known(truth)
    np.testing.assert_allclose(held[:4, 0, 0], 0.0)
    np.testing.assert_allclose(held[4:, 0, 0], 0.050)


# ---------------------------------------------------------------------------------------------- claims 4 and 6
def _recon(tr: float, lstm: float, mlp: float, n: int = 32) -> dict:
    rng = np.random.default_rng(3)
    base = rng.normal(0, 1, n)
    per = {"Transformer": tr, "LSTM": lstm, "MLP": mlp, "constant mean": 20.0, "last known": 18.0}
    return {"object_total_mm": {k: (v + base + rng.normal(0, 0.1, n)).tolist() for k, v in per.items()}}


def test_claim_4_agrees_when_the_paper_order_holds_and_disagrees_when_it_flips():
    rows = claims.finalize(claims.reconstruction_rows({"nominal": _recon(13.7, 15.6, 17.9), "pushes": None}))
    assert [r["claim"] for r in rows] == [4, 4, 4, 4] and all(r["verdict"] == "agrees" for r in rows)
    assert rows[0]["cells"] == ["sim:nominal"] and rows[0]["effect_r"] > 0.9
    flipped = claims.finalize(claims.reconstruction_rows({"nominal": _recon(17.9, 15.6, 13.7)}))
    by = {(r["better"], r["worse"]): r["verdict"] for r in flipped}
    assert by[("Transformer", "LSTM")] == "disagrees" and by[("LSTM", "MLP")] == "disagrees"
    assert by[("Transformer", "constant mean")] == "agrees"


def test_claim_6_is_a_trend_test_over_the_cube_sizes():
    rng = np.random.default_rng(4)
    conds = ("no cube", "45 mm", "55 mm", "65 mm")

    def study(slope: float) -> dict:
        per = {c: (2.0 + slope * i + rng.normal(0, 0.05, 8)).tolist() for i, c in enumerate(conds)}
        return {"per_env_deviation_deg": {"joint sensor": per}}

    (row,) = claims.finalize(claims.tracking_rows(study(0.5)))
    assert row["claim"] == 6 and row["verdict"] == "agrees" and row["effect_r"] > 0.9
    assert row["better"] == "65 mm" and row["worse"] == "no cube"
    (flat,) = claims.finalize(claims.tracking_rows(study(0.0)))
    assert flat["verdict"] == "inconclusive"
    assert claims.tracking_rows(None) == []


def test_a_claim_the_trials_pass_and_the_seeds_do_not_says_so():
    """Three seeds a side whose means overlap, each seed's 32 trials tight around its mean: the pooled
    trials reject, Welch on the seed means does not."""
    rng = np.random.default_rng(5)
    seeds = {"pt_joint": [7.8, 11.1, 10.2], "pt_motor": [5.9, 6.2, 11.4]}
    trials = {n: [rng.normal(m, 0.3, 32).tolist() for m in ms] for n, ms in seeds.items()}
    policies = {n: Path(n) for n in seeds}

    def run(folder, protocol):
        return {"per_trial": {"rpm": sum(trials[folder.name], [])}}

    def seed_means(folder, protocols, metric):
        return [float(np.mean(t)) for t in trials[folder.name]]

    rows = claims.claims_table(policies, EvalProtocol(trials=32, seconds=60.0), run=run, seed_means=seed_means)
    (row,) = [r for r in rows if (r["better"], r["worse"]) == ("pt_joint", "pt_motor")]
    assert row["p"] < 1e-3 and row["n_seeds"] == [3, 3]
    means = [[float(np.mean(t)) for t in trials[n]] for n in ("pt_joint", "pt_motor")]
    assert row["p_seeds"] == pytest.approx(stats.ttest_ind(*means, equal_var=False).pvalue)
    assert row["p_seeds"] > 0.2
    assert f"| {row['p_seeds']:.2g} (3 vs 3) |" in claims.markdown(rows)
    assert claims.seed_test([1.0], [2.0, 3.0]) is None  # one seed: no seed-level test


def test_bonferroni_spans_every_row_of_the_table():
    extra = claims.reconstruction_rows({"nominal": _recon(13.7, 15.6, 17.9)})
    rows = claims.finalize(extra)
    for r in rows:
        assert r["p_bonferroni"] == pytest.approx(min(1.0, r["p"] * len(rows)))


# ---------------------------------------------------------------------------------------------- cache by name
def _fake_policy(root: Path, name: str) -> Path:
    folder = root / name
    folder.mkdir(parents=True)
    (folder / "config.json").write_text(json.dumps({"type": "pt"}))
    (folder / "model.safetensors").write_bytes(b"weights of " + name.encode())
    return folder


def test_a_record_is_found_by_name_after_its_weights_leave_the_tree(tmp_path):
    folder = _fake_policy(tmp_path / "outputs" / "students", "pt_motor_w3")
    p = EvalProtocol(trials=4, seconds=2.0, condition="pushes")
    cache.store(folder, p, {"per_trial": {"rpm": [1.0, 2.0, 3.0, 4.0]}}, tmp_path / "evals")
    # another cell of the same policy is not confused with it
    cache.store(folder, EvalProtocol(trials=8, seconds=2.0, condition="pushes"), {"per_trial": {}}, tmp_path / "evals")
    for f in folder.iterdir():
        f.unlink()
    folder.rmdir()
    cell = runner.Cell("pt_motor_w3", None, p)
    rec = runner.lookup(cell, tmp_path / "evals")
    assert rec["per_trial"]["rpm"] == [1.0, 2.0, 3.0, 4.0] and rec["stale"] is False
    assert runner.cell_cost_s(cell) == 0.0  # never evaluated: weights absent
    assert cache.find_by_name("pt_motor_w3", EvalProtocol(trials=4, seconds=2.0), tmp_path / "evals") is None


def test_a_record_names_the_dataset_and_seed_that_trained_the_student(tmp_path):
    from orca_lerobot.data.fingerprint import dataset_fingerprint, write_training_data

    root = tmp_path / "dataset"
    (root / "data" / "chunk-000").mkdir(parents=True)
    (root / "meta").mkdir()
    (root / "meta" / "info.json").write_text("{}")
    records, prints = [], []
    for i, body in enumerate((b"frames A", b"frames B")):  # the root collected twice, one byte apart
        (root / "data" / "chunk-000" / "file-000.parquet").write_bytes(body)
        prints.append(dataset_fingerprint(root))
        folder = _fake_policy(tmp_path / f"run{i}", "pt_joint_w3")
        train_cfg = {"dataset": {"repo_id": "local/d", "root": str(root)}, "seed": 2}
        (folder / "train_config.json").write_text(json.dumps(train_cfg))
        write_training_data(folder, "local/d", root, prints[-1])  # as train-pt does, at training time
        records.append(folder)
    a, b = (cache.store(f, EvalProtocol(trials=4, seconds=2.0), {"per_trial": {}}, tmp_path / "evals") for f in records)
    a, b = a["training"], b["training"]
    assert a["seed"] == 2 and a["dataset"] == "local/d" and a["dataset_root"] == str(root)
    # evaluated after the second collection, the first student still names the data it trained on
    assert a["dataset_fingerprint"] == prints[0] != b["dataset_fingerprint"] == prints[1]
    (records[0] / "dataset.json").unlink()  # weights trained before train-pt recorded it: not guessed
    assert cache.training(records[0])["dataset_fingerprint"] is None


def test_a_record_made_by_other_code_is_marked_stale(tmp_path, monkeypatch):
    folder = _fake_policy(tmp_path, "pt_motor_mlp")
    p = EvalProtocol(trials=4, seconds=2.0)
    cache.store(folder, p, {"per_trial": {"rpm": [1.0]}}, tmp_path / "evals")
    monkeypatch.setattr(cache, "code_fingerprint", lambda kind=None: "changed-code")
    assert cache.load(folder, p, tmp_path / "evals") is None  # with weights: re-evaluated
    assert cache.find_by_name("pt_motor_mlp", p, tmp_path / "evals")["stale"] is True  # without: flagged
    assert cache.prune_stale(["someone_else"], tmp_path / "evals") == 0
    assert cache.prune_stale(["pt_motor_mlp"], tmp_path / "evals") == 1
    assert not list((tmp_path / "evals" / "pt_motor_mlp").glob("*.json"))


def test_the_reconstruction_study_is_read_back_without_its_students(tmp_path, monkeypatch):
    from orca_lerobot.eval.reconstruction import find_condition

    p = EvalProtocol(trials=4, seconds=2.0, condition="pushes")
    models = ["Transformer", "LSTM", "MLP"]
    base = {"condition": "pushes", "protocol": dataclasses.asdict(p), "models": models}
    old = {**base, "object_total_mm": {"Transformer": [9.0]}}  # before records named their code
    now = {
        **base,
        "code_fingerprint": cache.code_fingerprint("pt"),
        "created": 1.0,
        "object_total_mm": {"Transformer": [5.0]},
    }
    cache.write_record(tmp_path / "reconstruction" / "pushes_aaa.json", old)
    other = dataclasses.replace(p, trials=8)  # another cell of the study is not confused with it
    cache.write_record(tmp_path / "reconstruction" / "pushes_bbb.json", {**now, "protocol": dataclasses.asdict(other)})
    got = find_condition("pushes", p, models, tmp_path)
    assert got["object_total_mm"]["Transformer"] == [9.0] and got["stale"] is True
    cache.write_record(tmp_path / "reconstruction" / "pushes_ccc.json", now)
    got = find_condition("pushes", p, models, tmp_path)
    assert got["object_total_mm"]["Transformer"] == [5.0] and got["stale"] is False
    assert find_condition("pushes", p, ["Transformer"], tmp_path) is None  # other models
    monkeypatch.setattr(cache, "code_fingerprint", lambda kind=None: "changed-code")
    assert find_condition("pushes", p, models, tmp_path)["stale"] is True


def test_a_claim_never_compares_cells_of_two_codes():
    def run(d, p):
        rpm = {"pt_joint": 9.0, "pt_joint_w1": 3.0, "pt_joint_w3": 3.5}[d.name]
        return {"per_trial": {m: [rpm] * 8 for m in ("rpm", "dc", "dfsr")}}

    policies = {n: Path(n) for n in ("pt_joint", "pt_joint_w1", "pt_joint_w3")}
    pairs = lambda rows: {(r["better"], r["worse"]) for r in rows}  # noqa: E731
    both = claims.policy_rows(policies, EvalProtocol(trials=8, seconds=2.0), run)
    assert ("pt_joint", "pt_joint_w1") in pairs(both) and ("pt_joint", "pt_joint_w3") in pairs(both)
    stale = frozenset({"pt_joint_w1", "pt_joint_w3"})  # read from records of another model
    assert pairs(claims.policy_rows(policies, EvalProtocol(trials=8, seconds=2.0), run, stale=stale)) == set()
    # seed 0 evaluated by this code, seeds 1-2 read from another's: compared with neither kind
    mixed = frozenset({"pt_joint"})
    assert pairs(claims.policy_rows(policies, EvalProtocol(trials=8, seconds=2.0), run, mixed=mixed)) == set()


def test_the_runner_evaluates_nothing_the_cache_holds(tmp_path):
    folder = _fake_policy(tmp_path, "pt_joint")
    p = EvalProtocol(trials=4, seconds=2.0)
    cache.store(folder, p, {"per_trial": {"rpm": [5.0]}}, tmp_path / "evals")
    logs: list[str] = []
    out = runner.run([runner.Cell("pt_joint", str(folder), p)] * 2, cache_dir=tmp_path / "evals", log=logs.append)
    assert out["evaluated"] == 0 and list(out["cells"].values())[0]["per_trial"]["rpm"] == [5.0]
    assert "1 cells (1 cached, 0 to evaluate" in logs[0]
    full = runner.cell_cost_s(runner.Cell("x", str(folder), EvalProtocol()))
    assert full == runner.CELL_COST_S["pt"] + runner.CELL_OVERHEAD_S["pt"]


def test_a_change_to_one_kinds_adapter_re_evaluates_that_kind_only(tmp_path, monkeypatch):
    for rel in cache.CODE + tuple(f for files in cache.ADAPTERS.values() for f in files):
        path = tmp_path / rel
        if path.suffix in (".py", ".yaml"):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(f"# {rel}\n")
        else:  # a package: one module in it
            path.mkdir(parents=True, exist_ok=True)
            (path / "module.py").write_text(f"# {rel}\n")
    monkeypatch.setattr(cache, "ROOT", tmp_path)

    def prints() -> dict:
        cache.code_fingerprint.cache_clear()
        return {k: cache.code_fingerprint(k) for k in (*cache.ADAPTERS, None)}

    try:
        before = prints()
        assert len(set(before.values())) == len(before)  # every kind has its own
        (tmp_path / "orca_lerobot/rollout/pair_policy.py").write_text("# a size router\n")
        after = prints()
        assert after["orca_rsl_rl_pair"] != before["orca_rsl_rl_pair"]
        assert all(after[k] == before[k] for k in ("orca_rsl_rl_mlp", "pt", None))
        (tmp_path / "orca_lerobot/sim/module.py").write_text("# other physics\n")
        assert all(v != after[k] for k, v in prints().items())  # the physics: every record
    finally:
        cache.code_fingerprint.cache_clear()  # the real tree's prints for the tests after this one
