"""One cube-rotation env with the gymnasium API: N = 1 of ``CubeRotationBatch``, not a copy.

Observation keys are the dataset schema's without the ``observation.`` prefix (``schema.env_key``;
LeRobot's ``preprocess_observation`` adds it back), so a policy trained on the datasets runs here
as is. Actions are the 17 joint targets in radians, as the dataset's ``action``, the robot's and
the task's ``step``.
"""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from orca_lerobot import hand, schema
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig


class OrcaCubeRotationEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        cfg: SimConfig | None = None,
        include_privileged: bool = False,
        render_mode: str = "rgb_array",
        metrics_log: str | None = None,
        **overrides,
    ):
        cfg = dataclasses.replace(cfg or SimConfig(), num_envs=1, auto_reset=False, **overrides)
        self.cfg = cfg
        self.metrics_log = metrics_log  # a JSONL file that gets each finished episode's metrics
        self.include_privileged = include_privileged
        self._batch: CubeRotationBatch | None = None
        self.render_mode = render_mode
        self._renderer = None
        features = schema.features(include_privileged)
        self.keys = [k for k in features if k.startswith(schema.OBSERVATION_PREFIX)]  # the task's names
        self.observation_space = spaces.Dict(
            {schema.env_key(k): spaces.Box(-np.inf, np.inf, features[k]["shape"], dtype=np.float32) for k in self.keys}
        )
        self.action_space = spaces.Box(hand.ROM_LOW.astype(np.float32), hand.ROM_HIGH.astype(np.float32))

    @property
    def task_description(self) -> str:
        """The episode's task string, as the dataset states it (lerobot-eval asks vector envs for it)."""
        speed = self.cfg.task.command.fixed_speed if self._batch is None else float(self._batch.speed[0])
        return schema.task_string(speed if speed is not None else 0.0)

    @property
    def task(self) -> str:
        return self.task_description

    @property
    def batch(self) -> CubeRotationBatch:
        if self._batch is None:
            raise RuntimeError("call reset() before step()")
        return self._batch

    def _obs(self, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {schema.env_key(k): raw[k][0].astype(np.float32) for k in self.keys}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self._batch is None or seed is not None:
            s = self.cfg.seed if seed is None else seed
            self._batch = CubeRotationBatch(dataclasses.replace(self.cfg, seed=s), seeds=[s])
        else:
            self._batch.reset_all()
        return self._obs(self._batch.observations()), {}

    def render(self) -> np.ndarray:
        """An RGB frame of the hand and cube (offscreen, MUJOCO_GL=egl by default)."""
        import mujoco

        b = self.batch
        model, data = b.batch.get_model(0), b.batch.get_data(0)
        mujoco.mj_forward(model, data)
        if self._renderer is None:
            self._renderer = mujoco.Renderer(model, 240, 320)
        self._renderer.update_scene(data, camera="overview")
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def step(self, action: np.ndarray):
        target = np.asarray(action, dtype=float).reshape(1, hand.NUM_JOINTS)
        raw, reward, terminated, truncated, info = self.batch.step(target)
        # NaN (RA before any turn) is reported as None, so infos compare and serialize
        m = {k: (float(v[0]) if np.isfinite(v[0]) else None) for k, v in self.batch.metrics.summary().items()}
        drop = bool(info["drop"][0])
        out = {
            "reward_terms": {k: float(v[0]) for k, v in info["reward_terms"].items()},
            "drop": drop,
            "metrics": m,
            # success: no drop so far, and the cube has turned in the commanded direction
            "is_success": m["dc"] == 0 and not drop and (m["rpm"] or 0.0) > 0,
        }
        if self.metrics_log and (terminated[0] or truncated[0]):
            self._log_episode(m)
        return self._obs(raw), float(reward[0]), bool(terminated[0]), bool(truncated[0]), out

    def _log_episode(self, metrics: dict) -> None:
        """One line per episode (O_APPEND: lerobot-eval's parallel env processes may share the file)."""
        row = {
            "seed": int(self.batch.seeds[0]),
            "cube_mm": self.cfg.cube_size_mm,
            "speed": float(self.batch.speed[0]),
            **metrics,
        }
        with open(self.metrics_log, "a") as f:
            f.write(json.dumps(row) + "\n")
