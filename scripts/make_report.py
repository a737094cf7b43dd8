"""Write the reproduction report: every table at the evaluation protocol with 95% intervals, the
paper's claims as tests, the robustness grid, the reality proxy, the reconstruction and tracking
studies and pictures of the cube turning (``reports/README.md``; every sentence from the numbers).

``--mode full`` (``make report``): 32 trials x 60 s per cell (``orca_lerobot.protocol``), the whole
grid (``configs/eval/grid.yaml``) for the Table I policies (teacher, Proprio-PPO, Extero-PPO, PT-Motor,
PT-Joint) in the training world and three cubes in the proxy; for the ablations only the cells their
claims need. Policies come from ``policies/<name>``, then ``outputs/students/<name>`` (where ``make
students`` rebuilds the ablations); a name with neither is read from its committed records under
``reports/evals/<name>/``. Extra training seeds (``outputs/train/<name>_s<k>``, k >= 1, finished
runs only; on a clone without them, their records ``reports/evals/<name>_s<k>/``) widen the
intervals (a hierarchical bootstrap over seeds, then trials).

Every cell goes through the evaluation cache, so a rerun evaluates only what changed; the cells
the cache lacks run on a pool of ``os.cpu_count()`` single-threaded workers (``--workers``). The plan
(cells, cached, estimate) is printed first and the wall time last.

``--mode quick`` (``make report-quick``) runs the same code at tiny budgets into ``reports/quick/``
(its own cache, ``reports/quick/evals``); a policy found nowhere is replaced by a throwaway one
(random PPO actors; 10-step PT students), so its numbers test the pipeline and mean nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import re
import shlex
import sys
import tempfile
import time
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")


from orca_lerobot.data.fingerprint import read_training_data  # noqa: E402
from orca_lerobot.eval import (  # noqa: E402
    claims,
    filmstrip,
    grid_figures,
    paper,
    recon_figures,
    reconstruction,
    runner,
    tables,
    tracking,
)
from orca_lerobot.eval.conditions import condition_names, grid  # noqa: E402
from orca_lerobot.eval.stats import bootstrap_ci, fmt_ci, hierarchical_ci  # noqa: E402
from orca_lerobot.protocol import PROTOCOL, EvalProtocol  # noqa: E402

TABLE_I = tuple(tables.TABLE_I_ROWS.values())
BUDGETS = {
    "full": {
        "trials": PROTOCOL.trials,
        "seconds": PROTOCOL.seconds,
        "conditions": None,  # the whole grid
        "proxy_conditions": ("nominal", "cube_45", "cube_65"),
        "recon_envs": paper.RECON_ENVS,
        "recon_seconds": 20.0,
        "recon_conditions": reconstruction.RECON_CONDITIONS,
        "tracking_envs": 8,
        "tracking_seconds": 20.0,
        "film_seconds": 12.0,
    },
    "quick": {
        "trials": 4,
        "seconds": 2.0,
        "conditions": (*claims.HARD, "command_-1.0"),
        "proxy_conditions": ("nominal", "cube_65"),
        "recon_envs": 4,
        "recon_seconds": 2.0,
        "recon_conditions": ("nominal", "pushes"),
        "tracking_envs": 3,
        "tracking_seconds": 2.0,
        "film_seconds": 2.0,
    },
}
QUICK_PT_FLAGS = [  # a tiny network: the quick report tests plumbing, not learning
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_encoder_layers=1",
    "--policy.lstm_layers=1",
]
PACKAGES = ("lerobot", "mujoco", "torch", "rsl-rl-lib", "numpy", "scipy", "matplotlib")
REPORT_METRICS = ("rpm", "ra", "dfsr", "dc")
DIGITS = {"rpm": 2, "ra": 1, "dfsr": 1, "dc": 2, "omega_z": 3}


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mode", choices=tuple(BUDGETS), default="quick")
    p.add_argument("--policies", default="policies", help="shipped policies: <policies>/<name>")
    p.add_argument("--students", default="outputs/students", help="rebuilt ablations: <students>/<name>")
    p.add_argument("--train-root", default="outputs/train", help="extra training seeds: <train-root>/<name>_s<k>")
    p.add_argument("--out", help="report folder (default: reports/ in full mode, reports/quick/ in quick mode)")
    p.add_argument("--cache", help="evaluation cache (default: reports/evals; quick: <out>/evals)")
    p.add_argument("--workers", type=int, default=runner.workers_default(), help="parallel single-threaded workers")
    p.add_argument("--trials", type=int, help="override the mode's trials per cell")
    p.add_argument("--seconds", type=float, help="override the mode's seconds per trial")
    p.add_argument("--no-pictures", action="store_true", help="skip the rendered filmstrips")
    p.add_argument("--dry-run", action="store_true", help="print the plan (cells, cached, estimate) and stop")
    p.add_argument(
        "--prune-stale",
        action="store_true",
        help="after the run, remove the records other code made of the policies whose weights are here",
    )
    return p.parse_args(argv)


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
    from orca_lerobot.student.train import last_pretrained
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
    return last_pretrained(out)


def _fill(folders: dict[str, Path], tmp: Path, seed: int) -> list[str]:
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


# ---------------------------------------------------------------------------------------------- policies
@dataclasses.dataclass
class Policy:
    """A report name and its training seeds: [(record name, folder or None: committed records only)]."""

    name: str
    seeds: list[tuple[str, str | None]]
    origin: str  # where its weights are: a folder, "records only", or "throwaway (quick mode)"
    left_out: list[str] = dataclasses.field(default_factory=list)  # seeds of another dataset than seed 0's


def trained_on(record_name: str, folder: str | None, cache_dir: Path) -> str | None:
    """The content fingerprint of the dataset a seed trained on: its folder's ``dataset.json``, or
    (records only) what its committed records say; None where neither says."""
    if folder is not None:
        return (read_training_data(folder) or {}).get("fingerprint")
    for path in sorted((cache_dir / record_name).glob("*.json")):
        training = json.loads(path.read_text()).get("training") or {}
        if training.get("dataset_fingerprint"):
            return training["dataset_fingerprint"]
    return None


def same_dataset(seeds: list[tuple[str, str | None]], cache_dir: Path) -> tuple[list, list[str]]:
    """The seeds trained on seed 0's dataset, and the names of those left out: seeds of one variant
    on different data are different students, not one variant's spread (a seed that says nothing
    stays)."""
    first = trained_on(*seeds[0], cache_dir)
    keep, left = seeds[:1], []
    for rec, folder in seeds[1:]:
        other = trained_on(rec, folder, cache_dir)
        if first and other and other != first:
            left.append(rec)
        else:
            keep.append((rec, folder))
    return keep, left


def extra_seed(path: Path, name: str) -> int | None:
    """k of ``<name>_s<k>`` for k >= 1 (seed 0 is the name itself), else None."""
    m = re.fullmatch(rf"{re.escape(name)}_s(\d+)", path.name)
    return int(m.group(1)) if m and int(m.group(1)) > 0 else None


def find_policies(args: argparse.Namespace, cache_dir: Path) -> dict[str, Policy]:
    """Every report name with its training seeds: seed 0 from the shipped or rebuilt folder, seeds
    k >= 1 from ``<train-root>/<name>_s<k>`` (finished runs only) or, where no such folder is here (a
    fresh clone), from their committed records ``<cache>/<name>_s<k>/``, so the report regenerates
    with the same seeds without retraining."""
    out = {}
    for name in tables.POLICY_SPECS:
        main = tables.resolve_policy(Path(args.policies) / name) or tables.resolve_policy(Path(args.students) / name)
        seeds: list[tuple[str, str | None]] = [(name, str(main) if main else None)]
        runs = {p.name: p for p in sorted(Path(args.train_root).glob(f"{name}_s*")) if extra_seed(p, name)}
        for run in runs.values():
            folder = tables.resolve_policy(run)
            if folder is not None:
                seeds.append((run.name, str(folder)))
            elif (run / "checkpoints").is_dir():
                print(f"make_report: {run} left out: its training did not finish (train it again to count it)")
        records = [p for p in sorted(cache_dir.glob(f"{name}_s*")) if p.is_dir() and extra_seed(p, name)]
        seeds += [(p.name, None) for p in records if p.name not in runs]
        seeds[1:] = sorted(seeds[1:], key=lambda s: extra_seed(Path(s[0]), name))
        seeds, left = same_dataset(seeds, cache_dir)
        if left:
            print(f"make_report: {name}: {', '.join(left)} left out: trained on another dataset than seed 0")
        out[name] = Policy(name, seeds, str(main) if main else "records only", left)
    return out


def fill_missing(policies: dict[str, Policy], tmp: Path, seed: int = 0) -> list[str]:
    """Quick mode: a throwaway policy for every name without weights; returns the names it made."""
    folders = {n: Path(p.seeds[0][1]) if p.seeds[0][1] else tmp / "absent" / n for n, p in policies.items()}
    made = _fill(folders, tmp, seed)
    for n in made:
        policies[n] = Policy(n, [(n, str(folders[n]))], "throwaway (quick mode)")
    return made


# ---------------------------------------------------------------------------------------------- the plan
def base_protocol(budget: dict) -> EvalProtocol:
    return dataclasses.replace(PROTOCOL, trials=budget["trials"], seconds=budget["seconds"])


def grid_conditions(budget: dict) -> list[str]:
    return list(budget["conditions"] or condition_names())


def needed(policies: dict[str, Policy], budget: dict) -> dict[str, list[EvalProtocol]]:
    """{policy name: the protocol cells the report reads}: the grid and the proxy for Table I, the
    cells of each claim for the ablations, the nominal cell for Tables II and III."""
    base = base_protocol(budget)
    out: dict[str, list[EvalProtocol]] = {n: [] for n in policies}
    for n in TABLE_I:
        out[n] += [dataclasses.replace(base, condition=c) for c in grid_conditions(budget)]
        out[n] += [dataclasses.replace(base, condition=c, world="proxy") for c in budget["proxy_conditions"]]
    for c in claims.comparisons():
        for n in (c.better, c.worse):
            out[n] += claims.cells(c, base)
    for rows in (*tables.TABLE_II_ROWS.values(), tables.TABLE_III_ROWS):
        for n in rows.values():
            out[n].append(base)
    return {n: list(dict.fromkeys(ps)) for n, ps in out.items() if n in policies}


def plan_cells(policies: dict[str, Policy], budget: dict) -> list[runner.Cell]:
    return [
        runner.Cell(rec, folder, p)
        for n, ps in needed(policies, budget).items()
        for rec, folder in policies[n].seeds
        for p in ps
    ]


def study_jobs(policies: dict[str, Policy], budget: dict, args, out: Path, cache_dir: Path) -> list[runner.Job]:
    jobs = []
    recon = {k: policies[n].seeds[0][1] for k, n in tables.RECON_MODELS.items()}
    if all(recon.values()):
        cost = 3 * runner.CELL_COST_S["pt"] * budget["recon_envs"] * budget["recon_seconds"] / 1920
        for cond in budget["recon_conditions"]:
            kwargs = dict(models=recon, condition=cond, cache_dir=str(cache_dir), **recon_cell(budget))
            jobs.append(runner.Job(f"reconstruction {cond}", reconstruction.run_condition, kwargs, cost))
    kwargs = dict(
        out_dir=str(out),
        cache_dir=str(cache_dir),
        envs=budget["tracking_envs"],
        seconds=budget["tracking_seconds"],
        seed=PROTOCOL.seed,
        speed=PROTOCOL.speed,
    )
    cost = runner.CELL_COST_S["ppo"] * 4 * budget["tracking_envs"] * budget["tracking_seconds"] / 1920
    jobs.append(runner.Job("tracking", tracking.run_study, kwargs, cost))
    film = policies["pt_joint"].seeds[0][1]
    if film and not args.no_pictures:
        kwargs = dict(policy_dir=film, out_dir=str(out), seconds=budget["film_seconds"])
        jobs.append(runner.Job("pictures", filmstrip.pictures, kwargs, 2 * budget["film_seconds"]))
    return jobs


def recon_cell(budget: dict) -> dict:
    """The reconstruction study's rollouts at this budget (``reconstruction.study_protocol``'s arguments)."""
    return dict(envs=budget["recon_envs"], seconds=budget["recon_seconds"], seed=PROTOCOL.seed, speed=PROTOCOL.speed)


def committed_recon(budget: dict, cache_dir: Path) -> dict[str, dict | None]:
    """The reconstruction study's committed records, per condition, when its students' weights are
    not here (so the report regenerates without retraining, as the cells do)."""
    return {
        cond: reconstruction.find_condition(
            cond, reconstruction.study_protocol(cond, **recon_cell(budget)), list(tables.RECON_MODELS), cache_dir
        )
        for cond in budget["recon_conditions"]
    }


# ---------------------------------------------------------------------------------------------- numbers
class Results:
    """The cells' records by (policy name, protocol), every seed's."""

    def __init__(self, policies: dict[str, Policy], records: dict):
        self.policies, self.records = policies, records

    def seeds(self, name: str, p: EvalProtocol) -> list[dict]:
        if name not in self.policies:
            return []
        out = [self.records.get(runner.Cell(rec, folder, p)) for rec, folder in self.policies[name].seeds]
        return [r for r in out if r is not None]

    def stale(self, name: str, p: EvalProtocol) -> bool:
        return any(r.get("stale") for r in self.seeds(name, p))

    def mixed(self, name: str, p: EvalProtocol) -> bool:
        """Some seeds' records of the current code and some of other code (weights for some seeds)."""
        made = {bool(r.get("stale")) for r in self.seeds(name, p)}
        return len(made) > 1

    def interval(self, name: str, p: EvalProtocol, metric: str) -> dict | None:
        recs = self.seeds(name, p)
        if not recs:
            return None
        groups = [r["per_trial"][metric] for r in recs]
        ci = hierarchical_ci(groups) if len(groups) > 1 else bootstrap_ci(groups[0])
        return ci.to_json()

    def seed_means(self, name: str, ps: list[EvalProtocol], metric: str) -> list[float]:
        """Each training seed's mean of ``metric`` over its trials of all ``ps`` (seeds lacking a cell left out)."""
        out = []
        for rec, folder in self.policies[name].seeds:
            recs = [self.records.get(runner.Cell(rec, folder, p)) for p in ps]
            vals = [v for r in recs if r is not None for v in r["per_trial"][metric] if v is not None]
            if all(r is not None for r in recs) and vals:
                out.append(sum(vals) / len(vals))
        return out

    def per_trial(self, name: str, p: EvalProtocol) -> dict:
        """Every seed's trials, concatenated (the claims' pools)."""
        recs = self.seeds(name, p)
        if not recs:
            raise KeyError(f"{name}: no record for {p.world}:{p.condition}")
        return {"per_trial": {k: sum((r["per_trial"][k] for r in recs), []) for k in recs[0]["per_trial"]}}


