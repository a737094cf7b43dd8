"""rsl_rl ``VecEnv`` over the batched task: numpy in the env, torch tensors at the boundary."""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from orca_lerobot import hand
from orca_lerobot.rollout.action_space import ActionMap
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.task import REWARD_TERMS

# Actor observation sets of the three PPO policies of the paper (the critic sees "critic").
ACTOR_GROUPS = {
    "teacher": ("teacher",),  # the paper's 81-D privileged vector
    "proprio": ("proprio",),  # joint sensors, previous action and command, goal
    "extero": ("proprio", "object_camera"),  # + the object pose as a camera pipeline gives it
}


class CameraPoseModel:
    """Object pose as a vision pipeline reports it: noisy, a few control steps late, sometimes lost.

    A lost frame repeats the last delivered pose, as a tracker that holds its estimate does.
    """

    def __init__(
        self,
        num_envs: int,
        rng: np.random.Generator,
        pos_std: float = 0.004,
        rot_std: float = 0.05,
        latency_steps: int = 2,
        drop_prob: float = 0.1,
    ):
        self.rng, self.pos_std, self.rot_std, self.drop_prob = rng, pos_std, rot_std, drop_prob
        self.buffer = np.zeros((latency_steps + 1, num_envs, 7))
        self.buffer[..., 3] = 1.0
        self.last = self.buffer[0].copy()

    def reset(self, ids: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> None:
        self.buffer[:, ids] = np.concatenate([pos[ids], quat[ids]], -1)
        self.last[ids] = self.buffer[0, ids]

    def observe(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        n = len(pos)
        noisy_q = quat + self.rng.normal(0.0, self.rot_std / 2, quat.shape)
        noisy_q /= np.linalg.norm(noisy_q, axis=-1, keepdims=True)
        noisy_q = np.where(noisy_q[:, :1] < 0, -noisy_q, noisy_q)
        self.buffer = np.roll(self.buffer, 1, axis=0)
        self.buffer[0] = np.concatenate([pos + self.rng.normal(0.0, self.pos_std, pos.shape), noisy_q], -1)
        delivered = self.rng.random(n) >= self.drop_prob
        self.last[delivered] = self.buffer[-1, delivered]
        return self.last.copy()


def proprio_vector(obs: dict[str, np.ndarray], source: str = "joint") -> np.ndarray:
    """Joint position (normalized) and velocity from one sensor source, previous action and
    command (normalized), goal: what Proprio-PPO and the students see at one step."""
    return np.concatenate(
        [
            hand.joint_to_action(obs[f"{source}_pos"]),
            obs[f"{source}_vel"],
            hand.joint_to_action(obs["prev_action"]),
            hand.joint_to_action(obs["prev_command"]),
            obs["goal"],
        ],
        axis=-1,
    )


class OrcaVecEnv(VecEnv):
    def __init__(
        self, cfg: SimConfig, actor: str = "teacher", device: str = "cpu", action_map: ActionMap | None = None
    ):
        """``action_map``: the actor's action space (training); None: actions are the task's own."""
        if actor not in ACTOR_GROUPS:
            raise ValueError(f"actor must be one of {sorted(ACTOR_GROUPS)}, got {actor!r}")
        self.sim = CubeRotationBatch(cfg)
        self.actor = actor
        self.action_map = action_map
        self.num_envs = cfg.num_envs
        self.num_actions = hand.NUM_JOINTS
        self.max_episode_length = self.sim.max_steps
        self.device = device
        self.cfg = {"sim": repr(cfg), "actor": actor}
        self.camera = CameraPoseModel(cfg.num_envs, np.random.default_rng(cfg.seed + 10_000_019))
        self._obs = self.sim.observations()  # the raw groups, for policies that are not rsl_rl
        self.camera.reset(np.arange(self.num_envs), self._obs["object_pos"], self._obs["object_quat"])
        self._camera_obs = self.camera.observe(self._obs["object_pos"], self._obs["object_quat"])

    @property
    def episode_length_buf(self) -> torch.Tensor:
        return torch.as_tensor(self.sim.episode_step)

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self.sim.episode_step[:] = value.cpu().numpy()

    def _tensordict(self) -> TensorDict:
        o = self._obs
        groups = {
            "teacher": o["teacher"],
            "critic": o["critic"],
            "proprio": proprio_vector(o),
            "object_camera": self._camera_obs,
        }
        return TensorDict(
            {k: torch.as_tensor(v, dtype=torch.float32) for k, v in groups.items()}, batch_size=[self.num_envs]
        )

    def get_observations(self) -> TensorDict:
        return self._tensordict()

    @property
    def raw(self) -> dict[str, np.ndarray]:
        """The task's observation groups of the last step, in physical units (every group, privileged
        ones included): what the non-rsl_rl policies and the collector read."""
        return self._obs

    def refresh(self) -> None:
        """Observe again without stepping (after the task's state was changed from outside)."""
        self._obs = self.sim.observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        a = actions.detach().cpu().numpy()
        if self.action_map is not None:
            a = self.action_map.to_task(a)
        obs, reward, terminated, truncated, info = self.sim.step(a)
        self._obs = obs
        done_ids = info.get("done_ids", np.zeros(0, dtype=int))
        if len(done_ids):
            self.camera.reset(done_ids, obs["object_pos"], obs["object_quat"])
        self._camera_obs = self.camera.observe(obs["object_pos"], obs["object_quat"])
        log = {f"Episode_Reward/{k}": float(np.mean(v)) for k, v in info["reward_terms"].items() if k in REWARD_TERMS}
        log["Episode_Termination/drop"] = float(np.mean(info["drop"]))
        if len(done_ids):
            m = info["episode_metrics"]
            full = info["time_outs"][done_ids]
            if full.any():
                log["Metrics/rpm_train"] = torch.as_tensor(m["rpm"][full], dtype=torch.float32)
            log["Metrics/survival_train"] = torch.as_tensor(100.0 * full, dtype=torch.float32)
        extras = {"time_outs": torch.as_tensor(info["time_outs"]), "log": log}
        dones = torch.as_tensor(terminated | truncated, dtype=torch.long)
        return self._tensordict(), torch.as_tensor(reward, dtype=torch.float32), dones, extras
