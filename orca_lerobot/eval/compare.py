"""Two evaluations compared metric by metric: both means with intervals, the difference of means
with its interval, the test's p-value and the effect size (``orca-lerobot compare A.json B.json``).

The protocol seeds trial i with seed + i, so two policies evaluated on the same cell, trials and
seed met the same draws trial by trial: such records are paired (Wilcoxon signed-rank, matched-
pairs r). Records of different protocols are independent samples (Mann-Whitney U, rank-biserial
r). r > 0 means A's values are larger, which is better for RPM, RA, DFSR and omega_z, worse for DC
and tracking_error.

A side may be several records of one cell at other seeds, comma-joined (``A1.json,A2.json``): their
trials are pooled in that order, so two sides pooled from the same seed blocks stay paired.
"""

from __future__ import annotations

import json
from pathlib import Path

from orca_lerobot.eval.cell import METRICS
from orca_lerobot.eval.stats import Comparison, bootstrap_ci, compare, compare_paired, fmt_ci

# Derived per trial from a record: tracking_error = |omega_z - |command||, rad/s (omega_z is signed
# by the command), the quantity the tracking target bounds; smaller is better.
DERIVED = ("tracking_error",)
COMPARABLE = METRICS + DERIVED
PAIRING_KEYS = ("cube_size_mm", "speed", "direction", "trials", "seconds", "seed", "world", "condition")


class CompareError(ValueError):
    """A record that cannot be compared, named with the file and the field."""


def load_record(path: str | Path) -> dict:
    """An ``evaluate --json`` file or a cache record (reports/evals), checked for per-trial values."""
    path = Path(path)
    try:
        rec = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CompareError(f"{path}: not a readable JSON evaluation ({exc})") from None
    per_trial = rec.get("per_trial") if isinstance(rec, dict) else None
    if not isinstance(per_trial, dict) or "rpm" not in per_trial:
        raise CompareError(f"{path}: no per_trial.rpm (write it with `orca-lerobot evaluate --json`)")
    return rec


def load_pooled(paths: str) -> dict:
    """One record, or the trials of several records of one cell at distinct seeds, comma-joined,
    pooled in the order given (the seed becomes ``55555+77777``, the trials their sum)."""
    recs = [(p, load_record(p)) for p in paths.split(",")]
    if len(recs) == 1:
        return recs[0][1]
    cells = [{k: v for k, v in protocol_of(r).items() if k not in ("seed", "trials")} for _, r in recs]
    for (path, _), cell in zip(recs[1:], cells[1:], strict=True):
        if cell != cells[0]:
            raise CompareError(f"{path}: another cell than {recs[0][0]} ({cell} vs {cells[0]}): not one cell to pool")
    seeds = [protocol_of(r)["seed"] for _, r in recs]
    if len(set(seeds)) != len(seeds):
        raise CompareError(f"{paths}: a seed block twice ({seeds}): pooled trials must be distinct")
    metrics = set.intersection(*(set(r["per_trial"]) for _, r in recs))
    return {
        "per_trial": {m: [v for _, r in recs for v in r["per_trial"][m]] for m in sorted(metrics)},
        "cell": recs[0][1].get("cell"),
        "protocol": {
            **cells[0],
            "seed": "+".join(str(s) for s in seeds),
            "trials": sum(protocol_of(r)["trials"] or 0 for _, r in recs),
        },
    }


def protocol_of(rec: dict) -> dict:
    """The cell a record measured, as the cache writes it (``protocol``), from either form."""
    if isinstance(rec.get("protocol"), dict):
        return {k: rec["protocol"].get(k) for k in PAIRING_KEYS}
    cell = rec.get("cell", {})
    return {
        "cube_size_mm": rec.get("cube_mm", cell.get("cube_mm")),
        "speed": abs(rec["speed"]) if rec.get("speed") is not None else cell.get("speed"),
        "direction": cell.get("direction"),
        **{k: rec.get(k) for k in ("trials", "seconds", "seed", "world", "condition")},
    }


def paired(a: dict, b: dict) -> bool:
    """The same cell, trial count and seed: trial i of A met trial i of B's draws."""
    pa, pb = protocol_of(a), protocol_of(b)
    return None not in pa.values() and pa == pb


def trial_values(rec: dict, metric: str) -> list | None:
    """A metric's per-trial values, derived ones included; None where the record lacks them."""
    if metric == "tracking_error":
        # the cell's speed is the command; a cache record's protocol keeps the grid's base speed
        # and names a command condition (command_-0.5) beside it
        speed = (rec.get("cell") or {}).get("speed", protocol_of(rec)["speed"])
        omega = rec["per_trial"].get("omega_z")
        if omega is None or speed is None:
            return None
        return [None if w is None else abs(w - speed) for w in omega]
    return rec["per_trial"].get(metric)


def compare_records(
    a: dict, b: dict, metrics: tuple[str, ...] = COMPARABLE
) -> dict[str, tuple[dict, dict, Comparison]]:
    """{metric: (A's interval, B's interval, the comparison)} for the metrics both records hold."""
    unknown = [m for m in metrics if m not in COMPARABLE]
    if unknown:
        raise CompareError(f"--metrics: unknown {', '.join(unknown)} (known: {' '.join(COMPARABLE)})")
    test = compare_paired if paired(a, b) else compare
    out = {}
    for m in metrics:
        xa, xb = trial_values(a, m), trial_values(b, m)
        if xa is not None and xb is not None:
            out[m] = (bootstrap_ci(xa).to_json(), bootstrap_ci(xb).to_json(), test(xa, xb))
    return out


def report(a: dict, b: dict, names: tuple[str, str], metrics: tuple[str, ...] = COMPARABLE) -> str:
    """The comparison as a markdown table with a line saying which test was used and why."""
    how = (
        "paired by trial (same cell, trials and seed): Wilcoxon signed-rank, matched-pairs r"
        if paired(a, b)
        else f"independent samples (protocols differ: {protocol_of(a)} vs {protocol_of(b)}): Mann-Whitney U, r"
    )
    lines = [
        f"A = {names[0]}, B = {names[1]}; {how}; r > 0: A larger",
        "",
        "| metric | A: mean [95% CI] | B: mean [95% CI] | A - B [95% CI] | p | effect r |",
        "|---|---|---|---|---|---|",
    ]
    for m, (ia, ib, c) in compare_records(a, b, metrics).items():
        js = c.to_json()
        p = "n/a" if js["p"] is None else f"{js['p']:.2g}"
        r = "n/a" if js["effect_r"] is None else f"{js['effect_r']:+.2f}"
        lines.append(f"| {m} | {fmt_ci(ia)} | {fmt_ci(ib)} | {c.diff.fmt()} | {p} | {r} |")
    return "\n".join(lines)
