"""``--robot.type=orca_hand``: the real ORCA v1 hand through orca-core."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lerobot.robots.config import RobotConfig

from orca_lerobot import hand
from orca_lerobot.command import EMA_ALPHA, MAX_STEP_RAD
from orca_lerobot.protocol import PROTOCOL


@RobotConfig.register_subclass("orca_hand")
@dataclass
class OrcaHandConfig(RobotConfig):
    # Motor bus serial port (e.g. /dev/ttyUSB0); "auto" lets orca-core detect it.
    port: str = "auto"
    # Joint-encoder serial port when use_joint_encoders; "auto" lets orca-core resolve it.
    encoder_port: str = "auto"
    # orca-core config.yaml; None: orca-core's bundled model of hand_version / model_name.
    config_path: Path | None = None
    # orca-core calibration.yaml; None: <calibration_dir>/<id>.yaml under LeRobot's calibration dir
    # (HF_LEROBOT_CALIBRATION/robots/orca_hand/), never next to a bundled config in site-packages.
    calibration_path: Path | None = None
    hand_version: str = "v1"
    model_name: str = "orcahand-right"
    # Joint encoders (orca-core OrcaHandJointFeedback) or motors only (OrcaHand).  Needs a
    # config.yaml that declares joint_encoder_joints; the bundled v1 model does not.
    use_joint_encoders: bool = False
    control_hz: float = 20.0
    # The paper fixes the wrist at 0 on the real hand.
    hold_wrist_zero: bool = True
    # The simulation's EMA: a policy trained there expects its targets smoothed the same way.
    ema_alpha: float = EMA_ALPHA
    # Most a joint command may move per tick (rad); None disables the limit.
    max_step_rad: float | None = MAX_STEP_RAD
    # Park and release torque when no action arrives for this long (s); None disables it.
    watchdog_s: float | None = 1.0
    # Consecutive ticks an encoder may report a parity/angle error (its last good value is held)
    # before the robot stops with an error.
    max_encoder_error_ticks: int = 3
    # An encoder frame older than this (ms) is a dead encoder link.
    encoder_timeout_ms: float = 200.0
    # Duration of the move to orca-core's neutral pose when parking (s).
    park_s: float = 1.0
    # observation.goal: commanded cube speed about +z (rad/s) and the cube the target assumes.
    goal_speed: float = PROTOCOL.signed_speed  # the evaluation protocol's command
    cube_size_mm: float = PROTOCOL.cube_size_mm
    # calibrate(): restrict orca-core's calibration to these joints (None: all).
    calibrate_joints: list[str] | None = None
    # orca-core's in-memory MockOrcaHand / MockOrcaHandJointFeedback: no serial I/O.
    mock: bool = False

    def __post_init__(self):
        super().__post_init__()
        if self.hand_version != hand.HAND_VERSION:
            raise ValueError(f"hand_version {self.hand_version!r}: only {hand.HAND_VERSION!r} has a joint table")
        if self.control_hz <= 0:
            raise ValueError(f"control_hz must be positive, got {self.control_hz}")
        if self.watchdog_s is not None and self.watchdog_s <= 0:
            raise ValueError(f"watchdog_s must be positive or None, got {self.watchdog_s}")
        if self.max_encoder_error_ticks < 0:
            raise ValueError("max_encoder_error_ticks must be >= 0")
        if self.calibrate_joints is not None:
            for name in self.calibrate_joints:
                hand.joint_index(name)  # raises KeyError naming the known joints
