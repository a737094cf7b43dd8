"""The reset pose and cube placement for each cube size: the pre-grasp, opened just enough.

The pre-grasp was found for the 55 mm cube (fingertips about 4 mm from its sides); a 65 mm cube
placed in it starts inside the fingers (by 1-3 mm, more with the placement's jitter) and inside
the thumb's base link, and the solver throws it. For each size, once on a 1 mm grid (then
interpolated), by bisection with MuJoCo's geom distance, for the cube at the largest reset yaw:
1. the cube's placement moves away from the thumb base until the base clears it by
   ``open_clearance`` (p* stays the palm's centre: the placement is only where a reset puts it);
2. the pose is ``home + t (open - home)`` with the smallest ``t`` in [0, 1] at which every other
   finger link clears the resting cube by ``open_clearance``.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from orca_lerobot.constants import target_position
from orca_lerobot.sim.model import CUBE_GEOMETRY_FIELDS, CUBE_SIZE_RANGE_MM, joint_qpos_addr, write_cube_size
from orca_lerobot.sim.rotations import yaw_quat
from orca_lerobot.sim.task import TaskConfig

PALM_BODIES = ("right_tower", "right_palm")  # the cube rests on these: not fingers to clear
THUMB_BASE = "right_thumb_mp_col0"  # fixed beside the palm's centre: the cube moves away from it


class PregraspTable:
    def __init__(self, model: mujoco.MjModel, cfg: TaskConfig, palm_top: float):
        self.home, self.open = cfg.home_pose(), cfg.open_pose()
        self.sizes = np.arange(CUBE_SIZE_RANGE_MM[0], CUBE_SIZE_RANGE_MM[1] + 0.5, 1.0)
        rows = [self._solve(model, cfg, palm_top, s) for s in self.sizes]
        self.offset = np.array([r[0] for r in rows])  # (S, 2) xy shift of p* (m)
        self.t = np.array([r[1] for r in rows])

    def pose(self, size_mm: np.ndarray) -> np.ndarray:
        """(N,) cube edges (mm) -> (N, 17) reset poses (radians)."""
        t = np.interp(size_mm, self.sizes, self.t)
        return self.home + t[:, None] * (self.open - self.home)

    def xy_offset(self, size_mm: np.ndarray) -> np.ndarray:
        """(N,) cube edges (mm) -> (N, 2) shift of the cube's target from the palm centre (m)."""
        return np.stack([np.interp(size_mm, self.sizes, self.offset[:, k]) for k in range(2)], -1)

    def _solve(self, model: mujoco.MjModel, cfg: TaskConfig, top: float, size_mm: float) -> tuple:
        m = _copy_with_cube(model, size_mm)
        d = mujoco.MjData(m)
        cube, base = m.geom("cube").id, m.geom(THUMB_BASE).id
        palm = {m.body(b).id for b in PALM_BODIES}
        fingers = [g for g in range(m.ngeom) if g not in (cube, base) and m.geom_bodyid[g] not in palm]
        adr = m.jnt_qposadr[m.joint("cube").id]
        centre = target_position(size_mm)
        centre[2] = top + 0.002 + size_mm / 2000.0
        yaws = [yaw_quat(np.deg2rad(y)) for y in (-cfg.reset_yaw_deg, cfg.reset_yaw_deg)]  # the worst reset yaws
        jq, frame = joint_qpos_addr(m), np.zeros(6)
        d.qpos[jq] = self.home
        mujoco.mj_kinematics(m, d)
        away = centre[:2] - d.geom_xpos[base][:2]
        away /= np.linalg.norm(away)
        shift, t = 0.0, 0.0

        def gap(geoms: list[int]) -> float:
            """The smallest distance of ``geoms`` to the cube over both reset yaws."""
            out = np.inf
            for q in yaws:
                d.qpos[adr : adr + 3] = centre
                d.qpos[adr : adr + 2] += shift * away
                d.qpos[adr + 3 : adr + 7] = q
                d.qpos[jq] = self.home + t * (self.open - self.home)
                mujoco.mj_kinematics(m, d)
                out = min(out, *(mujoco.mj_geomDistance(m, d, g, cube, 0.05, frame) for g in geoms))
            return out

        def base_clear(x: float) -> bool:
            nonlocal shift
            shift = x
            return gap([base]) >= cfg.open_clearance

        shift = _smallest(base_clear, 0.02)

        def fingers_clear(x: float) -> bool:
            nonlocal t
            t = x
            return gap(fingers) >= cfg.open_clearance

        t = _smallest(fingers_clear, 1.0)
        return shift * away, t


def _smallest(ok, hi: float, iterations: int = 12) -> float:
    """The smallest x in [0, hi] with ok(x), for ok monotone in x (hi when none is)."""
    if ok(0.0):
        return 0.0
    lo = 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def _copy_with_cube(model: mujoco.MjModel, size_mm: float) -> mujoco.MjModel:
    """A copy of the model whose cube has edge ``size_mm`` (the fields a batch writes per env)."""
    m = copy.deepcopy(model)
    fields = {name: getattr(m, name)[None] for name in (*CUBE_GEOMETRY_FIELDS, "body_mass", "body_inertia")}
    write_cube_size(fields, [0], [size_mm], m.geom("cube").id, m.body("cube").id)
    return m
