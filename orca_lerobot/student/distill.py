"""``orca-lerobot distill``: DAgger for a PT student, round by round, as LeRobot datasets; resumable.

Round 0: the teacher acts and labels (behaviour-cloning data).  Round k >= 1: the student of round
k - 1 acts, the teacher labels every frame, and with probability beta_k (the round's recipe) the
teacher's action is executed instead (``collect``'s ``actor``/``labeler``/``beta``).  A teacher that
is a direction pair (``orca_rsl_rl_pair``) labels each env with the specialist of its command's
sign, through ``load_policy``.  After each round the rounds so far are merged into one dataset
(``aggregate-datasets``) and ``train-pt`` trains the round's student on it.

Everything is written under ``out_dir``::

    state.json              what has finished, phase by phase (and what was started)
    datasets/round<k>       collect's output for round k (one recipe per round: datasets/recipes/)
    datasets/aggregate<k>   rounds 0..k merged (k >= 1; round 0 trains on datasets/round0)
    students/round<k>       train-pt's output folder; its last checkpoint acts in round k + 1
    students/round<k>_s<j>  the same round's student at training seed j (``extra_seeds``): how far
                            a round's effect stands out of the seed's

A phase is recorded as started before it runs and as done only after it finished (a round's
dataset only after ``collect`` returned uninterrupted *and* ``validate-dataset`` passed), so a
killed loop restarts at the first unfinished phase of the first unfinished round and never
reuses a half-written round.  What an unfinished phase left behind is removed only if this loop
wrote it: the state says the phase was started at that path, and the leftover is ours by
``data.destination``'s rules (a complete dataset ``is_our_dataset``; a collect ``.partial`` carries
this loop's command in its journal; a train-pt folder holds its curve or checkpoints).  A held
``.partial`` (a live writer) or anything else is refused, naming it, and left as it is.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

STATE = "state.json"
STATE_VERSION = 1


class DistillError(RuntimeError):
    """The loop cannot go on; the message names the round, the phase and the file."""


@dataclass
class DistillConfig:
    teacher: str = "policies/teacher"  # labels every round (acts in round 0); a pair picks by command sign
    # One collect recipe per round (CollectConfig files); the loop sets actor, labeler, root and repo_id.
    recipes: list[str] = field(default_factory=lambda: [f"datasets/recipes/distill_round{k}.yaml" for k in range(3)])
    student: str = "configs/pt/pt_joint.yaml"  # the variant file (train-pt --config_path)
    budget: str | None = "configs/pt/budgets/cpu.yaml"  # train-pt values given as flags (None: the file's)
    train_args: list[str] = field(default_factory=list)  # more train-pt flags, last (they win)
    seed: int = 0  # train-pt's seed, every round (the student that acts in the next round)
    # More training seeds of every round's student, trained after it on the same data; they never
    # act. DAgger's effect is told from a seed's only with these (scripts/eval_dagger.py).
    extra_seeds: list[int] = field(default_factory=list)
    out_dir: str = "outputs/distill/pt_joint"
    repo_id: str = "local/distill_pt_joint"  # round k: <repo_id>_round<k>, aggregates <repo_id>_aggregate<k>
    # Overrides of every recipe (quick runs, tests); None keeps the recipe's value.
    episodes: int | None = None
    episode_seconds: float | None = None
    num_envs: int | None = None
    nthread: int | None = None  # physics threads (0: every core)
    progress: bool = True


# ---------------------------------------------------------------------------------------------- paths and state
def round_root(cfg: DistillConfig, k: int) -> Path:
    return Path(cfg.out_dir) / "datasets" / f"round{k}"


def aggregate_root(cfg: DistillConfig, k: int) -> Path:
    return Path(cfg.out_dir) / "datasets" / f"aggregate{k}"


def train_dataset(cfg: DistillConfig, k: int) -> tuple[str, Path]:
    """(repo_id, root) the student of round k trains on: round 0 alone, else the aggregate of rounds 0..k."""
    if k == 0:
        return f"{cfg.repo_id}_round0", round_root(cfg, 0)
    return f"{cfg.repo_id}_aggregate{k}", aggregate_root(cfg, k)


def student_dir(cfg: DistillConfig, k: int, seed: int | None = None) -> Path:
    """Round k's student at ``seed`` (None or cfg.seed: the one that acts in round k + 1)."""
    extra = seed is not None and seed != cfg.seed
    return Path(cfg.out_dir) / "students" / (f"round{k}_s{seed}" if extra else f"round{k}")


