"""Train every PT variant (``configs/pt/<name>.yaml``) over training seeds with ``orca-lerobot train-pt``.

Each variant file is the single definition of a student of Tables I-III; this script runs
``train-pt --config_path=configs/pt/<name>.yaml`` with the CPU budget of ``--budget``
(``configs/pt/budgets/cpu.yaml``: steps, batch, lr, bf16, as flags on top of the file), one
subprocess per (variant, seed), into ``outputs/train/<name>_s<seed>`` (its log beside it,
``outputs/train/<name>_s<seed>.log``).  The seed-0 run of every name is shipped (``ship-policy``:
the folder, its loss plot, the evaluation and its model card): the ``--ship`` names (PT-Joint and
PT-Motor, what the demo and the README's numbers need) to ``policies/<name>``, the ablations to
``outputs/students/<name>`` (``--students``, out of git), where ``make report`` finds them; their
evaluation records are committed under ``reports/evals/<name>/``, so the report reads them when the
weights are not here. Other seeds stay in ``outputs/train/`` (the report's intervals use them).

A shipped name (``policies/<name>/model.safetensors``) trained on the same dataset (the content
fingerprint train-pt recorded in its ``dataset.json``) is not retrained unless ``--overwrite``; one
trained on another dataset, or before train-pt recorded it, is refused (``--overwrite`` replaces it); a
run that this script started with the same train-pt arguments (the first line of its log) is reused
if it finished and started again if it was killed, so a killed ``make distill`` resumes; any other
non-empty run folder is refused before any work.  ``--overwrite`` removes only
folders this script or train-pt wrote.  Any other ``--key=value`` is passed to train-pt as is
(e.g. ``--policy.use_amp=false``); ``--dry-run`` prints the plan and the commands and trains nothing.

    python scripts/train_students.py                                   # every variant, seed 0 (make students)
    python scripts/train_students.py --names pt_joint pt_motor --seeds 0 1 2 --steps 3000
    python scripts/train_students.py --seeds 0 1 2 --dry-run
    python scripts/train_students.py --exclude pt_joint --seeds 0 1 2  # pt_joint trained elsewhere
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

from orca_lerobot.data.fingerprint import dataset_fingerprint, read_training_data  # noqa: E402
from orca_lerobot.protocol import PROTOCOL  # noqa: E402
from orca_lerobot.student.train import is_finished  # noqa: E402
from orca_lerobot.student.variants import (  # noqa: E402
    CONFIG_DIR,
    CPU_BUDGET,
    SHIPPED,
    budget_flags,
    dataset_of,
    read_budget,
    read_variant,
    variant_files,
)

PT_NAMES = list(variant_files())


def _rel(path: Path) -> str:
    """Relative to the working directory where it lies inside it (``make students`` runs in the repo), so
    that the commands and their logs read the same on any checkout; absolute otherwise."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def parse(argv: list[str] | None) -> tuple[argparse.Namespace, list[str]]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--names", nargs="+", choices=PT_NAMES, default=PT_NAMES, metavar="NAME", help=", ".join(PT_NAMES))
    p.add_argument("--exclude", nargs="+", choices=PT_NAMES, default=[], metavar="NAME", help="names left out")
    p.add_argument("--seeds", nargs="+", type=int, default=[0], metavar="SEED", help="training seeds (default: 0)")
    p.add_argument("--budget", default=_rel(CPU_BUDGET), help="train-pt budget values, given as flags")
    p.add_argument("--dataset-root", help="default: each variant file's dataset.root")
    p.add_argument("--repo-id", help="default: each variant file's dataset.repo_id")
    p.add_argument("--steps", type=int, help="default: the budget's steps")
    p.add_argument("--batch-size", type=int, help="default: the budget's batch_size (per process)")
    p.add_argument("--lr", type=float, help="default: the budget's policy.optimizer_lr")
    p.add_argument("--train-root", default="outputs/train", help="train-pt output folders: <train-root>/<name>_s<seed>")
    p.add_argument("--policies", default="policies", help="shipped folders: <policies>/<name>")
    p.add_argument("--students", default="outputs/students", help="the ablations' folders: <students>/<name>")
    p.add_argument(
        "--ship", nargs="*", choices=PT_NAMES, default=list(SHIPPED), metavar="NAME", help="seed 0 of these ships"
    )
    p.add_argument("--trials", type=int, default=PROTOCOL.trials, help="evaluation trials per cube (ship-policy)")
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds, help="seconds per trial (ship-policy)")
    p.add_argument("--eval-seed", type=int, default=PROTOCOL.seed, help="evaluation seed (ship-policy)")
    p.add_argument("--overwrite", action="store_true", help="retrain and reship what exists")
    p.add_argument("--dry-run", action="store_true", help="print the plan and the train-pt commands, train nothing")
    args, extra = p.parse_known_args(argv)
    bad = [a for a in extra if not a.startswith("--")]
    if bad:
        p.error(f"unrecognized arguments: {' '.join(bad)}")
    args.names = [n for n in args.names if n not in args.exclude]
    if len(set(args.seeds)) != len(args.seeds):
        p.error(f"--seeds: a seed is given twice: {args.seeds}")
    try:
        args.budget_values = read_budget(args.budget)
    except ValueError as exc:
        p.error(str(exc))
    for key, value in {"steps": args.steps, "batch_size": args.batch_size, "policy.optimizer_lr": args.lr}.items():
        if value is not None:
            args.budget_values[key] = value
    return args, extra


