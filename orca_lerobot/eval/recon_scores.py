"""What the reconstruction study scores: RMSE over time of a reconstructed trajectory, and the
baselines that say what an RMSE is worth.

Per env: RMSE of each axis of the object position and of the position error's norm (total =
sqrt(mean_t |p_hat - p|^2)), in mm. The constant-mean predictor answers the mean true position of
the cell (over its envs and steps: the best constant in hindsight, a generous baseline); the
last-known position holds where the cube was placed (the trial's start, and each re-placement
after a drop, which moves the cube by more than ``REPLACE_JUMP_M`` in one step).
"""

from __future__ import annotations

import numpy as np

AXES = ("x", "y", "z")
BASELINES = ("constant mean", "last known")
REPLACE_JUMP_M = 0.025


def rmse(err: np.ndarray, axis: int = 0) -> np.ndarray:
    """Root mean square of an error array along ``axis`` (time)."""
    return np.sqrt(np.mean(np.square(err), axis=axis))


def position_rmse_mm(pred: np.ndarray, true: np.ndarray) -> dict[str, np.ndarray]:
    """(S, N, 3) trajectories in metres -> per-env per-axis RMSE (N, 3) and total RMSE of the error norm (N,), mm."""
    err = (np.asarray(pred) - np.asarray(true)) * 1000.0
    return {"axis": rmse(err, axis=0), "total": np.sqrt(np.mean(np.sum(err**2, axis=-1), axis=0))}


def constant_mean(truth: np.ndarray) -> np.ndarray:
    """(S, N, 3) -> the mean position over steps and envs, at every step and env."""
    return np.broadcast_to(truth.reshape(-1, truth.shape[-1]).mean(0), truth.shape).copy()


def last_known(truth: np.ndarray, jump_m: float = REPLACE_JUMP_M) -> np.ndarray:
    """(S, N, 3) -> the position at the last placement (step 0, or a one-step jump > ``jump_m``), held."""
    out = np.empty_like(truth)
    held = truth[0].copy()
    out[0] = held
    for t in range(1, len(truth)):
        moved = np.linalg.norm(truth[t] - truth[t - 1], axis=-1) > jump_m
        held[moved] = truth[t][moved]
        out[t] = held
    return out
