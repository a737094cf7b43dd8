"""Joints held at the task's home pose for the first iterations of a training (a gait curriculum).

Every -z run from scratch settles on one gait: the thumb alone drives the cube (99% or more of the
driving torque about z, scripts/measure_drive_torque.py), the fingers touch it in under 3% of
the frames, and the gait plateaus at 4-7 RPM on the curve. The +z gait drives with the fingers' pp
links and holds with the thumb. Holding the thumb still takes that attractor away, so PPO has to
find a finger gait first; releasing it later lets the thumb join. The lock acts on the joint targets after the actor's
action map, in training and in the learning curve's evaluation alike. An actor exported while the
lock holds carries it baked in (``write_home`` on a copy), so the protocol evaluates what the curve did.

At the release (``hand_over``) the actor's outputs for the held joints are made the home pose:
its last layer's rows for them get zero weights and the home action as bias, so the release
changes nothing at first and PPO explores the joints from where the lock held them. The actor
never learned those outputs while they were overridden: released as they were, the thumb went
wherever they pointed and the -z finger gait of seed 8000 (with ``finger_sweep``) fell from 7.1 to
0.2 RPM on the curve at the release (reports/teacher_neg_experiments.md).

Measured: with the thumb held, -z from scratch stayed at 0.06-0.14 RPM over 16 min (seed 8000;
without the lock 8.2 RPM at 2 min); with ``finger_sweep`` as well, the fingers found a -z gait,
which kept going once released with the thumb's exploration std at 0.1 (``hand_over``'s ``std``):
the shipped -z.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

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

    def home_action(self) -> np.ndarray:
        """The actor outputs that the inner map takes onto the held joints' home pose."""
        if self.inner.scale is None:
            q = np.zeros(hand.NUM_JOINTS)
            q[self.index] = self.home
            return hand.joint_to_action(q)[self.index]
        return (self.home - np.asarray(self.inner.home)[self.index]) / self.inner.scale

    def hand_over(self, actor: torch.nn.Module, std: float | None = None) -> None:
        """Release the lock with the actor's outputs for the held joints set to home and, given
        ``std``, their exploration noise set to it (a narrower search from home than the other
        joints' at the time)."""
        self.write_home(actor)
        if std is not None:
            with torch.no_grad():
                actor.distribution.std_param[torch.as_tensor(self.index)] = std
        self.active = False

    @torch.no_grad()
    def write_home(self, actor: torch.nn.Module) -> None:
        """Make the actor output home for the held joints whatever it sees: the last linear
        layer's rows for them get zero weights and the home action as bias."""
        last = [m for m in actor.modules() if isinstance(m, torch.nn.Linear)][-1]
        if last.out_features != hand.NUM_JOINTS:
            raise ValueError(f"the actor's last linear layer has {last.out_features} outputs, not {hand.NUM_JOINTS}")
        rows = torch.as_tensor(self.index)
        last.weight[rows] = 0.0
        last.bias[rows] = torch.as_tensor(self.home_action(), dtype=last.bias.dtype)
