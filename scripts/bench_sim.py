"""Simulation throughput on this machine, one run, one JSON (``make bench``).

* raw physics: ``mj_step`` on one MjData per core (processes), random joint targets every
  control step, the cube re-placed when it falls: the limit of this model on these cores;
* the batched env (observations, rewards, sensors, resets) at N = 64 and 256, random actions;
* orca_sim's official mesh model stepped the same way at 120 Hz.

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
from orca_lerobot.sim.model import DECIMATION, PHYSICS_DT, ModelConfig, build_model, joint_qpos_addr, palm_top


def _raw_worker(args: tuple[str, float, int]) -> int:
    which, seconds, seed = args
    if which == "ours":
        m = build_model(ModelConfig(cube_size_mm=55))
        cube = m.jnt_qposadr[m.joint("cube").id]
        floor = palm_top(m)
    else:
        scene = Path(importlib.util.find_spec("orca_sim").origin).parent / "scene_right.xml"
        m = mujoco.MjModel.from_xml_path(str(scene))
        m.opt.timestep = PHYSICS_DT
        cube, floor = None, 0.0
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]

    def place() -> None:
        mujoco.mj_resetData(m, d)
        if cube is not None:
            d.qpos[joint_qpos_addr(m)] = 0.3
            d.qpos[cube : cube + 3] = [-0.01, 0.015, floor + 0.03]

    place()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        d.ctrl[:] = rng.uniform(lo, hi)
        for _ in range(DECIMATION):
            mujoco.mj_step(m, d)
        steps += DECIMATION
        if cube is not None and d.qpos[cube + 2] < floor:
            place()
    return int(steps / (time.perf_counter() - t0))


def raw_physics(which: str, cores: int, seconds: float) -> int:
    """Physics steps/s summed over one process per core."""
    with mp.get_context("spawn").Pool(cores) as pool:
        return sum(pool.map(_raw_worker, [(which, seconds, s) for s in range(cores)]))


def env_throughput(num_envs: int, seconds: float, nthread: int) -> int:
    env = CubeRotationBatch(SimConfig(num_envs=num_envs, nthread=nthread))
    rng = np.random.default_rng(0)
    env.step(rng.uniform(-1, 1, (num_envs, hand.NUM_JOINTS)))
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(rng.uniform(-1, 1, (num_envs, hand.NUM_JOINTS)))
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
