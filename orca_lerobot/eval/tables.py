"""Tables I-III of the paper with our simulated numbers beside the paper's real-hand numbers.

Every policy the report needs is named once, here (``POLICY_SPECS``): the folder under the
policies root and, for PT students, the variant file ``configs/pt/<name>.yaml`` that defines it.
A folder that is not there is a "not trained" row, so the report can be written before every
ablation exists.
Trials run through ``harness.run_trials`` exactly as ``orca-lerobot evaluate`` does (one env per
trial, trial mode, seeded ``seed + trial``), single-threaded so that they can share the machine.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from orca_lerobot.eval import paper
from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.rollout.trials import run_trials, trial_sim_config
from orca_lerobot.student.train import is_finished, last_pretrained


def _pt_specs() -> dict[str, dict]:
    """One row per variant file ``configs/pt/<name>.yaml`` (its single definition): the file and its title."""
    from orca_lerobot.student.variants import read_variant, variant_files, variant_title

    return {
        name: {"kind": "pt", "config": str(path), "title": variant_title(read_variant(path))}
        for name, path in variant_files().items()
    }


# The one place where report names meet folders: policies/<name>. PT students: the variant files.
POLICY_SPECS: dict[str, dict] = {
    "teacher": {"kind": "ppo", "actor": "teacher"},  # privileged PPO teacher (simulation only)
    "proprio_ppo": {"kind": "ppo", "actor": "proprio"},  # Proprio-PPO baseline
    "extero_ppo": {"kind": "ppo", "actor": "extero"},  # Extero-PPO baseline (camera-like object pose)
    **_pt_specs(),
}

TABLE_I_ROWS: dict[str, str] = {
    "Teacher (privileged)": "teacher",  # not in the paper: the upper bound the students distil
    "Proprio-PPO": "proprio_ppo",
    "Extero-PPO": "extero_ppo",
    "PT-Motor": "pt_motor",
    "PT-Joint": "pt_joint",
}
TABLE_I_CUBES = (55, 65)
WINDOWS = (1, 3, 6, 10)
TABLE_II_ROWS: dict[str, dict[int, str]] = {
    "PT-Joint": {1: "pt_joint_w1", 3: "pt_joint_w3", 6: "pt_joint_w6", 10: "pt_joint"},
    "PT-Motor": {1: "pt_motor_w1", 3: "pt_motor_w3", 6: "pt_motor_w6", 10: "pt_motor"},
}
# Table III is the paper's w/o-sensor configuration (motor, window 10).
TABLE_III_ROWS: dict[str, str] = {
    "No Recon": "pt_motor_norecon",
    "MLP": "pt_motor_mlp",
    "LSTM": "pt_motor_lstm",
    "Transformer": "pt_motor",
}
ABLATION_CUBE = 55
# The reconstruction study's encoders: the Table III students (motor, window 10), as in the paper.
RECON_MODELS: dict[str, str] = {"Transformer": "pt_motor", "LSTM": "pt_motor_lstm", "MLP": "pt_motor_mlp"}

METRIC_HEADERS = {"rpm": "RPM ↑", "ra": "RA (%) ↑", "dfsr": "DFSR (%) ↑", "dc": "DC ↓"}
OURS, PAPER = "ours, simulation", "paper, real hand"


def pt_train_flags(name: str) -> list[str]:
    """The ``orca-lerobot train-pt`` policy flags that make ``policies/<name>`` (a PT student), read
    from its variant file."""
    from orca_lerobot.student.variants import variant_flags

    spec = POLICY_SPECS[name]
    if spec["kind"] != "pt":
        raise ValueError(f"{name} is a PPO policy (orca-lerobot train-teacher), not a PT student")
    return variant_flags(spec["config"])


def resolve_policy(path: str | Path | None) -> Path | None:
    """The policy folder at ``path``: itself, or the ``pretrained_model`` a finished train-pt run leaves;
    None if absent. A killed run's ``checkpoints/last`` loads too, but it is not the student its
    config names, so it does not count as one (its own checkpoint folder can still be named)."""
    if path is None:
        return None
    path = Path(path)
    for candidate in (path, path / "pretrained_model"):
        if (candidate / "config.json").is_file():
            return candidate
    last = last_pretrained(path)
    return last if (last / "config.json").is_file() and is_finished(path) else None


def policy_folders(root: str | Path, names: Sequence[str] | None = None) -> dict[str, Path]:
    """{name: folder} under a policies root: the resolved policy folder, or the expected path when absent."""
    return {n: resolve_policy(Path(root) / n) or Path(root) / n for n in (names or POLICY_SPECS)}


# ---------------------------------------------------------------------------------------------- evaluation
@dataclass
class EvalBudget:
    trials: int = PROTOCOL.trials
    seconds: float = PROTOCOL.seconds
    seed: int = PROTOCOL.seed
    speed: float = PROTOCOL.speed  # |omega*| (rad/s)


@dataclass
class Evaluator:
    """Runs the protocol once per (policy, cube) and remembers it: Table I's PT-Joint is Table II's T=10."""

    budget: EvalBudget
    progress: bool = True
    cache: dict[tuple[str, int], dict] = field(default_factory=dict)
    wall_s: float = 0.0

    def __call__(self, folder: Path, cube_mm: int) -> dict:
        key = (str(Path(folder).resolve()), cube_mm)
        if key not in self.cache:
            import torch

            from orca_lerobot.rollout.load import load_policy

            torch.set_num_threads(1)
            b = self.budget
            t0 = time.perf_counter()
            cfg = trial_sim_config(cube_mm, b.trials, b.seconds, b.seed, b.speed, nthread=1)
            result = run_trials(load_policy(folder), cfg, progress=self.progress)
            result.update({"policy": str(folder), "cube_mm": cube_mm, "wall_s": round(time.perf_counter() - t0, 2)})
            self.wall_s += time.perf_counter() - t0
            self.cache[key] = result
        return self.cache[key]


# ---------------------------------------------------------------------------------------------- formatting
def _num(x: float) -> str:
    return f"{x:.2f}"


def fmt_ours(result: dict, metric: str) -> str:
    m, s = result[metric]["mean"], result[metric]["std"]
    if not math.isfinite(m):
        return "n/a (no turn)"
    return f"{_num(m)} ± {_num(s)}"


def fmt_paper(metric: paper.Metric) -> str:
    m, s = metric
    return f"{m:g}" if s is None else f"{m:g} ± {s:g}"


def _line(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _row_lines(label: str, result: dict | None, paper_row: paper.Row | None, missing: str) -> list[str]:
    if result is None:
        ours = [f"not trained ({missing})"] + ["—"] * 3
    else:
        ours = [fmt_ours(result, k) for k in paper.METRICS]
    theirs = [fmt_paper(paper_row[k]) for k in paper.METRICS] if paper_row else ["not reported"] + ["—"] * 3
    return [_line([f"**{label}**", OURS, *ours]), _line(["", PAPER, *theirs])]


def markdown_table(
    results: Mapping[str, dict | None],
    paper_rows: Mapping[str, paper.Row],
    missing: Mapping[str, str],
    first: str = "Policy",
) -> str:
    """One markdown table, two lines a row: ours (simulation) then the paper's (real hand)."""
    lines = [_line([first, "Result", *METRIC_HEADERS.values()]), _line(["---"] * (2 + len(METRIC_HEADERS)))]
    for label, result in results.items():
        lines += _row_lines(label, result, paper_rows.get(label), missing.get(label, "no folder"))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- tables
