"""The palm's drag on a resting cube: the torque about z above which the cube slides.

Why: the -z gait drives the cube with the thumb alone and the palm's friction takes that torque
back (reports/teacher_neg_experiments.md). This measures that drag in the training model (fitted
boxes) and in orca_sim's mesh hand (the proxy world), the cube at the nominal friction: settled
on the palm for 2 s with the hand held at a pose, then a constant torque about z on the cube for
3 s. MuJoCo's soft friction lets a cube creep under any torque (a few hundredths of a rad/s here),
so "slides" is a mean angular velocity above 1 rad/s over the last 2 s; the threshold is bisected.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np

from orca_lerobot import hand
from orca_lerobot.constants import target_position
from orca_lerobot.sim.model import ModelConfig, build_model, joint_qpos_addr
from orca_lerobot.sim.proxy import build_proxy_model
from orca_lerobot.sim.task import TaskConfig

SLIDING_RAD_S = 1.0
SETTLE_STEPS = 240  # 2 s of physics
PUSH_STEPS, MEASURE_FROM = 360, 120  # 3 s of torque, measured over the last 2 s


def settled(model: mujoco.MjModel, pose: np.ndarray, cube_mm: float) -> mujoco.MjData:
    """The cube at rest on the palm after SETTLE_STEPS, the hand held at ``pose``."""
    d = mujoco.MjData(model)
    d.qpos[joint_qpos_addr(model)] = pose
    d.ctrl[:] = pose
    qa = model.jnt_qposadr[model.joint("cube").id]
    d.qpos[qa : qa + 3] = target_position(cube_mm) + [0.0, 0.0, 0.003]
    d.qpos[qa + 3 : qa + 7] = [1.0, 0.0, 0.0, 0.0]
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(model, d)
    return d


def spin_rate(model: mujoco.MjModel, rest: mujoco.MjData, torque: float) -> float:
    """Mean angular velocity about z (rad/s) of the cube from ``rest`` under a constant ``torque`` (N m)."""
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, rest)
    d.xfrc_applied[model.body("cube").id, 5] = torque
    da = model.jnt_dofadr[model.joint("cube").id]
    rates = []
    for i in range(PUSH_STEPS):
        mujoco.mj_step(model, d)
        if i >= MEASURE_FROM:
            rates.append(d.qvel[da + 5])  # the free joint's angular velocity about the cube's z
    return float(np.mean(rates))


def sliding_torque(model: mujoco.MjModel, rest: mujoco.MjData, bisections: int = 12) -> float:
    """The smallest constant torque about z (N m, within 0.1 N m / 2**bisections) that slides the cube."""
    lo, hi = 0.0, 0.1
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        if abs(spin_rate(model, rest, mid)) > SLIDING_RAD_S:
            hi = mid
        else:
            lo = mid
    return hi


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cube", type=float, default=55.0, help="cube edge, mm")
    ap.add_argument("--json", help="also write the result here")
    args = ap.parse_args()
    worlds = {"sim": build_model(ModelConfig(cube_size_mm=args.cube)), "proxy": build_proxy_model(args.cube)}
    poses = {"home": TaskConfig().home_pose(), "zero": np.zeros(hand.NUM_JOINTS)}
    out: dict = {"cube_mm": args.cube, "sliding_rad_s": SLIDING_RAD_S}
    for world, model in worlds.items():
        for pose_name, pose in poses.items():
            rest = settled(model, pose, args.cube)
            torque = sliding_torque(model, rest)
            creep = spin_rate(model, rest, 0.5 * torque)
            height = rest.qpos[model.jnt_qposadr[model.joint("cube").id] + 2]
            out[f"{world}_{pose_name}_slides_above_mn_m"] = round(1000 * torque, 1)
            out[f"{world}_{pose_name}_creep_at_half_rad_s"] = round(creep, 3)
            out[f"{world}_{pose_name}_cube_z_mm"] = round(1000 * float(height), 1)
            print(f"{world:5s} {pose_name} pose: slides above {1000 * torque:.1f} mN m", end=", ")
            print(f"creeps at {creep:.3f} rad/s under half of it")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
