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
from orca_lerobot.sim.model import ModelConfig, build_model
from orca_lerobot.sim.proxy import build_proxy_model
from orca_lerobot.sim.task import TaskConfig

SLIDING_RAD_S = 1.0
SETTLE_STEPS = 240  # 2 s of physics
PUSH_STEPS, MEASURE_FROM = 360, 120  # 3 s of torque, measured over the last 2 s


def spin_rate(model: mujoco.MjModel, pose: np.ndarray, cube_mm: float, torque: float) -> tuple[float, float]:
    """(mean angular velocity about z in rad/s under a constant ``torque`` in N m, the resting
    cube's centre height in m)."""
    d = mujoco.MjData(model)
    for j, q in zip(hand.JOINTS, pose, strict=True):
        d.qpos[model.jnt_qposadr[model.joint(j.name).id]] = q
    d.ctrl[:] = pose
    qa = model.jnt_qposadr[model.joint("cube").id]
    da = model.jnt_dofadr[model.joint("cube").id]
    d.qpos[qa : qa + 3] = target_position(cube_mm) + [0.0, 0.0, 0.003]
    d.qpos[qa + 3 : qa + 7] = [1.0, 0.0, 0.0, 0.0]
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(model, d)
    height = float(d.qpos[qa + 2])
    d.xfrc_applied[model.body("cube").id, 5] = torque
    rates = []
    for i in range(PUSH_STEPS):
        mujoco.mj_step(model, d)
        if i >= MEASURE_FROM:
            rates.append(d.qvel[da + 5])  # the free joint's angular velocity about the cube's z
    return float(np.mean(rates)), height


def sliding_torque(model: mujoco.MjModel, pose: np.ndarray, cube_mm: float, bisections: int = 12) -> float:
    """The smallest constant torque about z (N m, within 0.1 N m / 2**bisections) that slides the cube."""
    lo, hi = 0.0, 0.1
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        if abs(spin_rate(model, pose, cube_mm, mid)[0]) > SLIDING_RAD_S:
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
            torque = sliding_torque(model, pose, args.cube)
            creep = spin_rate(model, pose, args.cube, 0.5 * torque)
            out[f"{world}_{pose_name}_slides_above_mn_m"] = round(1000 * torque, 1)
            out[f"{world}_{pose_name}_creep_at_half_rad_s"] = round(creep[0], 3)
            out[f"{world}_{pose_name}_cube_z_mm"] = round(1000 * creep[1], 1)
            print(f"{world:5s} {pose_name} pose: slides above {1000 * torque:.1f} mN m", end=", ")
            print(f"creeps at {creep[0]:.3f} rad/s under half of it")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
