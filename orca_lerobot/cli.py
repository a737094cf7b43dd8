"""``orca-lerobot``: one command, a subcommand per stage of the pipeline.

Each subcommand takes a draccus config (``--config FILE`` plus ``--key.sub=value`` overrides),
the way LeRobot's own CLIs do, and imports its stage lazily so that ``--help`` stays fast.

A failure is one line on stderr naming the file, field or flag, with a non-zero exit; ``--debug``
(anywhere on the line) or ``ORCA_DEBUG=1`` lets the exception and its traceback through.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

DEBUG_ENV = "ORCA_DEBUG"
# flags whose values start with "-": argparse would read "--direction -z" as two flags
DASH_VALUES = {"--direction": ("-z", "+z")}


def _parse(config_class, config: str | None, overrides: list[str]):
    import draccus

    if config is not None and not Path(config).is_file():
        raise SystemExit(f"config file not found: {config}")
    try:
        return draccus.parse(config_class=config_class, config_path=config, args=overrides)
    except draccus.utils.DraccusException as exc:
        where = f"{config}" if config else "overrides"
        why = f": {exc.__cause__}" if exc.__cause__ is not None else ""  # a config's own check, e.g. a range
        raise ValueError(f"{where}: {exc}{why} (overrides: {' '.join(overrides) or 'none'})") from exc


def join_dash_values(argv: list[str]) -> list[str]:
    """``--direction -z`` as ``--direction=-z``, so that the README's spelling parses."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in DASH_VALUES and i + 1 < len(argv) and argv[i + 1] in DASH_VALUES[a]:
            out.append(f"{a}={argv[i + 1]}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out


def one_line(exc: BaseException) -> str:
    """The first line of an exception's message, with a count of the lines left out."""
    lines = (str(exc).strip() or type(exc).__name__).splitlines()
    more = f" (and {len(lines) - 1} more lines)" if len(lines) > 1 else ""
    return lines[0] + more


def cmd_train_teacher(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.teacher.config import TrainConfig
    from orca_lerobot.teacher.train import train

    cfg = _parse(TrainConfig, args.config, rest)
    out = train(cfg, resume=args.resume)
    print(f"run: {out}  (TensorBoard: tensorboard --logdir {out / 'tensorboard'})")


def cmd_collect(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.rollout.collect import CollectConfig, collect

    result = collect(_parse(CollectConfig, args.config, rest), command=args.command_line)
    print(json.dumps(result))
    if result["interrupted"]:
        raise SystemExit(
            f"collect: interrupted by {result['interrupted']}: {result['episodes']} complete episodes kept in "
            f"{result['root']} (a valid dataset, but not the run asked for: exit status 1)"
        )
    print(
        f"dataset: {result['root']}  (train: lerobot-train --policy.type=pt --dataset.repo_id=... "
        f"--dataset.root={result['root']})"
    )


def cmd_recover_partial(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.recover import recover_partial

    print(json.dumps(recover_partial(args.root, command=args.command_line)))


def cmd_train_pt(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.student.train import main as train_pt

    train_pt(rest)


def cmd_to_schema(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.convert import to_schema

    print(f"dataset: {to_schema(args.src, args.out, args.repo_id, overwrite=args.overwrite)}")


def _with_flags(cfg, args: argparse.Namespace, fields: dict[str, str]):
    """``cfg`` (a draccus config) with the flags the user gave (``fields``: flag dest -> dotted field)."""
    import dataclasses

    for dest, path in fields.items():
        if dest not in args:  # argparse.SUPPRESS: absent unless given
            continue
        *parents, leaf = path.split(".")
        chain = [cfg]
        for name in parents:
            chain.append(getattr(chain[-1], name))
        value = getattr(args, dest)
        for obj, name in zip(reversed(chain), reversed([*parents, leaf]), strict=True):
            value = dataclasses.replace(obj, **{name: value})
        cfg = value
    return cfg


def cmd_ship_policy(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.ship.run import ShipConfig, ship

    cfg = _with_flags(
        _parse(ShipConfig, args.config, rest),
        args,
        {
            k: k
            for k in (
                "run",
                "out",
                "trials",
                "seconds",
                "seed",
                "large_run",
                "large_from_mm",
                "slow_run",
                "slow_max_speed",
                "slow_from_mm",
            )
        },
    )
    if not cfg.run or not cfg.out:
        raise ValueError("ship-policy: --run and --out are required (flags or the config's run/out)")
    extra = {"large_run": cfg.large_run, "large_from_mm": cfg.large_from_mm}
    extra |= {"slow_run": cfg.slow_run, "slow_max_speed": cfg.slow_max_speed, "slow_from_mm": cfg.slow_from_mm}
    print(f"shipped: {ship(cfg.run, cfg.out, trials=cfg.trials, seconds=cfg.seconds, seed=cfg.seed, **extra)}")


EVALUATE_FLAGS = {
    "policy": "policy",
    "cube": "protocol.cube_size_mm",
    "speed": "protocol.speed",
    "direction": "protocol.direction",
    "trials": "protocol.trials",
    "seconds": "protocol.seconds",
    "seed": "protocol.seed",
    "world": "protocol.world",
    "condition": "protocol.condition",
    "json": "json",
    "cache": "cache",
}


def cmd_evaluate(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.eval.evaluate import EvaluateConfig, evaluate_policy

    try:  # refused before anything loads: trials that never run would score DFSR 100%, DC 0
        cfg = _with_flags(_parse(EvaluateConfig, args.config, rest), args, EVALUATE_FLAGS)
    except ValueError as exc:
        raise SystemExit(f"evaluate: {exc}") from None
    if not cfg.policy:
        raise SystemExit("evaluate: --policy is required (a flag or the config's policy)")
    progress = cfg.progress and not args.no_progress
    result = evaluate_policy(cfg.policy, cfg.protocol, progress=progress, use_cache=cfg.cache)
    text = json.dumps(result, allow_nan=False)
    if cfg.json:
        Path(cfg.json).parent.mkdir(parents=True, exist_ok=True)
        Path(cfg.json).write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
    print(text)


def cmd_compare(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.eval.compare import COMPARABLE, CompareError, load_pooled, report

    try:
        a, b = load_pooled(args.a), load_pooled(args.b)
        print(report(a, b, (args.a, args.b), tuple(args.metrics or COMPARABLE)))
    except CompareError as exc:
        raise SystemExit(f"compare: {exc}") from None


def cmd_ingest_mcap(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.mcap_ingest import McapIngestConfig, McapIngestError, ingest_mcap
    from orca_lerobot.data.writer import DatasetExistsError

    cfg = _parse(McapIngestConfig, args.config, rest)
    try:
        out = ingest_mcap(args.bags, args.out, cfg, overwrite=args.overwrite, command=args.command_line)
    except (McapIngestError, DatasetExistsError) as exc:
        raise SystemExit(f"ingest-mcap: {exc}") from None
    from orca_lerobot.data.episode_info import read_episode_info

    episodes = read_episode_info(out)
    print(json.dumps({"dataset": str(out), "episodes": len(episodes), "frames": sum(e["length"] for e in episodes)}))


def cmd_validate_dataset(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.validate import validate_dataset

    problems = validate_dataset(args.path, repo_id=args.repo_id, expect=args.expect, load=not args.no_load)
    for p in problems:
        print(p)
    if problems:
        raise SystemExit(f"validate-dataset: {args.path}: {len(problems)} problem(s)")
    print(f"validate-dataset: {args.path}: OK")


def cmd_push_policy(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.hub import HubUnavailableError
    from orca_lerobot.ship.hub import push_policy

    try:
        url = push_policy(args.path, args.repo_id, private=args.private)
    except HubUnavailableError as exc:
        raise SystemExit(f"push-policy: {exc}") from None
    print(f"pushed {args.path} -> {url}")


def cmd_push_dataset(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.hub import HubUnavailableError, push_dataset
    from orca_lerobot.data.validate import ValidationError

    try:
        url = push_dataset(args.path, args.repo_id, private=args.private, license=args.license)
    except (HubUnavailableError, ValidationError, FileNotFoundError, ValueError) as exc:
        raise SystemExit(f"push-dataset: {exc}") from None
    print(f"pushed: {url}")


def cmd_distill(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.student.distill import DistillConfig, distill

    print(json.dumps(distill(_parse(DistillConfig, args.config, rest))))


def cmd_aggregate_datasets(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.data.aggregate import AggregateError, aggregate
    from orca_lerobot.data.episode_info import read_episode_info
    from orca_lerobot.data.writer import DatasetExistsError

    try:
        out = aggregate(args.sources, args.out, args.repo_id, overwrite=args.overwrite, command=args.command_line)
    except (AggregateError, DatasetExistsError) as exc:
        raise SystemExit(f"aggregate-datasets: {exc}") from None
    episodes = read_episode_info(out)
    print(json.dumps({"dataset": str(out), "episodes": len(episodes), "frames": sum(e["length"] for e in episodes)}))


def cmd_emulate_hand(args: argparse.Namespace, rest: list[str]) -> None:
    from orca_lerobot.emulator.cli import run

    run(args)


# The subcommands whose unknown arguments are draccus overrides (--key.sub=value) of their config.
DRACCUS_COMMANDS = {"train-teacher", "collect", "ingest-mcap", "train-pt", "distill", "evaluate", "ship-policy"}


def main(argv: list[str] | None = None) -> None:
    """Parse and run one subcommand; its failure is one line unless ``--debug``/``ORCA_DEBUG=1``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get(DEBUG_ENV, "") not in ("", "0")
    argv = join_dash_values([a for a in argv if a != "--debug"])
    parser = argparse.ArgumentParser(
        prog="orca-lerobot",
        description=__doc__.splitlines()[0],
        epilog=f"--debug (or {DEBUG_ENV}=1): show the traceback of a failure",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train-teacher", help="PPO teacher or baseline (rsl_rl), resumable")
    p.add_argument("--config", help="draccus YAML, e.g. configs/teacher.yaml")
    p.add_argument("--resume", action="store_true", help="continue the run in run_dir from its checkpoint")
    p.set_defaults(func=cmd_train_teacher)

    p = sub.add_parser("train-pt", help="lerobot-train's config and step for pt, with a fast windowed loader")
    p.set_defaults(func=cmd_train_pt)

    p = sub.add_parser("collect", help="policy rollouts (teacher, student, DAgger mixture) -> LeRobot dataset")
    p.add_argument("--config", help="draccus YAML, e.g. datasets/recipes/teacher_55mm.yaml")
    p.set_defaults(func=cmd_collect)

    p = sub.add_parser(
        "recover-partial", help="the complete episodes of an interrupted collect (ROOT.partial) -> the dataset ROOT"
    )
    p.add_argument("root", help="the dataset folder the interrupted write was for (not the .partial)")
    p.set_defaults(func=cmd_recover_partial)

    p = sub.add_parser("to-schema", help="a lerobot-record/-rollout dataset of an ORCA robot -> the shared schema")
    p.add_argument("src", help="the recorded dataset's folder")
    p.add_argument("--out", required=True)
    p.add_argument("--repo-id", default="local/orca_recording")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_to_schema)

    from orca_lerobot.protocol import PROTOCOL as P

    p = sub.add_parser("ship-policy", help="a PPO or train-pt run -> policies/<name>, evaluated, with its model card")
    S = argparse.SUPPRESS  # a flag not given leaves the config's value (draccus: --config, --key=value)
    p.add_argument("--config", help="draccus YAML of orca_lerobot.ship.run.ShipConfig; flags override it")
    p.add_argument(
        "--run",
        action="append",
        default=S,
        help="the run_dir of train-teacher, or the --output_dir of train-pt; twice (a +z and a -z "
        "train-teacher run) for the teacher pair",
    )
    p.add_argument("--out", default=S, help="e.g. policies/teacher")
    p.add_argument("--trials", type=int, default=S, help=f"default {P.trials}")
    p.add_argument("--seconds", type=float, default=S, help=f"default {P.seconds:g}")
    p.add_argument("--seed", type=int, default=S, help=f"default {P.seed}")
    p.add_argument(
        "--large_run", action="append", default=S, help="with two --run: one more train-teacher run (repeatable)"
    )
    p.add_argument(
        "--large_from_mm", action="append", type=float, default=S, help="the smallest cube each --large_run takes"
    )
    p.add_argument(
        "--slow_run", action="append", default=S, help="with two --run: one more train-teacher run (repeatable)"
    )
    p.add_argument(
        "--slow_max_speed",
        action="append",
        type=float,
        default=S,
        help="the fastest command (rad/s) each --slow_run takes",
    )
    p.add_argument(
        "--slow_from_mm",
        action="append",
        type=float,
        default=S,
        help="the smallest cube each --slow_run takes (one per --slow_run; default every cube)",
    )
    p.set_defaults(func=cmd_ship_policy)

    p = sub.add_parser("evaluate", help="one cell of the protocol: RPM, RA, DFSR, DC, omega_z with 95%% intervals")
    p.add_argument("--config", help="draccus YAML of orca_lerobot.eval.evaluate.EvaluateConfig; flags override it")
    p.add_argument("--policy", default=S, help="a policy folder (PPO, PPO pair or LeRobot pretrained_model)")
    p.add_argument("--cube", type=float, default=S, help=f"cube edge in mm, 40-70 (default {P.cube_size_mm:g})")
    p.add_argument("--trials", type=int, default=S, help=f"default {P.trials}")
    p.add_argument("--seconds", type=float, default=S, help=f"default {P.seconds:g}")
    p.add_argument("--seed", type=int, default=S, help=f"trial i is seeded seed + i, never a training seed ({P.seed})")
    p.add_argument("--speed", type=float, default=S, help=f"|omega*| in rad/s, finite and > 0 (default {P.speed:g})")
    p.add_argument("--direction", choices=("+z", "-z"), default=S, help=f"the command's sign (default {P.direction})")
    p.add_argument("--condition", default=S, help="a row of configs/eval/grid.yaml (e.g. cube_65, pushes)")
    p.add_argument("--world", choices=("sim", "proxy"), default=S, help="proxy: orca_sim's mesh hand (default sim)")
    p.add_argument("--json", default=S, help="also write the result here")
    p.add_argument("--cache", action="store_true", default=S, help="read/write the result in reports/evals")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("compare", help="two evaluations: means, difference, test, p-value and effect size")
    p.add_argument(
        "a",
        metavar="A.json",
        help="an `evaluate --json` file or a reports/evals record; A1.json,A2.json pools seed blocks",
    )
    p.add_argument("b", metavar="B.json")
    p.add_argument("--metrics", nargs="+", metavar="M", help="rpm ra dfsr dc omega_z tracking_error (default: all)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("ingest-mcap", help="ROS 2 MCAP bags of the real hand -> a LeRobot dataset (a bag an episode)")
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 2 .mcap files")
    p.add_argument("--out", required=True, help="the dataset folder to write")
    p.add_argument("--config", help="draccus YAML, e.g. configs/mcap_ingest.yaml; --key=value overrides it")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset at --out")
    p.set_defaults(func=cmd_ingest_mcap)

    p = sub.add_parser("validate-dataset", help="schema, values, timestamps, episodes, sidecar, LeRobot load; exit 1")
    p.add_argument("path", help="the dataset folder")
    p.add_argument("--repo-id", help="the repo id to load it under (default: local/<folder name>)")
    p.add_argument("--expect", choices=("sim", "real"), help="sim: every privileged key; real: object pose at most")
    p.add_argument("--no-load", action="store_true", help="skip the LeRobotDataset load")
    p.set_defaults(func=cmd_validate_dataset)

    p = sub.add_parser("push-policy", help="a policy folder (weights, processors, card) to the Hugging Face Hub")
    p.add_argument(
        "path", help="the policy folder, e.g. outputs/train/pt_motor_w3_s1/checkpoints/last/pretrained_model"
    )
    p.add_argument("--repo-id", required=True, help="user/name or org/name")
    p.add_argument("--private", action="store_true")
    p.set_defaults(func=cmd_push_policy)

    p = sub.add_parser("push-dataset", help="a dataset (validated, with its card) to the Hugging Face Hub")
    p.add_argument("path", help="the dataset folder")
    p.add_argument("--repo-id", required=True, help="user/name or org/name")
    p.add_argument("--private", action="store_true")
    p.add_argument("--license", help="the card's license (default apache-2.0, as LeRobot's push_to_hub)")
    p.set_defaults(func=cmd_push_dataset)

    p = sub.add_parser("aggregate-datasets", help="datasets (DAgger rounds) -> one dataset, sidecars merged")
    p.add_argument("sources", nargs="+", metavar="SRC", help="dataset folders, in the order their episodes go")
    p.add_argument("--out", required=True, help="the dataset folder to write")
    p.add_argument("--repo-id", required=True, help="the aggregated dataset's repo id")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset at --out")
    p.set_defaults(func=cmd_aggregate_datasets)

    p = sub.add_parser("distill", help="DAgger rounds (collect, aggregate, train-pt) for a PT student, resumable")
    p.add_argument("--config", help="draccus YAML, e.g. configs/distill/pt_joint.yaml; --key=value overrides it")
    p.set_defaults(func=cmd_distill)

    p = sub.add_parser("emulate-hand", help="an emulated ORCA v1 hand on two ptys for orca_hand, until Ctrl-C")
    from orca_lerobot.emulator.cli import add_arguments as emulator_arguments

    emulator_arguments(p)
    p.set_defaults(func=cmd_emulate_hand)

    args, rest = parser.parse_known_args(argv)
    args.command_line = shlex.join(["orca-lerobot", *argv])
    if rest and args.command not in {
        "train-teacher",
        "collect",
        "ingest-mcap",
        "train-pt",
        "distill",
        "evaluate",
        "ship-policy",
    }:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        args.func(args, rest)
    except Exception as exc:
        if debug:
            raise
        raise SystemExit(f"orca-lerobot {args.command}: {one_line(exc)}  (--debug for the traceback)") from None


if __name__ == "__main__":
    main(sys.argv[1:])
