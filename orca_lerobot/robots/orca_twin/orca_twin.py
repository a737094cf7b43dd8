"""The ORCA hand's simulated twin: ``orca_hand``'s features, backed by the MuJoCo task.

One env of ``CubeRotationBatch`` (num_envs=1, nthread=1, auto_reset=False, trial_mode=True: a
dropped cube is re-placed on the palm and the episode goes on).  The joint sensors and motor
encoders are the task's models, so ``observation.state`` is what the real hand would report and a
dataset recorded here has the real hand's layout (``orca_lerobot.robots.features``).

Each ``send_action`` hands the target to the task's ``step``, whose ``CommandShaper`` is the real
hand's (ROM clamp, the task's EMA, the per-tick rate limit, wrist at 0), and advances physics by
one control period (50 ms).  The twin never sleeps: lerobot's loops hold the rate with ``precise_sleep``, so running
``lerobot-record --dataset.fps=20`` paces it in real time, and anything else can step it as fast as
it likes.
"""

from __future__ import annotations

import numpy as np
from lerobot.robots.robot import Robot
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from orca_lerobot import hand as H
from orca_lerobot import schema
from orca_lerobot.robots import features

from .config_orca_twin import OrcaTwinConfig


class OrcaTwin(features.OrcaFeaturesMixin, Robot):
    config_class = OrcaTwinConfig
    name = "orca_twin"

    def __init__(self, config: OrcaTwinConfig):
        super().__init__(config)
        self.config = config
        self.batch = None
        self._obs: dict[str, np.ndarray] | None = None
        self.drops = 0

    @property
    def is_connected(self) -> bool:
        return self.batch is not None

    @property
    def is_calibrated(self) -> bool:
        return True

    @property
    def shaper(self):
        """The command path: the task's own ``CommandShaper`` (batch of one)."""
        return self.batch.shaper

    @property
    def sim_observation(self) -> dict[str, np.ndarray]:
        """The task's full observation of the last step (privileged groups included), for diagnostics."""
        return {k: v[0].copy() for k, v in self._obs.items()}

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        from orca_lerobot.sim import task as T
        from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
        from orca_lerobot.sim.randomize import RandomizationConfig

        c = self.config
        task = T.TaskConfig(
            lock_wrist=c.hold_wrist_zero, max_step_rad=c.max_step_rad, command=T.CommandConfig(fixed_speed=c.goal_speed)
        )
        sim = SimConfig(
            num_envs=1,
            nthread=1,
            seed=c.seed,
            cube_size_mm=c.cube_size_mm,
            trial_mode=True,
            auto_reset=False,
            task=task,
            randomization=RandomizationConfig(enabled=c.randomize),
        )
        self.batch = CubeRotationBatch(sim, seeds=[c.seed])
        self.reset()

    def reset(self) -> None:
        """A new episode of the task: home pose with noise, the cube re-placed, a new command."""
        self.batch.reset_all()
        self._obs = self.batch.observations()
        self.drops = 0

    def calibrate(self) -> None:
        """Nothing to calibrate in simulation."""

    def configure(self) -> None:
        """Nothing to configure in simulation."""

    @check_if_not_connected
    def get_observation(self) -> dict[str, float]:
        groups = {schema.env_key(k): self._obs[k][0] for k in schema.OBSERVATION_KEYS}
        return features.observation_from_groups(groups)

    @check_if_not_connected
    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        target = H.clamp_to_rom(features.action_to_vector(action))  # ValueError naming the joint, as on the hand
        obs, _, _, _, info = self.batch.step(target[None])
        self._obs = obs
        self.drops += int(info["drop"][0])
        return features.vector_to_action(self.batch.applied[0])

    @check_if_not_connected
    def disconnect(self) -> None:
        self.batch = None
        self._obs = None
