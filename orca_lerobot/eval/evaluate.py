"""``orca-lerobot evaluate``: one cell of the protocol for every kind of policy folder."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.eval.conditions import resolve
from orca_lerobot.protocol import EvalProtocol
from orca_lerobot.rollout.trials import format_metrics


@dataclass
class EvaluateConfig:
    """``orca-lerobot evaluate --config FILE`` (and ``--protocol.seed=...`` overrides); its flags
    (``--cube``, ``--speed``, ...) set the same fields."""

    policy: str = ""  # a policy folder (PPO, PPO pair or LeRobot pretrained_model) or a Hub repo id
    protocol: EvalProtocol = field(default_factory=EvalProtocol)
    json: str | None = None  # also write the result here
    cache: bool = False  # read/write the result in reports/evals (the report's cache)
    progress: bool = True


def evaluate_policy(
    path: str | Path,
    protocol: EvalProtocol,
    progress: bool = True,
    use_cache: bool = False,
    cache_dir: Path = CACHE_DIR,
) -> dict:
    """One cell of the protocol (``eval.cell``): per-trial values, mean/std and 95% intervals of
    RPM, RA, DFSR, DC and omega_z, with the cell's settings; prints the one-line summary.
    Non-finite values are null (strict JSON)."""
    result = evaluate_cell(path, protocol, use_cache=use_cache, cache_dir=cache_dir, progress=progress)
    cell = resolve(protocol)
    result.update(
        {
            "policy": str(path),
            "cube_mm": cell.cube_size_mm,
            "trials": cell.trials,
            "seconds": cell.seconds,
            "seed": cell.seed,
            "speed": cell.signed_speed,
            "world": cell.world,
            "condition": cell.condition,
        }
    )
    print(format_metrics(result))
    return result