def compare_table(
    rows: Mapping[str, Path | None],
    cubes: Sequence[int],
    paper_rows: Mapping[int, Mapping[str, paper.Row]],
    evaluator: Evaluator,
    first: str = "Policy",
) -> dict:
    """Evaluate each row's folder on each cube; markdown per cube.  Missing folders are "not trained"."""
    folders = {label: resolve_policy(p) for label, p in rows.items()}
    missing = {label: str(p) if p else "no folder" for label, p in rows.items() if folders[label] is None}
    ours: dict[int, dict[str, dict | None]] = {}
    jobs = [(c, label) for c in cubes for label in rows]
    for cube, label in tqdm(jobs, desc="tables", unit="eval", disable=not evaluator.progress, leave=False):
        folder = folders[label]
        ours.setdefault(cube, {})[label] = None if folder is None else evaluator(folder, cube)
    markdown = {c: markdown_table(ours[c], paper_rows.get(c, {}), missing, first) for c in cubes}
    return {"ours": ours, "markdown": markdown, "folders": {k: (str(v) if v else None) for k, v in folders.items()}}


def _rows(folders: Mapping[str, Path | None], mapping: Mapping[str, str]) -> dict[str, Path | None]:
    return {label: folders.get(name) for label, name in mapping.items()}


def table_i(folders: Mapping[str, Path | None], evaluator: Evaluator, cubes: Sequence[int] = TABLE_I_CUBES) -> dict:
    """Table I from {policy name: folder} (see POLICY_SPECS for the names)."""
    return compare_table(_rows(folders, TABLE_I_ROWS), cubes, paper.TABLE_I, evaluator)


