"""``orca-lerobot ship-policy``: a trained run (or two) into ``policies/<name>`` with its card.

One ``--run``: a train-teacher run (ship.ppo) or a train-pt output folder (ship.pt); two: a +z and a
-z train-teacher run, shipped as the teacher pair (ship.pair), with each ``--large_run`` one more
that takes its sign's cubes from its ``--large_from_mm`` up, and each ``--slow_run`` one more that
takes its sign's commands up to its ``--slow_max_speed`` (on cubes from its ``--slow_from_mm``, if given).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.ship.pair import ship_pair
from orca_lerobot.ship.ppo import ship_ppo
from orca_lerobot.ship.pt import is_pt_run, ship_pt


@dataclass
class ShipConfig:
    """``orca-lerobot ship-policy --config FILE`` (and ``--key=value`` overrides); its flags set
    the same fields."""

    run: list[str] = field(default_factory=list)  # one run, or a +z and a -z train-teacher run
    out: str = ""  # e.g. policies/teacher
    large_run: list[str] = field(default_factory=list)  # with a pair: more runs, each its sign's from a size up
    large_from_mm: list[float] = field(default_factory=list)  # the smallest cube each large_run takes
    slow_run: list[str] = field(default_factory=list)  # with a pair: more runs, each its sign's up to a speed
    slow_max_speed: list[float] = field(default_factory=list)  # the fastest command (rad/s) each slow_run takes
    slow_from_mm: list[float] = field(default_factory=list)  # the smallest cube each slow_run takes (empty: all)
    trials: int = PROTOCOL.trials
    seconds: float = PROTOCOL.seconds
    seed: int = PROTOCOL.seed


def ship(
    runs: str | Path | list[str | Path],
    out: str | Path,
    trials: int = PROTOCOL.trials,
    seconds: float = PROTOCOL.seconds,
    seed: int = PROTOCOL.seed,
    large_run: list[str | Path] = (),
    large_from_mm: list[float] = (),
    slow_run: list[str | Path] = (),
    slow_max_speed: list[float] = (),
    slow_from_mm: list[float] = (),
    cache_dir: Path = CACHE_DIR,
) -> Path:
    """``cache_dir``: where the card's evaluation records go (the report reads them there)."""
    runs = [Path(runs)] if isinstance(runs, str | Path) else [Path(r) for r in runs]
    if (large_run or slow_run) and len(runs) != 2:
        raise ValueError("--large_run, --slow_run: a specialist joins a teacher pair (two --run)")
    if len(large_run) != len(large_from_mm):
        raise ValueError(f"--large_run and --large_from_mm go in pairs: got {len(large_run)} and {len(large_from_mm)}")
    if len(slow_run) != len(slow_max_speed):
        raise ValueError(f"--slow_run and --slow_max_speed go in pairs: got {len(slow_run)} and {len(slow_max_speed)}")
    if slow_from_mm and len(slow_from_mm) != len(slow_run):
        raise ValueError(f"--slow_from_mm: one per --slow_run or none, got {len(slow_from_mm)} for {len(slow_run)}")
    protocol = EvalProtocol(trials=trials, seconds=seconds, seed=seed)
    if len(runs) == 2:
        sized = list(zip(large_run, large_from_mm, strict=True))
        slow = list(zip(slow_run, slow_max_speed, slow_from_mm or [0.0] * len(slow_run), strict=True))
        return ship_pair(runs, out, protocol, cache_dir, sized=sized, slow=slow)
    if len(runs) != 1:
        raise ValueError(f"--run: one run, or a +z and a -z run for the teacher pair; got {len(runs)}")
    if is_pt_run(runs[0]):
        return ship_pt(runs[0], out, protocol, cache_dir)
    return ship_ppo(runs[0], out, protocol, cache_dir)
