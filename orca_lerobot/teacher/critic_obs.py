"""The critic's view of each env's randomized physics (asymmetric actor-critic, as Isaac Lab's
dexterous tasks give their critics): under the heavy randomization a state's value depends on the
cube's size, friction and mass, the hand's strength, damping and link masses and the readings'
latency, none of which the 81-D teacher observation holds. Only the critic reads it, so a shipped
actor, its observation and the evaluation are unchanged (``PPOConfig.critic_physics``)."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import CubeRotationBatch

PHYSICS_GROUP = "physics"


def physics_obs(sim: CubeRotationBatch) -> np.ndarray:
    """(N, D) each env's current draw: cube size (mm), cube friction, cube mass scale, hand friction
    scale, log kp scales, log damping scales, link mass scales, latency (control steps)."""
    p = sim.randomizer.params
    return np.column_stack(
        [
            p["cube_size_mm"],
            p["cube_friction"],
            p["cube_mass_scale"],
            p["hand_friction_scale"],
            np.log(p["kp_scale"]),
            np.log(p["damping_scale"]),
            p["link_mass_scale"],
            sim.latency,
        ]
    ).astype(np.float32)


class PhysicsCriticVecEnv(OrcaVecEnv):
    """``OrcaVecEnv`` with the ``physics`` group beside the policy groups, for the critic."""

    def _tensordict(self) -> TensorDict:
        td = super()._tensordict()
        td[PHYSICS_GROUP] = torch.as_tensor(physics_obs(self.sim))
        return td
