"""How sure a result is: bootstrap intervals, two-sample tests, effect sizes, Bonferroni.

A cell's interval resamples its trials; a variant trained with several seeds resamples the seeds,
then the trials within each (a hierarchical bootstrap), so that a seed's luck widens the interval
instead of hiding in it. Two policies are compared with the Mann-Whitney U test (per-trial RPM and
drop counts are far from normal: drops are mostly 0 with a long tail) and the difference of
means with its bootstrap interval; the effect size is the rank-biserial correlation r in [-1, 1]
(the probability that a trial of A beats one of B, minus the reverse). Paired samples (the same
envs under two models) take the Wilcoxon signed-rank test, and an ordered trend Page's test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

N_BOOT = 4000
LEVEL = 0.95


def _clean(x) -> np.ndarray:
    a = np.asarray([v for v in np.ravel(np.asarray(x, dtype=object)) if v is not None], dtype=float)
    return a[np.isfinite(a)]


def fmt_ci(ci: dict, digits: int = 2) -> str:
    """An interval as ``Interval.to_json`` (and the cache's ``ci95``) holds it: ``mean [lo, hi]``,
    ``n/a`` when undefined."""
    if ci.get("mean") is None:
        return "n/a"
    return f"{ci['mean']:.{digits}f} [{ci['lo']:.{digits}f}, {ci['hi']:.{digits}f}]"


@dataclass(frozen=True)
class Interval:
    mean: float
    lo: float
    hi: float
    n: int

    def fmt(self, digits: int = 2) -> str:
        return fmt_ci(self.to_json(), digits)

    def to_json(self) -> dict:
        finite = self.n > 0 and np.isfinite(self.mean)
        return {k: (round(float(getattr(self, k)), 4) if finite else None) for k in ("mean", "lo", "hi")} | {
            "n": self.n
        }


def bootstrap_ci(values, seed: int = 0, n_boot: int = N_BOOT, level: float = LEVEL) -> Interval:
    """Mean of the trials and its percentile bootstrap interval (undefined trials left out)."""
    x = _clean(values)
    if len(x) == 0:
        return Interval(float("nan"), float("nan"), float("nan"), 0)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), (n_boot, len(x)))].mean(axis=1)
    a = (1 - level) / 2
    return Interval(float(x.mean()), float(np.quantile(means, a)), float(np.quantile(means, 1 - a)), len(x))


def hierarchical_ci(groups: list, seed: int = 0, n_boot: int = N_BOOT, level: float = LEVEL) -> Interval:
    """Trials grouped by training seed: resample seeds, then trials within each."""
    gs = [g for g in (_clean(g) for g in groups) if len(g)]
    if len(gs) <= 1:
        return bootstrap_ci(gs[0] if gs else [], seed, n_boot, level)
    rng = np.random.default_rng(seed)
    means = np.empty(n_boot)
    for b in range(n_boot):
        picked = [gs[i] for i in rng.integers(0, len(gs), len(gs))]
        means[b] = np.mean([g[rng.integers(0, len(g), len(g))].mean() for g in picked])
    a = (1 - level) / 2
    grand = float(np.mean([g.mean() for g in gs]))
    return Interval(grand, float(np.quantile(means, a)), float(np.quantile(means, 1 - a)), sum(len(g) for g in gs))


@dataclass(frozen=True)
class Comparison:
    diff: Interval  # mean(a) - mean(b), bootstrap interval
    p: float  # two-sided Mann-Whitney U
    effect: float  # rank-biserial r: P(a > b) - P(a < b)
    n_a: int
    n_b: int

    def to_json(self) -> dict:
        return {
            "diff": self.diff.to_json(),
            "p": None if not np.isfinite(self.p) else float(self.p),
            "effect_r": None if not np.isfinite(self.effect) else round(float(self.effect), 4),
            "n_a": self.n_a,
            "n_b": self.n_b,
        }


def compare(a, b, seed: int = 0, n_boot: int = N_BOOT) -> Comparison:
    """A vs B on per-trial values (higher is better is the caller's reading)."""
    x, y = _clean(a), _clean(b)
    if len(x) == 0 or len(y) == 0:
        nan = float("nan")
        return Comparison(Interval(nan, nan, nan, 0), nan, nan, len(x), len(y))
    rng = np.random.default_rng(seed)
    d = x[rng.integers(0, len(x), (n_boot, len(x)))].mean(1) - y[rng.integers(0, len(y), (n_boot, len(y)))].mean(1)
    alpha = (1 - LEVEL) / 2
    diff = Interval(float(x.mean() - y.mean()), float(np.quantile(d, alpha)), float(np.quantile(d, 1 - alpha)), 0)
    if np.all(x == x[0]) and np.all(y == x[0]):
        return Comparison(diff, 1.0, 0.0, len(x), len(y))  # identical constants: no evidence either way
    u, p = sps.mannwhitneyu(x, y, alternative="two-sided")
    effect = 2.0 * u / (len(x) * len(y)) - 1.0
    return Comparison(diff, float(p), float(effect), len(x), len(y))


def bonferroni(p: float, m: int) -> float:
    return float(min(1.0, p * m)) if np.isfinite(p) else float("nan")


def verdict(comparison: Comparison, expected_sign: int, m: int, alpha: float = 0.05) -> str:
    """``agrees`` when the corrected test rejects equality in the paper's direction, ``disagrees``
    when it rejects it the other way, ``inconclusive`` otherwise."""
    p = bonferroni(comparison.p, m)
    if not np.isfinite(p) or p >= alpha:
        return "inconclusive"
    return "agrees" if np.sign(comparison.effect) == expected_sign else "disagrees"


def compare_paired(a, b) -> Comparison:
    """A vs B on paired values (the same env, state or seed in both): the Wilcoxon signed-rank test
    and the matched-pairs rank-biserial r (the share of rank mass where a > b minus where a < b)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    nan = float("nan")
    if len(x) == 0:
        return Comparison(Interval(nan, nan, nan, 0), nan, nan, 0, 0)
    d = x - y
    diff = bootstrap_ci(d)
    nz = d[d != 0]
    if len(nz) == 0:
        return Comparison(diff, 1.0, 0.0, len(x), len(y))
    ranks = sps.rankdata(np.abs(nz))
    effect = float((ranks[nz > 0].sum() - ranks[nz < 0].sum()) / ranks.sum())
    p = float(sps.wilcoxon(x, y, zero_method="wilcox").pvalue)
    return Comparison(diff, p, effect, len(x), len(y))


@dataclass(frozen=True)
class Trend:
    rho: float  # mean Spearman correlation of value with the ordered condition, within blocks
    p: float  # Page's L test (one-sided: values rise with the order)
    n_blocks: int

    def to_json(self) -> dict:
        return {
            "rho": None if not np.isfinite(self.rho) else round(float(self.rho), 4),
            "p": None if not np.isfinite(self.p) else float(self.p),
            "n_blocks": self.n_blocks,
        }


def trend(blocks) -> Trend:
    """Do values rise with an ordered condition?  ``blocks``: (n_blocks, k) values, a row per block
    (the same env seeded alike in every condition), columns in the hypothesized increasing order.
    Page's L test for an ordered alternative, and the mean within-block Spearman rho as its effect."""
    m = np.asarray(blocks, dtype=float)
    m = m[np.isfinite(m).all(axis=1)]
    n, k = m.shape if m.ndim == 2 else (0, 0)
    if n == 0 or k < 3:
        return Trend(float("nan"), float("nan"), n)
    order = np.arange(k, dtype=float)
    rhos = [sps.spearmanr(order, row).statistic if np.ptp(row) > 0 else 0.0 for row in m]
    p = float(sps.page_trend_test(m).pvalue) if n >= 2 else float("nan")
    return Trend(float(np.mean(rhos)), p, n)


# ---------------------------------------------------------------------------------------------- paired t-tests
