"""Write the reproduction report: Tables I-III, reconstruction and joint tracking, ours beside the paper's.

``--mode full`` (``make report``) reads the trained policies from ``policies/<name>`` (names:
``orca_lerobot.eval.tables.POLICY_SPECS``) and runs the paper's budgets: 3 trials x 60 s per cell,
32 envs for reconstruction.  ``--mode quick`` (``make report-quick``) runs the same code at tiny
budgets into ``reports/quick/``; a policy missing from ``policies/`` is replaced by a throwaway
one made in a temporary folder (random-init PPO actors; 10-step PT students trained with
``train-pt`` on a few simulated episodes), so its numbers test the pipeline and mean nothing.
In full mode a missing policy is a "not trained" row.  Every comparison sentence is computed
from the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import tempfile
import time
from contextlib import contextmanager
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from orca_lerobot.eval import paper, reconstruction, tables, tracking  # noqa: E402
from orca_lerobot.protocol import PROTOCOL

BUDGETS = {
    "full": {
        "trials": paper.TRIALS,
        "seconds": paper.TRIAL_SECONDS,
        "recon_envs": paper.RECON_ENVS,
        "recon_seconds": 20.0,
        "tracking_envs": 2,
        "tracking_seconds": 20.0,
    },
    "quick": {
        "trials": 2,
        "seconds": 2.0,
        "recon_envs": 4,
        "recon_seconds": 2.0,
        "tracking_envs": 1,
        "tracking_seconds": 2.0,
    },
}
QUICK_PT_FLAGS = [  # a tiny network: the quick report tests plumbing, not learning
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_encoder_layers=1",
    "--policy.lstm_layers=1",
]
PACKAGES = ("lerobot", "mujoco", "torch", "rsl-rl-lib", "numpy", "scipy", "matplotlib")


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mode", choices=tuple(BUDGETS), default="quick")
    p.add_argument("--policies", default="policies", help="folder holding policies/<name> (see POLICY_SPECS)")
    p.add_argument("--out", help="report folder (default: reports/ in full mode, reports/quick/ in quick mode)")
    p.add_argument("--seed", type=int, default=0, help="trial i / env i is seeded seed + i")
    p.add_argument("--speed", type=float, default=PROTOCOL.speed, help="|omega*| in rad/s")
    p.add_argument("--tracking-policy", help="policy name or folder that drives the tracking study (default: sweep)")
    p.add_argument("--recon-driver", help="policy name or folder that drives the reconstruction rollout")
    for key, value in BUDGETS["full"].items():
        p.add_argument(f"--{key.replace('_', '-')}", type=type(value), help=f"override the mode's {key}")
    p.add_argument("--no-progress", action="store_true")
    return p.parse_args(argv)


@contextmanager
def timed(timings: dict[str, float], part: str):
    t0 = time.perf_counter()
    yield
    timings[part] = round(time.perf_counter() - t0, 2)


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


# ---------------------------------------------------------------------------------------------- quick policies
def random_ppo(actor: str, out: Path, seed: int) -> Path:
    """A freshly initialized PPO actor with the paper's architecture, as a shipped policy folder."""
    from orca_lerobot.teacher.policy import export_random_actor

    return export_random_actor(out, actor, seed, note="quick report: random init")


def quick_dataset(teacher: Path, root: Path, seed: int) -> str:
    from orca_lerobot.rollout.collect import collect_short

    return collect_short(teacher, root, "local/quick_report", episodes=4, episode_seconds=2.0, num_envs=4, seed=seed)[
        "root"
    ]


def quick_pt(name: str, dataset: str, out: Path, seed: int) -> Path:
    from orca_lerobot.student.train import main as train_pt

    train_pt(
        [
            *tables.pt_train_flags(name),
            *QUICK_PT_FLAGS,
            "--dataset.repo_id=local/quick_report",
            f"--dataset.root={dataset}",
            "--steps=10",
            "--batch_size=16",
            f"--output_dir={out}",
            "--policy.device=cpu",
            "--wandb.enable=false",
            "--log_freq=10",
            "--save_freq=10",
            f"--seed={seed}",
        ]
    )
    return out / "checkpoints" / "last" / "pretrained_model"


