"""Joints held at the task's home pose for the first iterations of a training (a gait curriculum).

Every -z run from scratch settles on one gait: the thumb alone drives the cube (99% or more of the
driving torque about z, scripts/measure_drive_torque.py), the fingers touch it in under 3% of
the frames, and the gait plateaus at 4-7 RPM on the curve. The +z gait drives with the fingers' pp
links and holds with the thumb. Holding the thumb still takes that attractor away, so PPO has to
find a finger gait first; releasing it later lets the thumb join. The lock acts on the joint targets after the actor's
action map, in training and in the learning curve's evaluation alike; an exported actor carries no
lock (ship a run only after its lock is released).

Measured: with the thumb held, -z from scratch stayed at 0.06-0.14 RPM over 16 min (seed 8000;
without the lock 8.2 RPM at 2 min), so no shipped config uses it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from orca_lerobot import hand
from orca_lerobot.rollout.action_space import ActionMap


class LockedActionMap:
    """``inner``'s joint targets with ``joints`` replaced by ``home`` (radians) while ``active``."""

    def __init__(self, inner: ActionMap, joints: Sequence[str], home: np.ndarray):
        self.inner = inner
        self.index = np.array([hand.joint_index(n) for n in joints], dtype=int)
        self.home = np.asarray(home, dtype=float)[self.index]
        self.active = True

    def to_joint(self, a: np.ndarray) -> np.ndarray:
        q = self.inner.to_joint(a)
        if self.active:
            q[:, self.index] = self.home
        return q

    def to_meta(self) -> dict:
        return self.inner.to_meta()  # the lock is the training's, not the actor's
