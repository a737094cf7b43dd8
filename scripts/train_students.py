"""Train every PT student of the report with ``orca-lerobot train-pt`` and ship each to ``policies/<name>``.

For each name (default: every PT student in ``orca_lerobot.eval.tables.POLICY_SPECS``) it runs
``train-pt`` in a subprocess on the base settings of ``--config`` (``configs/pt/pt_joint_cpu.yaml``:
the 2-core CPU budget) with the variant's flags (``pt_train_flags``) into ``outputs/train/<name>``
(its log beside it, ``outputs/train/<name>.log``), then ``ship-policy``: the folder, its loss plot,
the evaluation on the 55 and 65 mm cubes and its model card.  A name whose
``policies/<name>/model.safetensors`` exists is skipped unless ``--overwrite``; a finished run that
this script made with the same train-pt arguments (the first line of its log) is shipped without
training it again.  Any other ``--key=value`` is passed to train-pt as is (e.g.
``--policy.use_amp=true``).

    python scripts/train_students.py                       # all of them (make students)
    python scripts/train_students.py --names pt_joint pt_motor --steps 3000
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

from orca_lerobot.eval.tables import POLICY_SPECS, pt_train_flags  # noqa: E402

PT_NAMES = [n for n, spec in POLICY_SPECS.items() if spec["kind"] == "pt"]
DEFAULT_CONFIG = "configs/pt/pt_joint_cpu.yaml"


def parse(argv: list[str] | None) -> tuple[argparse.Namespace, list[str]]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--names", nargs="+", choices=PT_NAMES, default=PT_NAMES, metavar="NAME", help=", ".join(PT_NAMES))
    p.add_argument("--config", default=DEFAULT_CONFIG, help="train-pt base config (--config_path)")
    p.add_argument("--dataset-root", help="default: the config's dataset.root")
    p.add_argument("--repo-id", help="default: the config's dataset.repo_id")
    p.add_argument("--steps", type=int, help="default: the config's steps")
    p.add_argument("--batch-size", type=int, help="default: the config's batch_size")
    p.add_argument("--lr", type=float, help="default: the config's policy.optimizer_lr")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--train-root", default="outputs/train", help="train-pt output folders: <train-root>/<name>")
    p.add_argument("--policies", default="policies", help="shipped folders: <policies>/<name>")
    p.add_argument("--trials", type=int, default=3, help="evaluation trials per cube (ship-policy)")
    p.add_argument("--seconds", type=float, default=60.0, help="seconds per evaluation trial (ship-policy)")
    p.add_argument("--eval-seed", type=int, default=0, help="evaluation seed (ship-policy)")
    p.add_argument("--overwrite", action="store_true", help="retrain and reship names already shipped")
    args, extra = p.parse_known_args(argv)
    bad = [a for a in extra if not a.startswith("--")]
    if bad:
        p.error(f"unrecognized arguments: {' '.join(bad)}")
    return fill_defaults(args, p), extra


def fill_defaults(args: argparse.Namespace, p: argparse.ArgumentParser) -> argparse.Namespace:
    import yaml

    if not Path(args.config).is_file():
        p.error(f"config file not found: {args.config}")
    base = yaml.safe_load(Path(args.config).read_text()) or {}
    ds, pol = base.get("dataset", {}), base.get("policy", {})
    for key, value in {
        "dataset_root": ds.get("root"),
        "repo_id": ds.get("repo_id"),
        "steps": base.get("steps"),
        "batch_size": base.get("batch_size"),
        "lr": pol.get("optimizer_lr"),
    }.items():
        if getattr(args, key) is None:
            if value is None:
                p.error(f"--{key.replace('_', '-')} is not set and {args.config} has no value for it")
            setattr(args, key, value)
    return args


def check_dataset(root: str | Path) -> None:
    root = Path(root)
    if not root.is_dir():
        raise SystemExit(
            f"train_students: dataset root {root} does not exist: collect it first "
            "(orca-lerobot collect --config datasets/recipes/teacher_55mm.yaml) or pass --dataset-root"
        )
    if not (root / "meta" / "info.json").is_file():
        raise SystemExit(f"train_students: dataset root {root} has no meta/info.json: not a LeRobot dataset")


def train_args(name: str, args: argparse.Namespace, extra: list[str]) -> list[str]:
    """The ``orca-lerobot train-pt`` arguments that make ``<train-root>/<name>``."""
    return [
        f"--config_path={args.config}",
        *pt_train_flags(name),
        f"--dataset.repo_id={args.repo_id}",
        f"--dataset.root={args.dataset_root}",
        f"--steps={args.steps}",
        f"--batch_size={args.batch_size}",
        f"--policy.optimizer_lr={args.lr:g}",
        f"--seed={args.seed}",
        f"--output_dir={Path(args.train_root) / name}",
        f"--job_name={name}",
        *extra,
    ]


def train_command(name: str, args: argparse.Namespace, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "orca_lerobot.cli", "train-pt", *train_args(name, args, extra)]


def finished_as_asked(run: Path, name: str, args: argparse.Namespace, extra: list[str]) -> bool:
    """Whether ``run`` is a finished run that this script made with these train-pt arguments (its log's first line)."""
    last, log = run / "checkpoints" / "last", run.parent / f"{run.name}.log"
    step, cfg = last / "training_state" / "training_step.json", last / "pretrained_model" / "train_config.json"
    if not (step.is_file() and cfg.is_file() and log.is_file()):
        return False
    with log.open() as f:
        first = f.readline().rstrip("\n")
    finished = json.loads(step.read_text())["step"] == json.loads(cfg.read_text()).get("steps")
    expected = train_args(name, args, extra)
    prefix = len(train_command(name, args, extra)) - len(expected)  # interpreter, -m, module, train-pt
    return finished and shlex.split(first)[prefix:] == expected


def plan(args: argparse.Namespace, extra: list[str]) -> dict[str, str]:
    """{name: skip | ship | train}; refuses (before any work) a run folder it would have to overwrite."""
    todo, blocked = {}, []
    for name in args.names:
        run, shipped = Path(args.train_root) / name, Path(args.policies) / name
        if (shipped / "model.safetensors").exists() and not args.overwrite:
            todo[name] = "skip"
        elif run.exists() and any(run.iterdir()) and not args.overwrite:
            if finished_as_asked(run, name, args, extra):
                todo[name] = "ship"
            else:
                blocked.append(str(run))
        else:
            todo[name] = "train"
    if blocked:
        raise SystemExit(
            "train_students: these train-pt folders hold an unfinished run or one made with other settings; "
            f"remove them or pass --overwrite: {', '.join(blocked)}"
        )
    return todo


def train(name: str, args: argparse.Namespace, extra: list[str]) -> Path:
    run = Path(args.train_root) / name
    shutil.rmtree(run, ignore_errors=True)
    run.parent.mkdir(parents=True, exist_ok=True)
    log = run.parent / f"{name}.log"
    cmd = train_command(name, args, extra)
    with log.open("w") as f:
        f.write(shlex.join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    if r.returncode != 0:
        tail = "".join(log.read_text().splitlines(keepends=True)[-20:])
        raise RuntimeError(f"train-pt failed for {name} (exit {r.returncode}; log {log}):\n{tail}")
    return run


def _num(x: float | None, fmt: str = ".2f") -> str:
    return "—" if x is None or not math.isfinite(x) else format(x, fmt)


def summary_table(rows: dict[str, dict]) -> str:
    lines = ["| name | status | steps | final loss | 55 mm RPM | 65 mm RPM |", "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        rpm = [
            f"{_num(r.get(f'rpm_{c}'))} ± {_num(r.get(f'rpm_{c}_std'))}" if r.get(f"rpm_{c}") is not None else "—"
            for c in (55, 65)
        ]
        lines.append(
            f"| {name} | {r['status']} | {r.get('steps') or '—'} | {_num(r.get('loss'), '.4f')} | {rpm[0]} | {rpm[1]} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from orca_lerobot.ship.pt import shipped_summary
    from orca_lerobot.ship.run import ship

    args, extra = parse(argv)
    check_dataset(args.dataset_root)
    todo = plan(args, extra)
    rows: dict[str, dict] = {}
    bar = tqdm(todo.items(), desc="students", unit="variant")
    for name, action in bar:
        run, shipped = Path(args.train_root) / name, Path(args.policies) / name
        try:
            if action == "train":
                bar.set_postfix_str(f"{name}: training (log {run.parent / (name + '.log')})")
                train(name, args, extra)
            if action in ("train", "ship"):
                bar.set_postfix_str(f"{name}: evaluating")
                if args.overwrite:
                    shutil.rmtree(shipped, ignore_errors=True)
                ship(run, shipped, trials=args.trials, seconds=args.seconds, seed=args.eval_seed)
            status = {"skip": "skipped (shipped)", "ship": "shipped (run reused)", "train": "trained, shipped"}[action]
            rows[name] = {"status": status, **shipped_summary(shipped)}
        except Exception as exc:  # one variant failing does not stop the others
            tqdm.write(f"{name}: FAILED: {exc}")
            rows[name] = {"status": "failed"}
    bar.close()
    print(summary_table(rows))
    print(f"policies: {', '.join(str(Path(args.policies) / n) for n in rows)}")
    return 1 if any(r["status"] == "failed" for r in rows.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
