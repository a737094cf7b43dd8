"""The reconstruction study's figures, drawn from its cached records (``reconstruction.run_condition``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from orca_lerobot import hand
from orca_lerobot.eval.recon_scores import AXES, BASELINES

GROUP_LABELS = {"wrist": "Wrist", "abd": "ABD", "mcp": "MCP", "pip": "PIP", "dip": "DIP"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


MODEL_COLORS = {"Transformer": "tab:orange", "MLP": "tab:blue", "LSTM": "tab:green"}


def _color(name: str, i: int) -> str:
    return MODEL_COLORS.get(name, f"C{i + 3}")


def _joint_ticks() -> list[str]:
    return [f"{i} {n.replace('_', ' ')}" for i, n in enumerate(hand.JOINT_NAMES)]


def plot_study_bars(per_condition: Mapping[str, dict], path: Path) -> Path:
    """Object RMSE per condition, models and baselines side by side (mean and 95% interval over envs)."""
    from orca_lerobot.eval.stats import bootstrap_ci

    plt = _plt()
    runs = {c: r for c, r in per_condition.items() if r}
    names = list(next(iter(runs.values()))["object_total_mm"])
    width = 0.8 / len(names)
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(runs)), 4.5))
    for i, n in enumerate(names):
        cis = [bootstrap_ci(r["object_total_mm"][n]) for r in runs.values()]
        m = np.array([c.mean for c in cis])
        err = np.array([[c.mean - c.lo for c in cis], [c.hi - c.mean for c in cis]])
        x = np.arange(len(runs)) + (i - (len(names) - 1) / 2) * width
        hatch = "//" if n in BASELINES else None
        color = "lightgray" if n == "constant mean" else "darkgray" if n == "last known" else _color(n, i)
        ax.bar(x, m, width, yerr=err, capsize=2, color=color, hatch=hatch, label=n, edgecolor="k", lw=0.3)
    ax.set_xticks(np.arange(len(runs)), list(runs), rotation=20)
    ax.set_ylabel("object position RMSE (mm)")
    ax.set_title("Object position reconstruction over the grid: models and baselines (simulation)")
    ax.legend(fontsize=8, ncol=len(names))
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_study_trajectory(run: dict, path: Path) -> Path:
    """The paper's figure: one env, x / y / z over time, ground truth and each model (the baselines dashed)."""
    from orca_lerobot.sim.model import CONTROL_DT

    plt = _plt()
    tr = run["trajectory"]
    truth = np.asarray(tr["truth_mm"])
    t = np.arange(len(truth)) * CONTROL_DT
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(t, truth[:, k], color="black", lw=1.6, label="ground truth")
        for i, name in enumerate(run["object_total_mm"]):
            y = np.asarray(tr[f"{name}_mm"])[:, k]
            if name in BASELINES:
                ax.plot(t, y, color="gray", lw=0.8, ls="--" if name == "last known" else ":", label=name)
            else:
                ax.plot(t, y, color=_color(name, i), lw=1.0, label=name)
        ax.set_ylabel(f"{AXES[k]} (mm)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[0].set_title(f"Object position reconstruction, env {tr['env']}, {run['condition']} (simulation)")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_study_joint_heatmap(run: dict, path: Path) -> Path:
    """Models x joints, clean position (rad) and velocity (rad/s) RMSE from one condition's record,
    joints grouped as in the paper."""
    plt = _plt()
    names = list(run["joint_pos_rad"])
    fig, axes = plt.subplots(2, 1, figsize=(12, 2.2 + 1.1 * len(names) * 2))
    bounds = [max(hand.group_indices(g)) + 0.5 for g in hand.GROUPS[:-1]]
    for ax, key, unit in zip(axes, ("joint_pos_rad", "joint_vel_rad_s"), ("rad", "rad/s"), strict=True):
        grid = np.stack([np.asarray(run[key][n]) for n in names])
        im = ax.imshow(grid, aspect="auto", cmap="viridis")
        for (r, c), v in np.ndenumerate(grid):
            ax.text(
                c, r, f"{v:.3f}", ha="center", va="center", fontsize=6, color="white" if v < grid.max() / 2 else "k"
            )
        for b in bounds:
            ax.axvline(b, color="white", lw=1.5)
        ax.set_yticks(range(len(names)), names)
        ax.set_xticks(range(hand.NUM_JOINTS), _joint_ticks(), rotation=60, ha="right", fontsize=7)
        for g in hand.GROUPS:
            idx = hand.group_indices(g)
            ax.text(np.mean(idx), -0.55, GROUP_LABELS[g], ha="center", va="bottom", fontsize=8, weight="bold")
        ax.set_title(f"Clean joint {'position' if unit == 'rad' else 'velocity'} RMSE ({unit})", pad=26)
        fig.colorbar(im, ax=ax, fraction=0.02)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
