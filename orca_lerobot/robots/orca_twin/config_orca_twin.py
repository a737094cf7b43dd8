"""``--robot.type=orca_twin``: the ORCA hand's features, backed by the MuJoCo cube-rotation task."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.robots.config import RobotConfig

from orca_lerobot.command import MAX_STEP_RAD
from orca_lerobot.protocol import PROTOCOL


@RobotConfig.register_subclass("orca_twin")
@dataclass
class OrcaTwinConfig(RobotConfig):
    cube_size_mm: float = PROTOCOL.cube_size_mm
    seed: int = 0
    # Commanded cube speed about +z (rad/s); None: drawn at connect, as in training.
    goal_speed: float | None = None
    # One physics step of the task per send_action: 20 Hz is the task's control rate, and the only
    # one the twin runs at (lerobot's loop paces it: pass --dataset.fps=20).
    control_hz: float = 20.0
    # The real hand's command path (see orca_hand), so the twin behaves like the hand would; the EMA
    # is the task's own (TaskConfig.ema_alpha); both defaults are orca_lerobot.command's.
    hold_wrist_zero: bool = True
    max_step_rad: float | None = MAX_STEP_RAD
    # The task's domain randomization and sensor models, as in training.
    randomize: bool = True

    def __post_init__(self):
        super().__post_init__()
        from orca_lerobot.sim.model import CONTROL_DT

        if abs(self.control_hz * CONTROL_DT - 1.0) > 1e-9:
            raise ValueError(f"the twin steps at the task's {1 / CONTROL_DT:g} Hz; got control_hz={self.control_hz}")
