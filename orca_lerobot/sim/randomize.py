"""Domain randomization per the paper, and the per-env cube size, at reset, without recompiling.

Values are written into the batch's per-simulation model fields (``mujoco.batch.Batch.expand``).
A cube size is ``geom_size``, ``geom_rbound`` and ``geom_aabb`` written together, with the mass
from the density and the inertia of a solid cube (FACTS.md: what ``expand`` accepts).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from orca_lerobot.sim.model import CUBE_GEOMETRY_FIELDS, check_cube_size, combined_friction, write_cube_size


@dataclass(frozen=True)
class RandomizationConfig:
    enabled: bool = True
    hand_friction_scale: tuple[float, float] = (0.8, 2.0)  # paper: robot friction 0.8-2.0x
    link_mass_scale: tuple[float, float] = (0.95, 1.05)  # paper: link masses 0.95-1.05x
    kp_scale: tuple[float, float] = (0.75, 1.5)  # paper: joint stiffness, log-uniform (range ours)
    damping_scale: tuple[float, float] = (0.5, 2.0)  # paper: joint damping, log-uniform (range ours)
    cube_friction: tuple[float, float] = (0.3, 1.0)  # paper: object friction 0.3-1.0 (the material;
    # the contact gets the average with the hand's, model.combined_friction)
    cube_mass_scale: tuple[float, float] = (0.5, 1.5)  # paper: object mass 0.5-1.5x


def _log_uniform(rng: np.random.Generator, lo_hi: tuple[float, float], n: int) -> np.ndarray:
    lo, hi = np.log(lo_hi)
    return np.exp(rng.uniform(lo, hi, n))


class Randomizer:
    """Holds the model's nominal values and writes randomized copies for the reset envs."""

    def __init__(
        self,
        cfg: RandomizationConfig,
        model: mujoco.MjModel,
        batch: mujoco.batch.Batch,
        cube_size_range_mm: tuple[float, float] | None = None,
        hand_friction: float = 1.0,
    ):
        """``cube_size_range_mm``: each reset draws the cube's edge uniformly from it (None: the
        model's cube); ``hand_friction``: the hand material's nominal friction (ModelConfig)."""
        self.cfg = cfg
        self.model = model
        self.size_range = cube_size_range_mm
        for v in cube_size_range_mm or ():
            check_cube_size(v)
        self.hand_friction = hand_friction
        cube = model.body("cube").id if _has(model, "cube") else -1
        self.cube_body = cube
        self.cube_geom = model.geom("cube").id if cube >= 0 else -1
        self.hand_geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] != cube])
        self.hand_bodies = np.array([b for b in range(1, model.nbody) if b != cube])
        self.hand_dofs = np.array([model.jnt_dofadr[j] for j in range(model.njnt) if model.jnt_type[j] == 3])
        self.nominal = {
            name: getattr(model, name).copy()
            for name in (
                "geom_friction",
                "body_mass",
                "body_inertia",
                "dof_damping",
                "actuator_gainprm",
                "actuator_biasprm",
            )
        }
        self.sized = sized = cube_size_range_mm is not None and cube >= 0
        names = list(self.nominal) if cfg.enabled or sized else []
        names += list(CUBE_GEOMETRY_FIELDS) if sized else []
        self.fields = {name: batch.expand(name) for name in names}
        self.batch = batch
        n = batch.nsim
        nominal_mm = 2000.0 * model.geom_size[self.cube_geom, 0] if cube >= 0 else np.nan
        self.params = {
            "hand_friction_scale": np.ones(n),
            "link_mass_scale": np.ones((n, len(self.hand_bodies))),
            "kp_scale": np.ones((n, model.nu)),
            "damping_scale": np.ones((n, len(self.hand_dofs))),
            "cube_friction": np.full(n, model.geom_friction[self.cube_geom, 0] if cube >= 0 else np.nan),
            "cube_mass_scale": np.ones(n),
            "cube_size_mm": np.full(n, nominal_mm),
        }

    @property
    def cube_size_mm(self) -> np.ndarray:
        """(N,) each env's current cube edge (mm)."""
        return self.params["cube_size_mm"]

    def apply(self, ids: np.ndarray, rngs: list[np.random.Generator]) -> None:
        if not self.fields or len(ids) == 0:
            return
        c, f, nom, p = self.cfg, self.fields, self.nominal, self.params
        if self.sized:
            for i in ids:  # drawn first and from its own call, so a draw does not depend on DR
                p["cube_size_mm"][i] = rngs[i].uniform(*self.size_range)
        if not c.enabled:
            self._write_mass(ids)
            self.batch.set_const(ids)
            return
        for i in ids:
            r = rngs[i]
            p["hand_friction_scale"][i] = r.uniform(*c.hand_friction_scale)
            p["link_mass_scale"][i] = r.uniform(*c.link_mass_scale, len(self.hand_bodies))
            p["kp_scale"][i] = _log_uniform(r, c.kp_scale, self.model.nu)
            p["damping_scale"][i] = _log_uniform(r, c.damping_scale, len(self.hand_dofs))
            if self.cube_body >= 0:
                p["cube_friction"][i] = r.uniform(*c.cube_friction)
                p["cube_mass_scale"][i] = r.uniform(*c.cube_mass_scale)
        f["geom_friction"][ids] = nom["geom_friction"]
        f["geom_friction"][np.ix_(ids, self.hand_geoms, [0])] *= p["hand_friction_scale"][ids, None, None]
        if self.cube_body >= 0:
            hand_mu = self.hand_friction * p["hand_friction_scale"][ids]
            f["geom_friction"][ids, self.cube_geom, 0] = combined_friction(p["cube_friction"][ids], hand_mu)
        self._write_mass(ids)
        kp = nom["actuator_gainprm"][:, 0] * p["kp_scale"][ids]
        f["actuator_gainprm"][ids] = nom["actuator_gainprm"]
        f["actuator_gainprm"][ids, :, 0] = kp
        f["actuator_biasprm"][ids] = nom["actuator_biasprm"]
        f["actuator_biasprm"][ids, :, 1] = -kp
        f["dof_damping"][ids] = nom["dof_damping"]
        f["dof_damping"][np.ix_(ids, self.hand_dofs)] *= p["damping_scale"][ids]
        self.batch.set_const(ids)

    def _write_mass(self, ids: np.ndarray) -> None:
        """Link and cube masses (and inertias) from the scales and the drawn cube size, with the
        drawn size's collision extent."""
        f, nom, p = self.fields, self.nominal, self.params
        mass_scale = np.ones((len(ids), self.model.nbody))
        mass_scale[:, self.hand_bodies] = p["link_mass_scale"][ids]
        mass = nom["body_mass"] * mass_scale
        inertia = nom["body_inertia"] * mass_scale[..., None]
        f["body_mass"][ids] = mass
        f["body_inertia"][ids] = inertia
        if self.cube_body >= 0:
            size, scale = p["cube_size_mm"][ids], p["cube_mass_scale"][ids]
            write_cube_size(f, ids, size, self.cube_geom, self.cube_body, scale, geometry=self.sized)

    def describe(self, i: int) -> dict[str, float | list[float]]:
        """One env's draw, for the dataset's per-episode metadata."""
        return {k: (v[i].round(4).tolist() if v.ndim > 1 else round(float(v[i]), 4)) for k, v in self.params.items()}


def _has(model: mujoco.MjModel, body: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) >= 0
