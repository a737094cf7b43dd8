"""Scripted command sweeps around the task's home pose, inside the ROM.

Time is the tick count over ``fps`` rather than the wall clock, so a sweep is the same sequence of
targets however fast the loop that calls it runs (and a test can check it exactly).
"""

from __future__ import annotations

import numpy as np
from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from orca_lerobot import hand as H
from orca_lerobot.robots import features

from .config_orca_sweep import OrcaSweepConfig


def wave(pattern: str, phase: np.ndarray | float) -> np.ndarray:
    """Unit waves of ``phase`` (periods), all 0 at phase 0 and within [-1, 1]."""
    x = np.asarray(phase, dtype=float) % 1.0
    if pattern == "sine":
        return np.sin(2 * np.pi * x)
    if pattern == "ramp":
        return 1.0 - 4.0 * np.abs((x + 0.25) % 1.0 - 0.5)
    if pattern == "hold":
        return np.where(x == 0.0, 0.0, np.where(x < 0.5, 1.0, -1.0))
    raise ValueError(f"unknown pattern {pattern!r}")


def swept_joints(group: str) -> list[int]:
    if group == "all":
        return [i for i, j in enumerate(H.JOINTS) if j.group != "wrist"]
    return H.group_indices(group)


class OrcaSweep(features.ScriptedTeleopMixin, Teleoperator):
    config_class = OrcaSweepConfig
    name = "orca_sweep"

    def __init__(self, config: OrcaSweepConfig):
        super().__init__(config)
        self.config = config
        from orca_lerobot.sim.task import TaskConfig

        self.center = TaskConfig().home_pose()
        self.center[H.WRIST_INDEX] = 0.0
        self.half_span = 0.5 * (H.ROM_HIGH - H.ROM_LOW)
        self.mask = np.zeros(H.NUM_JOINTS, dtype=bool)
        self.mask[swept_joints(config.group)] = True
        self.tick = 0
        self._connected = False

    @property
    def is_connected(self) -> bool:
        return self._connected

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        self.tick = 0
        self._connected = True

    def target(self, tick: int) -> np.ndarray:
        """The joint targets (radians) of tick ``tick``."""
        c = self.config
        w = wave(c.pattern, tick / (c.fps * c.period_s))
        q = self.center + np.where(self.mask, c.amplitude * self.half_span * w, 0.0)
        return H.clamp_to_rom(q)

    @check_if_not_connected
    def get_action(self) -> dict[str, float]:
        q = self.target(self.tick)
        self.tick += 1
        return features.vector_to_action(q)

    @check_if_not_connected
    def disconnect(self) -> None:
        self._connected = False
