"""The task's constants, on the ground floor: what the simulation, the robots, the datasets and
the policies must agree on, with no simulator needed to know them.

The goal command c = [omega*, p*]: the commanded angular velocity about world z and the target
cube position, the palm's free centre with the cube resting on it. ``PALM_TOP_Z`` is the palm
surface of the training model at the zero pose (``sim.model.palm_top``; a test keeps the two
equal), so the real hand's goal is the simulation's without building a MuJoCo model.
"""

from __future__ import annotations

import numpy as np

PHYSICS_HZ = 120
DECIMATION = 6  # physics steps per control step
CONTROL_HZ = PHYSICS_HZ // DECIMATION  # 20 Hz: the policy, the datasets' fps and the robots' loop
PHYSICS_DT = 1.0 / PHYSICS_HZ
CONTROL_DT = PHYSICS_DT * DECIMATION

TARGET_XY = (-0.01, 0.015)  # m, world frame: the palm's free centre, clear of the thumb base
PALM_TOP_Z = 0.023808  # m, world frame: the palm surface (sim.model.palm_top of the training model)
RESTING_GAP = 0.001  # m: p* holds the cube this far above the palm


def target_position(cube_size_mm: float | np.ndarray | None) -> np.ndarray:
    """p* for one cube size ((3,)) or N sizes ((N, 3)): the cube resting on the palm's centre."""
    half = np.asarray(0.0 if cube_size_mm is None else cube_size_mm, dtype=float) / 2000.0
    out = np.zeros((*half.shape, 3))
    out[..., :2] = TARGET_XY
    out[..., 2] = PALM_TOP_Z + half + RESTING_GAP
    return out


def cube_size_from_target(target_z: float | np.ndarray) -> np.ndarray:
    """The cube edge (mm) that ``target_position`` put at p*_z: a goal carries the cube's size."""
    return 2000.0 * (np.asarray(target_z, dtype=float) - PALM_TOP_Z - RESTING_GAP)


def goal_command(speed: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N,) signed speeds about +z and a (3,) or (N, 3) target to the (N, 6) goal [omega*, p*]."""
    speed = np.asarray(speed, dtype=float)
    c = np.zeros((len(speed), 6))
    c[:, 2] = speed
    c[:, 3:] = target
    return c
