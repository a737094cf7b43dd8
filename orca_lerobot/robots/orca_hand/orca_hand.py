"""The real ORCA v1 hand as a LeRobot robot, driven through orca-core.

Features (see ``orca_lerobot.robots.features``): ``observation.state`` holds joint_pos, joint_vel,
motor_pos, motor_vel, prev_action, prev_command (17 each, radians, joint-table order) and goal (6);
``action`` holds the 17 joint targets ``<joint>.pos`` in radians.

Sensing.  ``motor_pos`` is orca-core's own motor -> joint map (``OrcaHand._motor_to_joint_pos`` of
``get_motor_pos()``, the calibrated limits and ratios), read once per tick.  ``joint_pos`` is the
joint encoders (``use_joint_encoders``: the unfiltered AA A9 frame decoded by orca-core's
``_raw_to_joint_angle``) for the sensed joints that orca-core can decode; every other slot (the
wrist, which has no encoder, and all joints on a motors-only hand) carries the motor estimate, as
the schema says.  Velocities difference positions at ``control_hz``, like the simulation.

Commands.  Targets go through ``CommandShaper`` (ROM clamp, the task's EMA, ``max_step_rad`` per
tick, wrist at 0) and then orca-core's ``set_joint_positions`` in degrees; ``send_action`` returns
the command actually sent.  A NaN or missing target raises ``ValueError`` naming the joint and
nothing is sent (the motors hold the previous command).

Safety.  Any exception or KeyboardInterrupt while reading or commanding, ``disconnect()``, and a
watchdog (no action for ``watchdog_s``) park the hand at orca-core's neutral pose and release
torque.  After a watchdog park the next action re-enables torque and resumes from the measured
pose, rate-limited, so the pause while lerobot-record saves an episode does not end a session.
Errors are ``OrcaHandError`` subclasses naming the port; they propagate unchanged, so lerobot-record
runs its ``finally`` (finalize the dataset: every episode saved before the error is kept; the
episode in progress is dropped, as lerobot-record does for any error) and ``is_connected`` is
already False, so it does not touch the released hand again.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import threading
import time
from pathlib import Path

import numpy as np
from lerobot.robots.robot import Robot
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected
from lerobot.utils.errors import DeviceNotConnectedError

from orca_lerobot import hand as H
from orca_lerobot.command import CommandShaper
from orca_lerobot.robots import features
from orca_lerobot.robots.validation import check_joint_targets

from .config_orca_hand import OrcaHandConfig

logger = logging.getLogger(__name__)


class OrcaHandError(Exception):
    """Something on the ORCA hand's link failed; ``port`` names where."""

    def __init__(self, port: str, detail: str):
        self.port = port
        super().__init__(f"ORCA hand on {port}: {detail}")


class OrcaHandConnectionError(OrcaHandError, ConnectionError):
    """The motor bus is missing, silent or failed mid-episode."""


class OrcaEncoderError(OrcaHandError):
    """The joint-encoder stream is missing, stale or reports errors for too long."""


class OrcaCalibrationError(OrcaHandError):
    """No usable calibration for this hand."""


def _port_gone(exc: BaseException) -> bool:
    """The motor port itself failed (unplugged, the device node gone), not a motor or a packet."""
    import errno
    import termios

    import serial

    while exc is not None:
        if isinstance(exc, serial.SerialException | termios.error):
            return True
        if isinstance(exc, OSError) and exc.errno in (errno.EIO, errno.ENXIO, errno.ENODEV, errno.EBADF):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