def window_label(sensor: str, window: int) -> str:
    return f"{sensor}, T={window}"


def table_ii(folders: Mapping[str, Path | None], evaluator: Evaluator, cube: int = ABLATION_CUBE) -> dict:
    rows = {window_label(s, w): folders.get(n) for s, by_w in TABLE_II_ROWS.items() for w, n in by_w.items()}
    theirs = {window_label(s, w): r for s, by_w in paper.TABLE_II.items() for w, r in by_w.items()}
    return compare_table(rows, [cube], {cube: theirs}, evaluator, first="Sensor, window")


def table_iii(folders: Mapping[str, Path | None], evaluator: Evaluator, cube: int = ABLATION_CUBE) -> dict:
    return compare_table(_rows(folders, TABLE_III_ROWS), [cube], {cube: paper.TABLE_III}, evaluator)


# ---------------------------------------------------------------------------------------------- text from numbers
def _ours_mean(result: dict | None, metric: str = "rpm") -> float | None:
    if result is None:
        return None
    m = result[metric]["mean"]
    return m if math.isfinite(m) else None


def ratio_sentence(
    ours: Mapping[str, dict | None],
    theirs: Mapping[str, paper.Row],
    a: str,
    b: str,
    what: str,
    metric: str = "rpm",
    label: str = OURS,
) -> str | None:
    """'A vs B (RPM, what): ours r x (x vs y); paper r x (x vs y).'  None when either side is missing."""
    oa, ob = _ours_mean(ours.get(a), metric), _ours_mean(ours.get(b), metric)
    if oa is None or ob is None or a not in theirs or b not in theirs:
        return None
    pa, pb = theirs[a][metric][0], theirs[b][metric][0]
    mine = f"{oa / ob:.2f}×" if ob > 0 else "n/a (denominator 0)"
    return (
        f"{a} vs {b} ({METRIC_HEADERS[metric].split()[0]}, {what}): {label} {mine} ({_num(oa)} vs {_num(ob)}); "
        f"{PAPER} {pa / pb:.2f}× ({pa:g} vs {pb:g})."
    )


def ranking_sentence(
    ours: Mapping[str, dict | None], theirs: Mapping[str, paper.Row], what: str, label: str = OURS
) -> str | None:
    """Which policy is fastest, and whether the RPM order agrees with the paper's, on the rows both have."""
    common = [k for k in theirs if _ours_mean(ours.get(k)) is not None]
    if len(common) < 2:
        return None
    mine = sorted(common, key=lambda k: -_ours_mean(ours[k]))  # type: ignore[operator]
    paper_order = sorted(common, key=lambda k: -theirs[k]["rpm"][0])
    verdict = "the same order as the paper" if mine == paper_order else "a different order from the paper"
    return (
        f"RPM order ({what}) — {label}: {' > '.join(mine)}; {PAPER}: {' > '.join(paper_order)}: {verdict}. "
        f"Fastest ({label.removeprefix('ours, ')}): {mine[0]} ({_num(_ours_mean(ours[mine[0]]))} RPM)."
    )


