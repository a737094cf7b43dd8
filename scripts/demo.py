"""The main job on the embedded default (``make demo``): the whole method, small, in simulation.

1. collect a dataset with the shipped teacher (``policies/teacher``), LeRobot v3, under ``outputs/``;
2. train PT-Joint on it with LeRobot's training step (``orca-lerobot train-pt``), starting from
   the shipped ``policies/pt_joint`` when it exists (said in the report), else from scratch;
3. evaluate it beside the teacher and the Proprio-PPO baseline with the paper's metrics;
4. write a short report (table + plot) and say where everything is and what to run next.

No hardware, no network.  ``--tiny`` runs the same path at test scale.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

from orca_lerobot.eval import filmstrip  # noqa: E402


@dataclasses.dataclass
class DemoConfig:
    out: Path = Path("outputs/demo")
    teacher: Path = Path("policies/teacher")
    baseline: Path = Path("policies/proprio_ppo")
    pt_init: Path = Path("policies/pt_joint")
    episodes: int = 32
    episode_seconds: float = 32.0
    num_envs: int = 32
    train_steps: int = 300
    batch_size: int = 256
    trials: int = 3
    trial_seconds: float = 60.0
    seed: int = 0


def tiny(cfg: DemoConfig) -> DemoConfig:
    return dataclasses.replace(
        cfg, episodes=4, episode_seconds=2.0, num_envs=4, train_steps=3, batch_size=16, trials=2, trial_seconds=1.0
    )


def collect_dataset(cfg: DemoConfig) -> dict:
    from orca_lerobot.rollout.collect import collect_short
    from orca_lerobot.sim.task import CommandConfig

    # the cell the demo evaluates: commands about +z (0.5-1.5 rad/s), as the paper's protocol
    return collect_short(
        cfg.teacher,
        cfg.out / "dataset",
        "local/demo_teacher",
        episodes=cfg.episodes,
        episode_seconds=cfg.episode_seconds,
        num_envs=cfg.num_envs,
        seed=cfg.seed,
        nthread=0,
        overwrite=True,
        command=CommandConfig(random_sign=False, direction=1),
    )


def train_student(cfg: DemoConfig) -> tuple[Path, str]:
    import torch

    from orca_lerobot.student.train import last_pretrained
    from orca_lerobot.student.train import main as train_pt

    torch.set_num_threads(len(os.sched_getaffinity(0)))  # collection left it at one
    run = cfg.out / "pt_joint"
    shutil.rmtree(run, ignore_errors=True)
    start = f"--policy.path={cfg.pt_init}" if (cfg.pt_init / "config.json").exists() else "--policy.type=pt"
    args = [
        start,
        "--dataset.repo_id=local/demo_teacher",
        f"--dataset.root={cfg.out / 'dataset'}",
        f"--steps={cfg.train_steps}",
        f"--batch_size={cfg.batch_size}",
        f"--output_dir={run}",
        "--policy.device=cpu",
        "--wandb.enable=false",
        f"--save_freq={cfg.train_steps}",
        f"--log_freq={max(1, cfg.train_steps // 30)}",
        "--policy.optimizer_lr=1e-5",  # the paper's lr: a fine-tune of the shipped student on 32 episodes
        "--policy.use_amp=true",  # bf16 autocast (AMX), as configs/pt/budgets/cpu.yaml
        f"--seed={cfg.seed}",
    ]
    train_pt(args)
    origin = f"fine-tuned from the shipped {cfg.pt_init}" if start.startswith("--policy.path") else "from scratch"
    return last_pretrained(run), origin


def evaluate_all(cfg: DemoConfig, student: Path) -> dict[str, dict]:
    from orca_lerobot.eval.evaluate import evaluate_policy
    from orca_lerobot.protocol import EvalProtocol

    rows = {"PT-Joint (this demo)": student, "Teacher (privileged)": cfg.teacher, "Proprio-PPO": cfg.baseline}
    out = {}
    for name, path in rows.items():
        if not (Path(path) / "config.json").exists():
            out[name] = None
            continue
        out[name] = evaluate_policy(
            path, EvalProtocol(trials=cfg.trials, seconds=cfg.trial_seconds, seed=cfg.seed + 1000), progress=True
        )
    return out


def plot(results: dict[str, dict], curve: Path, png: Path) -> None:
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    names = [n for n, r in results.items() if r]
    a.bar(
        names,
        [results[n]["rpm"]["mean"] for n in names],
        yerr=[results[n]["rpm"]["std"] for n in names],
        color=["tab:orange", "tab:gray", "tab:blue"][: len(names)],
    )
    a.set_ylabel("RPM (simulation, 55 mm, +1.5 rad/s)")
    a.tick_params(axis="x", labelrotation=15)
    rows = list(csv.DictReader(curve.open()))
    b.plot([int(r["step"]) for r in rows], [float(r["loss"]) for r in rows], label="total")
    b.plot([int(r["step"]) for r in rows], [float(r["loss_bc"]) for r in rows], label="behaviour cloning")
    b.set_xlabel("training step")
    b.set_ylabel("loss")
    b.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def pictures(cfg: DemoConfig, student: Path) -> dict:
    """PT-Joint turning the cube, rendered offscreen in the training world and the reality proxy
    (a filmstrip PNG and a GIF each); {"error": why} where no OpenGL backend works."""
    from orca_lerobot.eval.filmstrip import pictures as render

    return render(str(student), str(cfg.out), seconds=min(12.0, cfg.trial_seconds))


def report(cfg: DemoConfig, data: dict, origin: str, results: dict, seconds: dict, pics: dict | None = None) -> Path:
    from orca_lerobot.rollout.trials import mean_pm_std

    def cell(r: dict | None, k: str) -> str:
        return "not shipped" if r is None else mean_pm_std(r, k)

    lines = [
        "# orca-lerobot demo (simulation)",
        "",
        f"Dataset: {data['episodes']} teacher episodes, {data['frames']} frames at {data['frames_per_s']} frames/s "
        f"(`{data['root']}`).",
        f"PT-Joint: {cfg.train_steps} steps of batch {cfg.batch_size}, {origin}.",
        f"Evaluation: {cfg.trials} trials × {cfg.trial_seconds:g} s, 55 mm cube, +1.5 rad/s about z, "
        f"domain randomization on, seed {cfg.seed + 1000}. All numbers are simulation.",
        "",
        "| policy | RPM | RA (%) | DFSR (%) | DC |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        lines.append(f"| {name} | {cell(r, 'rpm')} | {cell(r, 'ra')} | {cell(r, 'dfsr')} | {cell(r, 'dc')} |")
    lines += [
        "",
        "![demo](demo.png)",
        "",
        *filmstrip.markdown_lines(pics or {}),
        "Wall time: " + ", ".join(f"{k} {v:.0f} s" for k, v in seconds.items()),
    ]
    path = cfg.out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def run(cfg: DemoConfig) -> Path:
    cfg.out.mkdir(parents=True, exist_ok=True)
    seconds = {}
    t = time.perf_counter()
    data = collect_dataset(cfg)
    seconds["collect"] = time.perf_counter() - t
    t = time.perf_counter()
    student, origin = train_student(cfg)
    seconds["train"] = time.perf_counter() - t
    t = time.perf_counter()
    results = evaluate_all(cfg, student)
    seconds["evaluate"] = time.perf_counter() - t
    from orca_lerobot.sim.metrics import strict_json

    (cfg.out / "results.json").write_text(json.dumps(strict_json(results), indent=2, allow_nan=False) + "\n")
    plot(results, cfg.out / "pt_joint" / "loss_curve.csv", cfg.out / "demo.png")
    t = time.perf_counter()
    pics = pictures(cfg, student)
    seconds["pictures"] = time.perf_counter() - t
    path = report(cfg, data, origin, results, seconds, pics)
    print(f"\ndataset: {data['root']}\npolicy:  {student}\nreport:  {path}\n")
    print("next, with LeRobot's own commands:")
    print(
        f"  lerobot-train --policy.type=pt --dataset.repo_id=local/demo_teacher --dataset.root={data['root']} "
        "--batch_size=256 --steps=6000 --policy.device=cpu --output_dir=outputs/train/pt_joint"
    )
    print(
        f"  lerobot-eval --policy.path={student} --env.type=orca_cube --eval.n_episodes=3 --eval.batch_size=3 "
        "--policy.device=cpu"
    )
    print(
        f"  lerobot-rollout --robot.type=orca_twin --policy.path={student} --strategy.type=base --duration=20 --fps=20"
    )
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tiny", action="store_true", help="test scale")
    ap.add_argument("--out", type=Path, default=DemoConfig.out)
    ap.add_argument("--teacher", type=Path, default=DemoConfig.teacher)
    args = ap.parse_args()
    cfg = DemoConfig(out=args.out, teacher=args.teacher)
    run(tiny(cfg) if args.tiny else cfg)


if __name__ == "__main__":
    main()
