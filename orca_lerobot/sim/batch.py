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
from orca_lerobot.command import CommandShaper
from orca_lerobot.constants import PALM_TOP_Z, goal_command, target_position
from orca_lerobot.sim import observations as O
from orca_lerobot.sim import task as T
from orca_lerobot.sim.metrics import RotationMetrics
from orca_lerobot.sim.model import (
    CONTROL_DT,
    DECIMATION,
    ModelConfig,
    build_model,
    joint_dof_addr,
    joint_qpos_addr,
)
from orca_lerobot.sim.observations import CameraPoseModel
from orca_lerobot.sim.pregrasp import PregraspTable
from orca_lerobot.sim.proxy import PROXY, build_proxy_model, proxy_motor_encoder
from orca_lerobot.sim.randomize import RandomizationConfig, Randomizer
from orca_lerobot.sim.rotations import (
    angular_velocity,
    canonical,
    face_yaw,
    level_to_nearest_face,
    quat_mul,
    quat_to_mat,
    random_quat,
    yaw_quat,
)
from orca_lerobot.sim.sensors import JointSensorConfig, JointSensors, MotorEncoderConfig, MotorEncoders


@dataclass(frozen=True)
class SimConfig:
    num_envs: int = 256
    cube_size_mm: float | None = 55  # the model's cube (mm), None: no cube
    # Training: each reset draws the cube's edge from this range (mm), through per-env model fields;
    # None: every env keeps cube_size_mm.
    cube_size_range_mm: tuple[float, float] | None = None
    hand_contacts: bool = True  # finger-finger and finger-palm contacts (model.hand_contact_pairs)
    # "sim": the training model; "proxy": orca_sim's mesh hand with fixed mismatches (sim.proxy),
    # a world no policy was trained in. The task's geometry (p*, the pre-grasp) is the same in both.
    world: str = "sim"
    nthread: int = 0  # 0: one thread per available core
    seed: int = 0
    trial_mode: bool = False  # evaluation: a drop re-places the cube and the trial goes on
    auto_reset: bool = True  # training: finished envs restart inside step() (the gym env says False)
    task: T.TaskConfig = field(default_factory=T.TaskConfig)
    randomization: RandomizationConfig = RandomizationConfig()
    joint_sensor: JointSensorConfig = JointSensorConfig()
    motor_encoder: MotorEncoderConfig = MotorEncoderConfig()


WORLDS = ("sim", "proxy")


def default_threads() -> int:
    return max(1, len(os.sched_getaffinity(0)))


