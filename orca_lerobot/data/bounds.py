"""Physical bounds of the shared schema's values: what a finite value must also satisfy.

NaN is caught everywhere; a 1e6 rad joint angle is finite and just as wrong (a unit, scale or
wiring error), and so is a one-frame episode.  ``validate-dataset`` and ``ingest-mcap`` refuse
values outside these bounds, naming key, joint, episode and frame.  The defaults and their
reasons are here; ``ingest-mcap`` reads them from its config (``bounds:``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orca_lerobot import hand
from orca_lerobot.messages import capped

# joint-angle keys, checked against the joint table's ROM (hand.ROM_LOW/ROM_HIGH) plus the margin
ANGLE_KEYS = (
    "observation.joint_pos",
    "observation.motor_pos",
    "observation.prev_action",
    "observation.prev_command",
    "action",
    "observation.privileged.joint_pos",
)
VELOCITY_KEYS = ("observation.joint_vel", "observation.motor_vel", "observation.privileged.joint_vel")


@dataclass
class ValueBounds:
    # Sensors read a little past the ROM (calibration offsets, overshoot; the simulation's joint
    # limits are soft), never 20 degrees past it: beyond that the value is not a joint angle.
    rom_margin_rad: float = 0.35
    # Crossing the whole ROM (< 2 rad) in one 50 ms tick is ~40 rad/s; a differenced or measured
    # joint velocity beyond 100 rad/s is a unit or timing error, not motion.
    max_joint_speed_rad_s: float = 100.0
    # One frame has no velocity and no transition; 5 frames (0.25 s) is the shortest episode the
    # collectors write (collect_short's min_episode_steps).
    min_episode_frames: int = 5


def check_values(key: str, values: np.ndarray, bounds: ValueBounds) -> tuple[np.ndarray, str] | None:
    """Rows of ``values`` (frames, 17) outside the bounds of ``key`` and what is wrong, or None."""
    if key in ANGLE_KEYS:
        low, high = hand.ROM_LOW - bounds.rom_margin_rad, hand.ROM_HIGH + bounds.rom_margin_rad
        bad = (values < low) | (values > high)
        what = f"outside the joint's ROM by more than rom_margin_rad ({bounds.rom_margin_rad} rad)"
    elif key in VELOCITY_KEYS:
        bad = np.abs(values) > bounds.max_joint_speed_rad_s
        what = f"faster than max_joint_speed_rad_s ({bounds.max_joint_speed_rad_s} rad/s)"
    else:
        return None
    if not bad.any():
        return None
    return bad, what


def describe(key: str, values: np.ndarray, bad: np.ndarray, what: str) -> tuple[int, str]:
    """The first bad frame and a message naming the joints and the first value."""
    rows, cols = np.nonzero(bad)
    frame, joint = int(rows[0]), int(cols[0])
    joints = [hand.JOINT_NAMES[j] for j in np.unique(cols)]
    msg = f"{capped(joints)} {what} (first: {hand.JOINT_NAMES[joint]} = {values[frame, joint]:.6g})"
    return frame, msg