def student_policy(cfg: DistillConfig, k: int, seed: int | None = None) -> Path:
    from orca_lerobot.student.train import last_pretrained

    return last_pretrained(student_dir(cfg, k, seed))


def collect_command(cfg: DistillConfig, k: int) -> str:
    """What the round's collect records as its command (card and journal): how the loop knows its own leftovers."""
    return f"orca-lerobot distill --out_dir={cfg.out_dir}  # round {k}: {cfg.recipes[k]}"


# Settings a resumed loop may change (a state written while one was still fingerprinted resumes too).
UNFINGERPRINTED = ("progress", "extra_seeds", "nthread")


def fingerprint(cfg: DistillConfig) -> dict[str, str]:
    """What a resumed loop must share with the one that wrote the state: every setting that changes the data
    or the students (progress aside; extra seeds may be added to a finished loop; the physics thread count
    changes no env's numbers, tests/test_batch.py) and the text of every recipe and config file it reads."""
    settings = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in UNFINGERPRINTED}
    out = {f"config.{k}": json.dumps(v, sort_keys=True) for k, v in settings.items()}
    for path in [*cfg.recipes, cfg.student, *([cfg.budget] if cfg.budget else [])]:
        out[f"file {path}"] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    teacher = Path(cfg.teacher)  # a teacher shipped anew would label later rounds differently
    for f in sorted(teacher.rglob("*")):
        if f.is_file() and f.name in ("config.json", "model.safetensors"):  # not its card or eval.json
            out[f"teacher {f.relative_to(teacher)}"] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def load_state(cfg: DistillConfig) -> dict[str, Any]:
    path = Path(cfg.out_dir) / STATE
    if not path.is_file():
        return {"version": STATE_VERSION, "fingerprint": fingerprint(cfg), "rounds": {}, "runs": []}
    try:
        state = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DistillError(f"{path}: not JSON ({exc}); it is the loop's record: fix or remove it yourself") from None
    if state.get("version") != STATE_VERSION:
        raise DistillError(f"{path}: version {state.get('version')!r}, this loop writes {STATE_VERSION}")
    now = fingerprint(cfg)
    stored = {k: v for k, v in state["fingerprint"].items() if k.removeprefix("config.") not in UNFINGERPRINTED}
    differ = sorted(k for k in set(now) | set(stored) if now.get(k) != stored.get(k))
    if differ:
        raise DistillError(
            f"{path} was written by another configuration ({', '.join(differ[:4])} differ): resuming would mix "
            "rounds of two setups; choose another --out_dir, or restore the files"
        )
    return state


def save_state(cfg: DistillConfig, state: dict[str, Any]) -> None:
    """Atomically: a kill leaves the old state or the new one, never half of one."""
    path = Path(cfg.out_dir) / STATE
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(state, indent=2, default=str) + "\n")
    os.replace(tmp, path)


def phase(state: dict[str, Any], k: int, name: str) -> dict[str, Any]:
    return state["rounds"].get(str(k), {}).get(name, {})


def set_phase(cfg: DistillConfig, state: dict[str, Any], k: int, name: str, **info: Any) -> None:
    state["rounds"].setdefault(str(k), {})[name] = info
    save_state(cfg, state)


def done(state: dict[str, Any], k: int, name: str) -> bool:
    return phase(state, k, name).get("status") == "done"


