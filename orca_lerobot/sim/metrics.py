"""The paper's four metrics, computed online per environment from the unwrapped cube yaw.

Definitions (exact, for N envs stepped at the control rate):

* The cube's yaw is unwrapped by integrating the z component of its rotation over each control
  step (the rotation vector of q_t q_{t-1}^-1), so it counts turns without wrapping.
* RPM = net yaw travelled in the commanded direction / 2 pi / minutes, floored at 0: complete
  rotations per minute, with back-and-forth oscillation cancelling (1 rad/s for 60 s is 9.55).
* Turns are counted each time the yaw has moved a further quarter turn (pi/2, the cube's
  symmetry) from the last counted point, in either direction; four are one complete rotation.
* RA  = quarter turns in the commanded direction / all quarter turns (NaN if there were none).
* DC  = drops during the trial.  A drop re-places the cube, and the turn in progress is lost.
* DFSR = successful rotation attempts / all attempts, where an attempt is one complete rotation
  (2 pi, either direction) and each drop ends one attempt unfinished; a success is a complete
  rotation in the commanded direction: DFSR = R+ / (R + DC) with R+ the commanded-way rotations
  and R all of them, so a cube turned the wrong way scores 0%, not 100%. NaN (n/a) when
  R + DC = 0: a cube that never moves never drops, and must not score 100%.  Means over trials
  skip the n/a trials.
* omega_z = net yaw in the commanded direction / seconds: the cube's mean angular velocity about
  z in rad/s, positive when it turns the commanded way.
"""

from __future__ import annotations

import numpy as np

QUARTER = np.pi / 2


class RotationMetrics:
    def __init__(self, num_envs: int, dt: float, direction: np.ndarray | float = 1.0):
        self.dt = dt
        self.direction = np.broadcast_to(np.sign(np.asarray(direction, dtype=float)), (num_envs,)).copy()
        self.yaw = np.zeros(num_envs)  # unwrapped yaw
        self.progress = np.zeros(num_envs)  # net yaw in the commanded direction
        self.anchor = np.zeros(num_envs)  # yaw at the last counted quarter turn
        self.correct = np.zeros(num_envs, dtype=int)
        self.wrong = np.zeros(num_envs, dtype=int)
        self.drops = np.zeros(num_envs, dtype=int)
        self.steps = np.zeros(num_envs, dtype=int)

    def update(self, yaw_delta: np.ndarray, dropped: np.ndarray | None = None) -> None:
        """One control step: the yaw change of each env, and which envs dropped the cube."""
        self.yaw += yaw_delta
        self.progress += yaw_delta * self.direction
        self.steps += 1
        moved = self.yaw - self.anchor
        n = np.trunc(moved / QUARTER).astype(int)  # whole quarter turns since the anchor
        self.anchor += n * QUARTER
        fwd = np.where(self.direction >= 0, n, -n)
        self.correct += np.maximum(fwd, 0)
        self.wrong += np.maximum(-fwd, 0)
        if dropped is not None and dropped.any():
            self.drops += dropped
            self.anchor[dropped] = self.yaw[dropped]

    def reset(self, ids: np.ndarray) -> None:
        for a in (self.yaw, self.progress, self.anchor):
            a[ids] = 0.0
        for a in (self.correct, self.wrong, self.drops, self.steps):
            a[ids] = 0

    def summary(self) -> dict[str, np.ndarray]:
        """Per-env RPM, RA (%), DFSR (%), DC and omega_z (rad/s, signed by the command)."""
        minutes = self.steps * self.dt / 60.0
        total = self.correct + self.wrong
        rotations = total / 4.0
        with np.errstate(invalid="ignore", divide="ignore"):
            rpm = np.where(minutes > 0, np.maximum(self.progress, 0.0) / (2 * np.pi) / minutes, 0.0)
            ra = np.where(total > 0, 100.0 * self.correct / total, np.nan)
            attempts = np.floor(rotations) + self.drops
            successes = np.minimum(np.floor(self.correct / 4.0), np.floor(rotations))
            dfsr = np.where(attempts > 0, 100.0 * successes / attempts, np.nan)
            omega_z = np.where(minutes > 0, self.progress / (minutes * 60.0), 0.0)
        return {"rpm": rpm, "ra": ra, "dfsr": dfsr, "dc": self.drops.astype(float), "omega_z": omega_z}


def mean_std(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std())


def strict_json(value):
    """``value`` with every non-finite float as None (JSON null): ``json.dumps`` would write bare
    NaN, which strict JSON readers refuse."""
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return strict_json(value.tolist())
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value
