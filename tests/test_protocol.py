"""The protocol, its grid of conditions, its statistics and its cache."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from orca_lerobot.eval import cache, conditions, stats
from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.protocol import EvalProtocol
from orca_lerobot.teacher.policy import export_random_actor

ROOT = Path(__file__).resolve().parents[1]


def test_protocol_defaults_and_refusals():
    p = EvalProtocol()
    assert (p.trials, p.seconds, p.cube_size_mm, p.speed) == (32, 60.0, 55.0, 1.5)
    assert EvalProtocol(direction="-z").signed_speed == -1.5
    for bad, match in [
        ({"trials": 0}, "--trials"),
        ({"seconds": -1}, "--seconds"),
        ({"speed": float("nan")}, "--speed"),
    ]:
        with pytest.raises(ValueError, match=match):
            EvalProtocol(**bad)
    with pytest.raises(ValueError, match="--cube"):
        EvalProtocol(cube_size_mm=80)


def _training_seed_ranges() -> list[tuple[str, int, int]]:
    """(file, first, last) seeds every training and collection config can draw."""
    out = []
    for f in sorted([*ROOT.glob("configs/*.yaml"), *ROOT.glob("datasets/recipes/*.yaml")]):
        cfg = yaml.safe_load(f.read_text()) or {}
        sim = cfg.get("sim", cfg)
        if "seed" not in sim:
            continue
        n = int(sim.get("num_envs", 256)) + int(cfg.get("num_episodes", 0))
        out.append((f.name, int(sim["seed"]), int(sim["seed"]) + n))
    return out


def test_evaluation_seeds_are_never_training_seeds():
    ranges = _training_seed_ranges()
    assert any(name == "teacher.yaml" for name, _, _ in ranges)
    seeds = set(EvalProtocol().trial_seeds)
    for name, lo, hi in ranges:
        assert not seeds & set(range(lo, hi + 1)), f"{name} trains on evaluation seeds"


def test_every_grid_condition_builds_its_simulation():
    names = conditions.condition_names()
    assert {"nominal", "cube_45", "cube_65", "latency_plus1", "pushes", "command_-0.5"} <= set(names)
    for name in names:
        cfg = conditions.sim_config(EvalProtocol(condition=name, trials=2))
        assert cfg.num_envs == 2 and cfg.trial_mode
    low = conditions.sim_config(EvalProtocol(condition="cube_friction_low"))
    assert low.randomization.cube_friction == (0.3, 0.3)
    assert conditions.resolve(EvalProtocol(condition="command_-0.5")).signed_speed == -0.5
    assert conditions.sim_config(EvalProtocol(condition="cube_65")).cube_size_mm == 65
    with pytest.raises(ValueError, match="not in"):
        conditions.sim_config(EvalProtocol(condition="nope"))
    with pytest.raises(ValueError, match="unknown field 'frction'"):
        conditions._replace(conditions.sim_config(EvalProtocol()), {"randomization": {"frction": 1}}, "test")


def test_intervals_and_tests_behave():
    rng = np.random.default_rng(0)
    a, b = rng.normal(10, 1, 32), rng.normal(8, 1, 32)
    ci = stats.bootstrap_ci(a)
    assert ci.lo < a.mean() < ci.hi and ci.hi - ci.lo < 1.5
    c = stats.compare(a, b)
    assert c.p < 1e-5 and c.effect > 0.6 and c.diff.lo > 0
    same = stats.compare(a, a + rng.normal(0, 1e-9, 32))
    assert same.p > 0.5
    assert stats.verdict(c, +1, m=6) == "agrees" and stats.verdict(c, -1, m=6) == "disagrees"
    assert stats.verdict(stats.compare(a[:3], b[:3] + 1.9), +1, m=6) == "inconclusive"
    wide = stats.hierarchical_ci([a, a + 5, a - 5])
    assert wide.hi - wide.lo > ci.hi - ci.lo  # a seed's luck widens the interval
    assert stats.bootstrap_ci([None, float("nan")]).fmt() == "n/a"


def test_a_cell_is_cached_and_refreshed_when_the_weights_change(tmp_path):
    policy = export_random_actor(tmp_path / "p", seed=0)
    protocol = EvalProtocol(trials=2, seconds=1.0)
    first = evaluate_cell(policy, protocol, cache_dir=tmp_path / "cache")
    assert set(first["ci95"]) >= {"rpm", "dc", "omega_z"} and first["git_commit"]
    record = cache.record_path(policy, protocol, tmp_path / "cache")
    json.loads(record.read_text())  # strict JSON
    record.write_text(json.dumps({**first, "marker": 1}))
    assert evaluate_cell(policy, protocol, cache_dir=tmp_path / "cache")["marker"] == 1  # read, not rerun
    export_random_actor(tmp_path / "p", seed=1)  # new weights: a new key
    assert "marker" not in evaluate_cell(policy, protocol, cache_dir=tmp_path / "cache")
    other = dataclasses.replace(protocol, seed=7)
    assert cache.record_path(policy, other, tmp_path / "cache") != cache.record_path(
        policy, protocol, tmp_path / "cache"
    )
