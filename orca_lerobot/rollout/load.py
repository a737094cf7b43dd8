"""A policy folder of any kind (PPO, a PPO direction pair, a LeRobot ``pt`` pretrained_model) as a
batch policy, with every file checked first so that a damaged folder is named, not a stack trace."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from orca_lerobot.rollout.trials import BatchPolicy


class PolicyLoadError(ValueError):
    """A policy folder that cannot be read; the message names the file."""


def check_policy_files(path: Path) -> None:
    """Every ``*.safetensors`` of the folder opens and reads whole: a truncated or corrupt file is
    named here instead of deep inside the loader."""
    from safetensors import safe_open

    for f in sorted(path.glob("*.safetensors")):
        try:
            with safe_open(str(f), framework="numpy") as st:
                for key in st.keys():
                    st.get_tensor(key)
        except Exception as exc:  # noqa: BLE001 - safetensors raises its own error types
            raise PolicyLoadError(f"{f}: not a readable safetensors file ({exc})") from exc


def check_finite_weights(path: Path) -> None:
    """Every tensor of every ``*.safetensors`` in the folder is finite: a NaN policy is not shipped."""
    from safetensors.numpy import load_file

    check_policy_files(path)
    for f in sorted(path.glob("*.safetensors")):
        for name, t in load_file(str(f)).items():
            if t.dtype.kind == "f" and not np.isfinite(t).all():
                n = int((~np.isfinite(t)).sum())
                raise PolicyLoadError(f"{f}: tensor {name} has {n} non-finite values (NaN or inf): a broken policy")


def read_policy_config(path: Path) -> dict:
    cfg_file = path / "config.json"
    if not cfg_file.is_file():
        raise PolicyLoadError(f"{cfg_file} not found: --policy must be a policy folder")
    try:
        cfg = json.loads(cfg_file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise PolicyLoadError(f"{cfg_file}: not JSON ({exc})") from exc
    if not isinstance(cfg, dict):
        raise PolicyLoadError(f"{cfg_file}: not a JSON object")
    return cfg


HUB_CACHE = Path("outputs/hub")


def resolve_policy_dir(path: str | Path) -> Path:
    """A local folder as is; a Hub repo id (``user/name``, not a local path) downloaded once into
    ``outputs/hub/<user>/<name>`` after the Hub preflight, which fails at once when offline."""
    p = Path(path)
    local_looking = p.exists() or p.parts[0] in (".", "/", "..") or Path(p.parts[0]).exists()
    if local_looking or str(path).count("/") != 1:
        return p  # a folder here (a missing config.json is then named as such, not as a Hub error)
    local = HUB_CACHE / str(path)
    if (local / "config.json").is_file():
        return local
    from orca_lerobot.data.hub import hub_preflight

    hub_preflight()
    from huggingface_hub import snapshot_download

    snapshot_download(str(path), repo_type="model", local_dir=str(local))
    return local


def load_policy(path: str | Path) -> BatchPolicy:
    """A shipped PPO folder (config.json type orca_rsl_rl_mlp), a pair of direction specialists
    (orca_rsl_rl_pair, with its large-cube members if any) or a LeRobot pretrained_model; a Hub
    repo id is fetched first."""
    path = resolve_policy_dir(path)
    cfg = read_policy_config(path)
    kind = cfg.get("type")
    from orca_lerobot.rollout.pair_policy import PAIR_KIND, PAIR_MEMBERS, DirectionPairPolicy
    from orca_lerobot.rollout.rsl_rl_policy import POLICY_KIND, RslRlPolicy

    for folder in [path] + ([path / m for m in cfg.get("members", PAIR_MEMBERS)] if kind == PAIR_KIND else []):
        check_policy_files(folder)
    try:
        if kind == POLICY_KIND:
            return RslRlPolicy.from_dir(path)
        if kind == PAIR_KIND:
            return DirectionPairPolicy.from_dir(path)
        if kind == "pt":
            from orca_lerobot.rollout.lerobot_policy import LeRobotBatchPolicy

            return LeRobotBatchPolicy.from_pretrained(path)
    except (KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise PolicyLoadError(f"{path}: cannot load the {kind} policy ({type(exc).__name__}: {exc})") from exc
    raise PolicyLoadError(f"{path / 'config.json'}: unknown policy type {kind!r}")
