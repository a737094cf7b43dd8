"""The one command path: a policy's joint targets (radians) -> the joint position command sent.

clamp to the ROM -> the task's EMA (``q_cmd = alpha q* + (1 - alpha) q_cmd_prev``) -> at most
``max_step_rad`` per tick and joint -> wrist at 0 when held.  The simulation's ``step``, the twin
and the real hand all call this one class, so "what the sim trained on" and "what the hand does"
cannot drift, and nothing needs to invert anything.  It works on one hand (``(17,)``) or a batch
of N (``(N, 17)``) alike.
"""

from __future__ import annotations

import numpy as np

from orca_lerobot import hand

# The command path's values, one place for the simulation (TaskConfig), the twin and the real hand
# (OrcaHandConfig): the EMA coefficient (value ours) and the most a joint command may move per
# control tick (rad). An evaluation without the rate limit is not the hand's: the +z teacher, trained
# with it, dropped the 65 mm cube within 5 s of the start in 15 of 32 trials when its targets went
# through unlimited (4.2 drops a trial; 0.03 with the limit).
EMA_ALPHA = 0.8
MAX_STEP_RAD = 0.3


class CommandShaper:
    """``prev_action`` / ``prev_command`` are the observation's definitions: after a tick,
    ``prev_action`` is the (clamped) target of that tick and ``prev_command`` the command sent."""

    def __init__(self, ema_alpha: float, max_step_rad: float | None, hold_wrist_zero: bool):
        if not 0.0 < ema_alpha <= 1.0:
            raise ValueError(f"ema_alpha must be in (0, 1], got {ema_alpha}")
        if max_step_rad is not None and not max_step_rad > 0:
            raise ValueError(f"max_step_rad must be positive or None, got {max_step_rad}")
        self.ema_alpha = ema_alpha
        self.max_step_rad = max_step_rad
        self.hold_wrist_zero = hold_wrist_zero
        self.reset(np.zeros(hand.NUM_JOINTS))

    def _hold(self, q: np.ndarray) -> np.ndarray:
        q = hand.clamp_to_rom(np.array(q, dtype=float))
        if self.hold_wrist_zero:
            q[..., hand.WRIST_INDEX] = 0.0
        return q

    def reset(self, q: np.ndarray, prev_action: np.ndarray | None = None, ids: np.ndarray | None = None) -> None:
        """Start from pose ``q`` (a measured pose, or the simulation's reset pose); with ``ids``,
        only those rows of a batch restart."""
        q = self._hold(q)
        prev = q.copy() if prev_action is None else hand.clamp_to_rom(np.asarray(prev_action, dtype=float))
        if ids is None:
            self.applied, self.prev_action = q, prev
        else:
            self.applied[ids], self.prev_action[ids] = q, prev

    def __call__(self, target: np.ndarray) -> np.ndarray:
        target = hand.clamp_to_rom(np.asarray(target, dtype=float).reshape(self.applied.shape))
        step = self.ema_alpha * (target - self.applied)
        if self.max_step_rad is not None:
            step = np.clip(step, -self.max_step_rad, self.max_step_rad)
        command = self._hold(self.applied + step)
        self.applied, self.prev_action = command, target
        return command.copy()

    @property
    def prev_command(self) -> np.ndarray:
        """The command last sent (the paper's q^cmd_{t-1} for the next observation)."""
        return self.applied.copy()
