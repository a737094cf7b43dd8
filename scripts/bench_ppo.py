"""PPO iteration time of the teacher, fp32 against bf16 autocast, one run, one JSON (``make bench``).

Two runners of the shipped teacher config (256 envs, one core: sim and torch one thread each) take
turns in this process, a few iterations each, so that both see the same machine. rsl_rl times each
iteration's rollout ("collect") and update ("learn"); the ratios are bf16 over fp32.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

import draccus
import torch

from orca_lerobot.bf16 import native_bf16
from orca_lerobot.teacher.config import TrainConfig
from orca_lerobot.teacher.train import TeacherRunner, make_env


def runner(run_dir: Path, bf16: bool) -> tuple[TeacherRunner, list[tuple[float, float]]]:
    """A TeacherRunner of configs/teacher.yaml that records each iteration's (collect, learn) seconds."""
    cfg = draccus.parse(
        TrainConfig,
        config_path="configs/teacher.yaml",
        args=[
            f"--run_dir={run_dir}",
            f"--ppo.use_mixed_precision={str(bf16).lower()}",
            "--eval_interval=1000000",
            "--checkpoint_minutes=1000000",
        ],
    )
    r = TeacherRunner(make_env(cfg), cfg)
    times: list[tuple[float, float]] = []
    after = r.logger.on_iteration

    def record(it: int, collect: float, learn: float, std: float) -> None:
        times.append((collect, learn))
        after(it, collect, learn, std)

    r.logger.on_iteration = record
    return r, times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=8, help="per runner and round")
    ap.add_argument("--out", default="reports/bench_ppo.json")
    args = ap.parse_args()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        runs = {name: runner(Path(tmp) / name, name == "bf16") for name in ("fp32", "bf16")}
        for _ in range(args.rounds):
            for r, _times in runs.values():
                r.learn(num_learning_iterations=args.iterations)
    r0 = runs["fp32"][0]
    samples = r0.train_cfg.ppo.num_steps_per_env * r0.env.num_envs
    out: dict[str, float | int | str] = {
        "envs": r0.env.num_envs,
        "threads": 1,
        "iterations_each": args.rounds * args.iterations,
        "cpu_native_bf16": native_bf16("cpu"),  # without it the "bf16" runner trains in fp32 too
    }
    for name, (_r, times) in runs.items():
        body = times[1:]  # the first iteration is torch's warm-up
        collect = statistics.median(c for c, _ in body)
        learn = statistics.median(ln for _, ln in body)
        out[f"{name}_collect_s"] = round(collect, 3)
        out[f"{name}_learn_s"] = round(learn, 3)
        out[f"{name}_learn_fraction"] = round(learn / (collect + learn), 3)
        out[f"{name}_env_steps_per_s"] = round(samples / (collect + learn))
    out["learn_time_ratio_bf16_over_fp32"] = round(out["bf16_learn_s"] / out["fp32_learn_s"], 3)
    out["iteration_time_ratio_bf16_over_fp32"] = round(
        (out["bf16_collect_s"] + out["bf16_learn_s"]) / (out["fp32_collect_s"] + out["fp32_learn_s"]), 3
    )
    out["target"] = "learning <= 40% of wall time (teacher issue)"
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