def run_name(name: str, seed: int) -> str:
    return f"{name}_s{seed}"


def dataset(name: str, args: argparse.Namespace) -> tuple[str, str]:
    """(repo_id, root) a variant trains on: the flags, else its file's dataset block."""
    repo_id, root = dataset_of(CONFIG_DIR / f"{name}.yaml")
    repo_id, root = args.repo_id or repo_id, args.dataset_root or root
    if not (repo_id and root):
        raise SystemExit(
            f"train_students: {CONFIG_DIR / name}.yaml has no dataset.repo_id/root; pass --repo-id/--dataset-root"
        )
    return repo_id, root


def check_dataset(root: str | Path) -> None:
    root = Path(root)
    if not root.is_dir():
        raise SystemExit(
            f"train_students: dataset root {root} does not exist: collect it first "
            "(orca-lerobot distill --config configs/distill/pt_joint.yaml, or orca-lerobot collect) "
            "or pass --dataset-root"
        )
    if not (root / "meta" / "info.json").is_file():
        raise SystemExit(f"train_students: dataset root {root} has no meta/info.json: not a LeRobot dataset")


def train_args(name: str, seed: int, args: argparse.Namespace, extra: list[str]) -> list[str]:
    """The ``orca-lerobot train-pt`` arguments that make ``<train-root>/<name>_s<seed>``."""
    repo_id, root = dataset(name, args)
    return [
        f"--config_path={_rel(CONFIG_DIR / f'{name}.yaml')}",
        *budget_flags(args.budget_values),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        f"--seed={seed}",
        f"--output_dir={Path(args.train_root) / run_name(name, seed)}",
        f"--job_name={run_name(name, seed)}",
        *extra,
    ]


def train_command(name: str, seed: int, args: argparse.Namespace, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "orca_lerobot.cli", "train-pt", *train_args(name, seed, args, extra)]


def log_path(run: Path) -> Path:
    return run.parent / f"{run.name}.log"


def made_as_asked(run: Path, name: str, seed: int, args: argparse.Namespace, extra: list[str]) -> bool:
    """Whether ``run`` is a run that this script started with these train-pt arguments (its log's first line)."""
    log = log_path(run)
    if not log.is_file():
        return False
    with log.open() as f:
        first = f.readline().rstrip("\n")
    expected = train_args(name, seed, args, extra)
    prefix = len(train_command(name, seed, args, extra)) - len(expected)  # interpreter, -m, module, train-pt
    return shlex.split(first)[prefix:] == expected


