"""A training-only physics curriculum: the palm's contact with the cube starts slippery and ends
at the model's friction.

Why: the -z gait drives the cube with the thumb alone, and the cube's friction on the palm (its
heel, the tower's box) takes that torque back (scripts/measure_drive_torque.py). With the palm's
contact at 0.2 (x the hand's randomized scale) PPO found a -z gait at 12-16 RPM on the learning
curve within 13-33 min, where the model's palm held every run at 4-7 RPM
(reports/teacher_neg_experiments.md). Whether the real palm is that slippery is unmeasured, so the
model keeps its friction and the evaluation its model: the slippery palm is a scaffold of training
only. Over the ramp's iterations the palm's contact friction moves linearly to exactly the value
the model gives it (the cube geom's, the average of the two materials), so from the ramp's end on
the run trains in the evaluation's world. The learning curve's evaluations always run in that
world (their own sims). Measured: the gait did not survive the ramp; the option stays for the
experiment's rerun, as ``lock_joints`` does.

The palm's and the tower's geoms get a priority above the cube's, so that their contacts with the
cube take the palm geom's friction instead of the cube geom's; both are condim 3 with default
solver parameters, so at the ramp's end the contact is the model's in every parameter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orca_lerobot.sim.batch import CubeRotationBatch
from orca_lerobot.sim.model import CUBE_PRIORITY
from orca_lerobot.sim.pregrasp import PALM_BODIES


@dataclass
class PalmFrictionConfig:
    # The palm's (and tower's) friction with the cube before the ramp, a multiple of the hand's
    # randomized friction scale as every hand geom's. None: off (the model's friction throughout).
    friction: float | None = None
    ramp_start: int = 800  # learning iterations: before it the start value, after ramp_end the model's
    ramp_end: int = 1100

    def __post_init__(self) -> None:
        if self.friction is not None and not self.friction > 0:
            raise ValueError(f"palm_friction.friction must be > 0, got {self.friction}")
        if self.ramp_end < self.ramp_start:
            raise ValueError(f"palm_friction.ramp_end ({self.ramp_end}) is before ramp_start ({self.ramp_start})")

    def model_weight(self, iteration: int) -> float:
        """0 before the ramp, 1 (the model's friction) from its end on, linear between."""
        if iteration >= self.ramp_end:
            return 1.0
        if iteration < self.ramp_start:
            return 0.0
        return (iteration - self.ramp_start) / (self.ramp_end - self.ramp_start)


class PalmFrictionCurriculum:
    """Writes the palm geoms' friction into each env's model after every reset's randomization
    and at each learning iteration (``set_progress``)."""

    def __init__(self, cfg: PalmFrictionConfig, sim: CubeRotationBatch):
        if cfg.friction is None:
            raise ValueError("PalmFrictionCurriculum needs palm_friction.friction")
        rand = sim.randomizer
        if "geom_friction" not in rand.fields or rand.cube_geom < 0:
            raise ValueError("the palm friction curriculum needs a cube and sim.randomization.enabled")
        self.cfg, self.sim, self.rand = cfg, sim, rand
        m = sim.model
        palm = {m.body(b).id for b in PALM_BODIES}
        self.geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] in palm])
        priority = sim.batch.expand("geom_priority")
        priority[:, self.geoms] = CUBE_PRIORITY + 1
        self.weight = cfg.model_weight(0)
        apply = rand.apply

        def apply_then_palm(ids: np.ndarray, rngs: list[np.random.Generator]) -> None:
            apply(ids, rngs)
            self.write(np.asarray(ids, dtype=int))

        rand.apply = apply_then_palm  # every reset's draw, then the palm's value from that draw
        self.write(np.arange(sim.n))

    def set_progress(self, iteration: int) -> None:
        self.weight = self.cfg.model_weight(iteration)
        self.write(np.arange(self.sim.n))

    def write(self, ids: np.ndarray) -> None:
        """The palm geoms' sliding friction of envs ``ids`` from their current draw."""
        if len(ids) == 0:
            return
        f = self.rand.fields["geom_friction"]
        model_mu = f[ids, self.rand.cube_geom, 0]  # the hand-cube contact's friction in the model
        start = self.cfg.friction * self.rand.params["hand_friction_scale"][ids]
        mu = (1.0 - self.weight) * start + self.weight * model_mu
        f[np.ix_(ids, self.geoms, [0])] = mu[:, None, None]

    def contact_friction(self) -> np.ndarray:
        """(N,) the palm-cube contact's sliding friction now (for the log)."""
        return self.rand.fields["geom_friction"][:, self.geoms[0], 0].copy()
