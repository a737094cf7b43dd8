"""Joint command vs actual position with no cube and 45 / 55 / 65 mm cubes (the paper's Fig. 4).

The paper's claim: without a cube the joints follow their commands (points on y = x); a cube
blocks fingers (volume) and loads them (weight), so the deviation grows with cube size and the
joint readings carry the object's presence and size.  Here the sim is driven in trial mode, one
sim per condition, either by a policy folder or, when none is given, by a scripted sweep: every
finger joint moves sinusoidally about the task's pre-grasp home pose (+- ``amplitude`` of its
half ROM, ``period_s`` a cycle, the wrist held), which closes the fingers onto the cube and opens
them again whatever the policies can do.  Each step records the joint command actually sent
(``applied``, after the EMA), the clean joint position it produced, the joint-sensor reading and
the motor-encoder estimate; the deviation (actual - command) is scored per joint and condition
as RMSE and mean signed error, for the joint sensor, the motor estimate and the true position.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tensordict import TensorDict

from orca_lerobot import hand, schema
from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.rollout.trials import BatchPolicy, run_trials, trial_sim_config

CONDITIONS: dict[str, int | None] = {"no cube": None, "45 mm": 45, "55 mm": 55, "65 mm": 65}
JOINTS = ("thumb_mcp", "thumb_pip", "index_mcp", "ring_mcp")  # the paper's panels (a)-(d)
# schema keys as the gym env names them (schema.env_key)
SOURCES = {"joint sensor": "joint_pos", "motor estimate": "motor_pos", "true position": "privileged.joint_pos"}
FIGURE_SOURCES = {src: key for src, key in SOURCES.items() if key != "privileged.joint_pos"}  # one scatter each
FINGERS = [i for i, j in enumerate(hand.JOINTS) if j.group != "wrist"]
COLORS = {"no cube": "tab:gray", "45 mm": "tab:blue", "55 mm": "tab:orange", "65 mm": "tab:red"}


class SweepPolicy:
    """Scripted closing/opening: the ``orca_sweep`` teleoperator's sine wave, for N envs at once."""

    actor = "teacher"  # reads no observation; any env groups do
    groups: tuple[str, ...] = ()

    def __init__(self, amplitude: float = 0.4, period_s: float = 4.0, fps: float = 20.0):
        from orca_lerobot.sim.task import TaskConfig
        from orca_lerobot.teleoperators.orca_sweep.orca_sweep import swept_joints, wave

        self.wave = wave
        self.center = TaskConfig().home_pose()
        self.center[hand.WRIST_INDEX] = 0.0
        self.span = np.zeros(hand.NUM_JOINTS)
        self.span[swept_joints("all")] = amplitude * 0.5 * (hand.ROM_HIGH - hand.ROM_LOW)[swept_joints("all")]
        self.ticks_per_period = fps * period_s
        self.tick = 0

    def target(self, tick: int) -> np.ndarray:
        return hand.clamp_to_rom(self.center + self.span * self.wave("sine", tick / self.ticks_per_period))

    def reset(self, ids: np.ndarray | None = None) -> None:
        if ids is None:
            self.tick = 0

    def act(self, groups: TensorDict, raw: dict[str, np.ndarray]) -> np.ndarray:
        q = self.target(self.tick)
        self.tick += 1
        return np.tile(q, (len(raw["observation.goal"]), 1))


class RecordingPolicy:
    """Wraps a BatchPolicy; keeps, per step, the command last sent and what it produced."""

    KEYS = ("prev_command", *SOURCES.values())

    def __init__(self, inner: BatchPolicy):
        self.inner, self.actor, self.groups = inner, inner.actor, inner.groups
        self.frames: list[dict[str, np.ndarray]] = []

    def reset(self, ids: np.ndarray | None = None) -> None:
        self.inner.reset(ids)

    def act(self, groups: TensorDict, raw: dict[str, np.ndarray]) -> np.ndarray:
        self.frames.append({k: raw[schema.OBSERVATION_PREFIX + k].copy() for k in self.KEYS})
        return self.inner.act(groups, raw)

    def arrays(self) -> dict[str, np.ndarray]:
        """(S, N, 17), without the reset frame (where command and position coincide by construction)."""
        return {k: np.stack([f[k] for f in self.frames[1:]]) for k in self.KEYS}


def deviation_deg(actual: np.ndarray, command: np.ndarray) -> dict[str, float]:
    """RMSE and mean signed error of actual - command, in degrees (arrays of any shape)."""
    err = np.rad2deg(np.asarray(actual) - np.asarray(command))
    return {"rmse_deg": float(np.sqrt(np.mean(err**2))), "mean_signed_deg": float(np.mean(err))}


def record(
    cube_mm: int | None, policy: BatchPolicy, envs: int, seconds: float, seed: int, speed: float, progress: bool
) -> dict[str, np.ndarray]:
    rec = RecordingPolicy(policy)
    run_trials(rec, trial_sim_config(cube_mm, envs, seconds, seed, speed, nthread=1), progress=progress)
    return rec.arrays()


def score(data: dict[str, dict[str, np.ndarray]]) -> dict:
    """{condition: {joint: {source: deviation}}} for the paper's four joints and the mean over all finger joints."""
    out: dict = {}
    for cond, d in data.items():
        out[cond] = {}
        for joint in (*JOINTS, "all fingers"):
            idx = FINGERS if joint == "all fingers" else [hand.joint_index(joint)]
            out[cond][joint] = {
                src: deviation_deg(d[key][..., idx], d["prev_command"][..., idx]) for src, key in SOURCES.items()
            }
    return out