# ---------------------------------------------------------------------------------------------- what a round reads
def round_collect_config(cfg: DistillConfig, k: int):
    """Round k's CollectConfig: its recipe, with the actor/labeler of DAgger and the loop's destination."""
    import draccus

    from orca_lerobot.rollout.collect import CollectConfig

    recipe = Path(cfg.recipes[k])
    if not recipe.is_file():
        raise DistillError(f"recipes[{k}]: {recipe} not found")
    try:
        c = draccus.parse(config_class=CollectConfig, config_path=str(recipe), args=[])
    except draccus.utils.DraccusException as exc:
        raise DistillError(f"{recipe}: {exc}") from None
    if k >= 1 and not 0.0 <= c.beta < 1.0:
        raise DistillError(f"{recipe}: beta {c.beta} must be in [0, 1): at 1 the student never acts")
    sim = c.sim
    if cfg.num_envs is not None:
        sim = dataclasses.replace(sim, num_envs=cfg.num_envs)
    if cfg.nthread is not None:
        sim = dataclasses.replace(sim, nthread=cfg.nthread)
    if cfg.episode_seconds is not None:
        sim = dataclasses.replace(sim, task=dataclasses.replace(sim.task, episode_seconds=cfg.episode_seconds))
    return dataclasses.replace(
        c,
        actor=cfg.teacher if k == 0 else str(student_policy(cfg, k - 1)),
        labeler=None if k == 0 else cfg.teacher,
        beta=0.0 if k == 0 else c.beta,
        root=str(round_root(cfg, k)),
        repo_id=f"{cfg.repo_id}_round{k}",
        episodes=cfg.episodes if cfg.episodes is not None else c.episodes,
        overwrite=False,
        progress=cfg.progress,
        sim=sim,
    )


def check_teacher(cfg: DistillConfig) -> None:
    """The teacher loads; a one-direction teacher under commands of both signs is worth a warning."""
    from orca_lerobot.rollout.load import load_policy

    load_policy(cfg.teacher)
    kind = json.loads((Path(cfg.teacher) / "config.json").read_text()).get("type")
    both = [r for k, r in enumerate(cfg.recipes) if round_collect_config(cfg, k).sim.task.command.random_sign]
    if both and kind != "orca_rsl_rl_pair":
        print(
            f"distill: warning: {cfg.teacher} is a {kind} policy, not a direction pair, and {both[0]} commands "
            "both signs: it labels the other direction with its own",
            file=sys.stderr,
        )


# ---------------------------------------------------------------------------------------------- leftovers
def journal_command(partial: Path) -> str | None:
    from orca_lerobot.data.destination import JOURNAL, WRITER_INFO

    try:
        return json.loads((partial / JOURNAL / WRITER_INFO).read_text()).get("command")
    except (OSError, json.JSONDecodeError):
        return None


def clear_dataset_leftover(root: Path, started: bool, command: str | None) -> bool:
    """Make ``root`` writable again after an unfinished phase of this loop; True: a complete dataset of
    ours is there (the caller replaces it).  Refuses (naming it, deleting nothing) what the loop did not write."""
    from orca_lerobot.data.destination import (
        JOURNAL,
        DatasetBusyError,
        DatasetExistsError,
        describe_partial,
        holder,
        is_held,
        is_our_dataset,
        partial_path,
    )

    partial = partial_path(root)
    if partial.exists():
        if is_held(partial):
            raise DatasetBusyError(f"{partial} is being written by another process ({holder(partial)}): wait for it")
        ours = started and (
            journal_command(partial) == command
            if command is not None  # collect: its journal names this loop's round
            else (partial / "meta" / "info.json").is_file() or (partial / JOURNAL).is_dir()  # aggregate's
        )
        if not ours:
            raise DatasetExistsError(describe_partial(partial, root))
        shutil.rmtree(partial)
    if root.exists() or root.is_symlink():
        if not (started and is_our_dataset(root)):
            raise DatasetExistsError(
                f"{root} exists and this loop's state does not say it started writing it: left as it is; "
                "remove it yourself or choose another --out_dir"
            )
        return True
    return False


def is_train_pt_run(run: Path) -> bool:
    return run.is_dir() and ((run / "loss_curve.csv").is_file() or (run / "checkpoints").is_dir())


