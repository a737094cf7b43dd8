"""A freshly initialized teacher-architecture actor as a shipped folder: what tests, quick reports
and benchmarks drive the pipeline with when no trained policy is at hand."""

from __future__ import annotations

from pathlib import Path

import torch

from orca_lerobot.rollout.rsl_rl_policy import actor_model_cfg, build_actor, export_policy
from orca_lerobot.rollout.vecenv import ACTOR_GROUPS


def export_random_actor(out: str | Path, actor: str = "teacher", seed: int = 0, note: str = "random init") -> Path:
    """A freshly initialized (seeded) actor with the paper's architecture, as a shipped folder: the
    stand-in that tests, quick reports and benchmarks drive the pipeline with."""
    from orca_lerobot.rollout.vecenv import OrcaVecEnv
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.teacher.config import PPOConfig

    groups = OrcaVecEnv(SimConfig(num_envs=1, nthread=1), actor=actor).get_observations()
    dims = {k: int(groups[k].shape[-1]) for k in ACTOR_GROUPS[actor]}
    torch.manual_seed(seed)
    p = PPOConfig()
    cfg = actor_model_cfg(p.actor_hidden_dims, p.activation, p.init_std)
    return export_policy(build_actor(dims, actor, cfg), actor, dims, cfg, out, {"note": note})
