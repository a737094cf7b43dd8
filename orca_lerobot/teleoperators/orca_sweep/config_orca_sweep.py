"""``--teleop.type=orca_sweep``: scripted joint sweeps for system identification and data."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.teleoperators.config import TeleoperatorConfig

SWEEP_GROUPS = ("abd", "mcp", "pip", "dip", "all")
SWEEP_PATTERNS = ("sine", "ramp", "hold")


@TeleoperatorConfig.register_subclass("orca_sweep")
@dataclass
class OrcaSweepConfig(TeleoperatorConfig):
    # Which joints move: one group of the joint table, or all finger joints (the wrist never moves).
    group: str = "all"
    # sine; ramp (triangle: constant-speed ramps up and down); hold (square: each extreme held half a period).
    pattern: str = "sine"
    period_s: float = 4.0
    # Peak excursion from the task's home pose, as a fraction of each joint's half ROM (0-1).
    amplitude: float = 0.3
    # Calls of get_action per second: the loop's rate (lerobot-record's --dataset.fps).
    fps: float = 20.0

    def __post_init__(self):
        if self.group not in SWEEP_GROUPS:
            raise ValueError(f"group {self.group!r} not in {SWEEP_GROUPS}")
        if self.pattern not in SWEEP_PATTERNS:
            raise ValueError(f"pattern {self.pattern!r} not in {SWEEP_PATTERNS}")
        if self.period_s <= 0 or self.fps <= 0:
            raise ValueError("period_s and fps must be positive")
        if not 0.0 <= self.amplitude <= 1.0:
            raise ValueError(f"amplitude is a fraction of the half ROM in [0, 1], got {self.amplitude}")
