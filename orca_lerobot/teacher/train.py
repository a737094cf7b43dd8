"""PPO training with rsl_rl's ``OnPolicyRunner``, in resumable chunks on a CPU.

The runner owns PPO, TensorBoard logging and the training loop; this module adds what a
2-core budget needs: atomic checkpoints every few minutes with the RNG state (a SIGKILL loses at
most one interval), ``--resume``, a wall-clock budget per chunk, a one-line progress report, a
deterministic evaluation every few iterations, the learning curve as CSV, and the task's reward
curriculum told the training's progress. It all hangs on rsl_rl's per-iteration ``Logger.log``
(``IterationLogger``), the one call its loop makes after each update.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import os
import shutil
import signal
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils.logger import Logger

from orca_lerobot import hand
from orca_lerobot.bf16 import use_bf16
from orca_lerobot.protocol import PROTOCOL, TRACKING_CELLS
from orca_lerobot.rollout.action_space import ActionMap
from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy, actor_model_cfg, build_actor, export_policy
from orca_lerobot.rollout.trials import format_metrics, run_trials, trial_sim_config
from orca_lerobot.rollout.vecenv import ACTOR_GROUPS, OrcaVecEnv
from orca_lerobot.teacher.checkpoint import CHECKPOINT, find_checkpoint, load_checkpoint, save_checkpoint
from orca_lerobot.teacher.config import TrainConfig, as_json, reward_of
from orca_lerobot.teacher.critic_obs import PHYSICS_GROUP, PhysicsCriticVecEnv
from orca_lerobot.teacher.finger_sweep import with_finger_sweep
from orca_lerobot.teacher.joint_lock import LockedActionMap
from orca_lerobot.teacher.palm_friction import PalmFrictionCurriculum
from orca_lerobot.teacher.speed_tracking import with_speed_tracking

DEVICE = "cpu"  # the runner's device; MuJoCo steps on the CPU, and bf16 is decided for it (orca_lerobot/bf16.py)
CURVE = "learning_curve.csv"
CURVE_FIELDS = (
    "iteration",
    "wall_minutes",
    "env_steps",
    "steps_per_s",
    "learn_fraction",
    "mean_return",
    "action_std",
    "eval_rpm",
    "eval_ra",
    "eval_dfsr",
    "eval_dc",
    "eval_rpm_neg",
    "eval_dc_neg",
    "eval_rpm_45",
    "eval_dc_45",
    "eval_rpm_65",
    "eval_dc_65",
    "eval_omega_z_slow",
)
# The learning curve's evaluations: (column suffix, |command| rad/s, sign or 0 for the run's trained
# direction (+z for a random sign), cube mm or None for the run's own cube, the metrics it logs).
# eval_rpm / eval_rpm_neg are +z / -z at the run's cube; eval_omega_z_slow is command tracking: the
# cube's mean omega_z (rad/s, signed by the command) under the slowest tracking command.
EVAL_CELLS = (
    ("", PROTOCOL.speed, 1, None, ("rpm", "ra", "dfsr", "dc")),
    ("_neg", PROTOCOL.speed, -1, None, ("rpm", "dc")),
    ("_45", PROTOCOL.speed, 0, 45, ("rpm", "dc")),
    ("_65", PROTOCOL.speed, 0, 65, ("rpm", "dc")),
    ("_slow", min(speed for _, speed, _ in TRACKING_CELLS), 0, None, ("omega_z",)),
)


def critic_extra(cfg: TrainConfig) -> list[str]:
    """The groups only the critic reads, beyond the task's ``critic`` group."""
    return [PHYSICS_GROUP] if cfg.ppo.critic_physics else []


def make_env(cfg: TrainConfig) -> OrcaVecEnv:
    """The training env of ``cfg``: the task in the actor's action space, with the critic's groups."""
    home = cfg.sim.task.home_pose()
    action_map = ActionMap.from_scale(cfg.action_scale, home)
    if cfg.lock_joints:
        action_map = LockedActionMap(action_map, cfg.lock_joints, home)
    env_class = PhysicsCriticVecEnv if cfg.ppo.critic_physics else OrcaVecEnv
    if cfg.finger_sweep.weight > 0:
        env_class = with_finger_sweep(env_class, cfg.finger_sweep)
    if cfg.speed_tracking.weight > 0:
        env_class = with_speed_tracking(env_class, cfg.speed_tracking)
    return env_class(cfg.sim, actor=cfg.actor, action_map=action_map)


