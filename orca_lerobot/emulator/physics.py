"""The MuJoCo hand behind the emulated bus: servo behaviour, tendon, encoders, in real time.

One plain ``mujoco.MjData`` of the sim's model (``orca_lerobot.sim.model``) with the cube resting on
the palm.  Each motor drives one joint through its tendon (orca-core's v1 ``joint_to_motor_map``:
a negative id is a motor that turns the other way).  A motor's shaft angle is
``theta0 + sign * ratio * m`` where ``m`` is the sim's motor-side estimate of the joint angle
(``sim.sensors.MotorEncoders``: cable stretch under load, backlash, friction hysteresis, noise), so
what orca-core reads is what the tendon lets the motor see.  The servo closes its position loop on
that shaft angle: the joint's position actuator gets ``ctrl = q + (q_goal - m)`` (force
``kp (q_goal - m)``), its force bounded by Goal Current (current-based position mode) or Goal PWM,
zero with torque off (the finger is limp and falls under gravity).  The joint range is the hard
stop; goals beyond it press the stop with the current limit, which is what orca-core's hard-stop
calibration looks for.  Present current is the actuator force on the motor's current scale.
Joint encoders (14-bit, orca-core's AS5048A) come from ``sim.sensors.JointSensors``.

Every shaft's travel lies inside one turn, so power-up and reboot (which restart the multi-turn
count inside [0, 2 pi)) never move a reading by a turn.
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import yaml

from orca_lerobot import hand as H
from orca_lerobot.sim.model import PHYSICS_DT, ModelConfig, build_model, joint_qpos_addr, palm_top
from orca_lerobot.sim.sensors import JointSensorConfig, JointSensors, MotorEncoderConfig, MotorEncoders

from .dynamixel import MODEL_XC330_T288, MODEL_XC430_T240BB, Motor

POS_SCALE = 2.0 * math.pi / 4096  # rad per Present Position unit
VEL_SCALE = 0.229 * 2.0 * math.pi / 60.0  # rad/s per Present Velocity unit
MAX_CURRENT_MA = 910.0  # XC330-T288-T Current Limit
ENCODER_COUNTS = 16384
# The sim's tendon model with its dead band and friction hysteresis at a tensioned hand's end of
# the sim's ranges: orca-core's arrival check allows 0.06 rad of shaft error, which a real hand meets.
TENSIONED = MotorEncoderConfig(backlash_range=(0.0, 0.02), hysteresis_range=(0.0, 0.008))
SERVO_GAIN = 20.0  # N m per joint rad of shaft error: a Dynamixel's position loop, seen at the joint
WRIST_SERVO_GAIN = 100.0
WRIST_BELT_STIFFNESS = 50.0  # N m / rad: the XC430 drives the wrist through a belt, not a tendon
SUBSTEPS = 2  # physics at PHYSICS_DT / 2 (240 Hz): the servo sampled faster than orca-core's 200 Hz loop


def orca_v1_config() -> dict:
    """orca-core's bundled v1 right-hand config (motor ids, joint map, ROMs, neutral)."""
    import orca_core

    path = Path(orca_core.__file__).parent / "models" / "v1" / "orcahand-right" / "config.yaml"
    return yaml.safe_load(path.read_text())


@dataclass(frozen=True)
class Transmission:
    """One motor's tendon, drawn once per emulated hand (a hand's build)."""

    motor_id: int
    joint: str
    joint_index: int
    sign: int  # -1: the motor turns the other way (a negative id in joint_to_motor_map)
    ratio: float  # motor rad per joint rad
    theta0: float  # shaft angle (rad) at joint angle 0
    anchor_count: int  # joint-encoder count at the joint's ROM upper end (the magnet's mounting)


