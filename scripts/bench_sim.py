"""Simulation throughput on this machine, one run, one JSON (``make bench``).

* raw physics: ``mj_step`` on one MjData per core (processes), random joint targets every
  control step, the cube re-placed when it falls: the limit of this model on these cores;
* the batched env (observations, rewards, sensors, resets) at N = 64 and 256, random actions;
* orca_sim's official mesh model, mounted palm up as ours with the same cube, stepped the same way
  at 120 Hz.

Ratios are against the raw physics measured in the same run.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import mujoco
import numpy as np

from orca_lerobot import hand
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig, default_threads
from orca_lerobot.sim.model import (
    DECIMATION,
    MOUNT_POS,
    MOUNT_ROT,
    PHYSICS_DT,
    ModelConfig,
    build_model,
    cube_mass,
    mat_to_quat,
    palm_top,
)


def mesh_model_with_cube() -> mujoco.MjModel:
    """orca_sim's MJCF (meshes) on our palm-up mount, with our 55 mm cube: the same scene."""
    scene = Path(importlib.util.find_spec("orca_sim").origin).parent / "scene_right.xml"
    child = mujoco.MjSpec.from_file(str(scene))
    spec = mujoco.MjSpec()
    spec.option.timestep = PHYSICS_DT
    mount = spec.worldbody.add_body(name="mount", pos=MOUNT_POS, quat=mat_to_quat(MOUNT_ROT))
    mount.add_frame().attach_body(child.body("right_tower"), "mesh_", "")
    cube = spec.worldbody.add_body(name="cube", pos=[-0.01, 0.015, 0.06])
    cube.add_freejoint(name="cube")
    cube.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.0275] * 3, mass=cube_mass(55))
    return spec.compile()


def _raw_worker(args: tuple[str, float, int]) -> int:
    which, seconds, seed = args
    m = build_model(ModelConfig(cube_size_mm=55)) if which == "ours" else mesh_model_with_cube()
    cube = m.jnt_qposadr[m.joint("cube").id]
    floor = palm_top(build_model(ModelConfig(cube_size_mm=55)))
    hand_q = np.array([m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE])
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]

    def place() -> None:
        mujoco.mj_resetData(m, d)
        d.qpos[hand_q] = np.clip(0.3, m.jnt_range[:, 0][m.jnt_type == 3], m.jnt_range[:, 1][m.jnt_type == 3])
        d.qpos[cube : cube + 3] = [-0.01, 0.015, floor + 0.03]

    place()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        d.ctrl[:] = rng.uniform(lo, hi)
        for _ in range(DECIMATION):
            mujoco.mj_step(m, d)
        steps += DECIMATION
        if d.qpos[cube + 2] < floor:
            place()
    return int(steps / (time.perf_counter() - t0))


def raw_physics(which: str, cores: int, seconds: float) -> int:
    """Physics steps/s summed over one process per core."""
    with mp.get_context("spawn").Pool(cores) as pool:
        return sum(pool.map(_raw_worker, [(which, seconds, s) for s in range(cores)]))


def env_throughput(num_envs: int, seconds: float, nthread: int, hand_contacts: bool = True) -> int:
    env = CubeRotationBatch(SimConfig(num_envs=num_envs, nthread=nthread, hand_contacts=hand_contacts))
    rng = np.random.default_rng(0)
    env.step(rng.uniform(hand.ROM_LOW, hand.ROM_HIGH, (num_envs, hand.NUM_JOINTS)))  # random joint targets (rad)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(rng.uniform(hand.ROM_LOW, hand.ROM_HIGH, (num_envs, hand.NUM_JOINTS)))
        steps += num_envs
    return int(steps / (time.perf_counter() - t0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--out", default="reports/bench_sim.json")
    args = ap.parse_args()
    cores = default_threads()
    raw = raw_physics("ours", cores, args.seconds)
    result: dict = {
        "cores": cores,
        "physics_hz": round(1 / PHYSICS_DT),
        "decimation": DECIMATION,
        "raw_physics_steps_per_s": raw,
    }
    for n in (64, 256):
        ctrl = env_throughput(n, args.seconds, cores)
        result[f"env_N{n}_control_steps_per_s"] = ctrl
        result[f"env_N{n}_fraction_of_raw_physics"] = round(ctrl * DECIMATION / raw, 3)
    # what the finger-finger and finger-palm contacts cost (the teacher issue): the same env without them
    bare = env_throughput(256, args.seconds, cores, hand_contacts=False)
    result["env_N256_without_hand_contacts_control_steps_per_s"] = bare
    result["env_N256_hand_contacts_cost"] = round(bare / result["env_N256_control_steps_per_s"], 2)
    if importlib.util.find_spec("orca_sim") is not None:
        mesh = raw_physics("orca_sim", cores, args.seconds)
        result["orca_sim_mesh_physics_steps_per_s"] = mesh
        result["orca_sim_mesh_control_steps_per_s"] = mesh // DECIMATION
        result["env_N256_vs_mesh_control_rate"] = round(result["env_N256_control_steps_per_s"] / (mesh / DECIMATION), 2)
    result["targets"] = {
        "fraction_of_raw_physics": ">= 0.90",
        "env_N256_control_steps_per_s": ">= 8000",
        "env_N256_vs_mesh_control_rate": ">= 3",
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