def clear_student_leftover(run: Path, started: bool) -> None:
    if not run.exists() or (run.is_dir() and not any(run.iterdir())):
        return
    if not (started and is_train_pt_run(run)):
        raise DistillError(
            f"{run} exists and is not a train-pt folder this loop started: left as it is; remove it yourself"
        )
    shutil.rmtree(run)


# ---------------------------------------------------------------------------------------------- the phases
def run_collect(cfg: DistillConfig, state: dict, k: int) -> None:
    from orca_lerobot.data.validate import validate_dataset
    from orca_lerobot.rollout.collect import collect

    c = round_collect_config(cfg, k)
    command = collect_command(cfg, k)
    replace = clear_dataset_leftover(Path(c.root), phase(state, k, "collect").get("status") == "started", command)
    set_phase(cfg, state, k, "collect", status="started", root=c.root, recipe=cfg.recipes[k], actor=c.actor)
    t0 = time.perf_counter()
    result = collect(dataclasses.replace(c, overwrite=replace), command=command)
    if result["interrupted"]:
        raise DistillError(
            f"round {k}: collect interrupted by {result['interrupted']} ({result['episodes']} of {c.episodes} "
            f"episodes in {c.root}); the round is not done: run the same command again to redo it"
        )
    problems = validate_dataset(c.root, repo_id=c.repo_id, expect="sim")
    if problems:
        raise DistillError(f"round {k}: {c.root} does not validate: {problems[0]} (and {len(problems) - 1} more)")
    set_phase(
        cfg,
        state,
        k,
        "collect",
        status="done",
        root=c.root,
        recipe=cfg.recipes[k],
        actor=c.actor,
        labeler=c.labeler,
        beta=c.beta,
        episodes=result["episodes"],
        frames=result["frames"],
        seconds=round(time.perf_counter() - t0, 2),
    )


def run_aggregate(cfg: DistillConfig, state: dict, k: int) -> None:
    from orca_lerobot.data.aggregate import aggregate

    repo_id, out = train_dataset(cfg, k)
    replace = clear_dataset_leftover(out, phase(state, k, "aggregate").get("status") == "started", None)
    set_phase(cfg, state, k, "aggregate", status="started", root=str(out))
    t0 = time.perf_counter()
    sources = [round_root(cfg, j) for j in range(k + 1)]
    aggregate(sources, out, repo_id, overwrite=replace, command=f"orca-lerobot distill --out_dir={cfg.out_dir}")
    set_phase(cfg, state, k, "aggregate", status="done", root=str(out), seconds=round(time.perf_counter() - t0, 2))


def train_args(cfg: DistillConfig, k: int, seed: int | None = None) -> list[str]:
    """train-pt's arguments for round k: the variant file, the budget, the round's dataset, then ``train_args``.

    From scratch every round (configs/distill/pt_joint.yaml says why)."""
    from orca_lerobot.student.variants import budget_flags, read_budget

    repo_id, root = train_dataset(cfg, k)
    seed = cfg.seed if seed is None else seed
    return [
        f"--config_path={cfg.student}",
        *(budget_flags(read_budget(cfg.budget)) if cfg.budget else []),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        f"--seed={seed}",
        f"--output_dir={student_dir(cfg, k, seed)}",
        f"--job_name=distill_round{k}" + (f"_s{seed}" if seed != cfg.seed else ""),
        *cfg.train_args,
    ]


def train_phase(seed: int | None) -> str:
    """The state's name of a train phase: "train" (the acting student), "train_s<j>" (an extra seed)."""
    return "train" if seed is None else f"train_s{seed}"


def run_train(cfg: DistillConfig, state: dict, k: int, seed: int | None = None) -> None:
    from orca_lerobot.student.train import is_finished, last_checkpoint
    from orca_lerobot.student.train import main as train_pt

    name, run = train_phase(seed), student_dir(cfg, k, seed)
    clear_student_leftover(run, phase(state, k, name).get("status") == "started")
    args = train_args(cfg, k, seed)
    set_phase(cfg, state, k, name, status="started", output_dir=str(run), args=args)
    t0 = time.perf_counter()
    argv = sys.argv
    try:
        train_pt(args)
    finally:
        sys.argv = argv
    if not is_finished(run):
        raise DistillError(f"round {k}: train-pt left no checkpoint of its last step in {last_checkpoint(run)}")
    set_phase(cfg, state, k, name, status="done", output_dir=str(run), seconds=round(time.perf_counter() - t0, 2))


