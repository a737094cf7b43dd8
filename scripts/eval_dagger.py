"""The measured effect of DAgger (issue 14): the student after behaviour cloning only (round 0)
and after each DAgger round, at every training seed the loop trained (``extra_seeds``), beside the
teacher that labelled it, on the target and tracking cells under the evaluation protocol (32 trials
x 60 s, seeds 12345+).

    python scripts/eval_dagger.py                                # outputs/distill/pt_joint
    python scripts/eval_dagger.py --distill-dir outputs/distill/pt_joint --out reports/dagger
    python scripts/eval_dagger.py --longer outputs/distill/pt_joint/longer   # + students trained longer

The last round is compared with round 0 in every cell on the same trial seeds (the same cube
draws and randomization), so the test is paired: each trial's value averaged over the training
seeds both rounds have, Wilcoxon signed-rank, Bonferroni over the cells, matched-pairs
rank-biserial r (> 0: the last round is better). Beside it, the sd of the cell mean over training
seeds: a round's effect smaller than that is not told from a seed's. ``--longer`` adds the final
dataset's students at a longer budget, tested against the last round the same way. Writes <out>.md and
<out>.json; cells are cached in reports/evals/<name> like every other evaluation.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import time
from pathlib import Path

import numpy as np
import scipy.stats as sps

from orca_lerobot.eval import runner
from orca_lerobot.eval.stats import bonferroni, compare_paired, fmt_ci
from orca_lerobot.protocol import PROTOCOL, TARGET_CELLS, cell_key, target_protocols
from orca_lerobot.student.train import is_finished, last_pretrained


def numbered(folder: Path, prefix: str) -> dict[int, Path]:
    """k -> ``folder/<prefix><k>/`` + train-pt's policy path, for each such run that finished
    (a run still training, or killed, has only an earlier step's checkpoint), in numeric order."""
    found = {}
    for d in folder.glob(f"{prefix}*"):
        m = re.fullmatch(rf"{re.escape(prefix)}(\d+)", d.name)
        if m and is_finished(d):
            found[int(m.group(1))] = last_pretrained(d)
    return dict(sorted(found.items()))


def rounds(distill_dir: Path) -> dict[int, dict[int, Path]]:
    """Round number -> {training seed -> its student's pretrained_model folder}, for the rounds whose
    acting student (``students/round<k>``, at the seed its train_config records) exists; the loop's
    ``extra_seeds`` are ``students/round<k>_s<j>``."""
    students = distill_dir / "students"
    return {
        k: {training_seed(f): f} | numbered(students, f"round{k}_s") for k, f in numbered(students, "round").items()
    }


def training_seed(policy: Path) -> int:
    """The seed train-pt ran at (its ``train_config.json``)."""
    return json.loads((policy / "train_config.json").read_text())["seed"]


def record_name(variant: str, group: str, seed: int) -> str:
    """``distill_<variant>_<group>`` for seed 0 (a round's acting student), ``..._s<j>`` for the others."""
    return f"distill_{variant}_{group}" + (f"_s{seed}" if seed else "")


def seed_mean(records: list[dict], metric: str) -> list[float]:
    """Per trial, the mean over training seeds (the trials are paired across seeds by their seed)."""
    return np.mean([r["per_trial"][metric] for r in records], axis=0).tolist()


def seed_level_p(a: list[dict], b: list[dict], metric: str) -> float | None:
    """Welch's t on the seeds' cell means (the seed as the unit: what a new seed would do); None
    below 2 seeds a side. With 3 a side it has little power: the trial-paired test is the main one."""
    ma, mb = ([r[metric]["mean"] for r in g] for g in (a, b))
    if min(len(ma), len(mb)) < 2:
        return None
    return float(sps.ttest_ind(ma, mb, equal_var=False).pvalue)


def metric_cell(record: dict | None, metric: str) -> str:
    if record is None:
        return "n/a"
    text = fmt_ci(record["ci95"][metric])
    return f"{text} · DC {record['dc']['mean']:.2f}" if metric == "rpm" else text


def spread(records: list[dict | None], metric: str) -> dict:
    """The cell mean over training seeds: how far seeds alone move it."""
    means = [r[metric]["mean"] for r in records if r is not None and r[metric]["mean"] is not None]
    return {
        "n": len(means),
        "mean": float(np.mean(means)) if means else None,
        "sd": float(np.std(means, ddof=1)) if len(means) > 1 else None,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--distill-dir", default="outputs/distill/pt_joint")
    p.add_argument("--teacher", default="policies/teacher")
    p.add_argument(
        "--longer",
        help="a scripts/train_students.py --train-root of the final aggregate at a longer budget (--steps): "
        "its <variant>_s<j> students are tested against the last round at the same seeds",
    )
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default="reports/dagger")
    a = p.parse_args()
    t0 = time.perf_counter()
    distill_dir = Path(a.distill_dir)
    students = rounds(distill_dir)
    if not students:
        raise SystemExit(f"{distill_dir}: no round's student (students/round<k>/{last_pretrained('')}): run distill")
    variant = distill_dir.name
    first, last = f"round{min(students)}", f"round{max(students)}"
    groups = {f"round{k}": seeds for k, seeds in students.items()}
    tests = [(last, first)] if last != first else []
    if a.longer:
        groups["longer"] = numbered(Path(a.longer), f"{variant}_s")
        if not groups["longer"]:
            raise SystemExit(f"--longer {a.longer}: no {last_pretrained(f'{variant}_s<j>')}")
        tests.append(("longer", last))
    policies = {"teacher": Path(a.teacher)} | {
        record_name(variant, g, j): f for g, seeds in groups.items() for j, f in seeds.items()
    }
    protocols = target_protocols(dataclasses.replace(PROTOCOL, trials=a.trials, seconds=a.seconds))
    cells = {
        (name, key): runner.Cell(name, str(folder), proto)
        for name, folder in policies.items()
        for key, proto in protocols.items()
    }
    done = runner.run(cells.values(), workers=a.workers)["cells"]
    records = {k: done[c] for k, c in cells.items()}

    m = len(protocols)
    rpm_cells = {cell_key(*cell) for cell in TARGET_CELLS}  # the rest are tracking cells
    rows = []
    for key in protocols:
        metric = "rpm" if key in rpm_cells else "omega_z"
        row = {"cell": key, "metric": metric, "values": {n: records[(n, key)] for n in policies}, "tests": {}}
        of = {g: {j: records[(record_name(variant, g, j), key)] for j in seeds} for g, seeds in groups.items()}
        row["groups"] = {g: spread(list(recs.values()), metric) for g, recs in of.items()}
        for ga, gb in tests:
            shared = sorted(set(of[ga]) & set(of[gb]))  # the seeds both have
            pa, pb = [of[ga][j] for j in shared], [of[gb][j] for j in shared]
            if shared and all(r is not None for r in pa + pb):
                c = compare_paired(seed_mean(pa, metric), seed_mean(pb, metric))
                row["tests"][f"{ga} - {gb}"] = c.to_json() | {
                    "p_bonferroni": bonferroni(c.p, m),
                    "seeds": shared,
                    "p_seeds": seed_level_p(pa, pb, metric),
                }
        rows.append(row)

    names = list(policies)
    tested = [f"{ga} - {gb}" for ga, gb in tests]
    lines = [
        f"# DAgger: {variant} after each round ({a.trials} trials x {a.seconds:g} s per cell, seeds {PROTOCOL.seed}+)",
        "",
        f"teacher: {a.teacher} (the labeller). RPM cells: mean [95% bootstrap interval] · drops per trial; tracking",
        "cells: omega_z (rad/s, signed by the command). Per group (a round, or the longer budget): mean ± sd of the",
        "cell mean over its training seeds. Tests (A - B): each trial averaged over the seeds both have, paired",
        f"Wilcoxon on the same trial seeds, Bonferroni x{m}, r > 0: A is better; p (seeds): Welch's t on the",
        "seeds' cell means, uncorrected (the seed as the unit; little power at 3 a side).",
        "",
        "| cell | metric | "
        + " | ".join(names)
        + " | "
        + " | ".join(f"{g}: seeds" for g in groups)
        + "".join(f" | {t} | p (Bonf.) | r | p (seeds)" for t in tested)
        + " |",
        "|---" * (2 + len(names) + len(groups) + 4 * len(tested)) + "|",
    ]
    for row in rows:
        vals = " | ".join(metric_cell(row["values"][n], row["metric"]) for n in names)
        sds = " | ".join(
            f"{r['mean']:.2f} ± {r['sd']:.2f} (n={r['n']})" if r["sd"] is not None else "n/a"
            for r in row["groups"].values()
        )
        test = "".join(
            f" | {fmt_ci(c['diff'])} | {c['p_bonferroni']:.3g} | {c['effect_r']:+.2f} | "
            + ("n/a" if c["p_seeds"] is None else f"{c['p_seeds']:.2g}")
            if (c := row["tests"].get(t)) and c["p"] is not None
            else " | n/a | n/a | n/a | n/a"
            for t in tested
        )
        lines.append(f"| {row['cell']} | {row['metric']} | {vals} | {sds}{test} |")
    wall = time.perf_counter() - t0
    used = [f for seeds in groups.values() for f in seeds.values()]
    lines += ["", f"Students: {', '.join(str(f) for f in used)}; wall time {wall:.0f} s."]
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    slim = [
        r
        | {
            "values": {
                n: (v and {k: v[k] for k in ("ci95", "rpm", "dc", "dfsr", "omega_z")}) for n, v in r["values"].items()
            }
        }
        for r in rows
    ]
    folders = {g: {j: str(f) for j, f in seeds.items()} for g, seeds in groups.items()}
    out.with_suffix(".json").write_text(
        json.dumps({"students": folders, "rows": slim}, indent=1, allow_nan=False) + "\n"
    )
    print("\n".join(lines))


if __name__ == "__main__":
    main()