class BudgetExceeded(Exception):
    """Raised from the per-iteration hook to end a chunk when its wall-clock budget is spent."""


def runner_cfg(cfg: TrainConfig) -> dict:
    p = cfg.ppo
    return {
        "num_steps_per_env": p.num_steps_per_env,
        # rsl_rl's own model_<it> snapshots: with this interval only at a fresh run's first iteration
        # and at the end of a run that completes (rsl_rl always writes those). The resumable
        # checkpoint is written every checkpoint_minutes by the per-iteration hook.
        "save_interval": max(1, cfg.max_iterations),
        "obs_groups": {"actor": list(ACTOR_GROUPS[cfg.actor]), "critic": ["critic", *critic_extra(cfg)]},
        "actor": {"class_name": "MLPModel", **actor_model_cfg(p.actor_hidden_dims, p.activation, p.init_std)},
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(p.critic_hidden_dims),
            "activation": p.activation,
            "obs_normalization": True,
        },
        "algorithm": {
            "class_name": "PPO",
            "num_learning_epochs": p.num_learning_epochs,
            "num_mini_batches": p.num_mini_batches,
            "clip_param": p.clip_param,
            "gamma": p.gamma,
            "lam": p.lam,
            "value_loss_coef": p.value_loss_coef,
            "entropy_coef": p.entropy_coef,
            "learning_rate": p.learning_rate,
            "max_grad_norm": p.max_grad_norm,
            "schedule": p.schedule,
            "desired_kl": p.desired_kl,
            "use_mixed_precision": use_bf16(p.use_mixed_precision, DEVICE, "train-teacher"),
        },
        "logger": "tensorboard",
        "multi_gpu": None,
        "check_for_nan": True,
    }


class IterationLogger(Logger):
    """rsl_rl's logger, its console block silenced when ``quiet``, that hands each iteration's
    timings and action std to ``on_iteration``: rsl_rl calls ``log`` once per learning iteration,
    after the update."""

    def __init__(self, *args, quiet: bool, on_iteration: Callable[[int, float, float, float], None], **kwargs):
        super().__init__(*args, **kwargs)
        self.quiet = quiet
        self.on_iteration = on_iteration

    def log(self, **kwargs) -> None:
        if self.quiet:
            with contextlib.redirect_stdout(io.StringIO()):
                super().log(**kwargs)
        else:
            super().log(**kwargs)
        std = float(kwargs["action_std"].detach().mean())
        self.on_iteration(kwargs["it"], kwargs["collect_time"], kwargs["learn_time"], std)