class OrcaHand(features.OrcaFeaturesMixin, Robot):
    config_class = OrcaHandConfig
    name = "orca_hand"

    def __init__(self, config: OrcaHandConfig):
        super().__init__(config)
        self.config = config
        self.calibration_path = (
            Path(config.calibration_path)
            if config.calibration_path
            else self.calibration_dir / f"{self.id or 'default'}.yaml"
        )
        self.dt = 1.0 / config.control_hz
        self.shaper = CommandShaper(config.ema_alpha, config.max_step_rad, config.hold_wrist_zero)
        self.goal = np.array(features.default_goal(config.goal_speed, config.cube_size_mm))
        self._hand = None  # the orca-core hand while connected
        self._operational = False  # False: connected for calibration only
        self._lock = threading.RLock()
        self._watchdog_stop = threading.Event()
        self._watchdog_thread: threading.Thread | None = None
        self._last_action_t: float | None = None  # None: watchdog not armed
        self._parked = False
        self._prev_joint: np.ndarray | None = None
        self._prev_motor: np.ndarray | None = None
        self._encoder_joints: list[str] = []
        self._enc_last_good: dict[str, float] = {}
        self._enc_bad_ticks: dict[str, int] = {}

    @property
    def hand(self):
        """The orca-core hand while connected (``None`` otherwise); for diagnostics."""
        return self._hand

    @property
    def port(self) -> str:
        return "mock" if self.config.mock else self.config.port

    @property
    def encoder_port(self) -> str:
        if self._hand is not None:
            return str(getattr(self._hand.config, "encoder_serial_port", self.config.encoder_port))
        return "mock" if self.config.mock else self.config.encoder_port

    @property
    def is_connected(self) -> bool:
        return self._hand is not None and self._hand.is_connected()

    @property
    def is_calibrated(self) -> bool:
        if not self.calibration_path.is_file():
            return False
        return self._hand is None or bool(self._hand.calibrated)

    @property
    def is_parked(self) -> bool:
        return self._parked

    # ------------------------------------------------------------------ lifecycle
    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        """Open the hand.  ``calibrate=False`` (what lerobot-calibrate passes) opens the motor bus only:
        no torque, no motion, nothing but :meth:`calibrate` allowed."""
        if calibrate and not self.calibration_path.is_file():
            raise OrcaCalibrationError(
                self.port,
                f"no calibration file at {self.calibration_path}; run `lerobot-calibrate --robot.type=orca_hand "
                f"--robot.id={self.id} --robot.port=...` first (or pass --robot.calibration_path)",
            )
        self._check_ports()
        hand = self._make_hand()
        engage = self.config.use_joint_encoders and calibrate
        try:
            ok, msg = hand.connect(interactive=False, engage_feedback=engage)
        except Exception as e:
            from orca_core import JointFeedbackConnectError

            if isinstance(e, JointFeedbackConnectError):
                raise OrcaEncoderError(self.encoder_port, str(e)) from e
            raise OrcaHandConnectionError(self.port, f"connect failed: {e}") from e
        if not ok:
            raise OrcaHandConnectionError(self.port, msg)
        if not self.config.mock and self.config.port != "auto" and hand.config.port != self.config.port:
            # orca-core falls back to an auto-detected port; a named port must be the one used.
            hand.disconnect()
            found = hand.config.port
            raise OrcaHandConnectionError(self.port, f"no hand answered here (orca-core found one on {found})")
        self._hand = hand
        if not calibrate:
            logger.info("%s connected for calibration only (%s)", self, msg)
            return
        try:
            if not hand.calibrated:
                raise OrcaCalibrationError(self.port, f"{self.calibration_path} is incomplete; run lerobot-calibrate")
            self.configure()
        except BaseException:
            self._release(park=False)
            raise
        self._operational = True
        self._start_watchdog()
        logger.info("%s connected (%s)", self, msg)

    def configure(self) -> None:
        """Torque on, orca-core's control mode and current limit, wrap offsets, then neutral."""
        hand = self._hand
        hand.init_joints(force_calibrate=False, move_to_neutral=True)
        if self.config.use_joint_encoders:
            self._setup_encoders()
        neutral = hand.config.neutral_position
        if all(n in neutral for n in H.JOINT_NAMES):
            q = H.from_orca_degrees(neutral)  # the command in force after the move
        else:
            q = H.from_orca_degrees(self._read_motor_deg())
        self.shaper.reset(q)
        self._prev_joint = self._prev_motor = None
        self._parked = False
        self._last_action_t = None

    @check_if_not_connected
    def calibrate(self) -> None:
        """orca-core's hardstop calibration, written to ``calibration_path`` (never to site-packages)."""
        hand = self._hand
        if self._operational and self.config.use_joint_encoders:
            raise OrcaCalibrationError(
                self.port, "calibration cannot run while the joint-feedback loop runs; connect(calibrate=False)"
            )
        self.calibration_path.parent.mkdir(parents=True, exist_ok=True)
        with self._lock:  # the watchdog cannot park the hand mid-calibration
            self._last_action_t = None
            link = client = None
            try:
                if self.config.use_joint_encoders:
                    link, client = self._open_calibration_encoders()
                hand.enable_torque()
                hand.set_control_mode(hand.config.control_mode)
                hand.set_max_current(hand.config.max_current)
                hand.calibrate(
                    blocking=True, persist=True, joints=self.config.calibrate_joints, joint_encoder_client=client
                )
            except BaseException:
                self._try("release torque", hand.disable_torque)
                raise
            finally:
                if client is not None:
                    self._try("close the encoder client", client.disconnect)
                if link is not None:
                    self._try("close the encoder link", link.disconnect)
            if not (self.calibration_path.is_file() and hand.calibrated):
                self._try("release torque", hand.disable_torque)
                raise OrcaCalibrationError(self.port, f"calibration incomplete; {self.calibration_path} not usable")
            if self._operational:
                self.configure()
            else:
                self._try("release torque", hand.disable_torque)
        print(f"Calibration saved to {self.calibration_path}")

    @check_if_not_connected
    def disconnect(self) -> None:
        """Park at neutral, release torque, close the ports."""
        self._release(park=self._operational and not self._parked)
        logger.info("%s disconnected", self)

    # ------------------------------------------------------------------ observation / action
    @check_if_not_connected
    def get_observation(self) -> dict[str, float]:
        self._require_operational()
        with self._lock:
            try:
                motor_q = H.from_orca_degrees(self._read_motor_deg())
                joint_q = self._read_encoders(motor_q) if self.config.use_joint_encoders else motor_q.copy()
            except BaseException as e:
                self._fault(e)
                if isinstance(e, Exception) and not isinstance(e, OrcaHandError):
                    raise OrcaHandConnectionError(self.port, f"observation failed: {e}") from e
                raise
            joint_v = np.zeros_like(joint_q) if self._prev_joint is None else (joint_q - self._prev_joint) / self.dt
            motor_v = np.zeros_like(motor_q) if self._prev_motor is None else (motor_q - self._prev_motor) / self.dt
            self._prev_joint, self._prev_motor = joint_q, motor_q
            groups = {
                "joint_pos": joint_q,
                "joint_vel": joint_v,
                "motor_pos": motor_q,
                "motor_vel": motor_v,
                "prev_action": self.shaper.prev_action,
                "prev_command": self.shaper.prev_command,
                "goal": self.goal,
            }
        return features.observation_from_groups(groups)

    @check_if_not_connected
    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        self._require_operational()
        check_joint_targets(action)  # "0.5", True, None: ValueError naming the joint, nothing sent
        target = features.action_to_vector(action)  # ValueError before anything is sent
        with self._lock:
            try:
                if self._parked:
                    self._resume()
                command = self.shaper(target)
                self._hand.set_joint_positions(H.to_orca_degrees(command))
            except BaseException as e:
                self._fault(e)
                if isinstance(e, Exception) and not isinstance(e, OrcaHandError):
                    raise OrcaHandConnectionError(self.port, f"command failed: {e}") from e
                raise
            self._last_action_t = time.monotonic()
        return features.vector_to_action(command)

    # ------------------------------------------------------------------ internals
    def _check_ports(self) -> None:
        """A named port that does not exist fails at once, before orca-core probes anything."""
        if self.config.mock:
            return
        named = [("motor", self.config.port)]
        if self.config.use_joint_encoders:
            named.append(("encoder", self.config.encoder_port))
        for what, port in named:
            if port != "auto" and not os.path.exists(port):
                cls = OrcaEncoderError if what == "encoder" else OrcaHandConnectionError
                raise cls(port, f"{what} serial port does not exist (plugged in? `lerobot-find-port` lists ports)")

    def _make_hand(self):
        """orca-core's own factory; the calibration always lives at our path."""
        import orca_core

        config_path = str(self.config.config_path) if self.config.config_path else None
        try:
            core = orca_core.load_hand(
                config_path=config_path,
                calibration_path=str(self.calibration_path),
                model_version=self.config.hand_version,
                model_name=self.config.model_name,
                mock=self.config.mock,
                engage_feedback=self.config.use_joint_encoders,
                engage_sensors=False,
            )
        except (FileNotFoundError, ValueError, orca_core.HandConfigValidationError) as e:
            raise OrcaHandConnectionError(self.port, f"orca-core config {config_path or 'bundled'}: {e}") from e
        if self.config.use_joint_encoders and not isinstance(core, orca_core.OrcaHandJointFeedback):
            raise OrcaEncoderError(
                self.encoder_port,
                f"use_joint_encoders needs a config.yaml declaring joint_encoder_joints; "
                f"{core.config.config_path} declares none",
            )
        replace: dict[str, str] = {}
        if not self.config.mock and self.config.port != "auto":
            replace["port"] = self.config.port
        if not self.config.mock and self.config.use_joint_encoders and self.config.encoder_port != "auto":
            replace["encoder_serial_port"] = self.config.encoder_port
        if replace:
            core.config = dataclasses.replace(core.config, **replace)
        return core

    def _setup_encoders(self) -> None:
        from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

        cal = self._hand.calibration.joint_encoder_calibration_dict
        backed = set(self._hand.encoder_backed_joints)
        self._encoder_joints = [
            name
            for name, sensed in zip(H.JOINT_NAMES, H.SENSED_MASK, strict=True)
            if sensed and name in backed and name in cal and name in JOINT_TO_ENCODER_SLOT
        ]
        sensed = [n for n, s in zip(H.JOINT_NAMES, H.SENSED_MASK, strict=True) if s]
        motor_only = [n for n in sensed if n not in self._encoder_joints]
        if motor_only:
            logger.warning("no decodable joint encoder for %s: joint_pos carries the motor estimate", motor_only)
        self._enc_last_good = {}
        self._enc_bad_ticks = dict.fromkeys(self._encoder_joints, 0)

    def _open_calibration_encoders(self):
        """An encoder stream for orca-core's encoder pass, on orca-core's own link and client classes."""
        hand = self._hand
        port = str(hand.config.encoder_serial_port)
        if port == "auto":
            from orca_core.hardware.sensing.serial_discovery import resolve_sensing_ports

            port = resolve_sensing_ports(tactile_override="disabled", encoder_override=port).encoder
            if port is None:
                raise OrcaEncoderError("auto", "no joint-encoder port found")
        link = hand._create_encoder_link(port)
        link.connect()
        client = hand._create_encoder_client(link)
        client.connect()
        client.start_stream()
        return link, client

    def _read_motor_deg(self) -> dict[str, float]:
        """Motor-derived joint angles (orca-core degrees); a stale or failed bus read is an error."""
        hand = self._hand
        for _ in range(2):  # one immediate retry: a single dropped status packet is not a fault
            try:
                motor = np.asarray(hand.get_motor_pos(), dtype=float)
                fresh = bool(hand.last_read_ok)
            except Exception as e:
                what = "the motor port failed (unplugged?)" if _port_gone(e) else "motor read failed"
                raise OrcaHandConnectionError(self.port, f"{what}: {e}") from e
            if fresh:
                break
        else:
            raise OrcaHandConnectionError(self.port, f"the motor bus stopped answering{self._silent_motors()}")
        self._check_hardware_errors()
        deg = hand._motor_to_joint_pos(motor)
        missing = [n for n in H.JOINT_NAMES if deg.get(n) is None]
        if missing:
            raise OrcaCalibrationError(self.port, f"no calibration for {', '.join(missing)} in {self.calibration_path}")
        return deg

    def _silent_motors(self) -> str:
        """Which motors stopped answering: one ping each, on the way to parking (a read has failed twice)."""
        hand = self._hand
        client = hand.motor_client
        ping = getattr(getattr(client, "packet_handler", None), "ping", None)
        if ping is None:  # orca-core's mock client: no wire to ask
            return " (cable or power lost?)"
        import dynamixel_sdk

        joint_of = hand.config.motor_to_joint_dict
        silent, corrupt = [], []
        try:
            with getattr(client, "_bus_lock", hand._motor_lock):
                for mid in client.responding_motor_ids():
                    comm = ping(client.port_handler, mid)[1]
                    if comm != dynamixel_sdk.COMM_SUCCESS:
                        (corrupt if comm == dynamixel_sdk.COMM_RX_CORRUPT else silent).append(mid)
                        client._flush_input_buffer()
        except Exception as e:  # the port itself is gone
            return f" ({type(e).__name__}: {e})"
        if len(silent) == len(client.responding_motor_ids()):
            return ": no motor answers a ping (cable or power lost?)"
        named = [f"motor {m} ({joint_of.get(m)}) sends no status packet" for m in silent]
        named += [f"motor {m} ({joint_of.get(m)}) sends corrupt status packets (CRC)" for m in corrupt]
        return ": " + "; ".join(named) if named else " (two reads failed; every motor answers a ping now)"

    def _check_hardware_errors(self) -> None:
        """A motor that latched a hardware error (the Alert bit of its status packets) has dropped its
        torque: the episode stops naming it.  orca-core's connect reboots an overloaded motor."""
        client = self._hand.motor_client
        latched = sorted(getattr(client, "motors_unable_to_move", set)())
        if not latched:
            return
        errors: dict = {}
        for _ in range(2):  # one more try for a status the bus did not deliver: a stale alert is common
            unread = [m for m in latched if errors.get(m) is None]
            if not unread:
                break
            try:
                errors.update(client.read_hardware_errors(unread))
            except Exception as e:
                logger.warning("could not read Hardware Error Status of motors %s: %r", unread, e)
        latched = [m for m in latched if errors.get(m) != 0]
        if not latched:
            # Alerts from before a reboot (orca-core notes the Alert bit of the reboot's own status
            # packet): the registers read clear now.
            client.take_hardware_alerts()
            return
        names = {0x01: "input voltage", 0x04: "overheating", 0x08: "motor encoder", 0x10: "electrical shock"}
        names[0x20] = "overload"
        joint_of = self._hand.config.motor_to_joint_dict
        parts = []
        for m in latched:
            bits = errors.get(m)
            what = "a hardware error" if not bits else " + ".join(n for b, n in names.items() if bits & b)
            parts.append(f"motor {m} ({joint_of.get(m)}) reports {what}" + (f" (0x{bits:02X})" if bits else ""))
        raise OrcaHandConnectionError(
            self.port, "; ".join(parts) + ": torque is off there; reconnect (orca-core reboots an overloaded motor)"
        )

    def _read_encoders(self, motor_q: np.ndarray) -> np.ndarray:
        """Joint encoders over the motor estimate.  A joint whose word fails parity or carries the
        angle-error bit holds its last good value (as orca-core's loop does) for up to
        ``max_encoder_error_ticks`` ticks; longer is an ``OrcaEncoderError``."""
        from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

        hand = self._hand
        client = getattr(hand, "_encoder_client", None)
        if client is None:
            raise OrcaEncoderError(self.encoder_port, "the encoder stream is not running")
        health = hand.get_encoder_link_health()
        if health is not None and health.port_dead:
            raise OrcaEncoderError(self.encoder_port, f"encoder serial link died: {health.port_error}")
        if hand.get_loop_stats().get("fallback_active"):
            raise OrcaEncoderError(self.encoder_port, "orca-core's joint loop e-stopped (encoder stream stalled)")
        reading = client.get_latest_unfiltered()
        if reading is None or reading.freshness_ms > self.config.encoder_timeout_ms:
            age = "never" if reading is None else f"{reading.freshness_ms:.0f} ms ago"
            raise OrcaEncoderError(self.encoder_port, f"last encoder frame {age}")
        angles = hand._raw_to_joint_angle(reading.raw_counts)
        q = motor_q.copy()
        flagged: list[str] = []
        for name in self._encoder_joints:
            slot = JOINT_TO_ENCODER_SLOT[name]
            if bool(reading.parity_ok[slot]) and not bool(reading.angle_error[slot]) and name in angles:
                self._enc_last_good[name] = float(np.deg2rad(angles[name]))
                self._enc_bad_ticks[name] = 0
            else:
                self._enc_bad_ticks[name] += 1
                flagged.append(name)
            i = H.joint_index(name)
            q[i] = self._enc_last_good.get(name, motor_q[i])
        if flagged:
            logger.warning("encoder parity/angle error on %s: holding the last good reading", flagged)
            failed = [n for n in flagged if self._enc_bad_ticks[n] > self.config.max_encoder_error_ticks]
            if failed:
                raise OrcaEncoderError(
                    self.encoder_port,
                    f"encoder parity/angle error on {', '.join(failed)} for more than "
                    f"{self.config.max_encoder_error_ticks} consecutive ticks",
                )
        return q

    def _require_operational(self) -> None:
        if not self._operational:
            raise DeviceNotConnectedError(f"{self} was connected with calibrate=False: only calibrate() is allowed")

    def _park(self) -> None:
        steps = max(1, round(self.config.park_s * 50))
        self._hand.set_neutral_position(num_steps=steps, step_size=self.config.park_s / steps)
        self._hand.disable_torque()

    def _resume(self) -> None:
        logger.warning("%s: resuming after a watchdog park: torque on, from the measured pose", self)
        self._hand.enable_torque()
        if self.config.use_joint_encoders:
            self._try("rebase orca-core's joint loop", self._hand.rebase_loop)
        q = H.clamp_to_rom(H.from_orca_degrees(self._read_motor_deg()))
        self.shaper.reset(q)
        self._prev_joint = self._prev_motor = None
        self._parked = False

    def _fault(self, exc: BaseException) -> None:
        if _port_gone(exc):
            # Nothing reaches the motors any more: they hold their last goal until power is cut.
            logger.error("%s: %s: the motor port is gone; cannot park or release torque", self, exc.__class__.__name__)
            self._release(park=False, release=False)
            return
        logger.error("%s: %s: parking and releasing torque", self, exc.__class__.__name__)
        self._release(park=not self._parked)

    def _release(self, park: bool, release: bool = True) -> None:
        """Best effort at every step: a dead bus must not stop the torque release being tried
        (``release=False`` only when the port itself is gone: nothing can reach the motors)."""
        self._stop_watchdog()
        hand = self._hand
        if hand is None:
            return
        with self._lock:
            if park:
                self._try("park at neutral", self._park)
            if release:
                self._try("release torque", hand.disable_torque)
            self._try("close the hand", hand.disconnect)
            self._hand = None
            self._operational = False
            self._parked = False
            self._last_action_t = None

    def _try(self, what: str, fn) -> None:
        # A second Ctrl-C during cleanup must not skip the torque release that follows.
        try:
            fn()
        except (Exception, KeyboardInterrupt) as e:
            logger.error("%s: could not %s: %r", self, what, e)

    # ------------------------------------------------------------------ watchdog
    def _start_watchdog(self) -> None:
        if self.config.watchdog_s is None:
            return
        self._watchdog_stop.clear()
        self._watchdog_thread = threading.Thread(target=self._watchdog_loop, name="OrcaHandWatchdog", daemon=True)
        self._watchdog_thread.start()

    def _stop_watchdog(self) -> None:
        self._watchdog_stop.set()
        thread, self._watchdog_thread = self._watchdog_thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=2.0 + self.config.park_s)

    def _watchdog_loop(self) -> None:
        limit = self.config.watchdog_s
        period = min(0.05, limit / 4)
        while not self._watchdog_stop.wait(period):
            if not self._lock.acquire(blocking=False):
                continue  # a tick is in progress: the hand is being commanded
            try:
                last = self._last_action_t
                if self._hand is None or self._parked or last is None or time.monotonic() - last <= limit:
                    continue
                logger.warning("%s: no action for %.2f s: parking and releasing torque", self, time.monotonic() - last)
                self._try("park at neutral", self._park)
                self._try("release torque", self._hand.disable_torque)
                self._parked = True
            finally:
                self._lock.release()
