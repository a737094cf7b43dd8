"""A training env whose reward carries one more training-only term: the shared wrapper of the
shaping terms (teacher/finger_sweep.py, teacher/speed_tracking.py)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import torch
from tensordict import TensorDict

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import CubeRotationBatch


class ShapingTerm(Protocol):
    def bonus(self, reset: np.ndarray) -> np.ndarray:
        """(N,) this step's term, already times the control dt."""


def with_term(
    env_class: type[OrcaVecEnv], attr: str, build: Callable[[CubeRotationBatch], ShapingTerm]
) -> type[OrcaVecEnv]:
    """``env_class`` whose reward adds the term ``build(sim)``, kept as ``env.<attr>`` and logged as
    ``Episode_Reward/<attr>`` (per second, as rsl_rl logs the task's terms)."""

    class ShapedVecEnv(env_class):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            setattr(self, attr, build(self.sim))

        def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
            obs, reward, dones, extras = super().step(actions)
            bonus = getattr(self, attr).bonus(dones.numpy().astype(bool))
            extras["log"][f"Episode_Reward/{attr}"] = float(bonus.mean() / CONTROL_DT)
            return obs, reward + torch.as_tensor(bonus, dtype=reward.dtype), dones, extras

    return ShapedVecEnv