def fill_missing(folders: dict[str, Path], tmp: Path, seed: int) -> list[str]:
    """Quick mode: make a throwaway policy for every missing name; returns the names it made."""
    missing = [n for n, p in folders.items() if tables.resolve_policy(p) is None]
    ppo = [n for n in missing if tables.POLICY_SPECS[n]["kind"] == "ppo"]
    for name in ppo:
        folders[name] = random_ppo(tables.POLICY_SPECS[name]["actor"], tmp / name, seed)
    pts = [n for n in missing if tables.POLICY_SPECS[n]["kind"] == "pt"]
    if pts:
        dataset = quick_dataset(folders["teacher"], tmp / "dataset", seed)
        for name in pts:
            folders[name] = quick_pt(name, dataset, tmp / "train" / name, seed)
    return missing


# ---------------------------------------------------------------------------------------------- report
def pick(arg: str | None, folders: dict[str, Path]) -> Path | None:
    if arg is None:
        return None
    return tables.resolve_policy(folders.get(arg, Path(arg))) or Path(arg)


def policy_section(folders: dict[str, Path], made: list[str], root: Path) -> list[str]:
    lines = ["| Name | What | Folder | Status |", "|---|---|---|---|"]
    for name, spec in tables.POLICY_SPECS.items():
        what = f"PPO, actor {spec['actor']}" if spec["kind"] == "ppo" else " ".join(tables.pt_train_flags(name)[1:])
        found = tables.resolve_policy(folders[name])
        status = "throwaway (quick mode)" if name in made else "found" if found else "not trained"
        lines.append(f"| `{name}` | {what} | `{root / name}` | {status} |")
    return lines


def table_section(title: str, result: dict, describe, cube_titles: bool = True) -> list[str]:
    lines = [f"## {title}", ""]
    for cube, md in result["markdown"].items():
        if cube_titles:
            lines += [f"**{cube} mm cube**", ""]
        lines += [md, ""]
    lines += [f"- {s}" for s in describe(result)] or ["- No row has both our number and the paper's yet."]
    return [*lines, ""]


def commands_section(args: argparse.Namespace, budget: dict) -> list[str]:
    evaluate = (
        f"orca-lerobot evaluate --policy {Path(args.policies) / 'pt_joint'} --cube 55 --trials {budget['trials']} "
        f"--seconds {budget['seconds']:g} --seed {args.seed} --speed {args.speed:g}"
    )
    return [
        "## Commands, seeds, versions",
        "",
        "```bash",
        f"{Path(sys.executable).name} scripts/make_report.py {shlex.join(args.argv)}   # this report",
        "make report         # full: policies/<name>, 3 trials x 60 s, 32 envs",
        "make report-quick   # quick: tiny budgets, throwaway policies where policies/ lacks them",
        f"{evaluate}   # one cell of Table I",
        "orca-lerobot train-pt " + " ".join(tables.pt_train_flags("pt_motor_lstm")) + " --dataset.root=...  # e.g.",
        "```",
        "",
        f"- Trials: {budget['trials']} × {budget['seconds']:g} s per cell, trial i seeded {args.seed} + i, "
        f"command +{args.speed:g} rad/s about z, domain randomization and sensor models on, trial mode "
        "(a drop re-places the cube and the trial goes on), physics and torch on one thread.",
        f"- Reconstruction: {budget['recon_envs']} envs × {budget['recon_seconds']:g} s on the 55 mm cube, "
        f"env i seeded {args.seed} + i.  Tracking: {budget['tracking_envs']} env(s) × "
        f"{budget['tracking_seconds']:g} s per condition, seed {args.seed}.",
    ]