class CubeRotationBatch:
    """The task over N envs.  ``step`` auto-resets finished envs (training) or re-places the
    cube after a drop (trial mode, where episodes end only by time)."""

    def __init__(self, cfg: SimConfig, seeds: list[int] | None = None):
        self.cfg = cfg
        self.n = n = cfg.num_envs
        if cfg.world not in WORLDS:
            raise ValueError(f"world must be one of {WORLDS}, got {cfg.world!r}")
        mcfg = ModelConfig(cube_size_mm=cfg.cube_size_mm, hand_contacts=cfg.hand_contacts)
        task_model = build_model(mcfg)  # the task's geometry, in either world
        self.model = task_model if cfg.world == "sim" else build_proxy_model(cfg.cube_size_mm)
        self.has_cube = cfg.cube_size_mm is not None
        self.batch = mujoco.batch.Batch(self.model, n, cfg.nthread or default_threads())
        self.qpos, self.qvel, self.ctrl = (self.batch.bind(k) for k in ("qpos", "qvel", "ctrl"))
        self.actuator_force = self.batch.bind("actuator_force")
        self.site_xpos = self.batch.bind("site_xpos")
        self.tip_sites = np.array([self.model.site(f"{f}_tip").id for f in hand.FINGERS])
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
        self.randomizer = Randomizer(
            cfg.randomization,
            self.model,
            self.batch,
            cfg.cube_size_range_mm if self.has_cube else None,
            mcfg.hand_friction,
        )
        self.joint_sensors = JointSensors(cfg.joint_sensor, n, CONTROL_DT)
        motor = cfg.motor_encoder if cfg.world == "sim" else proxy_motor_encoder(cfg.motor_encoder)
        self.motor_encoders = MotorEncoders(motor, n, CONTROL_DT)
        self.palm_top = PALM_TOP_Z  # the task's constant (a test keeps it the model's palm surface)
        self.pregrasp = PregraspTable(task_model, cfg.task, self.palm_top) if self.has_cube else None
        self.target = np.tile(target_position(cfg.cube_size_mm), (n, 1))  # p*, per env
        self.home = cfg.task.home_pose()
        self.max_steps = cfg.task.max_episode_steps
        # per-env task state
        t = cfg.task
        self.shaper = CommandShaper(t.ema_alpha, t.max_step_rad, t.lock_wrist)  # the hand's command path
        self.shaper.reset(np.tile(self.home, (n, 1)))
        self.speed = np.zeros(n)
        self.resample_step = np.full(n, -1)  # the step at which an episode re-samples its command
        self.latency = np.zeros(n, dtype=int)  # control steps the readings arrive late, per episode
        self.omega = np.zeros((n, 3))
        self.cube_quat_prev = np.tile([1.0, 0, 0, 0], (n, 1))
        self.episode_step = np.zeros(n, dtype=int)
        self.episode_return = np.zeros(n)
        self.metrics = RotationMetrics(n, CONTROL_DT)
        self.curriculum_scales = cfg.task.curriculum.scales(None)  # all 1 until training sets its progress
        z = np.zeros((n, hand.NUM_JOINTS))
        self.sensor = {"joint_pos": z.copy(), "joint_vel": z.copy(), "motor_pos": z.copy(), "motor_vel": z.copy()}
        # the last readings, newest first, for latency: history[k] is the reading k steps old
        depth = max(cfg.task.latency_steps, PROXY.latency_steps if cfg.world == "proxy" else 0) + 1
        self.history = [{k: v.copy() for k, v in self.sensor.items()} for _ in range(depth)]
        # Extero-PPO's object pose (its own generator: the other draws are the same with or without it)
        self.camera = CameraPoseModel(n, np.random.default_rng(cfg.seed + 10_000_019))
        self.reset_all()
        self.camera_obs = self.camera.observe(*self._cube_pose())

    def set_progress(self, iteration: int) -> None:
        """Training's progress: the reward curriculum's scales (TaskConfig.curriculum) for the
        learning iteration about to collect its rollouts."""
        self.curriculum_scales = self.cfg.task.curriculum.scales(iteration)

    @property
    def applied(self) -> np.ndarray:
        """(N, 17) the joint position command last sent (rad)."""
        return self.shaper.applied

    @property
    def cube_size_mm(self) -> np.ndarray:
        """(N,) each env's cube edge (mm)."""
        return self.randomizer.cube_size_mm

    # ---------------------------------------------------------------- reset
    def reset_all(self) -> None:
        self.reset(np.arange(self.n))

    def reset(self, ids: np.ndarray) -> None:
        ids = np.asarray(ids, dtype=int)
        if len(ids) == 0:
            return
        task = self.cfg.task
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE.value)
        self.randomizer.apply(ids, self.rngs)
        home = np.tile(self.home, (len(ids), 1))
        if self.has_cube:
            size = self.cube_size_mm[ids]
            home = self.pregrasp.pose(size)
            self.target[ids] = target_position(size)
        q0 = np.stack([home[k] + self.rngs[i].normal(0.0, 0.02, hand.NUM_JOINTS) for k, i in enumerate(ids)])
        q0 = hand.clamp_to_rom(q0)
        if task.lock_wrist:
            q0[:, hand.WRIST_INDEX] = 0.0
        self.qpos[np.ix_(ids, self.jq)] = q0
        self.qvel[ids] = 0.0
        self.ctrl[ids] = q0
        self.shaper.reset(q0, ids=ids)  # the previous target and command of a new episode: its pose
        self.speed[ids] = [T.sample_command(task.command, self.rngs[i]) for i in ids]
        self._draw_episode_extras(ids)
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
        for old in self.history:
            for k in s:
                old[k][ids] = s[k][ids]
        self.camera.reset(ids, *self._cube_pose())

    def _draw_episode_extras(self, ids: np.ndarray) -> None:
        """Per-episode draws beyond DR: the reading latency and when (if) the command re-samples.
        Each from the env's own generator only when its feature is on, so that turning a feature
        off leaves every other draw as it was."""
        task, steps = self.cfg.task, self.max_steps
        for i in ids:
            r = self.rngs[i]
            late = task.latency_steps > 0
            self.latency[i] = r.integers(task.latency_min, task.latency_steps + 1) if late else 0
            if self.cfg.world == "proxy":
                self.latency[i] = PROXY.latency_steps
            p = task.command.resample_prob
            self.resample_step[i] = r.integers(steps // 4, 3 * steps // 4) if p > 0 and r.random() < p else -1

    def _place_cube(self, ids: np.ndarray) -> None:
        """A uniformly random face up, the sides within ``reset_yaw_deg`` of square, on the palm."""
        task = self.cfg.task
        quats = level_to_nearest_face(np.stack([random_quat(self.rngs[i]) for i in ids]))
        yaw = np.deg2rad(np.array([self.rngs[i].uniform(-task.reset_yaw_deg, task.reset_yaw_deg) for i in ids]))
        quats = canonical(quat_mul(yaw_quat(yaw - face_yaw(quats)), quats))
        half = self.cube_size_mm[ids] / 2000.0
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        low = half * (quat_to_mat(quats) @ corners.T)[:, 2, :].min(-1)  # lowest corner, relative to the centre
        pos = self.target[ids].copy()
        pos[:, :2] += self.pregrasp.xy_offset(self.cube_size_mm[ids])  # clear of the thumb base
        jitter = task.reset_xy_jitter
        pos[:, :2] += np.stack([self.rngs[i].uniform(-jitter, jitter, 2) for i in ids])
        pos[:, 2] = self.palm_top + 0.002 - low
        self.qpos[ids, self.cube_q.start : self.cube_q.start + 3] = pos
        self.qpos[ids, self.cube_q.start + 3 : self.cube_q.stop] = quats
        self.qvel[ids, self.cube_d] = 0.0
        self.cube_quat_prev[ids] = quats

    # ---------------------------------------------------------------- step
    def step(self, target: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict]:
        """Apply joint targets (N, 17), radians in the joint table's order, clamped to the ROM (a NaN
        is 0 rad); returns obs, reward, terminated, truncated, info."""
        q = hand.clamp_to_rom(np.nan_to_num(np.asarray(target, dtype=float)))
        # the act and rate regularizers are defined on targets normalized over the ROM
        a, a_prev = hand.joint_to_action(q), hand.joint_to_action(self.shaper.prev_action)
        self.ctrl[:] = self.shaper(q)
        self._push()
        self.batch.step(nstep=DECIMATION)
        self.episode_step += 1
        self._resample_commands()

        q, qd = self.qpos[:, self.jq], self.qvel[:, self.jd]
        omega_prev = self.omega.copy()
        if self.has_cube:
            cube_pos = self.qpos[:, self.cube_q.start : self.cube_q.start + 3]
            cube_quat = self.qpos[:, self.cube_q.start + 3 : self.cube_q.stop]
            self.omega = angular_velocity(self.cube_quat_prev, cube_quat, CONTROL_DT)
            self.cube_quat_prev = cube_quat.copy()
            drop = T.dropped(self.cfg.task, cube_pos, self.target, self.palm_top)
        else:
            cube_pos = self.target.copy()
            drop = np.zeros(self.n, dtype=bool)
        omega_cmd = goal_command(self.speed, self.target)[:, :3]
        terms = T.reward_terms(
            self.cfg.task.reward,
            cube_pos,
            self.target,
            self.omega,
            omega_prev,
            omega_cmd,
            qd,
            a,
            a_prev,
            drop,
        )
        scaled = {k: v * self.curriculum_scales[k] for k, v in terms.items()}
        paid = sum(v for k, v in scaled.items() if k != "drop")
        reward = CONTROL_DT * (np.where(drop, 0.0, paid) + scaled["drop"])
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
        self.camera_obs = self.camera.observe(*self._cube_pose())
        return self.observations(), reward, terminated, timeout & ~terminated, info

    def _push(self) -> None:
        """Random pushes: a velocity increment on the cube of some envs (TaskConfig.push)."""
        push = self.cfg.task.push
        if push.prob <= 0 or not self.has_cube:
            return
        hit = [i for i in range(self.n) if self.rngs[i].random() < push.prob]
        for i in hit:
            r = self.rngs[i]
            dv = np.concatenate([r.uniform(-push.linear, push.linear, 3), r.uniform(-push.angular, push.angular, 3)])
            self.qvel[i, self.cube_d] += dv

    def _resample_commands(self) -> None:
        due = np.flatnonzero(self.episode_step == self.resample_step)
        if len(due) == 0:
            return
        self.speed[due] = [T.sample_command(self.cfg.task.command, self.rngs[i]) for i in due]
        self.metrics.reset(due)  # an episode's metrics are about the command now in force
        self.metrics.direction[due] = np.sign(self.speed[due]) + (self.speed[due] == 0)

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
        fresh = {"joint_pos": joint_pos, "joint_vel": joint_vel, "motor_pos": motor_pos, "motor_vel": motor_vel}
        self.history = [fresh, *self.history[:-1]]
        rows = np.arange(self.n)
        self.sensor = {k: np.stack([h[k] for h in self.history])[self.latency, rows] for k in fresh}

    # ---------------------------------------------------------------- observations
    def _cube_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) cube position and (N, 4) orientation (w >= 0); p* and identity without a cube."""
        if not self.has_cube:
            return self.target.copy(), np.tile([1.0, 0, 0, 0], (self.n, 1))
        pos = self.qpos[:, self.cube_q.start : self.cube_q.start + 3].copy()
        return pos, canonical(self.qpos[:, self.cube_q.start + 3 : self.cube_q.stop])

    def observations(self) -> dict[str, np.ndarray]:
        """One step's observation of every actor: the dataset schema's keys (privileged ones
        included, radians) and the policy groups of ``sim.observations.POLICY_GROUPS``."""
        cube_pos, cube_quat = self._cube_pose()
        if self.has_cube:
            cube_linvel = self.qvel[:, self.cube_d.start : self.cube_d.start + 3]
        else:
            cube_linvel = np.zeros((self.n, 3))
        frame = {
            **{f"observation.{k}": v.copy() for k, v in self.sensor.items()},
            O.PREV_ACTION: self.shaper.prev_action.copy(),  # the previous joint targets (clamped)
            O.PREV_COMMAND: self.applied.copy(),  # the joint command last sent, after the EMA
            O.GOAL: goal_command(self.speed, self.target),
            O.OBJECT_POS: cube_pos,
            O.OBJECT_QUAT: cube_quat,
            O.JOINT_POS_CLEAN: self.qpos[:, self.jq],
            O.JOINT_VEL_CLEAN: self.qvel[:, self.jd],
        }
        tips = self.site_xpos[:, self.tip_sites]
        return {**frame, **O.policy_groups(frame, cube_linvel, self.omega, tips, self.camera_obs.copy())}
