"""The measured effect of DAgger (issue 14): the student after behaviour cloning only (round 0)
and after each DAgger round, beside the teacher that labelled it, on the target and tracking cells
under the evaluation protocol (32 trials x 60 s, seeds 12345+).

    python scripts/eval_dagger.py                                # outputs/distill/pt_joint
    python scripts/eval_dagger.py --distill-dir outputs/distill/pt_joint --out reports/dagger

The last round is compared with round 0 in every cell on the same trial seeds (the same cube
draws and randomization), so the test is paired: Wilcoxon signed-rank, Bonferroni over the cells,
matched-pairs rank-biserial r (> 0: the last round is better). Writes <out>.md and <out>.json;
cells are cached in reports/evals/<name> like every other evaluation.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import time
from pathlib import Path

import numpy as np

from orca_lerobot.eval import runner
from orca_lerobot.eval.stats import bonferroni, compare_paired, fmt_ci
from orca_lerobot.protocol import PROTOCOL, TARGET_CELLS, target_protocols
from orca_lerobot.ship.pt import PRETRAINED


def numbered(folder: Path, prefix: str) -> dict[int, Path]:
    """k -> ``folder/<prefix><k>/`` + train-pt's policy path, for each such run whose policy was
    written (a run killed mid-training has no config.json), in numeric order."""
    found = {}
    for d in folder.glob(f"{prefix}*"):
        m = re.fullmatch(rf"{re.escape(prefix)}(\d+)", d.name)
        if m and (d / PRETRAINED / "config.json").is_file():
            found[int(m.group(1))] = d / PRETRAINED
    return dict(sorted(found.items()))


def rounds(distill_dir: Path) -> dict[int, Path]:
    """Round number -> its student's pretrained_model folder, for the rounds whose student exists."""
    return numbered(distill_dir / "students", "round")


def extra_seeds(distill_dir: Path, variant: str) -> dict[int, Path]:
    """Training seed -> the final dataset's student of that seed (``make distill``'s
    ``<distill>/train/<variant>_s<k>``, k >= 1; seed 0 is the last round's student)."""
    return {k: f for k, f in numbered(distill_dir / "train", f"{variant}_s").items() if k > 0}


def metric_cell(record: dict | None, metric: str) -> str:
    if record is None:
        return "n/a"
    text = fmt_ci(record["ci95"][metric])
    return f"{text} · DC {record['dc']['mean']:.2f}" if metric == "rpm" else text


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--distill-dir", default="outputs/distill/pt_joint")
    p.add_argument("--teacher", default="policies/teacher")
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default="reports/dagger")
    a = p.parse_args()
    t0 = time.perf_counter()
    distill_dir = Path(a.distill_dir)
    students = rounds(distill_dir)
    if not students:
        raise SystemExit(f"{distill_dir}: no round's student (students/round<k>/{PRETRAINED}): run distill")
    variant = distill_dir.name
    seeds = extra_seeds(distill_dir, variant)
    policies = (
        {"teacher": Path(a.teacher)}
        | {f"distill_{variant}_round{k}": f for k, f in students.items()}
        | {f"distill_{variant}_s{k}": f for k, f in seeds.items()}
    )
    protocols = target_protocols(dataclasses.replace(PROTOCOL, trials=a.trials, seconds=a.seconds))
    cells = {
        (name, key): runner.Cell(name, str(folder), proto)
        for name, folder in policies.items()
        for key, proto in protocols.items()
    }
    done = runner.run(cells.values(), workers=a.workers)["cells"]
    records = {k: done[c] for k, c in cells.items()}

    first, last = f"distill_{variant}_round{min(students)}", f"distill_{variant}_round{max(students)}"
    m = len(protocols)
    rpm_cells = {f"{c:g}mm_{d}_{s:g}" for c, s, d in TARGET_CELLS}  # the rest are tracking cells
    rows = []
    for key in protocols:
        metric = "rpm" if key in rpm_cells else "omega_z"
        row = {"cell": key, "metric": metric, "values": {n: records[(n, key)] for n in policies}}
        ra, rb = records[(last, key)], records[(first, key)]
        if ra is not None and rb is not None and len(students) > 1:
            c = compare_paired(ra["per_trial"][metric], rb["per_trial"][metric])
            row["last_vs_round0"] = c.to_json() | {"p_bonferroni": bonferroni(c.p, m)}
        finals = [records[(n, key)] for n in [last] + [f"distill_{variant}_s{k}" for k in seeds]]
        means = [r[metric]["mean"] for r in finals if r is not None and r[metric]["mean"] is not None]
        if len(means) > 1:  # how far training seeds alone move the last round's cell mean
            row["seeds"] = {"n": len(means), "mean": float(np.mean(means)), "sd": float(np.std(means, ddof=1))}
        rows.append(row)

    names = list(policies)
    lines = [
        f"# DAgger: {variant} after each round ({a.trials} trials x {a.seconds:g} s per cell, seeds {PROTOCOL.seed}+)",
        "",
        f"teacher: {a.teacher} (the labeller). RPM cells: mean [95% bootstrap interval] · drops per trial; tracking",
        "cells: omega_z (rad/s, signed by the command). Last round vs round 0: paired Wilcoxon on the same seeds,",
        f"Bonferroni x{m}, r > 0: better. Seeds: the last round (seed 0) and the other seeds.",
        "",
        "| cell | metric | " + " | ".join(names) + " | last round, seeds: mean ± sd | last - round 0 | p (Bonf.) | r |",
        "|---" * (len(names) + 6) + "|",
    ]
    for row in rows:
        vals = " | ".join(metric_cell(row["values"][n], row["metric"]) for n in names)
        c = row.get("last_vs_round0")
        test = (
            f"{fmt_ci(c['diff'])} | {c['p_bonferroni']:.3g} | {c['effect_r']:+.2f}"
            if c and c["p"] is not None
            else "n/a | n/a | n/a"
        )
        sd = row.get("seeds")
        spread = f"{sd['mean']:.2f} ± {sd['sd']:.2f} (n={sd['n']})" if sd else "n/a"
        lines.append(f"| {row['cell']} | {row['metric']} | {vals} | {spread} | {test} |")
    wall = time.perf_counter() - t0
    used = [*students.values(), *seeds.values()]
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
    folders = {"rounds": {k: str(v) for k, v in students.items()}, "seeds": {k: str(v) for k, v in seeds.items()}}
    out.with_suffix(".json").write_text(
        json.dumps({"students": folders, "rows": slim}, indent=1, allow_nan=False) + "\n"
    )
    print("\n".join(lines))


if __name__ == "__main__":
    main()
