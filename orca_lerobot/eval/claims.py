"""The paper's claims as a table of tests: each compares policies over the cells where it has
power (the grid's hard conditions and the reality proxy, not only the nominal cell), with the
effect size, a Bonferroni-corrected p-value across the whole table and a verdict.

A claim's comparison pools the per-trial values of its cells (the same cells for both policies,
so the pool is balanced) and applies ``stats.compare``: the Mann-Whitney U test and the
rank-biserial effect r (P(A beats B) - P(B beats A) per trial, signed so that > 0 is the paper's
direction). Cells come from ``eval.cell`` and its cache, so a rerun evaluates only what changed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.eval.stats import bonferroni, bootstrap_ci, compare, fmt_ci, verdict
from orca_lerobot.protocol import PROTOCOL, EvalProtocol

# Where a claim is tested: the nominal cell, the grid's hard conditions and the proxy.
HARD = ("nominal", "cube_65", "hand_friction_x0.8", "cube_friction_low", "sensor_noise_x2", "latency_plus1", "pushes")


@dataclass(frozen=True)
class Comparison:
    claim: int
    text: str
    better: str  # the policy the paper finds better
    worse: str
    metric: str  # a per-trial metric of eval.cell
    higher_is_better: bool
    conditions: tuple[str, ...] = HARD
    proxy: bool = True  # also in the reality proxy's nominal cell


NORECON = "pt_motor_norecon"


def comparisons() -> list[Comparison]:
    """Claims 1, 2, 3 and 5 of the paper, as policy pairs (claims 4 and 6 are the reconstruction
    and tracking studies' own tests)."""
    out = [
        Comparison(1, "PT-Joint rotates faster than Proprio-PPO", "pt_joint", "proprio_ppo", "rpm", True),
        Comparison(1, "PT-Joint rotates faster than Extero-PPO", "pt_joint", "extero_ppo", "rpm", True),
    ]
    for w in (1, 3, 6, 10):
        joint, motor = ("pt_joint", "pt_motor") if w == 10 else (f"pt_joint_w{w}", f"pt_motor_w{w}")
        out.append(Comparison(2, f"joint sensing beats motor encoders, window {w}", joint, motor, "rpm", True))
    for w in (1, 3, 6):
        out.append(Comparison(3, f"a window of 10 beats {w} (joint)", "pt_joint", f"pt_joint_w{w}", "rpm", True))
    out += [
        Comparison(5, "removing reconstruction adds drops (motor, T=10)", "pt_motor", "pt_motor_norecon", "dc", False),
        Comparison(
            5, "removing reconstruction lowers DFSR (motor, T=10)", "pt_motor", "pt_motor_norecon", "dfsr", True
        ),
    ]
    return out


def cells(c: Comparison, base: EvalProtocol) -> list[EvalProtocol]:
    out = [dataclasses.replace(base, condition=name) for name in c.conditions]
    if c.proxy:
        out.append(dataclasses.replace(base, world="proxy"))
    return out


def pooled(policy_dir: Path, protocols: list[EvalProtocol], metric: str, run: Callable = evaluate_cell) -> np.ndarray:
    values = []
    for p in protocols:
        values += run(policy_dir, p)["per_trial"][metric]
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def claims_table(policies: dict[str, Path], base: EvalProtocol = PROTOCOL, run: Callable = evaluate_cell) -> list[dict]:
    """One row per comparison whose two policies exist; Bonferroni over the rows that ran."""
    rows = []
    todo = [c for c in comparisons() if c.better in policies and c.worse in policies]
    for c in todo:
        ps = cells(c, base)
        a = pooled(policies[c.better], ps, c.metric, run)
        b = pooled(policies[c.worse], ps, c.metric, run)
        cmp = compare(a, b)
        sign = 1 if c.higher_is_better else -1
        rows.append(
            {
                "claim": c.claim,
                "text": c.text,
                "metric": c.metric,
                "better": c.better,
                "worse": c.worse,
                "cells": [f"{p.world}:{p.condition}" for p in ps],
                "a": bootstrap_ci(a).to_json(),
                "b": bootstrap_ci(b).to_json(),
                "effect_r": None if not np.isfinite(cmp.effect) else round(sign * cmp.effect, 3),
                "p": None if not np.isfinite(cmp.p) else float(cmp.p),
                "p_bonferroni": None if not np.isfinite(cmp.p) else bonferroni(cmp.p, len(todo)),
                "verdict": verdict(cmp, sign, m=len(todo)),
            }
        )
    return rows


def markdown(rows: list[dict]) -> str:
    lines = [
        "| # | claim | metric | A (paper: better) | B | A: mean [95% CI] | B: mean [95% CI] | effect r "
        "| p (Bonferroni) | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = "n/a" if r["p_bonferroni"] is None else f"{r['p_bonferroni']:.2g}"
        e = "n/a" if r["effect_r"] is None else f"{r['effect_r']:+.2f}"
        lines.append(
            f"| {r['claim']} | {r['text']} | {r['metric']} | {r['better']} | {r['worse']} | {fmt_ci(r['a'])} | "
            f"{fmt_ci(r['b'])} | {e} | {p} | {r['verdict']} |"
        )
    return "\n".join(lines)