def plot_scatter(data: dict[str, dict[str, np.ndarray]], key: str, label: str, path: Path) -> Path:
    """Four panels (the paper's joints): command vs reading, a colour per condition, and y = x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 4.2))
    for ax, joint, tag in zip(axes, JOINTS, "abcd", strict=True):
        j = hand.joint_index(joint)
        lo, hi = np.inf, -np.inf
        for cond, d in data.items():
            x, y = np.rad2deg(d["prev_command"][..., j]).ravel(), np.rad2deg(d[key][..., j]).ravel()
            ax.scatter(x, y, s=4, alpha=0.5, color=COLORS[cond], label=cond)
            lo, hi = min(lo, x.min(), y.min()), max(hi, x.max(), y.max())
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="y = x")
        ax.set_title(f"({tag}) {joint.replace('_', ' ')}")
        ax.set_xlabel("joint command (deg)")
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, markerscale=3)
    fig.suptitle(f"Joint command vs {label} (simulation)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown(result: dict) -> str:
    dev = result["deviation"]
    conds = list(dev)
    lines = []
    for src in SOURCES:
        lines += [
            f"**{src}** − command: RMSE (mean signed error), degrees",
            "",
            "| Joint | " + " | ".join(conds) + " |",
            "|---" * (1 + len(conds)) + "|",
        ]
        for joint in dev[conds[0]]:
            cells = [
                f"{dev[c][joint][src]['rmse_deg']:.2f} ({dev[c][joint][src]['mean_signed_deg']:+.2f})" for c in conds
            ]
            lines.append(f"| {joint.replace('_', ' ')} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [f"- {s}" for s in describe(result)]
    return "\n".join(lines)


def describe(result: dict) -> list[str]:
    """Does the deviation grow with cube size, as the paper says?  Said from the numbers."""
    dev = result["deviation"]
    conds = list(dev)
    out = []
    for src in SOURCES:
        rising = []
        for joint in JOINTS:
            r = [dev[c][joint][src]["rmse_deg"] for c in conds]
            if all(b > a for a, b in zip(r, r[1:], strict=False)):
                rising.append(joint)
        first, last = conds[0], conds[-1]
        a, b = dev[first]["all fingers"][src]["rmse_deg"], dev[last]["all fingers"][src]["rmse_deg"]
        out.append(
            f"{src}: deviation RMSE rises strictly from {first} to {last} for {len(rising)} of {len(JOINTS)} joints"
            f" ({', '.join(rising) or 'none'}); over all finger joints {a:.2f}° ({first}) vs {b:.2f}° ({last})."
        )
    return out


def per_env_deviation(data: dict[str, dict[str, np.ndarray]], source: str = "joint sensor") -> dict[str, list[float]]:
    """{condition: per-env RMSE (deg) of the source's reading minus the command over all finger joints}:
    the blocks of claim 6's trend test (env i is seeded alike in every condition)."""
    key = SOURCES[source]
    out = {}
    for cond, d in data.items():
        err = np.rad2deg(d[key][..., FINGERS] - d["prev_command"][..., FINGERS])  # (S, N, J)
        out[cond] = np.sqrt(np.mean(err**2, axis=(0, 2))).round(5).tolist()
    return out


def run_study(
    out_dir: str,
    cache_dir: str,
    policy_dir: str | None = None,
    envs: int = 8,
    seconds: float = 20.0,
    seed: int = PROTOCOL.seed,
    speed: float = PROTOCOL.speed,
) -> dict:
    """The study through the cache (``<cache_dir>/tracking/<key>.json``: the driver's weights or the
    sweep, the budget, the code); the scatter figures are drawn when it runs (or when absent)."""
    from orca_lerobot.eval import cache

    spec = {
        "driver": cache.fingerprint(policy_dir) if policy_dir else "sweep",
        "envs": envs,
        "seconds": seconds,
        "seed": seed,
        "speed": speed,
        "code": cache.code_fingerprint(cache.policy_kind(policy_dir) if policy_dir else None),
    }
    path = Path(cache_dir) / "tracking" / f"{cache.spec_key(spec)}.json"
    out = Path(out_dir)
    figures_there = all((out / f"tracking_{key}.png").is_file() for key in FIGURE_SOURCES.values())
    if figures_there and (cached := cache.read_record(path)) is not None:
        return cached
    import torch

    from orca_lerobot.rollout.load import load_policy

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    policy = load_policy(policy_dir) if policy_dir else SweepPolicy()
    data = {c: record(mm, policy, envs, seconds, seed, speed, False) for c, mm in CONDITIONS.items()}
    out.mkdir(parents=True, exist_ok=True)
    figures = {
        src: str(plot_scatter(data, key, src, out / f"tracking_{key}.png")) for src, key in FIGURE_SOURCES.items()
    }
    result = {
        "driver": policy_dir or "scripted sweep (amplitude 0.4 half ROM, 4 s period)",
        "envs": envs,
        "seconds": seconds,
        "seed": seed,
        "speed": speed,
        "deviation": score(data),
        "per_env_deviation_deg": {src: per_env_deviation(data, src) for src in SOURCES},
        "figures": figures,
        "wall_s": round(time.perf_counter() - t0, 2),
    }
    cache.write_record(path, result)
    return result
