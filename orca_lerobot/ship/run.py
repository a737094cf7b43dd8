"""``orca-lerobot ship-policy``: a trained run (or two) into ``policies/<name>`` with its card.

One ``--run``: a train-teacher run (ship.ppo) or a train-pt output folder (ship.pt); two: a +z and a
-z train-teacher run, shipped as the teacher pair (ship.pair).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.ship.pair import ship_pair
from orca_lerobot.ship.ppo import ship_ppo
from orca_lerobot.ship.pt import is_pt_run, ship_pt


@dataclass
class ShipConfig:
    """``orca-lerobot ship-policy --config FILE`` (and ``--key=value`` overrides); its flags set
    the same fields."""

    run: list[str] = field(default_factory=list)  # one run, or a +z and a -z train-teacher run
    out: str = ""  # e.g. policies/teacher
    trials: int = PROTOCOL.trials
    seconds: float = PROTOCOL.seconds
    seed: int = PROTOCOL.seed


def ship(
    runs: str | Path | list[str | Path],
    out: str | Path,
    trials: int = PROTOCOL.trials,
    seconds: float = PROTOCOL.seconds,
    seed: int = PROTOCOL.seed,
) -> Path:
    runs = [Path(runs)] if isinstance(runs, str | Path) else [Path(r) for r in runs]
    if len(runs) == 2:
        return ship_pair(runs, out)
    if len(runs) != 1:
        raise ValueError(f"--run: one run, or a +z and a -z run for the teacher pair; got {len(runs)}")
    if is_pt_run(runs[0]):
        return ship_pt(runs[0], out, trials=trials, seconds=seconds, seed=seed)
    return ship_ppo(runs[0], out, trials=trials, seconds=seconds, seed=seed)