def is_train_pt_run(run: Path) -> bool:
    """A folder train-pt wrote (its curve or its checkpoints), the only kind --overwrite removes."""
    return run.is_dir() and ((run / "loss_curve.csv").is_file() or (run / "checkpoints").is_dir())


def shipped_dataset(shipped: Path) -> str | None:
    """The dataset root a shipped policy was trained on (its train_config.json), None if it does not say."""
    cfg = shipped / "train_config.json"
    return json.loads(cfg.read_text()).get("dataset", {}).get("root") if cfg.is_file() else None


def shipped_on(shipped: Path, root: str) -> str | None:
    """Why a shipped policy is not the one this dataset would make (None: it is). train-pt records the
    dataset's content fingerprint beside the weights (``dataset.json``), so a dataset re-collected at
    the same root is told apart; with no dataset at ``root`` only the root can be compared."""
    was, trained, now = shipped_dataset(shipped), read_training_data(shipped), dataset_fingerprint(root)
    if now is None:
        return None if was in (None, str(root)) else f"{shipped} (trained on {was}, not {root})"
    if trained is None:
        return f"{shipped} (trained before train-pt recorded its dataset's fingerprint)"
    if trained.get("fingerprint") != now:
        return f"{shipped} (trained on {was} at fingerprint {trained.get('fingerprint')}, not {root} at {now})"
    return None


def ships(name: str, seed: int, args: argparse.Namespace) -> bool:
    """Seed 0 of every name ships (``destination``)."""
    return seed == 0


def destination(name: str, args: argparse.Namespace) -> Path:
    """Where seed 0 of ``name`` ships: policies/ for the --ship names, the students folder otherwise."""
    return Path(args.policies if name in args.ship else args.students) / name


def plan(args: argparse.Namespace, extra: list[str]) -> dict[tuple[str, int], str]:
    """{(name, seed): skip | reuse | train}; refuses (before any work) a folder it would have to overwrite."""
    todo, blocked = {}, []
    for name in args.names:
        for seed in args.seeds:
            run, shipped = Path(args.train_root) / run_name(name, seed), destination(name, args)
            busy = run.exists() and any(run.iterdir())
            if ships(name, seed, args) and (shipped / "model.safetensors").exists() and not args.overwrite:
                why = shipped_on(shipped, dataset(name, args)[1])
                if why is None:
                    todo[(name, seed)] = "skip"
                else:  # e.g. the behaviour-cloning students, with the DAgger dataset asked for
                    blocked.append(why)
            elif busy and not args.overwrite:
                if made_as_asked(run, name, seed, args, extra):  # finished: reused; killed: started again
                    todo[(name, seed)] = "reuse" if is_finished(run) else "train"
                else:
                    blocked.append(f"{run} (another run's folder, or other settings)")
            elif busy and not is_train_pt_run(run):
                blocked.append(f"{run} (not a train-pt output: --overwrite does not remove it)")
            else:
                todo[(name, seed)] = "train"
    if blocked:
        raise SystemExit(f"train_students: remove these yourself or pass --overwrite: {'; '.join(blocked)}")
    return todo


