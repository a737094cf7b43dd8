"""The evaluation protocol: one dataclass, the one place its values live.

Every evaluation (``orca-lerobot evaluate``, the report, ship-policy's card, the learning curve's
short version) starts from ``EvalProtocol()`` and changes only what it names. 32 trials x 60 s per
cell (3 trials hid differences that 16 showed plainly); seeds 12345 + trial, disjoint from every
training seed (``tests/test_protocol.py`` checks the configs); deterministic actions; domain
randomization and sensor models on.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

DIRECTIONS = {"+z": 1, "-z": -1}
CUBE_RANGE_MM = (40.0, 70.0)


@dataclass(frozen=True)
class EvalProtocol:
    cube_size_mm: float = 55.0
    speed: float = 1.5  # |omega*|, rad/s
    direction: str = "+z"
    trials: int = 32
    seconds: float = 60.0
    seed: int = 12345  # trial i is seeded seed + i
    world: str = "sim"  # "sim" (the training world) or "proxy" (sim.proxy)
    condition: str = "nominal"  # a row of the robustness grid (configs/eval/grid.yaml)

    def __post_init__(self):
        lo, hi = CUBE_RANGE_MM
        if not lo <= self.cube_size_mm <= hi:
            raise ValueError(f"--cube must be {lo:g}-{hi:g} mm, got {self.cube_size_mm}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"--speed must be finite and > 0 rad/s, got {self.speed}")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"--direction must be one of {list(DIRECTIONS)}, got {self.direction!r}")
        if self.trials <= 0:
            raise ValueError(f"--trials must be positive, got {self.trials}")
        if not (math.isfinite(self.seconds) and self.seconds > 0):
            raise ValueError(f"--seconds must be finite and > 0, got {self.seconds}")
        if self.world not in ("sim", "proxy"):
            raise ValueError(f"--world must be sim or proxy, got {self.world!r}")

    @property
    def signed_speed(self) -> float:
        """The commanded omega_z (rad/s): the speed with the direction's sign."""
        return DIRECTIONS[self.direction] * self.speed

    @property
    def trial_seeds(self) -> range:
        return range(self.seed, self.seed + self.trials)


PROTOCOL = EvalProtocol()  # the defaults, for modules that read one value

# The teacher's and the students' target cells (issues 13, 14): each cube size in both directions
# at the protocol's speed, and command tracking at 55 mm; (cube mm, |omega*| rad/s, direction).
TARGET_CELLS = [(cube, PROTOCOL.speed, d) for cube in (45, 55, 65) for d in DIRECTIONS]
TRACKING_CELLS = [(PROTOCOL.cube_size_mm, speed, d) for speed in (0.5, 1.0) for d in DIRECTIONS]


def cell_key(cube_mm: float, speed: float, direction: str) -> str:
    """A target or tracking cell's key in the cards and their ``eval.json`` (``55mm_+z_1.5``)."""
    return f"{cube_mm:g}mm_{direction}_{speed:g}"


def target_protocols(base: EvalProtocol = PROTOCOL) -> dict[str, EvalProtocol]:
    """The target and tracking cells as protocols, keyed by ``cell_key``."""
    return {
        cell_key(cube, speed, d): dataclasses.replace(base, cube_size_mm=float(cube), speed=speed, direction=d)
        for cube, speed, d in TARGET_CELLS + TRACKING_CELLS
    }
