"""Collection throughput on this machine, one process, one JSON.

* ``rollout``: the loop of ``collect()`` without the dataset: policy inference and env step over N envs,
  the frames it would record gathered as ``collect()`` gathers them (frames/s = env steps/s);
* ``collect``: ``collect()`` end to end, writing a LeRobot dataset to a temporary folder.

The rollout is measured before and after ``collect`` (their mean is the reference), so that a load
that drifts on a shared machine shows up instead of skewing the ratio.

The ratio ``collect / rollout`` is what writing costs.  Targets: >= 2,000 frames/s written and a ratio
>= 0.5.  With no policy folder given, a random-init actor of the teacher's architecture is exported to
a temporary folder (as ``tests/conftest.py`` does): the physics, not the weights, sets the rate.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from orca_lerobot.teacher.policy import export_random_actor


def sim_config(envs: int, nthread: int, seed: int):
    from orca_lerobot.sim.batch import SimConfig

    return SimConfig(num_envs=envs, nthread=nthread, seed=seed)


def bench_rollout(policy: Path, envs: int, nthread: int, frames: int, seed: int) -> dict:
    """collect()'s loop minus the writer: act, gather the frame, step."""
    from orca_lerobot import schema
    from orca_lerobot.rollout.load import load_policy
    from orca_lerobot.rollout.vecenv import OrcaVecEnv

    actor = load_policy(policy)
    env = OrcaVecEnv(sim_config(envs, nthread, seed), actor=actor.actor)
    groups, raw = env.get_observations(), env.raw
    keys = [k for k in schema.features(True) if k != "action"]  # the task emits the schema's keys
    steps, t0 = 0, time.perf_counter()
    while steps < frames:
        act = actor.act(groups, raw)
        frame = {k: raw[k] for k in keys}
        frame["action"] = act
        groups, _, _, _ = env.step(torch.as_tensor(act))
        raw = env.raw
        steps += envs
    seconds = time.perf_counter() - t0
    return {"frames": steps, "seconds": round(seconds, 2), "frames_per_s": round(steps / seconds, 1)}


def bench_collect(policy: Path, envs: int, nthread: int, frames: int, seed: int, root: Path) -> dict:
    """collect() end to end, about ``frames`` frames: a whole number of episodes per env, since the envs
    that are mid-episode when the last episode ends are not written (asking for fewer episodes than
    envs would measure that, not writing)."""
    from orca_lerobot import schema
    from orca_lerobot.rollout.collect import CollectConfig, collect

    sim = sim_config(envs, nthread, seed)
    episode_frames = int(round(sim.task.episode_seconds * schema.FPS))
    episodes = envs * max(1, round(frames / (episode_frames * envs)))
    cfg = CollectConfig(actor=str(policy), episodes=episodes, repo_id="local/bench", root=str(root), sim=sim)
    cfg.progress = False
    t0 = time.perf_counter()
    result = collect(cfg)
    result["wall_s"] = round(time.perf_counter() - t0, 2)
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy", nargs="?", help="a PPO policy folder; default: a random-init teacher actor")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--nthread", type=int, default=0, help="physics threads; 0: every available core")
    ap.add_argument("--frames", type=int, default=40_960, help="about this many frames per measurement")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from orca_lerobot.sim.batch import default_threads

    nthread = args.nthread or default_threads()
    torch.set_num_threads(1)  # as collect() does (CollectConfig.torch_threads)
    with tempfile.TemporaryDirectory(prefix="bench_collect_") as tmp:
        policy = Path(args.policy) if args.policy else export_random_actor(Path(tmp) / "teacher")
        before = bench_rollout(policy, args.envs, nthread, args.frames, args.seed)
        written = bench_collect(policy, args.envs, nthread, args.frames, args.seed, Path(tmp) / "dataset")
        after = bench_rollout(policy, args.envs, nthread, args.frames, args.seed)
    # the no-write rate is measured before and after: a shared machine's load drifts meanwhile
    frames, seconds = before["frames"] + after["frames"], before["seconds"] + after["seconds"]
    rollout = {"frames_per_s": round(frames / seconds, 1), "before": before, "after": after}
    ratio = written["frames_per_s"] / rollout["frames_per_s"]
    out = {
        "policy": str(args.policy or "random-init teacher"),
        "envs": args.envs,
        "nthread": nthread,
        "cores": os.cpu_count(),
        "load_avg_1min": round(os.getloadavg()[0], 2),
        "rollout_no_write": rollout,
        "collect_end_to_end": {k: written[k] for k in ("episodes", "frames", "seconds", "frames_per_s", "wall_s")},
        "ratio": round(ratio, 3),
        "targets_met": {"frames_per_s>=2000": written["frames_per_s"] >= 2000, "ratio>=0.5": ratio >= 0.5},
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
