"""One cell of the evaluation: a policy under the protocol, in a world and a grid condition,
with 95% intervals, read from the on-disk cache when nothing that makes it has changed."""

from __future__ import annotations

import time
from pathlib import Path

import torch

from orca_lerobot.eval import cache
from orca_lerobot.eval.conditions import resolve, sim_config
from orca_lerobot.eval.stats import bootstrap_ci
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.rollout.trials import run_trials
from orca_lerobot.sim.metrics import strict_json

METRICS = ("rpm", "ra", "dfsr", "dc", "omega_z")


def evaluate_cell(
    policy_dir: str | Path,
    protocol: EvalProtocol = PROTOCOL,
    use_cache: bool = True,
    cache_dir: Path = cache.CACHE_DIR,
    progress: bool = False,
    name: str | None = None,
) -> dict:
    """Per-trial metrics, mean and std, and ``ci95`` (bootstrap over trials) for each metric.
    ``name``: the record's folder under ``cache_dir`` (default: the policy folder's name)."""
    if use_cache and (hit := cache.load(policy_dir, protocol, cache_dir, name)) is not None:
        return hit
    from orca_lerobot.rollout.load import load_policy

    torch.set_num_threads(1)  # batch-of-trials inference: one thread, the physics has the rest
    t0 = time.perf_counter()
    policy = load_policy(policy_dir)
    result = run_trials(policy, sim_config(protocol), progress=progress, name=str(policy_dir))
    result["ci95"] = {k: bootstrap_ci(result["per_trial"][k]).to_json() for k in METRICS}
    p = resolve(protocol)
    result["cell"] = {"cube_mm": p.cube_size_mm, "speed": p.speed, "direction": p.direction}
    result["wall_s"] = round(time.perf_counter() - t0, 2)  # what the cell cost (the report's estimate)
    result = strict_json(result)
    return cache.store(policy_dir, protocol, result, cache_dir, name) if use_cache else result