def draw_transmissions(seed: int) -> list[Transmission]:
    cfg = orca_v1_config()
    rng = np.random.default_rng(seed)
    out = []
    for joint, signed in cfg["joint_to_motor_map"].items():
        j = H.joint_index(joint)
        lo, hi = H.ROM_LOW[j], H.ROM_HIGH[j]
        sign = 1 if signed > 0 else -1
        ratio = float(rng.uniform(1.2, 2.0))
        theta0 = math.pi - sign * ratio * 0.5 * (lo + hi)  # the travel centred in one turn
        out.append(Transmission(abs(signed), joint, j, sign, ratio, theta0, int(rng.integers(0, ENCODER_COUNTS))))
    return sorted(out, key=lambda t: t.motor_id)


class HandPhysics:
    """MuJoCo hand + servo model; ``advance_to(t)`` steps it to wall-clock time ``t``."""

    def __init__(self, seed: int = 0, cube_size_mm: int | None = 55, hand_contacts: bool = False):
        # Finger-finger contacts off by default: at orca-core's neutral pose the sim's fitted capsules
        # of index, middle and ring interpenetrate (up to 6 mm), so their servos would press each
        # other and never meet orca-core's arrival check; the real fingers clear each other there.
        self.model = m = build_model(ModelConfig(cube_size_mm=cube_size_mm, hand_contacts=hand_contacts))
        m.opt.timestep = PHYSICS_DT / SUBSTEPS
        self.dt = m.opt.timestep
        # Goals beyond the joint range press the hard stop: the servo's target is not the ROM.
        m.actuator_ctrlrange[:] = np.array([-2 * math.pi, 2 * math.pi])
        self.kp = m.actuator_gainprm[:, 0].copy()
        self.force_limit = m.actuator_forcerange[:, 1].copy()
        self.data = d = mujoco.MjData(m)
        self.qadr = joint_qpos_addr(m)
        self.dadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in H.JOINT_NAMES])
        if cube_size_mm is not None:
            cadr = m.jnt_qposadr[m.joint("cube").id]
            d.qpos[cadr : cadr + 3] = [0.0, 0.0, palm_top(m) + cube_size_mm / 2000.0 + 0.002]
        mujoco.mj_forward(m, d)

        self.tx = draw_transmissions(seed)
        n = len(self.tx)
        self.joint_of = np.array([t.joint_index for t in self.tx])
        self.sign = np.array([t.sign for t in self.tx], dtype=float)
        self.ratio = np.array([t.ratio for t in self.tx])
        self.theta0 = np.array([t.theta0 for t in self.tx])
        self.turn_offset = np.zeros(n)  # multi-turn count restarted at boot (kept 0: one-turn travel)
        self.rngs = [np.random.default_rng(seed + 1)]
        self.motor_enc = MotorEncoders(TENSIONED, 1, self.dt)
        self.joint_enc = JointSensors(JointSensorConfig(bits=14), 1, 1.0 / 466.0)
        q = self.q()
        self.motor_enc.reset(np.array([0]), self.rngs, q[None])
        self.motor_enc.stiffness[0, H.WRIST_INDEX] = WRIST_BELT_STIFFNESS
        self.joint_enc.reset(np.array([0]), [np.random.default_rng(seed + 2)], q[None])
        self._enc_rngs = [np.random.default_rng(seed + 3)]
        self.m_est = q.copy()  # motor-side joint estimate (joint order)
        # Servo commands, motor order; written by the bus thread through ``on_write``.
        self.torque = np.zeros(n, dtype=bool)
        self.mode = np.full(n, 3)
        self.goal = self.theta()  # rad
        self.traj = self.goal.copy()  # the profile's moving target
        self.goal_current = np.full(n, MAX_CURRENT_MA)
        self.goal_pwm = np.full(n, 885.0)
        self.goal_vel = np.zeros(n)
        self.profile_vel = np.zeros(n)
        self.has_current = np.array([t.joint != "wrist" for t in self.tx])
        self.wrist_motor = ~self.has_current
        self.temperature = np.full(n, 30.0)
        self._tau = np.zeros(self.model.nu)
        self._qd = np.zeros(self.model.nu)
        self._presents_step = 0
        self._pending: collections.deque = collections.deque()  # register writes not yet applied
        self.q_now = self.q()  # the latest joint angles, for readers on other threads
        self.t = time.monotonic()
        self.steps = 0
        self.lag_steps = 0  # steps skipped because the thread fell behind wall-clock time

    # ------------------------------------------------------------------ state
    def q(self) -> np.ndarray:
        return self.data.qpos[self.qadr].copy()

    def theta(self) -> np.ndarray:
        """Shaft angles (rad, motor order) as the motors' encoders see them."""
        return self.theta0 + self.sign * self.ratio * self.m_est[self.joint_of] - self.turn_offset

    def joint_target(self, theta: np.ndarray) -> np.ndarray:
        return (theta + self.turn_offset - self.theta0) / (self.sign * self.ratio)

    def cube_height(self) -> float | None:
        try:
            return float(self.data.body("cube").xpos[2])
        except KeyError:
            return None

    # ------------------------------------------------------------------ servo commands
    def command(self, index: int, address: int, value: int, motor: Motor) -> None:
        """A register write's physical effect, queued for the physics thread (the bus thread never
        waits for a physics step: a Dynamixel answers a write before its motor has moved)."""
        self._pending.append((index, address, value, motor))

    def _apply(self, index: int, address: int, value: int, motor: Motor) -> None:
        if address == -1:  # reboot: RAM defaults, torque off, multi-turn count restarted
            self.torque[index] = False
            self.mode[index] = motor.mem[11]
            self.goal_current[index] = motor.peek(102) if self.has_current[index] else MAX_CURRENT_MA
            self.goal_pwm[index] = motor.peek(100)
            self.profile_vel[index] = 0.0
            theta = self.theta()[index] + self.turn_offset[index]
            self.turn_offset[index] = 2 * math.pi * math.floor(theta / (2 * math.pi))
        elif address == 64:
            if value and not self.torque[index]:  # torque on holds where the shaft is
                self.goal[index] = self.traj[index] = self.theta()[index]
                motor.poke(116, int(round(self.goal[index] / POS_SCALE)))
            self.torque[index] = bool(value)
        elif address == 116:
            self.goal[index] = value * POS_SCALE
            if self.profile_vel[index] == 0:
                self.traj[index] = self.goal[index]
        elif address == 11:
            self.mode[index] = value
        elif address == 102:
            self.goal_current[index] = abs(value)
        elif address == 100:
            self.goal_pwm[index] = abs(value)
        elif address == 104:
            self.goal_vel[index] = value * VEL_SCALE
        elif address == 112:
            self.profile_vel[index] = value * VEL_SCALE

    # ------------------------------------------------------------------ stepping
    def _step(self) -> None:
        while self._pending:
            self._apply(*self._pending.popleft())
        m, d = self.model, self.data
        n = len(self.tx)
        j = self.joint_of
        q = d.qpos[self.qadr]
        gap = self.goal - self.traj
        limit = self.profile_vel * self.dt
        moving = self.profile_vel > 0
        self.traj = np.where(moving, self.traj + np.clip(gap, -limit, limit), self.goal)
        velocity_mode = self.mode == 1
        self.traj = np.where(velocity_mode, self.traj + self.goal_vel * self.dt, self.traj)
        target = self.joint_target(self.traj)
        frac = np.where(self.has_current & (self.mode == 5), self.goal_current / MAX_CURRENT_MA, 1.0)
        frac = np.minimum(frac, self.goal_pwm / 885.0)
        tau_lim = np.where(self.torque, self.force_limit[j] * np.clip(frac, 0.0, 1.0), 0.0)
        current_mode = self.mode == 0
        ctrl = np.zeros(n)
        # The servo is stiff on its own shaft (gain SERVO_GAIN); the joint's compliance is the
        # tendon's (stiffness k): solved implicitly, tau = K (target - e0 - tau / k).
        # The shaft without the friction hysteresis, backlash and noise the estimate adds: a
        # servo does not chatter on its own encoder's quantization.
        me = self.motor_enc
        k = me.stiffness[0, j]
        e0 = me.offset[0, j] + (1.0 + me.gain[0, j]) * q[j]
        gain = np.where(self.wrist_motor, WRIST_SERVO_GAIN, SERVO_GAIN)
        tau = gain * (target - e0) / (1.0 + gain / k)
        ctrl_motor = q[j] + tau / self.kp[j]
        # Current mode: a torque command of Goal Current, through the same actuator.
        ctrl_motor = np.where(current_mode, q[j] + np.sign(self.goal_current) * tau_lim / self.kp[j], ctrl_motor)
        ctrl[j] = np.where(tau_lim > 0, ctrl_motor, q[j])
        d.ctrl[:] = ctrl
        m.actuator_forcerange[j, 0] = -tau_lim
        m.actuator_forcerange[j, 1] = tau_lim
        mujoco.mj_step(m, d)
        q = d.qpos[self.qadr].copy()
        qd = d.qvel[self.dadr].copy()
        tau = d.actuator_force.copy()
        est, _ = self.motor_enc.read(q[None], qd[None], tau[None], self.rngs)
        self.m_est = est[0]
        self.q_now = q
        self._tau, self._qd = tau, qd
        self.steps += 1

    def advance_to(self, t: float, max_steps: int = 8) -> None:
        """Step until the simulated clock reaches ``t``; a thread that fell far behind skips time."""
        due = int((t - self.t) / self.dt)
        if due > max_steps:
            self.lag_steps += due - max_steps
            self.t += (due - max_steps) * self.dt
            due = max_steps
        for _ in range(due):
            self._step()
            self.t += self.dt

    def presents(self) -> dict[str, np.ndarray]:
        """Present position/velocity/current (raw register units) and temperature, motor order."""
        j = self.joint_of
        tau, qd = self._tau[j], self._qd[j]
        pos = np.round(self.theta() / POS_SCALE).astype(np.int64)
        vel = np.round(self.sign * self.ratio * qd / VEL_SCALE).astype(np.int64)
        load = tau / self.force_limit[j]  # fraction of the actuator's maximum
        cur = np.where(self.has_current, self.sign * load * MAX_CURRENT_MA, self.sign * load * 1000.0)
        # First-order heating with the square of the load (60 s time constant, +40 degC at stall).
        elapsed = (self.steps - self._presents_step) * self.dt
        self._presents_step = self.steps
        self.temperature += (30.0 + 40.0 * load**2 - self.temperature) * min(1.0, elapsed / 60.0)
        return {
            "position": pos,
            "velocity": vel,
            "current": np.round(cur).astype(np.int64),
            "temperature": np.round(self.temperature).astype(np.int64),
            "moving": (np.abs(vel) > 10).astype(np.int64),
        }

    def encoder_counts(self) -> np.ndarray:
        """14-bit joint-encoder counts per orca-core slot (17 slots), noise and bias included.

        Slot layout is orca-core's ``JOINT_TO_ENCODER_SLOT``; v1's thumb_pip sits in slot 3 (v2's
        thumb_cmc, a slot orca-core does not decode on a v1 hand); slot 16 (wrist) has no sensor
        on this hand and reads 0."""
        from orca_core.hardware.sensing.constants import (
            ENCODER_LSB_DEG,
            JOINT_ENCODER_POLARITY,
            JOINT_TO_ENCODER_SLOT,
        )

        pos, _ = self.joint_enc.read(self.q_now[None], self._enc_rngs)
        counts = np.zeros(17, dtype=np.int64)
        for t in self.tx:
            if t.joint == "wrist":
                continue
            slot_joint = "thumb_cmc" if t.joint == "thumb_pip" else t.joint
            slot = JOINT_TO_ENCODER_SLOT[slot_joint]
            polarity = JOINT_ENCODER_POLARITY[slot_joint]
            delta_deg = math.degrees(pos[0, t.joint_index]) - H.JOINTS[t.joint_index].rom_deg[1]
            counts[slot] = (t.anchor_count + int(round(polarity * delta_deg / ENCODER_LSB_DEG))) % ENCODER_COUNTS
        return counts


def model_number(t: Transmission) -> int:
    return MODEL_XC430_T240BB if t.joint == "wrist" else MODEL_XC330_T288