class TeacherRunner(OnPolicyRunner):
    def __init__(self, env: OrcaVecEnv, cfg: TrainConfig):
        self.train_cfg = cfg
        self.run_dir = Path(cfg.run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        super().__init__(env, runner_cfg(cfg), log_dir=str(self.run_dir / "tensorboard"), device=DEVICE)
        # the logger rsl_rl built, as our subclass (its buffers are still empty)
        self.logger = IterationLogger(
            log_dir=self.logger.log_dir,
            cfg=self.cfg,
            env_cfg=self.env.cfg,
            num_envs=self.env.num_envs,
            is_distributed=self.is_distributed,
            gpu_world_size=self.gpu_world_size,
            gpu_global_rank=self.gpu_global_rank,
            device=self.device,
            quiet=cfg.quiet,
            on_iteration=self._after_iteration,
        )
        self.wall_before = 0.0  # minutes spent in earlier chunks
        self.env_steps_before = 0
        self.chunk_start = time.time()
        self.last_save = time.time()
        self.last_eval: dict | None = None
        self.env_only_steps_per_s = float("nan")
        palm = cfg.palm_friction
        self.palm = PalmFrictionCurriculum(palm, env.sim) if palm.friction is not None else None
        self.set_progress(self.current_learning_iteration)
        self.frozen_actor: dict[str, torch.Tensor] | None = None  # critic warm-up (freeze_actor)
        # the iteration an --init_from run's critic warm-up ends at; stored in the checkpoint, so
        # that a resume needs the init_from folder no more (None: not known yet, or no warm-up)
        self.warmup_until: int | None = None
        if cfg.ppo.actor_learning_rate is not None:
            self.alg.optimizer = split_optimizer(self.alg, cfg.ppo.actor_learning_rate, cfg.ppo.learning_rate)

    def freeze_actor(self, until: int) -> None:
        """Keep the actor as it is now through learning iteration ``until - 1``: each update's actor
        change is undone, so only the critic (and its optimizer state) learns."""
        self.frozen_actor = {k: v.detach().clone() for k, v in self.alg.actor.state_dict().items()}
        self.warmup_until = until
        print(f"critic warm-up: the actor is held until iteration {until}", flush=True)

    def set_progress(self, it: int) -> None:
        """Training stands at iteration ``it``: the task's curriculum, the palm's friction (if its
        curriculum is on), and the joint lock, which holds before ``lock_iterations`` (None: always)
        and hands the held joints over to the actor at home (``LockedActionMap.hand_over``)."""
        self.env.sim.set_progress(it)
        if self.palm is not None:
            self.palm.set_progress(it)
        if hasattr(self.env, "finger_sweep"):
            self.env.finger_sweep.set_progress(it)
        lock, until = self.env.action_map, self.train_cfg.lock_iterations
        if isinstance(lock, LockedActionMap) and lock.active and until is not None and it >= until:
            if it == until:  # the release itself (a run resumed past it had it already)
                lock.hand_over(self.alg.actor, self.train_cfg.lock_release_std)
            lock.active = False
            print(f"joint lock released at iteration {it}: {', '.join(self.train_cfg.lock_joints)}", flush=True)

    # ------------------------------------------------------------------ time and logging
    def wall_minutes(self) -> float:
        return self.wall_before + (time.time() - self.chunk_start) / 60.0

    def _after_iteration(self, it: int, collect: float, learn: float, std: float) -> None:
        """After learning iteration ``it``: the curriculum's next step, the learning curve, the
        progress line, and a checkpoint when one is due or the chunk's budget is spent."""
        cfg = self.train_cfg
        if self.frozen_actor is not None:
            self.alg.actor.load_state_dict(self.frozen_actor)  # undo this update's actor change
            if it + 1 >= self.warmup_until:
                self.frozen_actor = None
        self.set_progress(it + 1)
        self.logger.writer.add_scalar("Curriculum/ramp_scale", cfg.sim.task.curriculum.ramp(it + 1), it)
        if hasattr(self.env, "finger_sweep"):
            self.logger.writer.add_scalar("Curriculum/finger_sweep_weight", self.env.finger_sweep.weight, it)
        if self.palm is not None:
            self.logger.writer.add_scalar("Curriculum/palm_friction", float(self.palm.contact_friction().mean()), it)
        steps = cfg.ppo.num_steps_per_env * self.env.num_envs
        ret = float(np.mean(self.logger.rewbuffer)) if len(self.logger.rewbuffer) else float("nan")
        row = {
            "iteration": it,
            "wall_minutes": round(self.wall_minutes(), 3),
            "env_steps": self.env_steps_before + self.logger.tot_timesteps,
            "steps_per_s": round(steps / (collect + learn)),
            "learn_fraction": round(learn / (collect + learn), 3),
            "mean_return": round(ret, 2),
            "action_std": round(std, 3),
        }
        if it % cfg.eval_interval == 0:
            self.last_eval = self.evaluate()
            for k, v in self.last_eval.items():
                if f"eval_{k}" in CURVE_FIELDS and v["mean"] is not None:
                    row[f"eval_{k}"] = round(v["mean"], 3)
                    self.logger.writer.add_scalar(f"Eval/{k}", v["mean"], it)
            self._append_curve(row)
        rpm = ""
        if self.last_eval and it % cfg.eval_interval == 0:
            e = self.last_eval
            rpm = f" | eval +z {format_metrics(e)} | -z RPM {e['rpm_neg']['mean']:.2f} DC {e['dc_neg']['mean']:.2f}"
            rpm += f" | 45 mm RPM {e['rpm_45']['mean']:.2f}"
            rpm += f" | 65 mm RPM {e['rpm_65']['mean']:.2f} DC {e['dc_65']['mean']:.2f}"
            rpm += f" | omega_z {e['omega_z_slow']['mean']:.2f} rad/s at {EVAL_CELLS[-1][1]:g}"
        print(
            f"[{cfg.actor}] it {it} | {row['wall_minutes']:.1f} min | {row['env_steps'] / 1e6:.2f}M steps | "
            f"{row['steps_per_s']} steps/s (learn {100 * row['learn_fraction']:.0f}%) | return {ret:.1f} | "
            f"std {std:.2f}{rpm}",
            flush=True,
        )
        if cfg.wall_minutes is not None and (time.time() - self.chunk_start) / 60.0 >= cfg.wall_minutes:
            self.save()
            raise BudgetExceeded
        if (time.time() - self.last_save) / 60.0 >= cfg.checkpoint_minutes:
            self.save()

    def _append_curve(self, row: dict) -> None:
        path = self.run_dir / CURVE
        new = not path.exists()
        if not new:
            upgrade_curve_columns(path)
        with path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
            if new:
                w.writeheader()
            w.writerow({k: row.get(k, "") for k in CURVE_FIELDS})

    def evaluate(self) -> dict:
        """Deterministic actions (a short version of the paper's protocol) in each of EVAL_CELLS:
        both directions, since a hand is not symmetric and PPO may learn one direction first, and
        the ends of the cube range. Keys: ``rpm``, ``ra``, ``dfsr``, ``dc`` (+z), ``rpm_neg``, ...."""
        cfg = self.train_cfg
        policy = RslRlPolicy(self.alg.get_policy(), cfg.actor, self.env.action_map.to_meta())
        policy.action_map = self.env.action_map  # with the training's joint lock, if any
        command = cfg.sim.task.command
        trained = 1.0 if command.random_sign else float(command.direction)
        try:
            out = {}
            for suffix, speed, sign, cube, keys in EVAL_CELLS:
                sim = trial_sim_config(
                    cube or cfg.sim.cube_size_mm or 55,
                    cfg.eval_envs,
                    cfg.eval_seconds,
                    10_000,
                    speed * (sign or trained),
                    nthread=1,
                    base=cfg.sim,
                )
                result = run_trials(policy, sim)
                out.update({f"{k}{suffix}": result[k] for k in keys})
            return out
        finally:
            self.alg.train_mode()

    # ------------------------------------------------------------------ checkpoints
    def save(self, path: str | os.PathLike | None = None, infos: dict | None = None) -> Path:
        """Write a checkpoint at ``path`` (default: the run's, which ``--resume`` reads), atomically
        (beside, then rename); ``infos`` are stored beside what a resume restores. The format is
        safetensors plus JSON whatever the name (rsl_rl's snapshots are named ``model_<it>.pt``)."""
        state = self.alg.save()
        state["iter"] = self.current_learning_iteration
        state["infos"] = {
            "wall_minutes": self.wall_minutes(),
            "env_steps": self.env_steps_before + self.logger.tot_timesteps,
            "torch_rng": torch.get_rng_state(),
            "env_rngs": [r.bit_generator.state for r in self.env.sim.rngs],
            "camera_rng": self.env.camera.rng.bit_generator.state,
            "config": json.dumps(dataclasses.asdict(self.train_cfg), default=str),
            **({"warmup_until": self.warmup_until} if self.warmup_until is not None else {}),
            **(infos or {}),
        }
        out = save_checkpoint(state, Path(path) if path is not None else self.run_dir / CHECKPOINT)
        self.last_save = time.time()
        return out

    def _note_reward_change(self, path: Path, stored: dict) -> None:
        """Say so when this config's reward or curriculum is not the one the checkpoint trained with
        (the run goes on under this config)."""
        task = self.train_cfg.sim.task
        try:
            reward, curriculum = reward_of(stored)
        except (TypeError, ValueError) as exc:
            print(f"note: {path}: its stored reward config is not comparable ({exc})", flush=True)
            return
        if (reward, curriculum) != (task.reward, task.curriculum):
            print(
                f"note: {path} trained with reward {reward} and curriculum {curriculum}; "
                f"it continues with reward {task.reward} and curriculum {task.curriculum}",
                flush=True,
            )

    def resume(self) -> Path | None:
        """Restore the run's checkpoint (either format, neither runs code); its path, or None."""
        path = find_checkpoint(self.run_dir)
        if path is None:
            return None
        state = load_checkpoint(path)
        self.alg.load(state, None, strict=True)
        ppo = self.train_cfg.ppo
        if ppo.actor_learning_rate is not None:  # this config's rates, not the stored ones
            actor_group, critic_group = self.alg.optimizer.param_groups
            actor_group["lr"], critic_group["lr"] = ppo.actor_learning_rate, ppo.learning_rate
        self.current_learning_iteration = state["iter"] + 1
        self.set_progress(self.current_learning_iteration)
        info = state["infos"]
        if "config" in info:
            self._note_reward_change(path, json.loads(info["config"]))
        self.wall_before = info["wall_minutes"]
        self.warmup_until = info.get("warmup_until")  # absent in checkpoints before 2026-12-23
        self.env_steps_before = info["env_steps"]
        torch.set_rng_state(info["torch_rng"])
        for r, s in zip(self.env.sim.rngs, info["env_rngs"], strict=False):
            r.bit_generator.state = s
        self.env.camera.rng.bit_generator.state = info["camera_rng"]
        self.env.sim.reset_all()
        return path


def split_optimizer(alg, actor_lr: float, critic_lr: float) -> torch.optim.Optimizer:
    """rsl_rl's Adam over the actor and the critic, as two parameter groups with their own rates
    (group 0 the actor, so that rsl_rl's ``learning_rate`` read from a checkpoint is the actor's)."""
    actor = list(alg.actor.parameters())
    own = {id(q) for q in actor}
    critic = [q for q in alg.critic.parameters() if id(q) not in own]
    groups = [{"params": actor, "lr": actor_lr}, {"params": critic, "lr": critic_lr}]
    return type(alg.optimizer)(groups, lr=critic_lr)


def upgrade_curve_columns(path: Path) -> None:
    """An older run's learning curve gets today's columns (empty where it had none), so a resumed
    run appends rows that line up."""
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames == list(CURVE_FIELDS):
            return
        rows = list(reader)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
        w.writeheader()
        w.writerows({k: r.get(k, "") for k in CURVE_FIELDS} for r in rows)


def measure_env_only(env: OrcaVecEnv, seconds: float = 3.0) -> float:
    """Env steps/s with random actions, no learning: the baseline for the learning overhead."""
    n, t0, steps = env.num_envs, time.perf_counter(), 0
    rng = np.random.default_rng(0)
    while time.perf_counter() - t0 < seconds:
        env.sim.step(rng.uniform(hand.ROM_LOW, hand.ROM_HIGH, (n, env.num_actions)))  # joint targets (rad)
        steps += n
    env.sim.reset_all()
    return steps / (time.perf_counter() - t0)


def _stop_on_sigterm() -> None:
    """SIGTERM (and SIGINT, which a shell ignores in background jobs) end the run like Ctrl-C:
    a checkpoint is written first."""

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def train(cfg: TrainConfig, resume: bool = False) -> Path:
    _stop_on_sigterm()
    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(cfg.sim.seed)
    runner = TeacherRunner(make_env(cfg), cfg)
    run_dir = runner.run_dir
    resumed = runner.resume() if resume else None
    if resumed is not None:
        print(f"resumed {resumed} at iteration {runner.current_learning_iteration}", flush=True)
    elif (existing := find_checkpoint(run_dir)) is not None:
        raise FileExistsError(f"{existing} exists: pass --resume, or choose another run_dir")
    elif cfg.init_from:
        init_actor(runner, cfg.init_from)
        continue_run(runner, cfg.init_from)
    if cfg.init_from:
        if runner.warmup_until is None:
            runner.warmup_until = shipped_iterations(shipped_meta(cfg.init_from)) + cfg.critic_warmup_iterations
        if runner.current_learning_iteration < runner.warmup_until:
            runner.freeze_actor(runner.warmup_until)  # also when a chunk ended inside the warm-up
    env_only = measure_env_only(runner.env)
    (run_dir / "throughput.json").write_text(json.dumps({"env_only_steps_per_s": round(env_only)}) + "\n")
    print(f"env-only throughput: {env_only:.0f} env steps/s (random actions, no learning)", flush=True)
    remaining = cfg.max_iterations - runner.current_learning_iteration
    if remaining > 0:
        try:
            runner.learn(num_learning_iterations=remaining)
        except BudgetExceeded:
            print(f"chunk budget of {cfg.wall_minutes} min spent; checkpoint saved, continue with --resume", flush=True)
        except KeyboardInterrupt:
            runner.save()
            print("interrupted: checkpoint saved, continue with --resume", flush=True)
        else:
            runner.save()
        if runner.logger.writer is not None:
            runner.logger.writer.flush()
    export(runner, run_dir / "policy")
    return run_dir


def init_actor(runner: TeacherRunner, folder: str | Path) -> None:
    """The actor's weights from a shipped PPO folder of the same actor and architecture."""
    shipped = RslRlPolicy.from_dir(folder)
    if shipped.actor != runner.train_cfg.actor:
        raise ValueError(f"--init_from {folder}: a {shipped.actor!r} actor, this run trains {runner.train_cfg.actor!r}")
    try:
        runner.alg.get_policy().load_state_dict(shipped.model.state_dict(), strict=True)
    except RuntimeError as exc:
        raise ValueError(f"--init_from {folder}: another architecture than this run's ({exc})") from None
    print(f"actor initialized from {folder}", flush=True)


def shipped_meta(folder: str | Path) -> dict:
    """A shipped PPO folder's config.json: its iteration, wall time, env steps, train config."""
    return json.loads((Path(folder) / "config.json").read_text())


def shipped_iterations(meta: dict) -> int:
    """How many learning iterations a shipped actor had (its last one plus one)."""
    return int(meta.get("iteration", -1)) + 1


def continue_run(runner: TeacherRunner, folder: str | Path) -> None:
    """A run from a shipped actor goes on with its clock: the iteration count (so the curriculum
    stands where it stood), wall time and env steps, and its learning curve as this run's first
    rows, so that the card and the time-to-skill read off the whole training."""
    meta = shipped_meta(folder)
    runner.current_learning_iteration = shipped_iterations(meta)
    runner.wall_before = float(meta.get("wall_minutes", 0.0))
    runner.env_steps_before = int(meta.get("env_steps", 0))
    runner.set_progress(runner.current_learning_iteration)
    curve, own = Path(folder) / CURVE, runner.run_dir / CURVE
    if curve.is_file() and not own.exists():
        own.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(curve, own)
        upgrade_curve_columns(own)
    print(
        f"continuing {folder}: iteration {runner.current_learning_iteration}, {runner.wall_before:.1f} min, "
        f"{runner.env_steps_before / 1e6:.2f}M env steps",
        flush=True,
    )


def export(runner: TeacherRunner, out: Path) -> Path:
    """The actor as a PPO folder; a joint lock still holding is baked into a copy of it."""
    cfg = runner.train_cfg
    groups = runner.env.get_observations()
    dims = {k: int(groups[k].shape[-1]) for k in ACTOR_GROUPS[cfg.actor]}
    p = cfg.ppo
    model_cfg = actor_model_cfg(p.actor_hidden_dims, p.activation, p.init_std)
    actor, lock = runner.alg.get_policy(), runner.env.action_map
    if isinstance(lock, LockedActionMap) and lock.active:  # a copy (a trained actor's graph cannot deepcopy)
        copied = build_actor(dims, cfg.actor, model_cfg)
        copied.load_state_dict(actor.state_dict())
        lock.write_home(copied)
        actor = copied
    meta = {
        "iteration": runner.current_learning_iteration,
        "wall_minutes": round(runner.wall_minutes(), 2),
        "env_steps": runner.env_steps_before + runner.logger.tot_timesteps,
        **runner.env.action_map.to_meta(),
        "train_config": as_json(cfg),
    }
    return export_policy(actor, cfg.actor, dims, model_cfg, out, meta)
