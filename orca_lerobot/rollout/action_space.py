"""The PPO actor's action space, and its map onto the task's joint targets (radians).

The task (and every dataset, robot and evaluation) speaks absolute joint targets in radians. The
paper's mapping spreads an actor's [-1, 1] over the ROM, which puts a zero action at the middle of
the ROM, far from the cube, so exploration seldom touches it. A residual around the pre-grasp home
pose (target = home + scale * a radians, clamped to the ROM), as MuJoCo Playground's LEAP-hand
rotate-z uses with scale 0.6, starts every joint beside the cube. The map lives with the actor:
training applies it in ``OrcaVecEnv``, a shipped policy applies it in ``RslRlPolicy.act``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orca_lerobot import hand


@dataclass(frozen=True)
class ActionMap:
    scale: float | None  # None: the paper's absolute mapping over the ROM
    home: tuple[float, ...] = ()  # radians, paper joint order (residual only)

    def __post_init__(self):
        if self.scale is not None and len(self.home) != hand.NUM_JOINTS:
            raise ValueError(f"a residual action map needs a {hand.NUM_JOINTS}-joint home, got {len(self.home)}")

    def to_joint(self, a: np.ndarray) -> np.ndarray:
        """Actor outputs (N, 17) in [-1, 1] to the task's joint targets (radians, within the ROM)."""
        a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
        if self.scale is None:
            return hand.action_to_joint(a)
        return hand.clamp_to_rom(np.asarray(self.home) + self.scale * a)

    def to_meta(self) -> dict:
        return {"action_scale": self.scale, "action_home": list(self.home)}

    @classmethod
    def from_meta(cls, meta: dict) -> ActionMap:
        return cls(meta.get("action_scale"), tuple(meta.get("action_home", ())))

    @classmethod
    def from_scale(cls, scale: float | None, home: np.ndarray) -> ActionMap:
        """The map of a training config's ``action_scale`` (None: the paper's absolute mapping)."""
        return cls(scale, tuple(float(x) for x in home) if scale is not None else ())
