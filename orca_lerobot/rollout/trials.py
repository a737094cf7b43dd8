"""The paper's evaluation protocol in batched simulation: trials x seconds at a fixed command.

Each trial is one environment of a batch in trial mode (a drop re-places the cube and the trial
goes on), with domain randomization and sensor models on, seeded ``seed + trial``.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np
import torch
from tensordict import TensorDict
from tqdm import tqdm

from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.sim.metrics import mean_std
from orca_lerobot.sim.task import CommandConfig


class BatchPolicy(Protocol):
    actor: str  # which kind of actor it is (an ACTOR_GROUPS key, or "pt")
    groups: tuple[str, ...]  # the observation groups it reads (policy groups or schema keys)

    def reset(self, ids: np.ndarray | None = None) -> None: ...

    def act(self, groups: TensorDict, raw: dict[str, np.ndarray]) -> np.ndarray: ...


def trial_sim_config(
    cube_size_mm: float,
    trials: int,
    seconds: float,
    seed: int,
    speed: float,
    nthread: int = 0,
    base: SimConfig | None = None,
    world: str = "sim",
) -> SimConfig:
    base = base or SimConfig()
    task = dataclasses.replace(
        base.task, episode_seconds=seconds, command=dataclasses.replace(CommandConfig(), fixed_speed=speed)
    )
    return dataclasses.replace(
        base,
        num_envs=trials,
        cube_size_mm=cube_size_mm,
        cube_size_range_mm=None,  # a trial's cube is the one asked for, not the training range
        seed=seed,
        trial_mode=True,
        nthread=nthread,
        task=task,
        world=world,
    )


class NonFiniteActionError(ValueError):
    """A policy answered with NaN or inf: its trials would score a cube that never moved."""


def check_actions(action: np.ndarray, step: int, name: str) -> np.ndarray:
    """``action`` if every entry is finite; else raise naming the policy, the step and the trials."""
    action = np.asarray(action)
    bad = ~np.isfinite(action).reshape(len(action), -1).all(axis=1)
    if bad.any():
        trials = np.flatnonzero(bad)
        raise NonFiniteActionError(
            f"{name}: non-finite action at step {step} in {len(trials)} of {len(action)} trials "
            f"(first: trial {int(trials[0])}); the policy is broken (NaN weights or normalization stats?)"
        )
    return action


def check_groups(policy: BatchPolicy, observation: dict, name: str) -> None:
    """Every observation group the policy declares must be one the task emits: a policy folder
    made for another schema fails here, naming what it misses, not deep inside its forward."""
    missing = [g for g in policy.groups if g not in observation]
    if missing:
        raise ValueError(f"{name}: reads observation groups the task does not emit: {', '.join(missing)}")


def run_trials(policy: BatchPolicy, cfg: SimConfig, progress: bool = False, name: str = "policy") -> dict:
    """Run one trial per env for the task's episode length; per-trial metrics and mean +- std.
    ``name`` (the policy's folder) is what a non-finite action's error names."""
    from orca_lerobot.rollout.vecenv import OrcaVecEnv

    if cfg.num_envs <= 0 or not cfg.task.episode_seconds > 0:
        raise ValueError(f"trials ({cfg.num_envs}) and seconds ({cfg.task.episode_seconds}) must be positive")
    env = OrcaVecEnv(cfg)
    check_groups(policy, env.raw, name)
    policy.reset()
    steps = env.sim.max_steps
    groups = env.get_observations()
    for step in tqdm(range(steps), desc="evaluate", unit="step", disable=not progress, leave=False):
        action = check_actions(policy.act(groups, env.raw), step, name)
        groups, _, _, _ = env.step(torch.as_tensor(action))
    per_trial = env.sim.metrics.summary()
    out = {"per_trial": {k: v.round(4).tolist() for k, v in per_trial.items()}}
    for k, v in per_trial.items():
        m, s = mean_std(v)
        out[k] = {"mean": m, "std": s}
    return out


def mean_pm_std(result: dict, key: str) -> str:
    """``12.00 ± 0.50`` for one metric of a ``run_trials`` result; ``n/a`` when undefined (RA
    before any quarter turn, DFSR without a rotation or a drop)."""
    m, s = result[key]["mean"], result[key]["std"]
    return "n/a" if m is None or m != m else f"{m:.2f} ± {s:.2f}"


def format_metrics(result: dict) -> str:
    m = {k: mean_pm_std(result, k) for k in ("rpm", "ra", "dfsr", "dc")}
    pct = {k: m[k] + ("" if m[k] == "n/a" else "%") for k in ("ra", "dfsr")}
    return f"RPM {m['rpm']} | RA {pct['ra']} | DFSR {pct['dfsr']} | DC {m['dc']}"