def cell_text(res: Results, name: str, p: EvalProtocol, metric: str) -> str:
    ci = res.interval(name, p, metric)
    if ci is None:
        return "not evaluated"
    return fmt_ci(ci, DIGITS[metric]) + (" †" if res.stale(name, p) else "")


def means(res: Results, rows: dict[str, str], p: EvalProtocol) -> dict[str, dict | None]:
    """{label: {metric: {"mean"}}} in the shape eval.tables' sentences read."""
    out = {}
    for label, name in rows.items():
        cis = {m: res.interval(name, p, m) for m in REPORT_METRICS}
        out[label] = (
            None
            if any(c is None for c in cis.values())
            else {m: {"mean": float("nan") if c["mean"] is None else c["mean"]} for m, c in cis.items()}
        )
    return out


def interval_table(res: Results, rows: dict[str, str], p: EvalProtocol, paper_rows: dict, first: str) -> str:
    lines = [
        f"| {first} | Result | " + " | ".join(tables.METRIC_HEADERS[m] for m in REPORT_METRICS) + " |",
        "|---" * (2 + len(REPORT_METRICS)) + "|",
    ]
    for label, name in rows.items():
        lines.append(
            f"| **{label}** | ours, {p.world} | "
            + " | ".join(cell_text(res, name, p, m) for m in REPORT_METRICS)
            + " |"
        )
        pr = paper_rows.get(label)
        theirs = [tables.fmt_paper(pr[m]) for m in REPORT_METRICS] if pr else ["not reported", "—", "—", "—"]
        lines.append("| | paper, real hand | " + " | ".join(theirs) + " |")
    return "\n".join(lines)


