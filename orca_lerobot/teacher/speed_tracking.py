"""A training-only term paying the cube's smoothed yaw rate for matching the commanded speed.

Why: every teacher turns at 1.1-1.3 rad/s whatever the command (reports/teacher_neg_experiments.md),
and doubling or quadrupling the task's speed term did not slow one down. That term reads the
per-step |omega|, whose spread within a gait (measured on the shipped +z at a 0.5 rad/s command:
omega_z 0.55-1.8 rad/s from the 10th to the 90th percentile, std 0.55) flattens its kernel: the
gait at 1.15 rad/s earns 0.32 of it, one at the command with the same spread little more. What
tracking asks for is the mean, so this term reads the yaw rate low-passed over ``tau_s``
(an EMA of the per-step omega_z, signed by the command) and pays
``weight * exp(-|rate - |omega*|| / sigma)``: near its full weight at the command, about nothing
at twice it. The learning curve measures the task (its own sims) throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import CubeRotationBatch
from orca_lerobot.teacher.shaping_env import with_term


@dataclass
class SpeedTrackingConfig:
    weight: float = 0.0  # reward per step at the command, before the task's dt; 0: off
    sigma: float = 0.2  # rad/s: the kernel's width
    tau_s: float = 0.5  # s: the low-pass's time constant

    def __post_init__(self) -> None:
        if self.weight < 0 or self.sigma <= 0 or self.tau_s <= 0:
            raise ValueError(f"speed_tracking: weight must be >= 0, sigma and tau_s > 0, got {self}")

    @property
    def keep(self) -> float:
        """The EMA's weight on its previous value per control step."""
        return math.exp(-CONTROL_DT / self.tau_s)


class SpeedTrackingShaping:
    """The term of one training env's batch; ``bonus`` once after every step."""

    def __init__(self, cfg: SpeedTrackingConfig, sim: CubeRotationBatch):
        self.cfg, self.sim = cfg, sim
        self.rate = np.zeros(sim.n)  # the low-passed yaw rate, signed by the command

    def bonus(self, reset: np.ndarray) -> np.ndarray:
        """(N,) this step's term (already times the control dt, as the task's terms); an env that
        ended this step starts its next episode's rate at rest."""
        s, k = self.sim, self.cfg.keep
        self.rate = k * self.rate + (1.0 - k) * np.sign(s.speed) * s.omega[:, 2]
        term = self.cfg.weight * np.exp(-np.abs(self.rate - np.abs(s.speed)) / self.cfg.sigma)
        self.rate[reset] = 0.0
        return CONTROL_DT * term


def with_speed_tracking(env_class: type[OrcaVecEnv], cfg: SpeedTrackingConfig) -> type[OrcaVecEnv]:
    """``env_class`` whose reward carries the term (``env.speed_tracking``)."""
    return with_term(env_class, "speed_tracking", lambda sim: SpeedTrackingShaping(cfg, sim))
