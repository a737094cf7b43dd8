"""``orca-lerobot collect``: policy rollouts in the batched env, written as LeRobot datasets.

Who drives (``actor``) and who labels (``labeler``, whose action is stored as ``action``) are
separate, which is DAgger: the teacher acting and labelling is plain distillation data; a
student acting with the teacher labelling is a DAgger round; ``beta`` mixes them per step (with
probability beta the labeler's action is executed).  Each finished episode (a drop or the time
limit) is written as it ends; the dataset stores the sensor readings (noise, bias, motor error)
and the privileged truth, so one dataset trains students of either sensor source.

SIGINT and SIGTERM end the rollout after the current step and keep the complete episodes (a
second signal does not interrupt the write); the result says ``interrupted``, and the command
exits non-zero.  Each episode is journaled as it is written, so even a SIGKILL leaves a
``.partial`` that ``orca-lerobot recover-partial ROOT`` turns into the dataset; so does an
exception after some episodes were written (it is re-raised, with the recovery command on stderr).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from orca_lerobot import schema
from orca_lerobot.data.destination import check_destination, check_partial_free
from orca_lerobot.data.interrupt import StopSignals
from orca_lerobot.data.writer import OrcaDatasetWriter
from orca_lerobot.rollout.trials import check_groups
from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.sim.task import CommandConfig, TaskConfig


@dataclass
class CollectConfig:
    actor: str = "policies/teacher"  # a policy folder (PPO or LeRobot pt)
    labeler: str | None = None  # a PPO policy folder; default: the actor labels itself
    beta: float = 0.0  # probability per step that the labeler's action is executed (DAgger mixture)
    episodes: int = 16
    repo_id: str = "local/orca_teacher_55mm"
    root: str = "outputs/datasets/orca_teacher_55mm"
    overwrite: bool = False
    min_episode_steps: int = 20  # shorter episodes (an early drop) are not written
    sim: SimConfig = field(default_factory=lambda: SimConfig(num_envs=64, nthread=0))
    progress: bool = True
    torch_threads: int = 1  # small-batch inference: one thread beats two fighting the physics threads


class _Episodes:
    """Each env's current episode in preallocated (steps, envs, dim) arrays, written at its end."""

    def __init__(self, n: int, max_steps: int):
        self.buf = {
            k: np.zeros((max_steps + 1, n, *ft["shape"]), np.float32) for k, ft in schema.features(True).items()
        }
        self.observation_keys = [k for k in self.buf if k != "action"]  # the task emits them by these names
        self.length = np.zeros(n, dtype=int)
        self.info: list[dict] = [{} for _ in range(n)]
        self.envs = np.arange(n)

    def start(self, i: int, info: dict) -> None:
        self.length[i] = 0
        self.info[i] = info

    def add(self, frame: dict[str, np.ndarray]) -> None:
        """One step of every env."""
        for k, v in frame.items():
            self.buf[k][self.length, self.envs] = v
        self.length += 1

    def take(self, i: int) -> tuple[dict[str, np.ndarray], dict]:
        return {k: v[: self.length[i], i] for k, v in self.buf.items()}, self.info[i]


def _mm(size: float) -> float | int:
    """A cube edge as the card prints it: 55, not 55.0; a drawn size to 0.01 mm."""
    size = round(float(size), 2)
    return int(size) if size.is_integer() else size


def episode_info(env, i: int, cfg: CollectConfig, episode_seed: int) -> dict:
    sim = env.sim
    return {
        "source": "simulation",
        "cube_size_mm": _mm(sim.cube_size_mm[i]) if sim.has_cube else None,  # drawn per env
        "command_speed": float(sim.speed[i]),
        "randomization": sim.randomizer.describe(i),
        "joint_sensor": dataclasses.asdict(sim.cfg.joint_sensor),
        "joint_sensor_bias": sim.joint_sensors.bias[i].round(5).tolist(),
        "motor_encoder": sim.motor_encoders.params(i),
        "actor": cfg.actor,
        "labeler": cfg.labeler or cfg.actor,
        "beta": cfg.beta,
        "env_seed": int(sim.seeds[i]),
        "episode_seed": episode_seed,
    }