def condition_table(res: Results, names: list[str], protocols: dict[str, EvalProtocol], metric: str) -> str:
    lines = ["| Condition | " + " | ".join(names) + " |", "|---" * (1 + len(names)) + "|"]
    for label, p in protocols.items():
        lines.append(f"| {label} | " + " | ".join(cell_text(res, n, p, metric) for n in names) + " |")
    return "\n".join(lines)


def grid_sentences(res: Results, names: list[str], protocols: dict[str, EvalProtocol]) -> list[str]:
    """Per policy: its worst condition by RPM (of those at the nominal commanded speed: a slower
    command is not a harder condition), and in how many conditions each policy is fastest."""
    out, fastest = [], {n: 0 for n in names}
    nominal = protocols.get("nominal")
    conditions = grid()
    speed = conditions["nominal"].get("command", {}).get("speed", PROTOCOL.speed)
    same_speed = {k for k in protocols if conditions.get(k, {}).get("command", {}).get("speed", speed) == speed}
    for p in protocols.values():
        rpm = {n: (res.interval(n, p, "rpm") or {}).get("mean") for n in names}
        rpm = {n: v for n, v in rpm.items() if v is not None}
        if rpm:
            fastest[max(rpm, key=rpm.get)] += 1
    out.append(
        f"Fastest (mean RPM) across the {len(protocols)} conditions: "
        + ", ".join(f"{n} in {k}" for n, k in sorted(fastest.items(), key=lambda t: -t[1]))
        + "."
    )
    for n in names:
        vals = {label: (res.interval(n, p, "rpm") or {}).get("mean") for label, p in protocols.items()}
        vals = {k: v for k, v in vals.items() if v is not None}
        if not vals or nominal is None or vals.get("nominal") is None:
            continue
        worst = min((k for k in vals if k in same_speed), key=vals.get)
        out.append(
            f"{n}: nominal {vals['nominal']:.2f} RPM; its hardest condition is {worst} ({vals[worst]:.2f} RPM, "
            f"{100 * (vals[worst] - vals['nominal']) / max(vals['nominal'], 1e-9):+.0f}%)."
        )
    return out


