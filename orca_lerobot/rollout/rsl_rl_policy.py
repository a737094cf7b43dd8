"""PPO policies (teacher, Proprio-PPO, Extero-PPO) as shipped artifacts: safetensors + config.json.

A shipped policy is rsl_rl's own ``MLPModel`` (normalizer included), rebuilt from its config.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from rsl_rl.models import MLPModel
from safetensors.torch import load_file, save_file
from tensordict import TensorDict

from orca_lerobot import hand
from orca_lerobot.rollout.action_space import ActionMap
from orca_lerobot.rollout.vecenv import ACTOR_GROUPS

POLICY_KIND = "orca_rsl_rl_mlp"


def actor_model_cfg(hidden_dims: list[int], activation: str, init_std: float) -> dict:
    return {
        "hidden_dims": list(hidden_dims),
        "activation": activation,
        "obs_normalization": True,
        "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": init_std, "std_type": "scalar"},
    }


def build_actor(group_dims: dict[str, int], actor: str, model_cfg: dict) -> MLPModel:
    obs = TensorDict({k: torch.zeros(1, d) for k, d in group_dims.items()}, batch_size=[1])
    return MLPModel(obs, {"actor": list(ACTOR_GROUPS[actor])}, "actor", hand.NUM_JOINTS, **model_cfg)


class RslRlPolicy:
    """Deterministic (mean) actions of a PPO actor, from the observation groups of ``OrcaVecEnv``,
    as the task's joint targets (radians) through the actor's ``ActionMap``."""

    def __init__(self, model: MLPModel, actor: str, meta: dict | None = None):
        self.model = model.eval()
        self.actor = actor
        self.groups = ACTOR_GROUPS[actor]  # the observation groups it reads
        self.meta = meta or {}
        self.action_map = ActionMap.from_meta(self.meta)

    @classmethod
    def from_dir(cls, path: str | Path) -> RslRlPolicy:
        path = Path(path)
        cfg_file = path / "config.json"
        if not cfg_file.is_file():
            raise FileNotFoundError(f"{cfg_file} not found: not a shipped PPO policy folder")
        cfg = json.loads(cfg_file.read_text())
        if cfg.get("type") != POLICY_KIND:
            raise ValueError(f"{cfg_file}: 'type' is {cfg.get('type')!r}, expected {POLICY_KIND!r}")
        model = build_actor(cfg["group_dims"], cfg["actor"], cfg["model"])
        model.load_state_dict(load_file(path / "model.safetensors"))
        return cls(model, cfg["actor"], cfg)

    def reset(self, ids: np.ndarray | None = None) -> None:
        """An MLP keeps no state between steps."""

    @torch.inference_mode()
    def act(self, groups: TensorDict, raw: dict[str, np.ndarray] | None = None) -> np.ndarray:
        return self.action_map.to_joint(self.model(groups).numpy())


def export_policy(
    model: MLPModel, actor: str, group_dims: dict[str, int], model_cfg: dict, out: str | Path, meta: dict
) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    save_file(state, out / "model.safetensors")
    cfg = {"type": POLICY_KIND, "actor": actor, "group_dims": group_dims, "model": model_cfg, **meta}
    (out / "config.json").write_text(json.dumps(cfg, indent=2) + "\n")
    return out
