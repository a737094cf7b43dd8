"""``orca-lerobot evaluate``: one entry for every kind of policy folder."""

from __future__ import annotations

import json
from pathlib import Path

from orca_lerobot.eval.harness import BatchPolicy, format_metrics, run_trials, trial_sim_config


def load_policy(path: str | Path) -> BatchPolicy:
    """A shipped PPO folder (config.json type orca_rsl_rl_mlp) or a LeRobot pretrained_model."""
    path = Path(path)
    cfg_file = path / "config.json"
    if not cfg_file.is_file():
        raise FileNotFoundError(f"{cfg_file} not found: --policy must be a policy folder")
    kind = json.loads(cfg_file.read_text()).get("type")
    from orca_lerobot.teacher.policy import POLICY_KIND, RslRlPolicy

    if kind == POLICY_KIND:
        return RslRlPolicy.from_dir(path)
    if kind == "pt":
        from orca_lerobot.eval.lerobot_policy import LeRobotBatchPolicy

        return LeRobotBatchPolicy.from_pretrained(path)
    raise ValueError(f"{cfg_file}: unknown policy type {kind!r}")


def evaluate_policy(
    path: str | Path,
    cube_size_mm: int = 55,
    trials: int = 3,
    seconds: float = 60.0,
    seed: int = 0,
    speed: float = 1.5,
    progress: bool = True,
) -> dict:
    import torch

    torch.set_num_threads(1)  # batch-of-trials inference: one thread, the physics has the rest
    policy = load_policy(path)
    result = run_trials(policy, trial_sim_config(cube_size_mm, trials, seconds, seed, speed), progress=progress)
    result.update(
        {
            "policy": str(path),
            "cube_mm": cube_size_mm,
            "trials": trials,
            "seconds": seconds,
            "seed": seed,
            "speed": speed,
        }
    )
    print(format_metrics(result))
    return result
