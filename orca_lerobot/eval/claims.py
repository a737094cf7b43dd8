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
from scipy import stats

from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.eval.stats import bonferroni, bootstrap_ci, compare, compare_paired, fmt_ci, trend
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
    """Claims 1, 2, 3 and 5 of the paper, as policy pairs (claims 4 and 6 come from the
    reconstruction and tracking studies: ``reconstruction_rows``, ``tracking_rows``)."""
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


def _row(claim, text, metric, better, worse, cells, a, b, effect, p, sign) -> dict:
    return {
        "claim": claim,
        "text": text,
        "metric": metric,
        "better": better,
        "worse": worse,
        "cells": cells,
        "a": a,
        "b": b,
        "effect_r": None if not np.isfinite(effect) else round(sign * effect, 3),
        "p": None if not np.isfinite(p) else float(p),
        "_sign": sign,
        "_effect": effect,
    }


def seed_test(a: list[float], b: list[float]) -> float | None:
    """Welch's t on the training seeds' means (the seed as the unit, uncorrected); None under two
    seeds a side. A seed's spread the trials cannot see shows here."""
    if len(a) < 2 or len(b) < 2:
        return None
    p = stats.ttest_ind(a, b, equal_var=False).pvalue
    return float(p) if np.isfinite(p) else None


def policy_rows(
    policies: dict[str, Path],
    base: EvalProtocol = PROTOCOL,
    run: Callable = evaluate_cell,
    seed_means: Callable[[Path, list[EvalProtocol], str], list[float]] | None = None,
    stale: frozenset[str] = frozenset(),
    mixed: frozenset[str] = frozenset(),
) -> list[dict]:
    """Claims 1, 2, 3, 5: one row per comparison whose two policies exist (uncorrected); with
    ``seed_means`` (each training seed's mean over the pooled cells), also the seed-level test.
    A policy in ``stale`` (its cells read from records that other code made) is compared only with
    another such: a difference across two physics models is no ablation's effect. A policy in
    ``mixed`` (some training seeds' cells of the current code, some of other code) with none."""
    rows = []
    for c in (c for c in comparisons() if c.better in policies and c.worse in policies):
        if (c.better in stale) != (c.worse in stale) or c.better in mixed or c.worse in mixed:
            continue
        ps = cells(c, base)
        a = pooled(policies[c.better], ps, c.metric, run)
        b = pooled(policies[c.worse], ps, c.metric, run)
        cmp = compare(a, b)
        sign = 1 if c.higher_is_better else -1
        rows.append(
            _row(
                c.claim,
                c.text,
                c.metric,
                c.better,
                c.worse,
                [f"{p.world}:{p.condition}" for p in ps],
                bootstrap_ci(a).to_json(),
                bootstrap_ci(b).to_json(),
                cmp.effect,
                cmp.p,
                sign,
            )
        )
        if seed_means is not None:
            sa, sb = seed_means(policies[c.better], ps, c.metric), seed_means(policies[c.worse], ps, c.metric)
            rows[-1].update({"p_seeds": seed_test(sa, sb), "n_seeds": [len(sa), len(sb)]})
    return rows


# Claim 4: the reconstruction study's encoders (names as eval.tables.RECON_MODELS) and its baselines.
CLAIM_4 = (
    ("Transformer", "LSTM", "object-position RMSE: Transformer < LSTM (motor, T=10)"),
    ("LSTM", "MLP", "object-position RMSE: LSTM < MLP (motor, T=10)"),
    ("Transformer", "constant mean", "object-position RMSE: Transformer < the constant-mean predictor"),
    ("Transformer", "last known", "object-position RMSE: Transformer < the last-known position"),
)


