"""Can the teacher recover from the states a student leads the cube into? (issue 14: why DAgger
loses -z.)

DAgger labels the student's states with the teacher's actions. Those labels teach a gait only if
the teacher, put in those states, turns the cube from there. This runs each trial of an
evaluation cell three ways on the same trial seeds (the same cube, randomization and pushes) and
counts the rotation metrics only after ``--switch`` seconds:

- ``takeover``: the student (``--first``) acts until the switch, the teacher (``--then``) after;
- ``teacher``: the teacher acts throughout (the window a teacher reaches from its own states);
- ``student``: the student acts throughout.

In the takeover arm both policies see every observation from the trial's start (a teacher with a
history, such as a PT policy, has it current at the switch); the other two arms run one policy.
``takeover`` close to ``teacher``: the labels at the student's states lead back to the gait. ``takeover`` close to
``student``: the teacher too is stuck there, and DAgger teaches the stall. Paired over the trial
seeds (Wilcoxon signed-rank, rank-biserial r).

    python scripts/takeover.py --first outputs/distill/pt_joint/students/round2/checkpoints/last/pretrained_model \\
        --then policies/teacher --cube 55 --direction=-z --json reports/takeover/round2_55_neg.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from orca_lerobot.constants import CONTROL_DT  # noqa: E402
from orca_lerobot.eval.conditions import sim_config  # noqa: E402
from orca_lerobot.eval.stats import bootstrap_ci, compare_paired  # noqa: E402
from orca_lerobot.protocol import DIRECTIONS, PROTOCOL  # noqa: E402
from orca_lerobot.rollout.load import PolicyLoadError, load_policy  # noqa: E402
from orca_lerobot.rollout.trials import check_actions, check_groups  # noqa: E402
from orca_lerobot.rollout.vecenv import OrcaVecEnv  # noqa: E402
from orca_lerobot.sim.metrics import strict_json  # noqa: E402

METRICS = ("rpm", "dc", "omega_z", "cube_x_mm")
STALL_RPM = 1.0  # a trial under this over the window is stalled
ARMS = ("takeover", "teacher", "student")


def run_arm(first, then, protocol, switch_step: int, executed: str, progress: bool) -> dict[str, np.ndarray]:
    """One arm: ``executed`` picks whose action the hand gets (``takeover``: ``first`` before
    ``switch_step``, ``then`` after, both acting every step). The metrics restart at the switch;
    ``cube_x_mm`` is the cube's mean x offset from p* over the window (> 0: toward the fingertips,
    < 0: toward the wrist), where a stalled cube lies."""
    env = OrcaVecEnv(sim_config(protocol))
    for p in (first, then):
        check_groups(p, env.raw, "policy")
        p.reset()
    groups = env.get_observations()
    sim = env.sim
    everyone, offset = np.arange(env.num_envs), np.zeros(env.num_envs)
    for step in tqdm(range(env.sim.max_steps), desc=executed, unit="step", disable=not progress, leave=False):
        if step == switch_step:
            sim.metrics.reset(everyone)
        a_first = check_actions(first.act(groups, env.raw), step, "--first") if executed != "teacher" else None
        a_then = check_actions(then.act(groups, env.raw), step, "--then") if executed != "student" else None
        use_then = executed == "teacher" or (executed == "takeover" and step >= switch_step)
        groups, _, _, _ = env.step(torch.as_tensor(a_then if use_then else a_first))
        if step >= switch_step:
            offset += sim.qpos[:, sim.cube_q.start] - sim.target[:, 0]
    out = {k: v for k, v in sim.metrics.summary().items() if k in METRICS}
    out["cube_x_mm"] = 1000.0 * offset / (sim.max_steps - switch_step)
    return out


def summarize(arms: dict[str, dict[str, np.ndarray]]) -> dict:
    out = {"arms": {}, "paired": {}}
    for arm, metrics in arms.items():
        out["arms"][arm] = {
            k: {**bootstrap_ci(v).to_json(), "per_trial": v.round(4).tolist()} for k, v in metrics.items()
        }
    for other in ("teacher", "student"):
        out["paired"][f"takeover - {other}"] = {
            k: compare_paired(arms["takeover"][k], arms[other][k]).to_json() for k in METRICS
        }
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--first", required=True, help="the policy that acts until the switch (a student)")
    p.add_argument("--then", required=True, help="the policy that acts after it (the teacher)")
    p.add_argument("--cube", type=float, default=PROTOCOL.cube_size_mm, help="cube size, mm")
    p.add_argument("--speed", type=float, default=PROTOCOL.speed, help="|omega*|, rad/s")
    p.add_argument("--direction", default=PROTOCOL.direction, choices=list(DIRECTIONS))
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=40.0, help="trial length, s")
    p.add_argument("--switch", type=float, default=10.0, help="seconds before the teacher takes over")
    p.add_argument("--seed", type=int, default=PROTOCOL.seed)
    p.add_argument("--json", help="write the result here")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if not 0 < args.switch < args.seconds:
        p.error(f"--switch must be inside the trial (0, {args.seconds}) s, got {args.switch}")
    protocol = dataclasses.replace(
        PROTOCOL,
        cube_size_mm=args.cube,
        speed=args.speed,
        direction=args.direction,
        trials=args.trials,
        seconds=args.seconds,
        seed=args.seed,
    )
    torch.set_num_threads(1)
    try:
        first, then = load_policy(args.first), load_policy(args.then)
    except PolicyLoadError as exc:
        p.error(str(exc))
    switch_step = int(round(args.switch / CONTROL_DT))
    arms = {arm: run_arm(first, then, protocol, switch_step, arm, not args.no_progress) for arm in ARMS}
    result = summarize(arms)
    result["config"] = {**vars(args), "switch_step": switch_step}
    window = args.seconds - args.switch
    cell = f"{args.cube:g} mm {args.direction} at {args.speed} rad/s, {args.trials} trials"
    print(f"{cell}, the {window:g} s after {args.switch:g} s:")
    for arm in ARMS:
        r = result["arms"][arm]
        rpm = f"{r['rpm']['mean']:6.2f} [{r['rpm']['lo']:.2f}, {r['rpm']['hi']:.2f}]"
        stalled = np.asarray(r["rpm"]["per_trial"]) < STALL_RPM
        x = np.asarray(r["cube_x_mm"]["per_trial"])
        where = f"cube x {x[stalled].mean():+.0f} mm" if stalled.any() else "none"
        turning = f"{x[~stalled].mean():+.0f} mm" if (~stalled).any() else "none"
        print(
            f"  {arm:9s} RPM {rpm}  drops {r['dc']['mean']:.2f}  stalled {stalled.sum()} ({where}; turning {turning})"
        )
    for name, c in result["paired"].items():
        print(f"  {name}: RPM {c['rpm']['diff']['mean']:+.2f}, p = {c['rpm']['p']:.2g}, r = {c['rpm']['effect_r']}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(strict_json(result), indent=1) + "\n")


if __name__ == "__main__":
    main()