# ---------------------------------------------------------------------------------------------- the README
def write_readme(out: Path, args, budget, policies, made, res: Results, parts: dict, timings: dict) -> Path:
    base = base_protocol(budget)
    at = {c: dataclasses.replace(base, condition=c) for c in grid_conditions(budget)}
    proxy = {c: dataclasses.replace(base, condition=c, world="proxy") for c in budget["proxy_conditions"]}
    L = [
        f"# Reproduction report ({args.mode} mode)",
        "",
        f"Generated {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')} by `scripts/make_report.py --mode {args.mode}`. "
        f"Every cell: {base.trials} trials × {base.seconds:g} s, seeds {base.seed}+ (disjoint from training), "
        "deterministic actions, domain randomization and sensor models on; **mean [95% interval]** (bootstrap "
        "over trials, and over training seeds where a variant has several). Simulation and the paper's real "
        "hand are different worlds: what compares is the ordering, not the values. † marks a cell read from a "
        "committed record made by other code (its weights are not here).",
        "",
    ]
    if made:
        L += [
            f"> **Quick mode: {len(made)} policies are throwaway** (random PPO actors, 10-step tiny PT students). "
            "Their numbers check that the pipeline runs and mean nothing about the method.",
            "",
        ]
    L += ["## Policies", "", "| Name | Weights | Seeds |", "|---|---|---|"]
    L += [
        f"| `{n}` | {p.origin} | {len(p.seeds)}"
        + (f" ({', '.join(p.left_out)} left out: trained on another dataset than seed 0)" if p.left_out else "")
        + " |"
        for n, p in policies.items()
    ]
    L += [""]
    pics = parts.get("pictures") or {}
    L += ["## The cube turning (PT-Joint)", ""]
    if pics:
        L += filmstrip.markdown_lines(pics, label="")
    else:
        L += ["Not rendered (`--no-pictures`, or PT-Joint has no weights here).", ""]

    L += ["## The paper's claims, tested", ""]
    L += [
        "Each claim compares per-trial values pooled over the cells where it has power (the grid's hard "
        "conditions and the proxy; claims 4 and 6 over the studies' conditions, paired by env); effect r > 0 "
        "is the paper's direction; p-values Bonferroni-corrected across the table. The verdict reads the "
        "trials, which share their training seed; the last column takes each seed's mean over those cells as "
        "one value (Welch's t, two seeds a side or more): where it does not reject, a seed's luck can explain "
        "the verdict. A policy whose cells are read from records other code made (†) is compared only with "
        "another such: across two physics models a difference is no ablation's effect.",
        "",
        claims.markdown(parts["claims"]) if parts["claims"] else "No claim has both its policies evaluated.",
        "",
    ]
    counts = {v: sum(r["verdict"] == v for r in parts["claims"]) for v in ("agrees", "disagrees", "inconclusive")}
    L += [f"- Of {len(parts['claims'])} tests: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + "."]
    if parts.get("claims_mixed"):
        L += [
            f"- Left out of every comparison: {', '.join(parts['claims_mixed'])} (some training seeds' cells "
            "are the current code's, weights here; the other seeds' are read from records other code made)."
        ]
    L += [""]

    for world, cells in (("sim", {55: "nominal", 65: "cube_65"}), ("proxy", {55: "nominal", 65: "cube_65"})):
        title = "training world" if world == "sim" else "reality proxy (`sim/proxy.py`)"
        L += [f"## Table I: PT vs PPO baselines, {title}", ""]
        ours = {}
        for cube, cond in cells.items():
            p = dataclasses.replace(base, condition=cond, world=world)
            if world == "proxy" and cond not in budget["proxy_conditions"]:
                continue
            L += [
                f"**{cube} mm cube**",
                "",
                interval_table(res, tables.TABLE_I_ROWS, p, paper.TABLE_I[cube], "Policy"),
                "",
            ]
            ours[cube] = means(res, tables.TABLE_I_ROWS, p)
        label = "ours, proxy" if world == "proxy" else tables.OURS
        L += [f"- {s}" for s in tables.describe_table_i({"ours": ours}, label)] + [""]

    L += ["## Table II: observation window and sensor feedback (55 mm)", ""]
    rows2 = {tables.window_label(s, w): n for s, by_w in tables.TABLE_II_ROWS.items() for w, n in by_w.items()}
    paper2 = {tables.window_label(s, w): r for s, by_w in paper.TABLE_II.items() for w, r in by_w.items()}
    L += [interval_table(res, rows2, base, paper2, "Sensor, window"), ""]
    L += [f"- {s}" for s in tables.describe_table_ii({"ours": {55: means(res, rows2, base)}})] + [""]

    L += ["## Table III: encoder and reconstruction loss (motor, T=10, 55 mm)", ""]
    L += [interval_table(res, tables.TABLE_III_ROWS, base, paper.TABLE_III, "Encoder"), ""]
    m3 = means(res, tables.TABLE_III_ROWS, base)
    s3 = [tables.ranking_sentence(m3, paper.TABLE_III, "55 mm, motor, T=10")]
    s3 += [tables.ratio_sentence(m3, paper.TABLE_III, "Transformer", b, "55 mm") for b in ("LSTM", "MLP", "No Recon")]
    L += [f"- {s}" for s in s3 if s] + [""]

    names = [n for n in TABLE_I if n in policies]
    L += ["## The robustness grid (training world, Table I policies)", ""]
    L += ["RPM, mean [95% interval]:", "", condition_table(res, names, at, "rpm"), ""]
    L += ["Drops per trial (DC):", "", condition_table(res, names, at, "dc"), ""]
    L += [f"- {s}" for s in grid_sentences(res, names, at)] + [""]
    L += ["![every policy over the grid](grid_compare.png)", ""]
    L += [f"![{n}](grid_{n}.png)" for n in names if (out / f"grid_{n}.png").is_file()] + [""]

    L += ["## The reality proxy", ""]
    L += ["RPM, mean [95% interval]:", "", condition_table(res, names, proxy, "rpm"), ""]
    L += ["Drops per trial (DC):", "", condition_table(res, names, proxy, "dc"), ""]
    L += [f"- {s}" for s in grid_sentences(res, names, proxy)] + [""]

    rec = parts.get("recon") or {}
    L += ["## Object-position reconstruction over the grid (simulation)", ""]
    if not any(rec.values()):
        L += [
            "Not run: the reconstruction students ("
            + ", ".join(tables.RECON_MODELS.values())
            + ") have no weights here, and no committed record of theirs matches this study.",
            "",
        ]
    else:
        first = next(r for r in rec.values() if r)
        L += [
            f"{first['protocol']['trials']} envs × {first['protocol']['seconds']:g} s per condition, driven by "
            f"{first['driver']}; every model reads the same observations (paired by env). Baselines: the "
            "constant-mean predictor (the cell's mean true position: the best constant in hindsight) and the "
            "last-known position (where the cube was placed, held until it is re-placed).",
            "",
            *(
                [
                    "† Read from committed records made by other code (the students' weights are not here): "
                    + ", ".join(c for c, r in rec.items() if r and r.get("stale"))
                    + ".",
                    "",
                ]
                if any(r and r.get("stale") for r in rec.values())
                else []
            ),
            reconstruction.study_markdown(rec, parts["recon_tests"]),
            "",
            "![RMSE over the grid](recon_grid.png)",
            "",
            "![object position, one env](recon_xyz.png)",
            "",
            "![joint-state RMSE](joint_heatmap.png)",
            "",
        ]
    trk = parts.get("tracking")
    L += ["## Joint command vs actual position (simulation)", ""]
    if trk:
        L += [
            f"Driver: {trk['driver']}; {trk['envs']} env(s) × {trk['seconds']:g} s per condition.",
            "",
            tracking.markdown(trk),
            "",
            "![joint sensor](tracking_joint_pos.png)",
            "",
            "![motor estimate](tracking_motor_pos.png)",
            "",
        ]
    else:
        L += ["Not run (the study failed; see the log).", ""]

    L += [
        "## Commands, cost, versions",
        "",
        "```bash",
        f"{Path(sys.executable).name} scripts/make_report.py {shlex.join(args.argv)}   # this report",
        "make report         # full: 32 x 60 s per cell, the whole grid for Table I",
        "make report-quick   # the same code at tiny budgets into reports/quick/",
        "orca-lerobot evaluate --policy policies/pt_joint --condition cube_65 --world proxy --trials 32 --json F",
        "```",
        "",
        f"- Cells: {timings['cells']} ({timings['evaluated']} evaluated this run, the rest from the cache "
        f"`{args.cache_dir}`), on {args.workers} worker(s).",
        "- Versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()) + ".",
        "- Wall time (s): " + ", ".join(f"{k} {v:g}" for k, v in timings["parts"].items()) + ".",
        "",
    ]
    path = out / "README.md"
    path.write_text("\n".join(L))
    return path


def draw_grid(res: Results, names: list[str], protocols: dict[str, EvalProtocol], out: Path) -> None:
    for n in names:
        means = {
            c: {m: (res.interval(n, p, m) or {}).get("mean") for m in grid_figures.METRICS}
            for c, p in protocols.items()
        }
        if any(v is not None for g in means.values() for v in g.values()):
            grid_figures.heatmap(f"{n}: the grid (training world), mean per trial", means, out / f"grid_{n}.png")
    intervals = {n: {c: res.interval(n, p, "rpm") for c, p in protocols.items()} for n in names}
    grid_figures.compare_policies(intervals, out / "grid_compare.png")


def main(argv: list[str] | None = None) -> Path:
    t_all = time.perf_counter()
    args = parse(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    budget = dict(BUDGETS[args.mode])
    budget.update({k: v for k, v in (("trials", args.trials), ("seconds", args.seconds)) if v is not None})
    out = Path(args.out or ("reports" if args.mode == "full" else "reports/quick"))
    out.mkdir(parents=True, exist_ok=True)
    cache_dir = Path(args.cache or (runner.cache.CACHE_DIR if args.mode == "full" else out / "evals"))
    args.cache_dir = cache_dir
    parts_t: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="orca_report_") as tmp:
        policies = find_policies(args, cache_dir)
        made: list[str] = []
        if args.mode == "quick":
            t = time.perf_counter()
            made = fill_missing(policies, Path(tmp))
            parts_t["quick policies"] = round(time.perf_counter() - t, 1)
        cells = plan_cells(policies, budget)
        jobs = study_jobs(policies, budget, args, out, cache_dir)
        if args.dry_run:
            todo = [c for c in cells if c.folder is not None and runner.lookup(c, cache_dir) is None]
            cost = sum(map(runner.cell_cost_s, todo)) + sum(j.cost_s for j in jobs)
            print(
                f"{len(cells)} cells, {len(todo)} to evaluate, {len(jobs)} studies: estimate {cost:.0f} core-s "
                f"= {cost / args.workers / 60:.1f} min on {args.workers} worker(s)"
            )
            return out / "README.md"
        t = time.perf_counter()
        done = runner.run(cells, jobs, cache_dir, args.workers)
        parts_t["evaluation"] = round(time.perf_counter() - t, 1)
        t = time.perf_counter()
        res = Results(policies, done["cells"])
        parts: dict = {}
        rec = {j.kwargs["condition"]: done["jobs"].get(j.label) for j in jobs if j.label.startswith("reconstruction")}
        rec = rec or committed_recon(budget, cache_dir)
        parts["recon"] = rec
        parts["recon_tests"] = reconstruction.study_tests(rec)
        if rec.get("nominal"):
            recon_figures.plot_study_trajectory(rec["nominal"], out / "recon_xyz.png")
            recon_figures.plot_study_joint_heatmap(rec["nominal"], out / "joint_heatmap.png")
        if any(rec.values()):
            recon_figures.plot_study_bars(rec, out / "recon_grid.png")
        parts["tracking"] = done["jobs"].get("tracking")
        parts["pictures"] = done["jobs"].get("pictures")
        plan = needed(policies, budget)
        have = {n: Path(n) for n in policies if all(res.seeds(n, p) for p in plan[n])}
        mixed = frozenset(n for n in have if any(res.mixed(n, p) for p in plan[n]))
        stale = frozenset(n for n in have if n not in mixed and any(res.stale(n, p) for p in plan[n]))
        parts["claims_mixed"] = sorted(mixed)
        extra = claims.reconstruction_rows(rec) + claims.tracking_rows(parts["tracking"])
        parts["claims"] = claims.claims_table(
            have,
            base_protocol(budget),
            run=lambda d, p: res.per_trial(d.name, p),
            extra=extra,
            seed_means=lambda d, ps, metric: res.seed_means(d.name, ps, metric),
            stale=stale,
            mixed=mixed,
        )
        names = [n for n in TABLE_I if n in policies]
        draw_grid(
            res,
            names,
            {c: dataclasses.replace(base_protocol(budget), condition=c) for c in grid_conditions(budget)},
            out,
        )
        parts_t["tables and figures"] = round(time.perf_counter() - t, 1)
        parts_t["total"] = round(time.perf_counter() - t_all, 1)
        timings = {"cells": len(cells), "evaluated": done["evaluated"], "parts": parts_t}
        readme = write_readme(out, args, budget, policies, made, res, parts, timings)
        results = {
            "mode": args.mode,
            "budget": {k: list(v) if isinstance(v, tuple) else v for k, v in budget.items()},
            "claims": parts["claims"],
            "cells": {
                f"{c.name} {c.protocol.world}:{c.protocol.condition}": None if r is None else r.get("ci95")
                for c, r in done["cells"].items()
            },
            "reconstruction_tests": parts["recon_tests"],
            "tracking": None if not parts["tracking"] else parts["tracking"]["deviation"],
            "pictures": parts["pictures"],
            "throwaway_policies": made,
            "versions": versions(),
            "wall_s": parts_t,
        }
        (out / "results.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    if args.prune_stale:
        here = [rec for p in policies.values() for rec, folder in p.seeds if folder is not None]
        print(f"pruned {runner.cache.prune_stale(here, cache_dir)} stale records from {cache_dir}")
    print(f"report: {readme}")
    print(f"wall time {parts_t['total']:.0f} s ({done['evaluated']} of {len(cells)} cells evaluated)")
    return readme


if __name__ == "__main__":
    main()
