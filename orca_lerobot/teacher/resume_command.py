"""The ``train-teacher --resume`` command that continues a run as it was trained.

A resume rebuilds its config from the command line, not from the checkpoint, so a run started
with flags beside its config file (rates, seeds, starts) continues only with those flags again:
a checkpoint of a two-group optimizer does not even load under the file's single rate. Cards
print this command from the run's exported config.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
import types
import typing
from pathlib import Path

from orca_lerobot.teacher.config import TrainConfig, as_json

REPO = Path(__file__).resolve().parents[2]
# Not carried: run_dir is given apart; init_from would start a new critic warm-up counted from
# what that folder holds now (a resume needs none: the checkpoint has the critic), and
# critic_warmup_iterations acts only with it; wall_minutes is the next chunk's own budget.
NOT_CARRIED = frozenset({"run_dir", "init_from", "critic_warmup_iterations", "wall_minutes"})


def _dict_fields(cls: type, prefix: str = "") -> set[str]:
    """Dotted names of the dict-valued fields (``sim.task.reward.scales``): draccus takes such a
    field whole (``--sim.task.reward.scales={drop: -1000}``), not key by key."""
    out: set[str] = set()
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        union = typing.get_origin(hint) in (typing.Union, types.UnionType)
        for t in typing.get_args(hint) if union else (hint,):
            if dataclasses.is_dataclass(t):
                out |= _dict_fields(t, f"{prefix}{f.name}.")
            elif (typing.get_origin(t) or t) is dict:
                out.add(prefix + f.name)
    return out


def _flat(d: dict, prefix: str = "", whole: frozenset[str] = frozenset()) -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v and key not in whole:
            out.update(_flat(v, f"{key}.", whole))
        else:
            out[key] = v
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
    whole = frozenset(_dict_fields(TrainConfig))
    base = _flat(as_json(draccus.parse(config_class=TrainConfig, config_path=str(path), args=[])), whole=whole)
    run = _flat(train_config, whole=whole)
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