def collect(cfg: CollectConfig, command: str | None = None) -> dict:
    """Roll out, write the dataset and its card (``command``: the command line, for the card)."""
    from orca_lerobot.rollout.load import load_policy
    from orca_lerobot.rollout.vecenv import OrcaVecEnv

    inputs = [Path(p) for p in (cfg.actor, cfg.labeler) if p]
    check_destination(Path(cfg.root), cfg.overwrite, inputs)  # before minutes of loading and rollout
    check_partial_free(Path(cfg.root))
    torch.set_num_threads(cfg.torch_threads)
    actor = load_policy(cfg.actor)
    labeler = load_policy(cfg.labeler) if cfg.labeler else actor
    env = OrcaVecEnv(cfg.sim)
    for p, policy in ((cfg.actor, actor), (cfg.labeler or cfg.actor, labeler)):
        check_groups(policy, env.raw, str(p))
    n = env.num_envs
    mix = np.random.default_rng(cfg.sim.seed + 7919)
    buffers = _Episodes(n, env.sim.max_steps)
    started = 0
    for i in range(n):
        buffers.start(i, episode_info(env, i, cfg, started))
        started += 1
    with StopSignals() as stop:
        writer, written, steps, t0 = _write(cfg, command, env, actor, labeler, buffers, mix, stop)
    if stop.received:
        print(f"interrupted by {stop.received}: kept the {written} complete episodes written so far", flush=True)
    seconds = time.perf_counter() - t0
    return {
        "root": str(writer.root),
        "episodes": written,
        "frames": writer.num_frames,
        "env_steps": steps,
        "seconds": round(seconds, 2),
        "frames_per_s": round(writer.num_frames / seconds, 1),
        "interrupted": stop.received,
    }


def _write(cfg: CollectConfig, command, env, actor, labeler, buffers: _Episodes, mix, stop: StopSignals):
    """Roll out until ``cfg.episodes`` are written or a stop signal arrives; finalize what is complete."""
    from orca_lerobot.data.card import config_text

    n = env.num_envs
    started = n
    inputs = [Path(p) for p in (cfg.actor, cfg.labeler) if p]
    journal_info = {"tool": "orca-lerobot collect", "command": command, "config": config_text(cfg)}
    writer = OrcaDatasetWriter(
        cfg.repo_id,
        cfg.root,
        privileged=True,
        overwrite=cfg.overwrite,
        inputs=inputs,
        journal=True,
        journal_info=journal_info,
    )
    written, steps, t0 = 0, 0, time.perf_counter()
    bar = tqdm(total=cfg.episodes, desc="collect", unit="episode", disable=not cfg.progress)
    actor.reset()
    if labeler is not actor:
        labeler.reset()
    groups, raw = env.get_observations(), env.raw
    try:
        while written < cfg.episodes and stop.received is None:
            label = labeler.act(groups, raw)
            act = label if actor is labeler else actor.act(groups, raw)
            if cfg.beta > 0 and actor is not labeler:
                take = mix.random(n) < cfg.beta
                act = np.where(take[:, None], label, act)
            frame = {k: raw[k] for k in buffers.observation_keys}
            frame["action"] = label  # the labeler's joint targets (radians)
            buffers.add(frame)
            groups, _, dones, _ = env.step(torch.as_tensor(act))
            raw = env.raw
            steps += n
            for i in np.flatnonzero(dones.numpy()):
                frames, info = buffers.take(i)
                length = len(frames["action"])
                if length >= cfg.min_episode_steps and written < cfg.episodes:
                    info["termination"] = "time_limit" if length >= env.sim.max_steps else "drop"
                    writer.add_episode(frames, schema.task_string(info["command_speed"]), info)
                    written += 1
                    bar.update(1)
                buffers.start(i, episode_info(env, i, cfg, started))
                started += 1
                actor.reset(np.array([i]))
                if labeler is not actor:
                    labeler.reset(np.array([i]))
        if written == 0:
            raise RuntimeError("no episode was completed: nothing written")
    except BaseException:
        kept = writer.keep_partial()  # complete episodes survive a failure, as they survive a SIGKILL
        if kept:
            print(f"collect failed: {kept}", file=sys.stderr, flush=True)
        raise
    finally:
        bar.close()
    writer.finalize(card_info={"tool": "orca-lerobot collect", "command": command, "config": cfg})
    return writer, written, steps, t0


def collect_short(
    actor: str | Path,
    root: str | Path,
    repo_id: str,
    episodes: int,
    episode_seconds: float,
    num_envs: int,
    seed: int = 0,
    nthread: int = 1,
    overwrite: bool = False,
    command: CommandConfig | None = None,
) -> dict:
    """A small dataset of short episodes (tests, quick reports, benchmarks, the demo); ``command``:
    the episodes' commands (default: the task's, both signs)."""
    task = dataclasses.replace(TaskConfig(), episode_seconds=episode_seconds, command=command or CommandConfig())
    sim = SimConfig(num_envs=num_envs, nthread=nthread, seed=seed, task=task)
    return collect(
        CollectConfig(
            actor=str(actor),
            episodes=episodes,
            root=str(root),
            repo_id=repo_id,
            sim=sim,
            progress=False,
            min_episode_steps=5,
            overwrite=overwrite,
        )
    )