def train(name: str, seed: int, args: argparse.Namespace, extra: list[str]) -> Path:
    run = Path(args.train_root) / run_name(name, seed)
    if run.exists() and is_train_pt_run(run):  # plan() refused anything else
        shutil.rmtree(run)
    run.parent.mkdir(parents=True, exist_ok=True)
    log = log_path(run)
    cmd = train_command(name, seed, args, extra)
    with log.open("w") as f:
        f.write(shlex.join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    if r.returncode != 0:
        tail = "".join(log.read_text().splitlines(keepends=True)[-20:])
        raise RuntimeError(f"train-pt failed for {run.name} (exit {r.returncode}; log {log}):\n{tail}")
    return run


def run_summary(run: Path) -> dict:
    """Steps and final loss of an unshipped run, from its loss curve."""
    from orca_lerobot.ship.pt import read_curve

    rows = read_curve(run / "loss_curve.csv") if (run / "loss_curve.csv").is_file() else []
    return {"steps": int(rows[-1]["step"]) if rows else None, "loss": float(rows[-1]["loss"]) if rows else None}


def _num(x: float | None, fmt: str = ".2f") -> str:
    return "—" if x is None or not math.isfinite(x) else format(x, fmt)


def summary_table(rows: dict[str, dict]) -> str:
    cells = ("55mm_+z_1.5", "55mm_-z_1.5", "65mm_+z_1.5")
    lines = [
        "| run | status | steps | final loss | " + " | ".join(f"{c.replace('_', ' ')} RPM" for c in cells) + " |",
        "|---|---|---|---|" + "---|" * len(cells),
    ]
    for name, r in rows.items():
        rpm = [
            f"{_num(r.get(f'rpm_{c}'))} ± {_num(r.get(f'rpm_{c}_std'))}" if r.get(f"rpm_{c}") is not None else "—"
            for c in cells
        ]
        lines.append(
            f"| {name} | {r['status']} | {r.get('steps') or '—'} | {_num(r.get('loss'), '.4f')} | {' | '.join(rpm)} |"
        )
    return "\n".join(lines)


def dry_run(todo: dict[tuple[str, int], str], args: argparse.Namespace, extra: list[str]) -> int:
    for (name, seed), action in todo.items():
        where = f" -> {destination(name, args)}" if ships(name, seed, args) else ""
        print(f"# {run_name(name, seed)}: {action}{where}  ({read_variant(CONFIG_DIR / f'{name}.yaml')})")
        if action == "train":
            print(shlex.join(train_command(name, seed, args, extra)))
    return 0


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from orca_lerobot.ship.pt import shipped_summary
    from orca_lerobot.ship.run import ship

    args, extra = parse(argv)
    todo = plan(args, extra)
    if args.dry_run:
        return dry_run(todo, args, extra)
    for root in sorted({dataset(name, args)[1] for name, _ in todo}):
        check_dataset(root)
    rows: dict[str, dict] = {}
    bar = tqdm(todo.items(), desc="students", unit="run")
    for (name, seed), action in bar:
        run, shipped = Path(args.train_root) / run_name(name, seed), destination(name, args)
        try:
            if action == "train":
                bar.set_postfix_str(f"{run.name}: training (log {log_path(run)})")
                train(name, seed, args, extra)
            if action in ("train", "reuse") and ships(name, seed, args):
                bar.set_postfix_str(f"{run.name}: evaluating")
                if args.overwrite and (shipped / "config.json").is_file():  # a shipped policy folder
                    shutil.rmtree(shipped)
                ship(run, shipped, trials=args.trials, seconds=args.seconds, seed=args.eval_seed)
            if ships(name, seed, args):
                status = {"skip": "skipped (shipped)", "reuse": "shipped (run reused)", "train": "trained, shipped"}
                rows[run.name] = {"status": status[action], **shipped_summary(shipped)}
            else:
                rows[run.name] = {"status": {"reuse": "reused", "train": "trained"}[action], **run_summary(run)}
        except Exception as exc:  # one run failing does not stop the others
            tqdm.write(f"{run.name}: FAILED: {exc}")
            rows[run.name] = {"status": "failed"}
    bar.close()
    print(summary_table(rows))
    print(
        f"runs: {args.train_root}/<name>_s<seed>; shipped: {', '.join(str(destination(n, args)) for n in args.names)}"
    )
    return 1 if any(r["status"] == "failed" for r in rows.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
