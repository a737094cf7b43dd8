"""Would a transformed +z gait turn the cube about -z? An open-loop probe for a -z prior.

    python scripts/probe_gait_transforms.py --json reports/gait_transforms.json

The +z specialist's commands (what the CommandShaper sent, 20 Hz) are recorded over a closed-loop
trial and replayed open-loop, after a 1-s move from the reset pose to the sequence's first pose, in
the same envs (same seeds, so the same randomized physics and cube placement):

- ``forward``: as recorded (how much of the gait survives open loop at all: the control);
- ``reversed``: played backwards in time, at 0.5x, 1x and 1.5x the recorded rate: under
  quasi-static friction a finger dragging the cube one way, played back, drags it the other way;
- ``mirrored``: index <-> pinky and middle <-> ring, each joint's offset from the task's pre-grasp
  copied (abduction offsets with either sign), the thumb held at home or doing what it did, and
  the same reversed.

The replay bypasses the EMA and the rate limit (the recorded commands already obey the limit).
Each row is the cube's mean angular velocity about z over the replay, per env and overall
(rad/s, +z positive): -z needs a negative number.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from orca_lerobot import hand
from orca_lerobot.rollout.load import load_policy
from orca_lerobot.rollout.trials import trial_sim_config
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.task import TaskConfig

SWAP = {"index": "pinky", "pinky": "index", "middle": "ring", "ring": "middle"}


def record(policy_dir: str, cube: float, trials: int, seconds: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The commands sent (steps, trials, 17) and the cube's omega_z (steps, trials), closed loop."""
    policy = load_policy(policy_dir)
    env = OrcaVecEnv(trial_sim_config(cube, trials, seconds, seed, 1.5, nthread=1))
    policy.reset()
    groups, sent, omega = env.get_observations(), [], []
    for _ in tqdm(range(env.sim.max_steps), desc="record +z", unit="step"):
        groups, *_ = env.step(torch.as_tensor(policy.act(groups, env.raw)))
        sent.append(env.sim.applied.copy())
        omega.append(env.sim.omega[:, 2].copy())
    return np.array(sent), np.array(omega)


def replay(seq: np.ndarray, cube: float, seconds: float, seed: int) -> np.ndarray:
    """The cube's omega_z (steps, trials) under ``seq`` (steps, trials, 17) sent as is."""
    env = OrcaVecEnv(trial_sim_config(cube, seq.shape[1], seconds, seed, -1.5, nthread=1))
    sim = env.sim
    sim.shaper.ema_alpha, sim.shaper.max_step_rad = 1.0, None
    start = sim.applied.copy()
    for k in range(20):
        sim.step(start + (seq[0] - start) * (k + 1) / 20)
    omega = []
    for command in seq:
        sim.step(command)
        omega.append(sim.omega[:, 2].copy())
    return np.array(omega)


def resample(seq: np.ndarray, rate: float) -> np.ndarray:
    """``seq`` played at ``rate`` times its recorded speed (linear interpolation in time)."""
    t = np.arange(0.0, len(seq) - 1, rate)
    lo = np.floor(t).astype(int)
    w = (t - lo)[:, None, None]
    return (1 - w) * seq[lo] + w * seq[lo + 1]


def mirrored(seq: np.ndarray, home: np.ndarray, abd_sign: float, thumb: str) -> np.ndarray:
    """The fingers' motions swapped across the hand (offsets from ``home``); the thumb at home
    (``thumb="home"``) or as recorded (``"same"``); the wrist as recorded."""
    out = seq.copy()
    index = {n: i for i, n in enumerate(hand.JOINT_NAMES)}
    for name, i in index.items():
        finger, _, group = name.partition("_")
        if finger in SWAP:
            src = index[f"{SWAP[finger]}_{group}"]
            sign = abd_sign if group == "abd" else 1.0
            out[..., i] = home[i] + sign * (seq[..., src] - home[src])
        elif finger == "thumb" and thumb == "home":
            out[..., i] = home[i]
    return hand.clamp_to_rom(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", default="policies/teacher/pos")
    p.add_argument("--cube", type=float, default=55.0)
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--seed", type=int, default=777)
    p.add_argument("--skip", type=int, default=100, help="steps of the recording left out (the gait's start)")
    p.add_argument("--json", type=Path)
    a = p.parse_args()
    torch.set_num_threads(1)
    sent, omega = record(a.policy, a.cube, a.trials, a.seconds, a.seed)
    gait = sent[a.skip :]
    home = TaskConfig().home_pose()
    variants = {"forward": gait}
    for rate in (0.5, 1.0, 1.5):
        variants[f"reversed x{rate:g}"] = resample(gait[::-1], rate)[: len(gait)]
    for sign in (-1.0, 1.0):
        for thumb in ("home", "same"):
            m = mirrored(gait, home, sign, thumb)
            variants[f"mirrored abd{sign:+.0f} thumb {thumb}"] = m
            variants[f"mirrored abd{sign:+.0f} thumb {thumb} reversed"] = m[::-1]
    rows = [{"variant": "closed loop +z", "omega_z": omega[a.skip :].mean(0).round(3).tolist()}]
    for name, seq in tqdm(variants.items(), desc="replay", unit="variant"):
        rows.append({"variant": name, "omega_z": replay(seq, a.cube, a.seconds, a.seed).mean(0).round(3).tolist()})
    for r in rows:
        r["mean"] = round(float(np.mean(r["omega_z"])), 3)
        print(f"{r['variant']:34s} {r['mean']:+.3f} rad/s  per env {r['omega_z']}")
    if a.json:
        meta = {k: getattr(a, k) for k in ("policy", "cube", "trials", "seconds", "seed", "skip")}
        a.json.write_text(json.dumps({**meta, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
