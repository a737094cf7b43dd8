"""``--env.type=orca_cube``: the gymnasium env of the task for ``lerobot-eval``.

Observation keys are the dataset schema's (``joint_pos`` -> ``observation.joint_pos`` ...), so a
``pt`` policy trained on the datasets runs as is.  ``info["is_success"]`` is "no drop, and the
cube turned in the commanded direction"; the paper's metrics (RPM, RA, DFSR, DC) are in each
step's ``info["metrics"]`` (LeRobot does not aggregate custom metrics: ``orca-lerobot evaluate``
does, over the same env code).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import gymnasium as gym
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig

from orca_lerobot import schema
from orca_lerobot.protocol import PROTOCOL

GYM_ID = "OrcaCubeRotateZ-v0"


def _make(**kwargs) -> gym.Env:
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.sim.gym_env import OrcaCubeRotationEnv
    from orca_lerobot.sim.task import CommandConfig, TaskConfig

    task = dataclasses.replace(
        TaskConfig(),
        episode_seconds=kwargs.pop("episode_seconds"),
        command=CommandConfig(fixed_speed=kwargs.pop("speed")),
    )
    sim = SimConfig(cube_size_mm=kwargs.pop("cube_size_mm"), nthread=1, trial_mode=True, task=task)
    return OrcaCubeRotationEnv(sim, **kwargs)


if GYM_ID not in gym.registry:
    gym.register(GYM_ID, entry_point=_make)


@EnvConfig.register_subclass("orca_cube")
@dataclass
class OrcaCubeEnv(EnvConfig):
    task: str | None = GYM_ID
    fps: int = schema.FPS
    cube_size_mm: float = PROTOCOL.cube_size_mm
    speed: float = PROTOCOL.signed_speed  # signed rad/s about +z
    episode_seconds: float = PROTOCOL.seconds  # the paper's trial
    # lerobot-eval does not aggregate custom metrics: each episode's RPM, RA, DFSR, DC go here
    metrics_log: str | None = None
    features: dict[str, PolicyFeature] = field(
        default_factory=lambda: {
            "action": PolicyFeature(type=FeatureType.ACTION, shape=(17,)),
            **{
                schema.env_key(k): PolicyFeature(type=FeatureType.STATE, shape=schema.REAL_FEATURES[k]["shape"])
                for k in schema.OBSERVATION_KEYS
            },
        }
    )
    features_map: dict[str, str] = field(
        default_factory=lambda: {"action": "action", **{schema.env_key(k): k for k in schema.OBSERVATION_KEYS}}
    )

    @property
    def package_name(self) -> str:
        return "orca_lerobot.envs.configs"

    @property
    def gym_id(self) -> str:
        return GYM_ID

    @property
    def gym_kwargs(self) -> dict:
        return {
            "cube_size_mm": self.cube_size_mm,
            "speed": self.speed,
            "episode_seconds": self.episode_seconds,
            "max_episode_steps": int(round(self.episode_seconds * self.fps)),
            "metrics_log": self.metrics_log,
        }
