"""The gait studies' shared command line (scripts/measure_interpenetration.py,
scripts/measure_drive_torque.py): a policy, a few trials at the protocol's cube (or several, one
after another) and seeds, both commands by default, and a JSON to write."""

from __future__ import annotations

import argparse
from pathlib import Path

from orca_lerobot.protocol import PROTOCOL


def gait_parser(doc: str, seconds: float) -> argparse.ArgumentParser:
    """The study's parser (its description: the first paragraph of ``doc``), ``seconds`` a trial."""
    p = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    p.add_argument("--policy", default="policies/teacher")
    p.add_argument("--trials", type=int, default=4)
    p.add_argument("--seconds", type=float, default=seconds)
    p.add_argument("--seed", type=int, default=PROTOCOL.seed)
    p.add_argument("--cube", type=float, nargs="+", default=[PROTOCOL.cube_size_mm], help="cube sizes (mm)")
    p.add_argument("--speeds", type=float, nargs="+", default=[PROTOCOL.speed, -PROTOCOL.speed])
    p.add_argument("--json", type=Path)
    return p
