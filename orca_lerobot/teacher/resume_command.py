"""The ``train-teacher --resume`` command that continues a run as it was trained.

A resume rebuilds its config from the command line, not from the checkpoint, so a run started
with flags beside its config file (rates, seeds, starts) continues only with those flags again:
a checkpoint of a two-group optimizer does not even load under the file's single rate. Cards
print this command from the run's exported config.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from orca_lerobot.teacher.config import TrainConfig, as_json

REPO = Path(__file__).resolve().parents[2]
# Not carried: run_dir is given apart; init_from would start a new critic warm-up counted from
# what that folder holds now (a resume needs none: the checkpoint has the critic), and
# critic_warmup_iterations acts only with it; wall_minutes is the next chunk's own budget.
NOT_CARRIED = frozenset({"run_dir", "init_from", "critic_warmup_iterations", "wall_minutes"})


def _flat(d: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _cli_value(v: object) -> str:
    if isinstance(v, str):
        return v
    return json.dumps(v, separators=(",", ":"))  # lists, numbers, booleans and null parse as YAML


def overrides(config_path: str | Path, train_config: dict) -> list[str]:
    """The ``--key=value`` flags that turn ``config_path`` into ``train_config`` (fields either
    side lacks, from an older or newer version, are left to the file)."""
    import draccus

    path = Path(config_path)
    if not path.is_file():  # a card's path is relative to the repository
        path = REPO / path
    base = _flat(as_json(draccus.parse(config_class=TrainConfig, config_path=str(path), args=[])))
    run = _flat(train_config)
    flags = []
    for key, value in run.items():
        if key in NOT_CARRIED or key not in base or base[key] == value:
            continue
        flags.append(f"--{key}={_cli_value(value)}")
    return flags


def resume_command(config_path: str | Path, run_dir: str | Path, train_config: dict) -> str:
    """``orca-lerobot train-teacher --config F --run_dir=R <the run's flags> --resume``."""
    parts = ["orca-lerobot", "train-teacher", "--config", str(config_path), f"--run_dir={run_dir}"]
    parts += overrides(config_path, train_config)
    return " ".join(shlex.quote(p) for p in parts) + " --resume"
