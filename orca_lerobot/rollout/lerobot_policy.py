"""A LeRobot ``pt`` policy driving N simulated envs at once, each with its own window.

``PTPolicy.select_action`` keeps one window for a batch that starts together; envs that reset
at different times (collection, DAgger) need a window each.  This adapter keeps per-env windows
of normalized frames and fills a reset env's window with its first frame, exactly as
``select_action`` (``populate_queues``) and the dataset's padding do, then calls the policy's
own ``predict_action_chunk`` and LeRobot's processors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from orca_lerobot import hand
from orca_lerobot.rollout.action_space import ActionMap

PAPER_MAP = ActionMap(scale=None)


def on_normalized_grid(q: np.ndarray) -> np.ndarray:
    """Joint targets (radians, as the dataset's ``action``) as the paper's normalized map writes
    them: within 1 ulp of ``q``.  The shipped students were measured when the task took normalized
    actions, which put every target through this round trip; keeping it here (the one place)
    keeps their evaluations bit-identical.  Without it, pt_joint's 3-trial RPM at 55 mm moves in
    the 4th decimal of one trial (14.0394 -> 14.0393): 1-ulp commands through contact dynamics."""
    return PAPER_MAP.to_joint(hand.joint_to_action(q))


class LeRobotBatchPolicy:
    actor = "pt"

    def __init__(self, policy, preprocessor, postprocessor):
        self.policy = policy.eval()
        self.pre, self.post = preprocessor, postprocessor
        self.keys = list(policy.config.input_features)  # dataset keys, which the task emits as they are
        self.groups = tuple(self.keys)  # the observation groups it reads
        self.T = policy.config.n_obs_steps
        self.windows: dict[str, torch.Tensor] | None = None
        self.fresh: np.ndarray | None = None
        self.last_reconstruction: dict[str, np.ndarray] = {}

    @classmethod
    def from_pretrained(cls, path: str | Path) -> LeRobotBatchPolicy:
        from lerobot.policies.factory import make_pre_post_processors

        from orca_lerobot.policies.pt.modeling_pt import PTPolicy

        policy = PTPolicy.from_pretrained(str(path))
        policy.config.device = "cpu"
        pre, post = make_pre_post_processors(policy.config, pretrained_path=str(path))
        return cls(policy, pre, post)

    def reset(self, ids: np.ndarray | None = None) -> None:
        if ids is None or self.fresh is None:
            self.windows, self.fresh = None, None
        else:
            self.fresh[ids] = True

    @torch.inference_mode()
    def act(self, groups: TensorDict | None, raw: dict[str, np.ndarray]) -> np.ndarray:
        n = len(raw["observation.goal"])
        frame = {k: torch.as_tensor(raw[k], dtype=torch.float32) for k in self.keys}
        frame = self.pre(frame)
        if self.windows is None:
            self.windows = {k: frame[k][:, None].repeat(1, self.T, 1) for k in self.keys}
            self.fresh = np.zeros(n, dtype=bool)
        else:
            fresh = torch.as_tensor(self.fresh)
            for k in self.keys:
                w = torch.roll(self.windows[k], -1, dims=1)
                w[:, -1] = frame[k]
                w[fresh] = frame[k][fresh][:, None].expand(-1, self.T, -1)
                self.windows[k] = w
            self.fresh[:] = False
        chunk = self.policy.predict_action_chunk(self.windows)
        action = self.post(chunk[:, 0])
        self.last_reconstruction = {k: v.numpy() for k, v in self.policy.last_reconstruction.items()}
        return on_normalized_grid(action.numpy().astype(np.float64))
