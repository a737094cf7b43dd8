"""rsl_rl ``VecEnv`` over the batched task: numpy in the env, torch tensors at the boundary.

The task observes for every actor (``sim.observations``); this adapter passes the policy groups
through as a TensorDict and maps the actor's outputs to the task's joint targets (radians) with
the actor's ``ActionMap``.
"""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from orca_lerobot import hand
from orca_lerobot.rollout.action_space import ActionMap
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.observations import ACTOR_GROUPS, POLICY_GROUPS, CameraPoseModel
from orca_lerobot.sim.task import REWARD_TERMS

__all__ = ["ACTOR_GROUPS", "OrcaVecEnv"]


class OrcaVecEnv(VecEnv):
    def __init__(
        self, cfg: SimConfig, actor: str = "teacher", device: str = "cpu", action_map: ActionMap | None = None
    ):
        """``actor``: the PPO actor a training run trains (recorded in ``cfg``; the task observes for
        every actor whatever it is). ``action_map``: the actor's action space (training); None:
        actions are the task's own joint targets (radians), as a shipped policy's ``act`` returns them."""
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
        self._obs = self.sim.observations()

    @property
    def episode_length_buf(self) -> torch.Tensor:
        return torch.as_tensor(self.sim.episode_step)

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self.sim.episode_step[:] = value.cpu().numpy()

    @property
    def camera(self) -> CameraPoseModel:
        """The task's camera pose model (a checkpoint keeps its generator)."""
        return self.sim.camera

    def _tensordict(self) -> TensorDict:
        groups = {k: torch.as_tensor(self._obs[k], dtype=torch.float32) for k in POLICY_GROUPS}
        return TensorDict(groups, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._tensordict()

    @property
    def raw(self) -> dict[str, np.ndarray]:
        """The task's observation of the last step (``CubeRotationBatch.observations``: the schema's
        keys, privileged ones included, and the policy groups): what the non-rsl_rl policies and the
        collector read."""
        return self._obs

    def refresh(self) -> None:
        """Observe again without stepping (after the task's state was changed from outside)."""
        self._obs = self.sim.observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        a = actions.detach().cpu().numpy()
        if self.action_map is not None:
            a = self.action_map.to_joint(a)
        obs, reward, terminated, truncated, info = self.sim.step(a)
        self._obs = obs
        done_ids = info.get("done_ids", np.zeros(0, dtype=int))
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