def describe_table_i(result: dict, label: str = OURS) -> list[str]:
    """The comparison sentences of Table I; ``label`` names our world (training or proxy)."""
    out = []
    for cube, ours in result["ours"].items():
        theirs = paper.TABLE_I.get(cube, {})
        what = f"{cube} mm"
        out.append(ranking_sentence(ours, theirs, what, label))
        for b in ("Proprio-PPO", "Extero-PPO", "PT-Motor"):
            out.append(ratio_sentence(ours, theirs, "PT-Joint", b, what, label=label))
        teacher = _ours_mean(ours.get("Teacher (privileged)"))
        best = _ours_mean(ours.get("PT-Joint"))
        if teacher is not None and best is not None:
            out.append(
                f"Teacher (privileged, simulation only) on {what}: {_num(teacher)} RPM vs PT-Joint {_num(best)}."
            )
    return [s for s in out if s]


def _mean_over(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if len(v) == len(values) and v else None


def describe_table_ii(result: dict) -> list[str]:
    ((cube, ours),) = result["ours"].items()
    out = []
    for sensor, by_w in paper.TABLE_II.items():
        per_metric = []
        for metric in paper.METRICS:
            m = _mean_over([_ours_mean(ours.get(window_label(sensor, w)), metric) for w in by_w])
            per_metric.append(f"{metric.upper()} {'—' if m is None else _num(m)}")
        theirs = ", ".join(f"{k.upper()} {v:g}" for k, v in paper.TABLE_II_MEAN[sensor].items())
        out.append(f"{sensor} mean over windows — {OURS}: {', '.join(per_metric)}; {PAPER}: {theirs}.")
    for w_lo, w_hi in ((1, 10),):
        mine = [_mean_over([_ours_mean(ours.get(window_label(s, w))) for s in paper.TABLE_II]) for w in (w_lo, w_hi)]
        theirs = [float(np.mean([paper.TABLE_II[s][w]["rpm"][0] for s in paper.TABLE_II])) for w in (w_lo, w_hi)]
        if None not in mine:
            lo, hi = round(mine[0], 2), round(mine[1], 2)
            trend = "rises" if hi > lo else "falls" if hi < lo else "unchanged at two decimals"
            out.append(
                f"Window T={w_lo} → T={w_hi}, RPM averaged over sensors — {OURS}: {_num(mine[0])} → {_num(mine[1])} "
                f"({trend}); {PAPER}: {theirs[0]:.2f} → {theirs[1]:.2f}."
            )
    joint = {w: _ours_mean(ours.get(window_label("PT-Joint", w))) for w in WINDOWS}
    motor = {w: _ours_mean(ours.get(window_label("PT-Motor", w))) for w in WINDOWS}
    wins = [w for w in WINDOWS if joint[w] is not None and motor[w] is not None and joint[w] > motor[w]]
    both = [w for w in WINDOWS if joint[w] is not None and motor[w] is not None]
    if both:
        out.append(f"PT-Joint out-rotates PT-Motor at {len(wins)} of {len(both)} windows in simulation ({cube} mm).")
    return out


def describe_table_iii(result: dict) -> list[str]:
    ((cube, ours),) = result["ours"].items()
    what = f"{cube} mm, motor, T=10"
    out = [ranking_sentence(ours, paper.TABLE_III, what)]
    for b in ("LSTM", "MLP", "No Recon"):
        out.append(ratio_sentence(ours, paper.TABLE_III, "Transformer", b, what))
    tr, nr = ours.get("Transformer"), ours.get("No Recon")
    if tr is not None and nr is not None:
        out.append(
            f"Reconstruction loss off (No Recon) vs on (Transformer): DFSR {fmt_ours(nr, 'dfsr')} vs "
            f"{fmt_ours(tr, 'dfsr')} %, DC {fmt_ours(nr, 'dc')} vs {fmt_ours(tr, 'dc')} in simulation; "
            f"{PAPER}: DFSR {fmt_paper(paper.TABLE_III['No Recon']['dfsr'])} vs "
            f"{fmt_paper(paper.TABLE_III['Transformer']['dfsr'])} %."
        )
    return [s for s in out if s]