def phases(cfg: DistillConfig, k: int) -> list[str]:
    data = ["collect", "train"] if k == 0 else ["collect", "aggregate", "train"]
    return data + [train_phase(s) for s in cfg.extra_seeds]


def run_phase(cfg: DistillConfig, state: dict, k: int, name: str) -> None:
    if name.startswith("train_s"):
        run_train(cfg, state, k, int(name.removeprefix("train_s")))
    else:
        {"collect": run_collect, "aggregate": run_aggregate, "train": run_train}[name](cfg, state, k)


def _duration(s: float) -> str:
    return f"{s:.1f} s" if s < 120 else f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.2f} h"


def distill(cfg: DistillConfig) -> dict[str, Any]:
    """Run (or resume) every round; returns the final dataset and student and the wall times."""
    import torch

    t0 = time.perf_counter()
    threads = torch.get_num_threads()  # collect sets its own (1, for small-batch inference); training gets these
    if not cfg.recipes:
        raise DistillError("recipes: no round to run")
    for path in [*cfg.recipes, cfg.student, *([cfg.budget] if cfg.budget else [])]:
        if not Path(path).is_file():
            raise DistillError(f"{path}: file not found")
    if cfg.seed in cfg.extra_seeds or len(set(cfg.extra_seeds)) < len(cfg.extra_seeds):
        raise DistillError(f"extra_seeds {cfg.extra_seeds}: each once, and not seed ({cfg.seed})")
    for k in range(len(cfg.recipes)):
        round_collect_config(cfg, k)  # every recipe parses before the first minute of work
    state = load_state(cfg)
    check_teacher(cfg)
    first = next((k for k in range(len(cfg.recipes)) if not all(done(state, k, p) for p in phases(cfg, k))), None)
    if first is None:
        print(f"distill: every round of {cfg.out_dir} is done ({Path(cfg.out_dir) / STATE})")
    elif state["rounds"]:
        print(f"distill: resuming {cfg.out_dir} at round {first}, phase "
              f"{next(p for p in phases(cfg, first) if not done(state, first, p))}")  # fmt: skip
    state["runs"].append({"started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "first_round": first})
    save_state(cfg, state)
    for k in range(first if first is not None else len(cfg.recipes), len(cfg.recipes)):
        todo = phases(cfg, k)
        bar = tqdm(total=len(todo), desc=f"distill round {k}/{len(cfg.recipes) - 1}", unit="phase",
                   disable=not cfg.progress)  # fmt: skip
        for name in todo:
            if not done(state, k, name):
                bar.set_postfix_str(name)
                if name.startswith("train"):
                    torch.set_num_threads(threads)
                run_phase(cfg, state, k, name)
            bar.update(1)
        bar.close()
    wall = time.perf_counter() - t0
    state["runs"][-1]["wall_s"] = round(wall, 2)
    save_state(cfg, state)
    total = sum(p.get("seconds", 0.0) for r in state["rounds"].values() for p in r.values())
    last = len(cfg.recipes) - 1
    repo_id, root = train_dataset(cfg, last)
    print(
        f"distill: {len(cfg.recipes)} rounds done; wall time {_duration(wall)} this run, "
        f"{_duration(total)} of collect/aggregate/train over every run ({Path(cfg.out_dir) / STATE})"
    )
    variant = Path(cfg.student).stem
    print(
        f"final dataset: {root} ({repo_id}); student: {student_policy(cfg, last)}; every other variant on it "
        f"(this round's seeds are {variant}'s): python scripts/train_students.py --dataset-root "
        f"{root} --repo-id {repo_id} --exclude {variant} --seeds 0 1 2 (make distill runs both)"
    )
    return {
        "dataset": str(root),
        "repo_id": repo_id,
        "student": str(student_policy(cfg, last)),
        "wall_s": round(wall, 2),
        "phase_s": round(total, 2),
    }
