"""N cube-rotation environments stepped together with MuJoCo's multithreaded batch API.

Observations, rewards and resets are vectorized in numpy; only per-env random draws loop, so
that env i of a batch seeded ``seeds`` behaves exactly as a single env seeded ``seeds[i]``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import mujoco
import mujoco.batch
import numpy as np

from orca_lerobot import hand
from orca_lerobot.eval.metrics import RotationMetrics
from orca_lerobot.sim import task as T
from orca_lerobot.sim.model import (
    CONTROL_DT,
    DECIMATION,
    ModelConfig,
    build_model,
    joint_dof_addr,
    joint_qpos_addr,
    palm_top,
)
from orca_lerobot.sim.randomize import RandomizationConfig, Randomizer
from orca_lerobot.sim.rotations import angular_velocity, canonical, level_to_nearest_face, quat_to_mat, random_quat
from orca_lerobot.sim.sensors import JointSensorConfig, JointSensors, MotorEncoderConfig, MotorEncoders

FINGERS = ("thumb", "index", "middle", "ring", "pinky")


@dataclass(frozen=True)
class SimConfig:
    num_envs: int = 256
    cube_size_mm: int | None = 55
    nthread: int = 0  # 0: one thread per available core
    seed: int = 0
    trial_mode: bool = False  # evaluation: a drop re-places the cube and the trial goes on
    auto_reset: bool = True  # training: finished envs restart inside step() (the gym env says False)
    task: T.TaskConfig = field(default_factory=T.TaskConfig)
    randomization: RandomizationConfig = RandomizationConfig()
    joint_sensor: JointSensorConfig = JointSensorConfig()
    motor_encoder: MotorEncoderConfig = MotorEncoderConfig()


def default_threads() -> int:
    return max(1, len(os.sched_getaffinity(0)))


class CubeRotationBatch:
    """The task over N envs.  ``step`` auto-resets finished envs (training) or re-places the
    cube after a drop (trial mode, where episodes end only by time)."""

    def __init__(self, cfg: SimConfig, seeds: list[int] | None = None):
        self.cfg = cfg
        self.n = n = cfg.num_envs
        self.model = build_model(ModelConfig(cube_size_mm=cfg.cube_size_mm))
        self.has_cube = cfg.cube_size_mm is not None
        self.batch = mujoco.batch.Batch(self.model, n, cfg.nthread or default_threads())
        self.qpos, self.qvel, self.ctrl = (self.batch.bind(k) for k in ("qpos", "qvel", "ctrl"))
        self.actuator_force = self.batch.bind("actuator_force")
        self.site_xpos = self.batch.bind("site_xpos")
        self.tip_sites = np.array([self.model.site(f"{f}_tip").id for f in FINGERS])
        self.jq, self.jd = joint_qpos_addr(self.model), joint_dof_addr(self.model)
        if self.has_cube:
            adr = self.model.jnt_qposadr[self.model.joint("cube").id]
            self.cube_q = slice(adr, adr + 7)
            dadr = self.model.jnt_dofadr[self.model.joint("cube").id]
            self.cube_d = slice(dadr, dadr + 6)
        self.seeds = list(seeds) if seeds is not None else [cfg.seed + i for i in range(n)]
        if len(self.seeds) != n:
            raise ValueError(f"got {len(self.seeds)} seeds for {n} envs")
        self.rngs = [np.random.default_rng(s) for s in self.seeds]
        self.randomizer = Randomizer(cfg.randomization, self.model, self.batch)
        self.joint_sensors = JointSensors(cfg.joint_sensor, n, CONTROL_DT)
        self.motor_encoders = MotorEncoders(cfg.motor_encoder, n, CONTROL_DT)
        self.palm_top = palm_top(self.model)
        self.target = T.target_position(cfg.task, self.palm_top, cfg.cube_size_mm)
        self.home = cfg.task.home_pose()
        self.max_steps = cfg.task.max_episode_steps
        # per-env task state
        self.applied = np.tile(self.home, (n, 1))  # the last joint position command, after the EMA (rad)
        self.prev_action = np.tile(hand.joint_to_action(self.home), (n, 1))
        self.speed = np.zeros(n)
        self.omega = np.zeros((n, 3))
        self.cube_quat_prev = np.tile([1.0, 0, 0, 0], (n, 1))
        self.episode_step = np.zeros(n, dtype=int)
        self.episode_return = np.zeros(n)
        self.metrics = RotationMetrics(n, CONTROL_DT)
        self.ramp_scale = 1.0  # a training curriculum may ramp reward terms in (teacher.config)
        self.ramped_terms: tuple[str, ...] = ()  # which terms ramp_scale applies to
        z = np.zeros((n, hand.NUM_JOINTS))
        self.sensor = {"joint_pos": z.copy(), "joint_vel": z.copy(), "motor_pos": z.copy(), "motor_vel": z.copy()}
        self.reset_all()

    # ---------------------------------------------------------------- reset
    def reset_all(self) -> None:
        self.reset(np.arange(self.n))

    def reset(self, ids: np.ndarray) -> None:
        ids = np.asarray(ids, dtype=int)
        if len(ids) == 0:
            return
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE.value)
        self.randomizer.apply(ids, self.rngs)
        q0 = np.stack([self.home + self.rngs[i].normal(0.0, 0.02, hand.NUM_JOINTS) for i in ids])
        q0 = hand.clamp_to_rom(q0)
        if self.cfg.task.lock_wrist:
            q0[:, hand.WRIST_INDEX] = 0.0
        self.qpos[np.ix_(ids, self.jq)] = q0
        self.qvel[ids] = 0.0
        self.ctrl[ids] = q0
        self.applied[ids] = q0
        self.prev_action[ids] = hand.joint_to_action(q0)
        self.speed[ids] = [T.sample_command(self.cfg.task.command, self.rngs[i]) for i in ids]
        self.metrics.reset(ids)
        self.metrics.direction[ids] = np.sign(self.speed[ids]) + (self.speed[ids] == 0)
        if self.has_cube:
            self._place_cube(ids)
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_POS.value)
        self.omega[ids] = 0.0
        self.episode_step[ids] = 0
        self.episode_return[ids] = 0.0
        self.joint_sensors.reset(ids, self.rngs, self.qpos[:, self.jq])
        self.motor_encoders.reset(ids, self.rngs, self.qpos[:, self.jq])
        # first readings of a new episode: the sensors' noiseless start, at rest
        s = self.sensor
        s["motor_pos"][ids] = self.motor_encoders.prev[ids]
        s["joint_pos"][ids] = np.where(hand.SENSED_MASK, self.joint_sensors.prev[ids], s["motor_pos"][ids])
        s["joint_vel"][ids] = 0.0
        s["motor_vel"][ids] = 0.0

    def _place_cube(self, ids: np.ndarray) -> None:
        """Uniform SO(3) orientation levelled onto its nearest face, just above the palm."""
        quats = level_to_nearest_face(np.stack([random_quat(self.rngs[i]) for i in ids]))
        half = self.cfg.cube_size_mm / 2000.0
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * half
        low = (quat_to_mat(quats) @ corners.T)[:, 2, :].min(-1)  # lowest corner, relative to the centre
        pos = np.tile(self.target, (len(ids), 1))
        pos[:, :2] += np.stack([self.rngs[i].uniform(-0.005, 0.005, 2) for i in ids])
        pos[:, 2] = self.palm_top + 0.002 - low
        self.qpos[ids, self.cube_q.start : self.cube_q.start + 3] = pos
        self.qpos[ids, self.cube_q.start + 3 : self.cube_q.stop] = quats
        self.qvel[ids, self.cube_d] = 0.0
        self.cube_quat_prev[ids] = quats

    # ---------------------------------------------------------------- step
    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict]:
        """Apply normalized actions (N, 17); returns obs, reward, terminated, truncated, info."""
        a = np.clip(np.nan_to_num(np.asarray(action, dtype=float)), -1.0, 1.0)
        self.applied[:] = T.ema(self.applied, hand.action_to_joint(a), self.cfg.task.ema_alpha)
        if self.cfg.task.lock_wrist:
            self.applied[:, hand.WRIST_INDEX] = 0.0
        self.ctrl[:] = self.applied
        self.batch.step(nstep=DECIMATION)
        self.episode_step += 1

        q, qd = self.qpos[:, self.jq], self.qvel[:, self.jd]
        omega_prev = self.omega.copy()
        if self.has_cube:
            cube_pos = self.qpos[:, self.cube_q.start : self.cube_q.start + 3]
            cube_quat = self.qpos[:, self.cube_q.start + 3 : self.cube_q.stop]
            self.omega = angular_velocity(self.cube_quat_prev, cube_quat, CONTROL_DT)
            self.cube_quat_prev = cube_quat.copy()
            drop = T.dropped(self.cfg.task, cube_pos, self.target, self.palm_top)
        else:
            cube_pos = np.tile(self.target, (self.n, 1))
            drop = np.zeros(self.n, dtype=bool)
        omega_cmd = T.goal_command(self.speed, self.target)[:, :3]
        terms = T.reward_terms(
            self.cfg.task.reward,
            cube_pos,
            self.target,
            self.omega,
            omega_prev,
            omega_cmd,
            qd,
            a,
            self.prev_action,
            drop,
        )
        scaled = {k: v * (self.ramp_scale if k in self.ramped_terms else 1.0) for k, v in terms.items()}
        paid = sum(v for k, v in scaled.items() if k != "drop")
        reward = CONTROL_DT * (np.where(drop, 0.0, paid) + scaled["drop"])
        self.prev_action = a
        self.episode_return += reward
        self._read_sensors(q, qd)
        self.metrics.update(self.omega[:, 2] * CONTROL_DT, drop)

        timeout = self.episode_step >= self.max_steps
        info = {"reward_terms": terms, "drop": drop, "time_outs": timeout & ~drop}
        if self.cfg.trial_mode:
            terminated = np.zeros(self.n, dtype=bool)
            if drop.any():
                self._replace_cube(np.flatnonzero(drop))
        else:
            terminated = drop
            done = np.flatnonzero(drop | timeout)
            info["episode_return"] = self.episode_return[done].copy()
            info["episode_metrics"] = {k: v[done] for k, v in self.metrics.summary().items()}
            info["done_ids"] = done
            if len(done) and self.cfg.auto_reset:
                self.reset(done)
        return self.observations(), reward, terminated, timeout & ~terminated, info

    def _replace_cube(self, ids: np.ndarray) -> None:
        self._place_cube(ids)
        self.omega[ids] = 0.0
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_POS.value)

    def _read_sensors(self, q: np.ndarray, qd: np.ndarray) -> None:
        torque = self.actuator_force.copy()
        motor_pos, motor_vel = self.motor_encoders.read(q, qd, torque, self.rngs)
        joint_pos, joint_vel = self.joint_sensors.read(q, self.rngs)
        # the wrist has no joint sensor: its slot carries the motor estimate, as on the real hand
        joint_pos[:, hand.WRIST_INDEX] = motor_pos[:, hand.WRIST_INDEX]
        joint_vel[:, hand.WRIST_INDEX] = motor_vel[:, hand.WRIST_INDEX]
        self.sensor = {"joint_pos": joint_pos, "joint_vel": joint_vel, "motor_pos": motor_pos, "motor_vel": motor_vel}

    # ---------------------------------------------------------------- observations
    def observations(self) -> dict[str, np.ndarray]:
        """Every observation group, in physical units, plus the assembled policy vectors."""
        q, qd = self.qpos[:, self.jq], self.qvel[:, self.jd]
        if self.has_cube:
            cube_pos = self.qpos[:, self.cube_q.start : self.cube_q.start + 3].copy()
            cube_quat = canonical(self.qpos[:, self.cube_q.start + 3 : self.cube_q.stop])
            cube_linvel = self.qvel[:, self.cube_d.start : self.cube_d.start + 3]
        else:
            cube_pos, cube_quat = np.tile(self.target, (self.n, 1)), np.tile([1.0, 0, 0, 0], (self.n, 1))
            cube_linvel = np.zeros((self.n, 3))
        goal = T.goal_command(self.speed, self.target)
        obs = {
            **{k: v.copy() for k, v in self.sensor.items()},
            "prev_action": hand.action_to_joint(self.prev_action),  # previous joint targets (rad)
            "prev_command": self.applied.copy(),  # the joint command last sent, after the EMA (rad)
            "goal": goal,
            "object_pos": cube_pos,
            "object_quat": cube_quat,
            "joint_pos_clean": q.copy(),
            "joint_vel_clean": qd.copy(),
        }
        pieces = {
            "joint_pos": hand.joint_to_action(q),
            "joint_vel": qd,
            "object_pos": cube_pos,
            "object_quat": cube_quat,
            "goal": goal,
            "prev_action": self.prev_action,
            "prev_command": hand.joint_to_action(self.applied),
        }
        teacher = np.concatenate([pieces[name] for name, _ in T.TEACHER_OBS], axis=-1)
        tips = self.site_xpos[:, self.tip_sites].reshape(self.n, -1)
        obs["teacher"] = teacher
        obs["critic"] = np.concatenate([teacher, cube_linvel, self.omega, tips - np.tile(cube_pos, 5)], axis=-1)
        return obs
