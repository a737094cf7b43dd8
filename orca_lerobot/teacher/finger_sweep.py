"""A training-only shaping term: the fingers' links sweeping around the cube in the commanded
direction while they touch it.

Why: every -z run finds the thumb gait within 3 min (the thumb drives, the fingers touch the cube
in under 3% of the frames) and stays on its plateau, capped by the palm's drag; holding the thumb
still left PPO with no gait at all (reports/teacher_neg_experiments.md). The +z gait drives the
cube with the fingers' pp links. The task's reward only pays for the cube's turning, which a finger
gait gives only once it works; this term pays for the motion a finger gait is made of: a finger
link within ``margin_mm`` of the cube moving about the cube's vertical axis in the commanded
direction earns its angular rate (clipped), moving the other way pays it back, so a finger that
rubs to and fro nets nothing and only a stroke with the return stroke lifted off earns. It fades
to zero over ``fade_start``-``fade_end`` learning iterations, after which the run trains on the
task's reward alone; the learning curve measures the task (its own sims) throughout.

The links are the index, middle, ring and pinky fingers' pp and ip capsules (the thumb's gait needs
no help); each capsule's distance to the cube's box is taken at its two ends and its middle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import CubeRotationBatch
from orca_lerobot.sim.rotations import quat_to_mat
from orca_lerobot.teacher.shaping_env import with_term

SWEEP_FINGERS = ("index", "middle", "ring", "pinky")
SWEEP_LINKS = ("pp", "ip")


@dataclass
class FingerSweepConfig:
    weight: float = 0.0  # reward per (rad/s) per touching link, before the task's dt; 0: off
    margin_mm: float = 3.0  # a link "touches" the cube within this distance of its box
    max_rate: float = 2.0  # rad/s: each link's rate is clipped to +-max_rate
    fade_start: int = 300  # learning iterations: full weight before, none from fade_end on
    fade_end: int = 600

    def __post_init__(self) -> None:
        if self.weight < 0 or self.margin_mm < 0 or self.max_rate <= 0:
            raise ValueError(f"finger_sweep: weight and margin_mm must be >= 0 and max_rate > 0, got {self}")
        if self.fade_end < self.fade_start:
            raise ValueError(f"finger_sweep.fade_end ({self.fade_end}) is before fade_start ({self.fade_start})")

    def scale(self, iteration: int) -> float:
        """1 before the fade, 0 from its end on, linear between."""
        if iteration >= self.fade_end:
            return 0.0
        if iteration < self.fade_start:
            return 1.0
        return 1.0 - (iteration - self.fade_start) / (self.fade_end - self.fade_start)


def box_distance(points: np.ndarray, centre: np.ndarray, rot: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance (m) from ``points`` (N, ..., 3) to each env's box (centre (N, 3), rotation (N, 3, 3),
    half size (N,)); 0 inside."""
    extra = (1,) * (points.ndim - 2)
    local = np.einsum("nji,n...j->n...i", rot, points - centre.reshape(-1, *extra, 3))
    outside = np.maximum(np.abs(local) - half.reshape(-1, *extra, 1), 0.0)
    return np.linalg.norm(outside, axis=-1)


def sweep_rates(pos: np.ndarray, vel: np.ndarray, centre: np.ndarray, centre_vel: np.ndarray) -> np.ndarray:
    """Each link's angular rate (rad/s) about the vertical axis through the cube's centre: (N, G)
    from link positions and velocities (N, G, 3) and the cube's (N, 3)."""
    r = pos[..., :2] - centre[:, None, :2]
    v = vel[..., :2] - centre_vel[:, None, :2]
    return (r[..., 0] * v[..., 1] - r[..., 1] * v[..., 0]) / np.maximum((r**2).sum(-1), 1e-6)


class FingerSweepShaping:
    """The shaping term of one training env's batch; ``bonus`` once after every step."""

    def __init__(self, cfg: FingerSweepConfig, sim: CubeRotationBatch):
        if not sim.has_cube:
            raise ValueError("finger_sweep needs a cube")
        m = sim.model
        names = [f"right_{f}_{link}" for f in SWEEP_FINGERS for link in SWEEP_LINKS]
        self.geoms = np.array([g for g in range(m.ngeom) if m.body(int(m.geom_bodyid[g])).name in names])
        if len(self.geoms) != len(names):
            raise ValueError(f"finger_sweep: expected one geom on each of {names}, found {len(self.geoms)}")
        self.radius = m.geom_size[self.geoms, 0]
        self.half_length = m.geom_size[self.geoms, 1]
        self.cfg, self.sim = cfg, sim
        self.xpos, self.xmat = sim.batch.bind("geom_xpos"), sim.batch.bind("geom_xmat")
        self.prev: np.ndarray | None = None
        self.was_reset = np.ones(sim.n, dtype=bool)  # its previous positions are not this episode's
        self.weight = cfg.weight * cfg.scale(0)

    def set_progress(self, iteration: int) -> None:
        self.weight = self.cfg.weight * self.cfg.scale(iteration)

    def touching(self, pos: np.ndarray, centre: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """(N, G) links within the margin of the cube's box (capsule ends and middle)."""
        axis = self.xmat[:, self.geoms].reshape(-1, len(self.geoms), 3, 3)[..., 2]
        along = np.array([-1.0, 0.0, 1.0])[None, None, :, None] * self.half_length[None, :, None, None]
        points = pos[:, :, None] + along * axis[:, :, None]
        half = self.sim.cube_size_mm / 2000.0
        gap = box_distance(points, centre, quat_to_mat(quat), half).min(-1) - self.radius
        return gap < self.cfg.margin_mm / 1000.0

    def bonus(self, reset: np.ndarray) -> np.ndarray:
        """(N,) this step's term (already times the control dt, as the task's terms); 0 for envs
        that ended this step or the step before (no velocity across a reset) and on the first step."""
        pos = self.xpos[:, self.geoms].copy()
        prev, self.prev = self.prev, pos
        skip, self.was_reset = reset | self.was_reset, reset.copy()
        if prev is None or self.weight == 0.0:
            return np.zeros(self.sim.n)
        s = self.sim
        q = s.qpos[:, s.cube_q]
        centre, quat = q[:, :3], q[:, 3:7]
        rate = sweep_rates(pos, (pos - prev) / CONTROL_DT, centre, s.qvel[:, s.cube_d][:, :3])
        cap = self.cfg.max_rate
        signed = np.clip(np.sign(s.speed)[:, None] * rate, -cap, cap)
        term = (self.touching(pos, centre, quat) * signed).sum(-1)
        return np.where(skip, 0.0, CONTROL_DT * self.weight * term)


def with_finger_sweep(env_class: type[OrcaVecEnv], cfg: FingerSweepConfig) -> type[OrcaVecEnv]:
    """``env_class`` whose reward carries the term (``env.finger_sweep``)."""
    return with_term(env_class, "finger_sweep", lambda sim: FingerSweepShaping(cfg, sim))
