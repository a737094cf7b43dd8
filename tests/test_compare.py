"""orca-lerobot compare: two evaluations, the right test for how they were drawn, errors named."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot.eval.compare import CompareError, compare_records, load_record, paired, report

CLI = str(Path(sys.executable).parent / "orca-lerobot")


def record(rpm, dc, seed=12345, cube=55.0, speed=-1.5) -> dict:
    """An ``evaluate --json`` result as the command writes it (per-trial values and the cell)."""
    return {
        "per_trial": {"rpm": list(rpm), "dc": list(dc), "dfsr": [None if r == 0 else 100.0 for r in rpm]},
        "cell": {"cube_mm": cube, "speed": abs(speed), "direction": "-z" if speed < 0 else "+z"},
        "cube_mm": cube,
        "trials": len(rpm),
        "seconds": 60.0,
        "seed": seed,
        "speed": speed,
        "world": "sim",
        "condition": "nominal",
    }


def test_the_same_cell_and_seed_is_paired_by_trial_and_a_cache_record_matches_an_evaluate_file():
    a = record([5.0] * 8, [0] * 8)
    cached = {"per_trial": a["per_trial"], "protocol": {
        "cube_size_mm": 55.0, "speed": 1.5, "direction": "-z", "trials": 8, "seconds": 60.0, "seed": 12345,
        "world": "sim", "condition": "nominal"}}  # fmt: skip
    assert paired(a, cached)
    assert not paired(a, record([5.0] * 8, [0] * 8, seed=777))
    assert not paired(a, record([5.0] * 8, [0] * 8, speed=1.5))


def test_a_policy_faster_on_every_paired_trial_is_told_apart_and_a_copy_is_not():
    rng = np.random.default_rng(0)
    base = rng.uniform(2.0, 6.0, 32)
    slow, fast = record(base, [1] * 32), record(base + rng.uniform(1.0, 3.0, 32), [0] * 32)
    rpm, _, c = compare_records(fast, slow)["rpm"]
    assert c.p < 1e-5 and c.effect == pytest.approx(1.0) and 1.0 < c.diff.mean < 3.0
    assert rpm["mean"] == pytest.approx(float(np.mean(fast["per_trial"]["rpm"])), abs=1e-3)
    dc = compare_records(fast, slow)["dc"][2]
    assert dc.effect == pytest.approx(-1.0)  # fewer drops: r < 0 (A smaller)
    same = compare_records(slow, slow)["rpm"][2]
    assert same.p == 1.0 and same.effect == 0.0
    # trials where one side is undefined (no DFSR without a turn) leave the pair out
    assert compare_records(record([0.0] + [4.0] * 7, [0] * 8), record([3.0] * 8, [0] * 8))["dfsr"][2].n_a == 7


def test_different_protocols_are_compared_as_independent_samples():
    a, b = record([6.0] * 16, [0] * 16, seed=1), record(np.linspace(1, 3, 16), [0] * 16, seed=2)
    text = report(a, b, ("a.json", "b.json"), ("rpm",))
    assert "Mann-Whitney" in text and "| rpm |" in text


def test_bad_input_is_named_with_the_file_and_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"rpm": {"mean": 3.0}}))
    with pytest.raises(CompareError, match=r"bad\.json: no per_trial\.rpm"):
        load_record(bad)
    with pytest.raises(CompareError, match="unknown speed"):
        compare_records(record([1.0], [0]), record([1.0], [0]), ("speed",))
    good = tmp_path / "good.json"
    good.write_text(json.dumps(record([4.0, 5.0], [0, 1])))
    out = subprocess.run([CLI, "compare", str(good), str(tmp_path / "missing.json")], capture_output=True, text=True)
    assert out.returncode != 0 and "missing.json: not a readable JSON evaluation" in out.stderr
    out = subprocess.run([CLI, "compare", str(good), str(good), "--metrics", "rpm"], capture_output=True, text=True)
    assert out.returncode == 0 and "paired by trial" in out.stdout and "| rpm | 4.50" in out.stdout


def test_tracking_error_is_the_distance_from_the_command_and_a_policy_nearer_it_scores_lower():
    rng = np.random.default_rng(1)
    speed = 0.5
    near, far = record([3.0] * 32, [0] * 32, speed=-speed), record([6.0] * 32, [0] * 32, speed=-speed)
    near["per_trial"]["omega_z"] = list(speed + rng.normal(0.0, 0.05, 32))  # turning at the command
    far["per_trial"]["omega_z"] = list(2 * speed + rng.normal(0.0, 0.05, 32))  # twice as fast: faster, not better
    a, b, c = compare_records(near, far, ("tracking_error", "omega_z"))["tracking_error"]
    assert a["mean"] < 0.06 and b["mean"] == pytest.approx(speed, abs=0.05)
    assert c.p < 1e-5 and c.effect == pytest.approx(-1.0)  # A's error smaller on every paired trial
    assert compare_records(near, far, ("omega_z",))["omega_z"][2].effect == pytest.approx(-1.0)
    cached = {"per_trial": near["per_trial"], "cell": {"cube_mm": 55.0, "speed": speed, "direction": "-z"},
              "protocol": {"cube_size_mm": 55.0, "speed": 1.5, "direction": "+z", "trials": 32, "seconds": 60.0,
                           "seed": 12345, "world": "sim", "condition": "command_-0.5"}}  # fmt: skip
    assert compare_records(cached, cached, ("tracking_error",))["tracking_error"][0]["mean"] < 0.06  # vs 0.5, not 1.5
    without = record([3.0] * 4, [0] * 4)  # no omega_z recorded: the derived metric is left out
    assert "tracking_error" not in compare_records(without, without)


def test_seed_blocks_pool_into_one_paired_side_and_a_block_of_another_cell_is_refused(tmp_path):
    from orca_lerobot.eval.compare import load_pooled

    rng = np.random.default_rng(1)
    files = {}
    for name, shift in (("a", 0.6), ("b", 0.0)):
        for seed in (55555, 77777):
            base = rng.uniform(2.0, 6.0, 16) if name == "a" else files[("a", seed)][1]
            rec = record(base - shift, [0] * 16, seed=seed)
            path = tmp_path / f"{name}_{seed}.json"
            path.write_text(json.dumps(rec))
            files[(name, seed)] = (path, base)
    a = load_pooled(f"{files[('a', 55555)][0]},{files[('a', 77777)][0]}")
    b = load_pooled(f"{files[('b', 55555)][0]},{files[('b', 77777)][0]}")
    assert len(a["per_trial"]["rpm"]) == 32 and paired(a, b) and a["protocol"]["seed"] == "55555+77777"
    c = compare_records(b, a)["rpm"][2]  # b is 0.6 RPM faster on each of the 32 pooled trials
    assert c.n_a == 32 and c.p < 1e-5 and c.diff.mean == pytest.approx(0.6, abs=1e-6)
    assert not paired(a, load_record(files[("b", 55555)][0]))  # a block against the pool is not paired
    other = tmp_path / "other.json"
    other.write_text(json.dumps(record([1.0] * 16, [0] * 16, seed=88888, cube=65.0)))
    with pytest.raises(CompareError, match="another cell"):
        load_pooled(f"{files[('a', 55555)][0]},{other}")
    with pytest.raises(CompareError, match="seed block twice"):
        load_pooled(f"{files[('a', 55555)][0]},{files[('a', 55555)][0]}")
