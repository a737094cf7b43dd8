"""Interpenetration over a policy's gait: the share of frames in which two hand links that a real
hand keeps apart overlap by more than a threshold (default 2 mm), and the deepest overlap.

    python scripts/measure_interpenetration.py --policy policies/teacher --cube 45 55 65 --trials 16 \
        --json reports/interpenetration.json

Deterministic actions in the training world (DR on), the commands and cube of the evaluation
protocol; with --no-hand-contacts the model of the first teacher (hand-hand contacts off).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import torch
from tqdm import tqdm

from orca_lerobot.eval.gait import gait_parser
from orca_lerobot.rollout.load import load_policy
from orca_lerobot.rollout.trials import trial_sim_config
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.interpenetration import checked_pairs, deepest_overlap


def measure(policy_dir: str, trials: int, seconds: float, seed: int, cube: float, speed: float, contacts: bool) -> dict:
    policy = load_policy(policy_dir)
    cfg = dataclasses.replace(trial_sim_config(cube, trials, seconds, seed, speed, nthread=1), hand_contacts=contacts)
    env = OrcaVecEnv(cfg)
    model = env.sim.model
    pairs = checked_pairs(model)
    groups, depths, worst_pair = env.get_observations(), [], {}
    for _ in tqdm(range(env.sim.max_steps), desc="gait", unit="step"):
        groups, *_ = env.step(torch.as_tensor(policy.act(groups, env.raw)))
        for i in range(trials):
            depth, k = deepest_overlap(env.sim.batch.get_model(i), env.sim.batch.get_data(i), pairs)
            depths.append(depth)
            if depth > 0.002:
                name = f"{model.geom(pairs[k][0]).name} / {model.geom(pairs[k][1]).name}"
                worst_pair[name] = worst_pair.get(name, 0) + 1
    d = np.array(depths)
    return {
        "policy": policy_dir,
        "frames": len(d),
        "pairs_checked": len(pairs),
        "hand_contacts": contacts,
        "cube_mm": cube,
        "speed": speed,
        "frames_over_2mm_pct": round(100.0 * float((d > 0.002).mean()), 3),
        "frames_over_5mm_pct": round(100.0 * float((d > 0.005).mean()), 3),
        "max_overlap_mm": round(1000.0 * float(d.max()), 2),
        "pairs_over_2mm": dict(sorted(worst_pair.items(), key=lambda kv: -kv[1])),
    }


def main() -> None:
    p = gait_parser(__doc__, seconds=20.0)
    p.add_argument("--no-hand-contacts", action="store_true")
    a = p.parse_args()
    torch.set_num_threads(1)
    contacts = not a.no_hand_contacts
    rows = [measure(a.policy, a.trials, a.seconds, a.seed, c, s, contacts) for c in a.cube for s in a.speeds]
    for r in rows:
        print(
            f"{r['policy']} {r['speed']:+.1f} rad/s, {r['cube_mm']:g} mm: {r['frames_over_2mm_pct']}% of "
            f"{r['frames']} frames over 2 mm, deepest {r['max_overlap_mm']} mm"
        )
    if a.json:
        a.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
