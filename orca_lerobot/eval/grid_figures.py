"""The robustness grid as pictures: a heatmap per policy (conditions x metrics) and one figure that
sets every policy's RPM side by side over the conditions (mean and 95% interval)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

METRICS = {"rpm": "RPM", "ra": "RA %", "dfsr": "DFSR %", "dc": "DC", "omega_z": "omega_z"}
HIGHER_IS_BETTER = {"rpm": True, "ra": True, "dfsr": True, "dc": False, "omega_z": True}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def heatmap(title: str, grid: Mapping[str, Mapping[str, float | None]], path: Path) -> Path:
    """``grid[condition][metric]`` = mean; each column coloured on its own scale (green: better)."""
    plt = _plt()
    conds, metrics = list(grid), list(METRICS)
    vals = np.array([[np.nan if grid[c].get(m) is None else grid[c][m] for m in metrics] for c in conds], dtype=float)
    shade = np.full_like(vals, np.nan)
    for j, m in enumerate(metrics):
        col = vals[:, j]
        if np.isfinite(col).any():
            lo, hi = np.nanmin(col), np.nanmax(col)
            z = (col - lo) / (hi - lo) if hi > lo else np.full_like(col, 0.5)
            shade[:, j] = z if HIGHER_IS_BETTER[m] else 1 - z
    fig, ax = plt.subplots(figsize=(6.5, 0.32 * len(conds) + 1.4))
    ax.imshow(np.ma.masked_invalid(shade), aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
    for (r, c), v in np.ndenumerate(vals):
        ax.text(
            c,
            r,
            "n/a" if not np.isfinite(v) else f"{v:.1f}" if abs(v) >= 10 else f"{v:.2f}",
            ha="center",
            va="center",
            fontsize=7,
        )
    ax.set_xticks(range(len(metrics)), [METRICS[m] for m in metrics])
    ax.set_yticks(range(len(conds)), conds, fontsize=7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def compare_policies(intervals: Mapping[str, Mapping[str, dict | None]], path: Path, metric: str = "rpm") -> Path:
    """``intervals[policy][condition]`` = {"mean", "lo", "hi"}: a dot per policy and condition, with its interval."""
    plt = _plt()
    policies = list(intervals)
    conds = list(dict.fromkeys(c for p in policies for c in intervals[p]))
    fig, ax = plt.subplots(figsize=(8, 0.3 * len(conds) + 1.6))
    dy = 0.8 / max(1, len(policies))
    for i, p in enumerate(policies):
        ys, xs, lo, hi = [], [], [], []
        for k, c in enumerate(conds):
            ci = intervals[p].get(c)
            if ci is None or ci.get("mean") is None:
                continue
            ys.append(k + (i - (len(policies) - 1) / 2) * dy)
            xs.append(ci["mean"])
            lo.append(ci["mean"] - ci["lo"])
            hi.append(ci["hi"] - ci["mean"])
        ax.errorbar(xs, ys, xerr=[lo, hi], fmt="o", ms=3, lw=1, capsize=2, label=p, color=f"C{i}")
    ax.set_yticks(range(len(conds)), conds, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel(f"{METRICS.get(metric, metric)} (mean, 95% interval over trials)")
    ax.set_title("The robustness grid: every Table I policy (simulation)", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
