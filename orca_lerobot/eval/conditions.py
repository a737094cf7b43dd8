"""The robustness grid's named conditions (configs/eval/grid.yaml) applied to the protocol.

A condition is a nested dict of SimConfig fields (as ``--sim.*`` names them) plus an optional
``command`` (speed, direction) that replaces the protocol's. Unknown keys are refused naming the
condition and the key, so a typo in the grid cannot silently evaluate the nominal cell.
"""

from __future__ import annotations

import dataclasses
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from orca_lerobot.protocol import EvalProtocol
from orca_lerobot.rollout.trials import trial_sim_config
from orca_lerobot.sim.batch import SimConfig

GRID_FILE = Path(__file__).resolve().parents[2] / "configs" / "eval" / "grid.yaml"


@cache
def grid(path: Path = GRID_FILE) -> dict[str, dict]:
    """Condition name -> its overrides, in the file's order."""
    data = yaml.safe_load(path.read_text())
    conditions = data.get("conditions") if isinstance(data, dict) else None
    if not isinstance(conditions, dict) or "nominal" not in conditions:
        raise ValueError(f"{path}: expected a 'conditions' mapping with a 'nominal' entry")
    return {str(k): (v or {}) for k, v in conditions.items()}


def condition_names() -> list[str]:
    return list(grid())


def _replace(obj: Any, overrides: dict, where: str) -> Any:
    """``dataclasses.replace`` through nested dataclasses; lists become tuples (the configs' ranges)."""
    fields = {f.name for f in dataclasses.fields(obj)}
    changes = {}
    for key, value in overrides.items():
        if key not in fields:
            raise ValueError(f"{where}: unknown field {key!r} (known: {', '.join(sorted(fields))})")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ValueError(f"{where}.{key}: expected a mapping of its fields, got {value!r}")
            changes[key] = _replace(current, value, f"{where}.{key}")
        else:
            changes[key] = tuple(value) if isinstance(value, list) else value
    return dataclasses.replace(obj, **changes)


def resolve(protocol: EvalProtocol) -> EvalProtocol:
    """The protocol with its condition's command (speed, direction) in force."""
    spec = _condition(protocol.condition)
    command = spec.get("command") or {}
    unknown = set(command) - {"speed", "direction"}
    if unknown:
        raise ValueError(f"{GRID_FILE}: condition {protocol.condition!r}: unknown command keys {sorted(unknown)}")
    cube = spec.get("cube_size_mm", protocol.cube_size_mm)
    return dataclasses.replace(protocol, cube_size_mm=float(cube), **command)


def sim_config(protocol: EvalProtocol, base: SimConfig | None = None, nthread: int = 0) -> SimConfig:
    """The SimConfig of one evaluation cell: the protocol's trials in its world and condition."""
    p = resolve(protocol)
    cfg = trial_sim_config(
        p.cube_size_mm, p.trials, p.seconds, p.seed, p.signed_speed, nthread=nthread, base=base, world=p.world
    )
    overrides = {k: v for k, v in _condition(p.condition).items() if k not in ("command", "cube_size_mm")}
    return _replace(cfg, overrides, f"{GRID_FILE.name}: {p.condition}")


def _condition(name: str) -> dict:
    conditions = grid()
    if name not in conditions:
        raise ValueError(f"--condition {name!r} is not in {GRID_FILE}; known: {', '.join(conditions)}")
    return conditions[name]