def reconstruction_rows(per_condition: dict[str, dict]) -> list[dict]:
    """Claim 4 from the reconstruction study's records: per-env RMSE paired by (condition, env),
    pooled over the conditions; Wilcoxon signed-rank, lower is better."""
    runs = {c: r for c, r in per_condition.items() if r}
    rows = []
    for better, worse, text in CLAIM_4:
        if not runs or any(n not in next(iter(runs.values()))["object_total_mm"] for n in (better, worse)):
            continue
        a = np.concatenate([r["object_total_mm"][better] for r in runs.values()])
        b = np.concatenate([r["object_total_mm"][worse] for r in runs.values()])
        cmp = compare_paired(a, b)
        rows.append(
            _row(
                4,
                text,
                "rmse_mm",
                better,
                worse,
                [f"sim:{c}" for c in runs],
                bootstrap_ci(a).to_json(),
                bootstrap_ci(b).to_json(),
                cmp.effect,
                cmp.p,
                -1,
            )
        )
    return rows


def tracking_rows(tracking: dict | None, source: str = "joint sensor") -> list[dict]:
    """Claim 6 from the tracking study: the per-env deviation (reading - command, all finger joints)
    rises over no cube < 45 < 55 < 65 mm; Page's trend test, effect the within-env Spearman rho."""
    if not tracking or "per_env_deviation_deg" not in tracking:
        return []
    per = tracking["per_env_deviation_deg"][source]
    conds = list(per)
    blocks = np.array([per[c] for c in conds]).T  # (envs, conditions)
    t = trend(blocks)
    first, last = conds[0], conds[-1]
    return [
        _row(
            6,
            f"joint command-vs-actual deviation ({source}) grows with cube size ({' < '.join(conds)})",
            "deviation_deg",
            last,
            first,
            [f"sim:{c}" for c in conds],
            bootstrap_ci(per[last]).to_json(),
            bootstrap_ci(per[first]).to_json(),
            t.rho,
            t.p,
            1,
        )
    ]


def finalize(rows: list[dict], alpha: float = 0.05) -> list[dict]:
    """Bonferroni across the whole table, and each row's verdict: ``agrees`` when the corrected test
    rejects in the paper's direction, ``disagrees`` the other way, ``inconclusive`` otherwise."""
    m = len(rows)
    out = []
    for r in rows:
        r = dict(r)
        sign, effect = r.pop("_sign"), r.pop("_effect")
        p = bonferroni(r["p"], m) if r["p"] is not None else float("nan")
        r["p_bonferroni"] = None if not np.isfinite(p) else p
        if not np.isfinite(p) or p >= alpha or not np.isfinite(effect):
            r["verdict"] = "inconclusive"
        else:
            r["verdict"] = "agrees" if np.sign(effect) == sign else "disagrees"
        out.append(r)
    return out


def claims_table(
    policies: dict[str, Path],
    base: EvalProtocol = PROTOCOL,
    run: Callable = evaluate_cell,
    extra: list[dict] | None = None,
    seed_means: Callable[[Path, list[EvalProtocol], str], list[float]] | None = None,
    stale: frozenset[str] = frozenset(),
    mixed: frozenset[str] = frozenset(),
) -> list[dict]:
    """Every claim that can be tested: the policy comparisons (claims 1, 2, 3, 5) and ``extra`` rows
    (claims 4 and 6, from ``reconstruction_rows`` / ``tracking_rows``); Bonferroni over all of them."""
    rows = policy_rows(policies, base, run, seed_means, stale, mixed) + list(extra or [])
    return finalize(sorted(rows, key=lambda r: r["claim"]))


def markdown(rows: list[dict]) -> str:
    lines = [
        "| # | claim | metric | A (paper: better or larger) | B | A: mean [95% CI] | B: mean [95% CI] | effect r "
        "| p (Bonferroni) | verdict | p (seeds: Welch, uncorrected) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = "n/a" if r["p_bonferroni"] is None else f"{r['p_bonferroni']:.2g}"
        e = "n/a" if r["effect_r"] is None else f"{r['effect_r']:+.2f}"
        ps = "n/a" if r.get("p_seeds") is None else f"{r['p_seeds']:.2g} ({r['n_seeds'][0]} vs {r['n_seeds'][1]})"
        lines.append(
            f"| {r['claim']} | {r['text']} | {r['metric']} | {r['better']} | {r['worse']} | {fmt_ci(r['a'])} | "
            f"{fmt_ci(r['b'])} | {e} | {p} | {r['verdict']} | {ps} |"
        )
    return "\n".join(lines)
