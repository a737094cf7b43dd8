"""``orca-lerobot``: one command, a subcommand per stage of the pipeline.

Each subcommand takes a draccus config (``--config FILE`` plus ``--key.sub=value`` overrides),
the way LeRobot's own CLIs do, and imports its stage lazily so that ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _parse(config_class, config: str | None, overrides: list[str]):
    import draccus

    if config is not None and not Path(config).is_file():
        raise SystemExit(f"config file not found: {config}")
    return draccus.parse(config_class=config_class, config_path=config, args=overrides)


def cmd_train_teacher(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.teacher.config import TrainConfig
    from orca_lerobot.teacher.train import train

    cfg = _parse(TrainConfig, args.config, rest)
    out = train(cfg, resume=args.resume)
    print(f"run: {out}  (TensorBoard: tensorboard --logdir {out / 'tensorboard'})")


def cmd_collect(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.collect import CollectConfig, collect

    result = collect(_parse(CollectConfig, args.config, rest))
    print(json.dumps(result))
    print(
        f"dataset: {result['root']}  (train: lerobot-train --policy.type=pt --dataset.repo_id=... "
        f"--dataset.root={result['root']})"
    )


def cmd_train_pt(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.student.train import main as train_pt

    train_pt(rest)


def cmd_to_schema(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.convert import to_schema

    print(f"dataset: {to_schema(args.src, args.out, args.repo_id, overwrite=args.overwrite)}")


def cmd_evaluate(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.eval.evaluate import evaluate_policy

    result = evaluate_policy(
        args.policy,
        cube_size_mm=args.cube,
        trials=args.trials,
        seconds=args.seconds,
        seed=args.seed,
        speed=args.speed * (1 if args.direction == "+z" else -1),
        progress=not args.no_progress,
    )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))


def cmd_ingest_mcap(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.mcap_ingest import McapIngestConfig, McapIngestError, ingest_mcap
    from orca_lerobot.data.writer import DatasetExistsError

    cfg = _parse(McapIngestConfig, args.config, rest)
    try:
        out = ingest_mcap(args.bags, args.out, cfg, overwrite=args.overwrite)
    except (McapIngestError, DatasetExistsError) as exc:
        raise SystemExit(f"ingest-mcap: {exc}") from None
    from orca_lerobot.data.writer import read_episode_info

    episodes = read_episode_info(out)
    print(json.dumps({"dataset": str(out), "episodes": len(episodes), "frames": sum(e["length"] for e in episodes)}))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="orca-lerobot", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train-teacher", help="PPO teacher or baseline (rsl_rl), resumable")
    p.add_argument("--config", help="draccus YAML, e.g. configs/teacher.yaml")
    p.add_argument("--resume", action="store_true", help="continue the run in run_dir from its checkpoint")
    p.set_defaults(func=cmd_train_teacher)

    p = sub.add_parser("train-pt", help="lerobot-train's config and step for pt, with a fast windowed loader")
    p.set_defaults(func=cmd_train_pt)

    p = sub.add_parser("collect", help="policy rollouts (teacher, student, DAgger mixture) -> LeRobot dataset")
    p.add_argument("--config", help="draccus YAML, e.g. configs/collect_teacher.yaml")
    p.set_defaults(func=cmd_collect)

    p = sub.add_parser("to-schema", help="a lerobot-record/-rollout dataset of an ORCA robot -> the shared schema")
    p.add_argument("src", help="the recorded dataset's folder")
    p.add_argument("--out", required=True)
    p.add_argument("--repo-id", default="local/orca_recording")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_to_schema)

    p = sub.add_parser("evaluate", help="the paper's protocol: RPM, RA, DFSR, DC (mean ± std)")
    p.add_argument("--policy", required=True, help="a policy folder (PPO or LeRobot pretrained_model)")
    p.add_argument("--cube", type=int, default=55, choices=(45, 55, 65))
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--speed", type=float, default=1.5, help="|omega*| in rad/s")
    p.add_argument("--direction", choices=("+z", "-z"), default="+z")
    p.add_argument("--json", help="also write the result here")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("ingest-mcap", help="ROS 2 MCAP bags of the real hand -> a LeRobot dataset (a bag an episode)")
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 2 .mcap files")
    p.add_argument("--out", required=True, help="the dataset folder to write")
    p.add_argument("--config", help="draccus YAML, e.g. configs/mcap_ingest.yaml; --key=value overrides it")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset at --out")
    p.set_defaults(func=cmd_ingest_mcap)

    args, rest = parser.parse_known_args(argv)
    if rest and args.command not in {"train-teacher", "collect", "ingest-mcap", "train-pt"}:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    args.func(args, rest)


if __name__ == "__main__":
    main(sys.argv[1:])
