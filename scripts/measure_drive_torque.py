"""Which links turn the cube in a policy's gait: the contact torque about z on the cube, per finger
(and palm, tower), along the command, and how often each touches the cube.

    python scripts/measure_drive_torque.py --policy policies/teacher --json reports/drive_torque.json

A positive share drives the cube the commanded way, a negative one resists (the palm's friction
under a turning cube). Over a steady gait the shares sum to about zero. Deterministic actions in
the training world (DR on), the evaluation protocol's cube and seeds; contact forces from a
``mj_forward`` of each env's state at every control step.
"""

from __future__ import annotations

import copy
import json

import mujoco
import numpy as np
import torch
from tqdm import tqdm

from orca_lerobot.eval.gait import gait_parser
from orca_lerobot.rollout.load import load_policy
from orca_lerobot.rollout.trials import trial_sim_config
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.interpenetration import _finger


def owners(m: mujoco.MjModel) -> dict[int, str]:
    """Each geom's owner: its finger ("thumb", ...), "palm", or its body's name (the tower)."""
    return {g: _finger(m, int(m.geom_bodyid[g])) or m.body(int(m.geom_bodyid[g])).name for g in range(m.ngeom)}


def cube_wrench_by_owner(
    m: mujoco.MjModel, d: mujoco.MjData, owner: dict[int, str]
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The contact force (N, world) on the cube and its torque about the cube's centre (N m), summed
    per owner of the touching geom, at ``d``'s current contacts."""
    cube, centre = m.geom("cube").id, d.xpos[m.body("cube").id]
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    f6 = np.zeros(6)
    for k in range(d.ncon):
        con = d.contact[k]
        if cube not in (con.geom1, con.geom2):
            continue
        mujoco.mj_contactForce(m, d, k, f6)
        force = con.frame.reshape(3, 3).T @ f6[:3]  # on geom2, by geom1, in the world frame
        if con.geom1 == cube:
            force = -force
        other = owner[con.geom2 if con.geom1 == cube else con.geom1]
        f, t = out.get(other, (np.zeros(3), np.zeros(3)))
        out[other] = (f + force, t + np.cross(con.pos - centre, force))
    return out


def measure(policy_dir: str, trials: int, seconds: float, seed: int, cube: float, speed: float) -> dict:
    policy = load_policy(policy_dir)
    env = OrcaVecEnv(trial_sim_config(cube, trials, seconds, seed, speed, nthread=1))
    owner = owners(env.sim.model)
    torque: dict[str, float] = {}
    touch: dict[str, int] = {}
    groups, frames = env.get_observations(), 0
    for _ in tqdm(range(env.sim.max_steps), desc=f"gait {speed:+g} rad/s", unit="step"):
        groups, *_ = env.step(torch.as_tensor(policy.act(groups, env.raw)))
        for i in range(trials):
            m, d = env.sim.batch.get_model(i), copy.copy(env.sim.batch.get_data(i))
            mujoco.mj_forward(m, d)
            for name, (_, t) in cube_wrench_by_owner(m, d, owner).items():
                torque[name] = torque.get(name, 0.0) + float(t[2]) * np.sign(speed)
                touch[name] = touch.get(name, 0) + 1
            frames += 1
    order = sorted(torque, key=lambda n: -torque[n])
    return {
        "policy": policy_dir,
        "cube_mm": cube,
        "speed": speed,
        "frames": frames,
        "torque_along_command_mNm": {n: round(1000.0 * torque[n] / frames, 3) for n in order},
        "contact_pct": {n: round(100.0 * touch[n] / frames, 1) for n in order},
    }


def main() -> None:
    p = gait_parser(__doc__, seconds=15.0)
    a = p.parse_args()
    torch.set_num_threads(1)
    rows = [measure(a.policy, a.trials, a.seconds, a.seed, c, s) for c in a.cube for s in a.speeds]
    for r in rows:
        print(f"{r['policy']} {r['speed']:+.1f} rad/s, {r['cube_mm']:g} mm, {r['frames']} frames:")
        for n, t in r["torque_along_command_mNm"].items():
            print(f"  {n:12s} {t:+8.2f} mN m along the command, touching {r['contact_pct'][n]:5.1f}% of frames")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