def write_readme(out: Path, args, budget, folders, made, parts, timings) -> Path:
    t1, t2, t3, rec, trk = (parts.get(k) for k in ("table_i", "table_ii", "table_iii", "recon", "tracking"))
    lines = [
        f"# Reproduction report ({args.mode} mode)",
        "",
        f"Generated {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')} by `scripts/make_report.py`.  "
        "Each table shows **ours, simulation** (MuJoCo, this project) above **paper, real hand** (the paper's "
        "ORCA hand, Tables I-III); the reconstruction numbers of the paper are its own simulation results. "
        "Simulation and the real hand are different worlds: what is comparable is the ordering of the "
        "policies, not the values.",
        "",
    ]
    if made:
        lines += [
            f"> **Quick mode: {len(made)} policies are throwaway** (random PPO actors, 10-step tiny PT students). "
            "Their numbers check that the pipeline runs and mean nothing about the method.",
            "",
        ]
    lines += ["## Policies", "", *policy_section(folders, made, Path(args.policies)), ""]
    lines += table_section("Table I: PT vs PPO baselines", t1, tables.describe_table_i)
    lines += table_section("Table II: observation window and sensor feedback (55 mm)", t2, tables.describe_table_ii)
    lines += table_section(
        "Table III: encoder and reconstruction loss (motor, T=10, 55 mm)", t3, tables.describe_table_iii
    )
    lines += ["## Object and joint-state reconstruction (simulation)", ""]
    if rec is None:
        lines += [
            "Not run: none of the reconstruction students (" + ", ".join(tables.RECON_MODELS.values()) + ") "
            "is trained.",
            "",
        ]
    else:
        lines += [
            f"{rec['envs']} envs × {rec['seconds']:g} s, {rec['cube_mm']} mm cube; driven by {rec['driver']} "
            f"(drops per env: {rec['driver_drops']['mean']:.2f}); every model reads the same observations, so the "
            "tests are paired by env and state.",
            "",
            rec["markdown"],
            "",
            f"![object position, env {rec['plot_env']}](recon_xyz.png)",
            "",
            "![RMSE bars](recon_bar.png)",
            "",
            "![joint-state RMSE heatmap](joint_heatmap.png)",
            "",
        ]
    lines += [
        "## Joint command vs actual position (simulation)",
        "",
        f"Driver: {trk['driver']}; {trk['envs']} env(s) × {trk['seconds']:g} s per condition.",
        "",
        trk["markdown"],
        "",
        "![joint sensor](tracking_joint_pos.png)",
        "",
        "![motor estimate](tracking_motor_pos.png)",
        "",
    ]
    lines += commands_section(args, budget)
    lines += ["- Versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()) + "."]
    lines += ["- Wall time (s): " + ", ".join(f"{k} {v:g}" for k, v in timings.items()) + ".", ""]
    path = out / "README.md"
    path.write_text("\n".join(lines))
    return path


def _jsonable(parts: dict) -> dict:
    out = {}
    for k, v in parts.items():
        if v is None:
            out[k] = None
        elif "ours" in v:
            out[k] = {"ours": {str(c): rows for c, rows in v["ours"].items()}, "folders": v["folders"]}
        else:
            out[k] = {kk: vv for kk, vv in v.items() if kk != "markdown"}
    return out


def main(argv: list[str] | None = None) -> Path:
    import torch

    args = parse(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    budget = {k: getattr(args, k) if getattr(args, k) is not None else v for k, v in BUDGETS[args.mode].items()}
    out = Path(args.out or ("reports" if args.mode == "full" else "reports/quick"))
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    progress = not args.no_progress
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="orca_report_") as tmp:
        folders = tables.policy_folders(args.policies)
        made: list[str] = []
        if args.mode == "quick":
            with timed(timings, "quick policies"):
                made = fill_missing(folders, Path(tmp), args.seed)
        ev = tables.Evaluator(tables.EvalBudget(budget["trials"], budget["seconds"], args.seed, args.speed), progress)
        parts: dict = {}
        with timed(timings, "Table I"):
            parts["table_i"] = tables.table_i(folders, ev)
        with timed(timings, "Table II"):
            parts["table_ii"] = tables.table_ii(folders, ev)
        with timed(timings, "Table III"):
            parts["table_iii"] = tables.table_iii(folders, ev)
        recon = {k: tables.resolve_policy(folders[n]) for k, n in tables.RECON_MODELS.items()}
        recon = {k: v for k, v in recon.items() if v is not None}
        with timed(timings, "reconstruction"):
            parts["recon"] = (
                reconstruction.evaluate(
                    recon,
                    out,
                    budget["recon_envs"],
                    budget["recon_seconds"],
                    tables.ABLATION_CUBE,
                    args.seed,
                    args.speed,
                    pick(args.recon_driver, folders),
                    progress,
                )
                if recon
                else None
            )
        with timed(timings, "tracking"):
            parts["tracking"] = tracking.evaluate(
                out,
                pick(args.tracking_policy, folders),
                budget["tracking_envs"],
                budget["tracking_seconds"],
                args.seed,
                args.speed,
                progress,
            )
        timings["total"] = round(time.perf_counter() - t_all, 2)
        readme = write_readme(out, args, budget, folders, made, parts, timings)
        results = {"mode": args.mode, "budget": budget, "seed": args.seed, "speed": args.speed, **_jsonable(parts)}
        results.update({"throwaway_policies": made, "versions": versions(), "wall_s": timings})
        (out / "results.json").write_text(json.dumps(results, indent=2, default=str) + "\n")
    print(f"report: {readme}")
    return readme


if __name__ == "__main__":
    main()
