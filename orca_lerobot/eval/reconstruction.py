"""How well each PT encoder reconstructs what it never sees: the cube's position and the clean joint state.

Protocol (the paper's Fig. 5-6, in simulation), per grid condition (``RECON_CONDITIONS``): N envs
in trial mode for S seconds. One policy drives (by default the first model, the Transformer);
every model reads the same observations with its own per-env window and reports its
reconstruction heads each step, so all models are scored on identical states and the comparison
is paired by env. Per env: RMSE over time of each axis of the object position, and of the position
error's norm (total = sqrt(mean_t |p_hat - p|^2)), in mm, for the models and two baselines (the
constant mean and the last known placement); per joint: RMSE of clean position (rad) and velocity
(rad/s). Across conditions: paired Wilcoxon tests of the pooled (condition, env) RMSEs with
Bonferroni correction (``study_tests``). Each condition is cached (``run_condition``).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from tensordict import TensorDict

from orca_lerobot.eval import paper
from orca_lerobot.eval.recon_scores import (
    BASELINES,
    REPLACE_JUMP_M,
    constant_mean,
    last_known,
    position_rmse_mm,
    rmse,
)
from orca_lerobot.rollout.trials import BatchPolicy, run_trials

PAPER_ENV = 21  # the paper's representative environment
RECON_CONDITIONS = ("nominal", "cube_45", "cube_50", "cube_60", "cube_65", "pushes")


# ---------------------------------------------------------------------------------------------- rollout
# What the study scores, by its names here, from the task's observation keys (sim.observations).
TRUTH_KEYS = {
    "object_pos": "observation.privileged.object_pos",
    "joint_pos_clean": "observation.privileged.joint_pos",
    "joint_vel_clean": "observation.privileged.joint_vel",
    **{k: f"observation.{k}" for k in ("joint_pos", "joint_vel", "motor_pos", "motor_vel")},
}


class ObservingPolicy:
    """A BatchPolicy that lets ``driver`` act and every model observe, recording truth and reconstructions."""

    def __init__(self, driver: BatchPolicy, models: Mapping[str, BatchPolicy]):
        self.driver, self.models = driver, dict(models)
        self.actor = driver.actor
        reads = (driver, *self.models.values())
        self.groups = tuple(dict.fromkeys(g for p in reads for g in p.groups))  # every group any of them reads
        self.truth: list[dict[str, np.ndarray]] = []
        self.pred: dict[str, list[dict[str, np.ndarray]]] = {k: [] for k in self.models}

    def reset(self, ids: np.ndarray | None = None) -> None:
        for m in {id(p): p for p in (self.driver, *self.models.values())}.values():
            m.reset(ids)

    def act(self, groups: TensorDict, raw: dict[str, np.ndarray]) -> np.ndarray:
        self.truth.append({name: raw[key].copy() for name, key in TRUTH_KEYS.items()})
        action = None
        for name, m in self.models.items():
            a = m.act(groups, raw)
            self.pred[name].append({k: v.copy() for k, v in m.last_reconstruction.items()})
            action = a if m is self.driver else action
        return self.driver.act(groups, raw) if action is None else action

    def arrays(self) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
        """Truth and predictions as (S, N, d) arrays."""
        truth = {k: np.stack([f[k] for f in self.truth]) for k in self.truth[0]}
        pred = {n: {k: np.stack([f[k] for f in fs]) for k in fs[0]} for n, fs in self.pred.items()}
        return truth, pred


def load_reconstructing(path: Path):
    """A LeRobot ``pt`` policy folder with its reconstruction heads (a No-Recon student has none)."""
    from orca_lerobot.rollout.load import load_policy

    policy = load_policy(path)
    if getattr(policy, "actor", None) != "pt":
        raise ValueError(f"{path}: reconstruction needs a LeRobot pt policy, got a {policy.actor!r} PPO policy")
    if not policy.policy.config.reconstruction:
        raise ValueError(f"{path}: trained with reconstruction=false, it has no reconstruction heads")
    return policy


# ---------------------------------------------------------------------------------------------- the study over the grid
def study_protocol(condition: str, envs: int, seconds: float, seed: int, speed: float):
    """The cell of one condition of the study: ``envs`` rollouts of ``seconds`` (its records' key)."""
    from orca_lerobot.protocol import EvalProtocol

    return EvalProtocol(trials=envs, seconds=seconds, seed=seed, speed=speed, condition=condition)


def find_condition(condition: str, protocol, models: list[str], cache_dir: str | Path) -> dict | None:
    """The committed record of one condition of the study, for a report whose students' weights are
    not here: same models (by their role), condition and cell; the current code's if there is one,
    else the newest, returned with ``"stale": true`` (a record made by other code, or before records
    said which code made them)."""
    import dataclasses

    from orca_lerobot.eval import cache

    want = dataclasses.asdict(protocol)
    hits = []
    for path in sorted((Path(cache_dir) / "reconstruction").glob(f"{condition}_*.json")):
        rec = cache.read_record(path)
        if rec and rec.get("protocol") == want and rec.get("models") == list(models):
            hits.append(rec)
    return cache.newest_current(hits, "pt")


def study_key(models: Mapping[str, Path], driver: Path | None, protocol, extra: dict) -> str:
    import dataclasses

    from orca_lerobot.eval import cache

    spec = {
        "models": {k: cache.fingerprint(v) for k, v in models.items()},
        "driver": cache.fingerprint(driver) if driver is not None else None,
        "code": cache.code_fingerprint("pt"),
        **dataclasses.asdict(protocol),
        **extra,
    }
    return cache.spec_key(spec)


def run_condition(
    models: Mapping[str, str],
    condition: str,
    envs: int,
    seconds: float,
    seed: int,
    speed: float,
    cache_dir: str,
    driver: str | None = None,
    plot_env: int = PAPER_ENV,
) -> dict:
    """One grid condition of the study, every model observing the same rollout; the numbers (per-env
    object RMSE of the models and the baselines, per-axis and per-joint RMSE, one env's trajectory),
    cached in ``<cache_dir>/reconstruction/`` by the models' weights, the cell and the code."""
    import dataclasses

    import torch

    from orca_lerobot.eval import cache
    from orca_lerobot.eval.conditions import sim_config
    from orca_lerobot.rollout.load import load_policy

    protocol = study_protocol(condition, envs, seconds, seed, speed)
    paths = {k: Path(v) for k, v in models.items()}
    drv = Path(driver) if driver else None
    key = study_key(paths, drv, protocol, {"plot_env": plot_env, "jump": REPLACE_JUMP_M})
    path = Path(cache_dir) / "reconstruction" / f"{condition}_{key}.json"
    if (cached := cache.read_record(path)) is not None:
        return cached
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    loaded = {name: load_reconstructing(p) for name, p in paths.items()}
    drive = load_policy(drv) if drv is not None else next(iter(loaded.values()))
    obs = ObservingPolicy(drive, loaded)
    metrics = run_trials(obs, sim_config(protocol, nthread=1), name=str(drv or next(iter(paths.values()))))
    truth, pred = obs.arrays()
    true_pos = truth["object_pos"]
    predictions = {name: p["object_pos"] for name, p in pred.items()}
    predictions |= {"constant mean": constant_mean(true_pos), "last known": last_known(true_pos)}
    env = min(plot_env, envs - 1)
    out = {
        "condition": condition,
        "protocol": dataclasses.asdict(protocol),
        "code_fingerprint": cache.code_fingerprint("pt"),
        "created": time.time(),
        "models": list(models),
        "driver": str(drv) if drv else next(iter(models)),
        "driver_drops": metrics["dc"],
        "object_total_mm": {},
        "object_axis_mm": {},
        "joint_pos_rad": {},
        "joint_vel_rad_s": {},
        "input_pos_rad": {},
        "sensor_source": {},
        "trajectory": {"env": env, "truth_mm": (true_pos[:, env] * 1000).round(2).tolist()},
    }
    for name, p in predictions.items():
        r = position_rmse_mm(p, true_pos)
        out["object_total_mm"][name] = r["total"].round(4).tolist()
        out["object_axis_mm"][name] = r["axis"].round(4).tolist()
        out["trajectory"][f"{name}_mm"] = (p[:, env] * 1000).round(2).tolist()
    for name, m in loaded.items():
        src = m.policy.config.sensor_source
        out["sensor_source"][name] = src
        out["joint_pos_rad"][name] = rmse(pred[name]["joint_pos"] - truth["joint_pos_clean"]).mean(0).round(5).tolist()
        out["joint_vel_rad_s"][name] = (
            rmse(pred[name]["joint_vel"] - truth["joint_vel_clean"]).mean(0).round(5).tolist()
        )
        out["input_pos_rad"][name] = rmse(truth[f"{src}_pos"] - truth["joint_pos_clean"]).mean(0).round(5).tolist()
    out["wall_s"] = round(time.perf_counter() - t0, 2)
    cache.write_record(path, out, indent=None)
    return out


def study_tests(per_condition: Mapping[str, dict]) -> list[dict]:
    """Paired (condition, env) tests of object RMSE pooled over the conditions: every model pair
    and each model against each baseline (Wilcoxon signed-rank, Bonferroni over these tests)."""
    from orca_lerobot.eval.stats import bonferroni as bonf
    from orca_lerobot.eval.stats import compare_paired

    runs = [r for r in per_condition.values() if r]
    if not runs:
        return []
    names = list(runs[0]["object_total_mm"])
    pooled = {n: np.concatenate([r["object_total_mm"][n] for r in runs]) for n in names}
    models = [n for n in names if n not in BASELINES]
    pairs = list(itertools.combinations(models, 2)) + [(m, b) for m in models for b in BASELINES]
    out = []
    for a, b in pairs:
        c = compare_paired(pooled[a], pooled[b])
        out.append(
            {
                "a": a,
                "b": b,
                "mean_a": float(np.mean(pooled[a])),
                "mean_b": float(np.mean(pooled[b])),
                "diff": c.diff.to_json(),
                "effect_r": c.effect,
                "p": c.p,
                "p_bonferroni": bonf(c.p, len(pairs)),
                "n": c.n_a,
            }
        )
    return out


# ---------------------------------------------------------------------------------------------- markdown
def _paper_total(name: str) -> str:
    m = paper.RECON_RMSE_MM.get(name)
    return f"{m[0]:g} ± {m[1]:g}" if m else "—"


def _fmt_p(p: float) -> str:
    return "n/a" if not np.isfinite(p) else f"{p:.2e}" if p < 1e-3 else f"{p:.3f}"


def study_markdown(per_condition: Mapping[str, dict], tests: list[dict]) -> str:
    """Object RMSE (mean [95% interval] over envs) per condition for the models and the baselines,
    the paper's numbers beside, the pooled tests, and the sentences the numbers say."""
    from orca_lerobot.eval.stats import bootstrap_ci, fmt_ci

    runs = {c: r for c, r in per_condition.items() if r}
    if not runs:
        return "Not run."
    names = list(next(iter(runs.values()))["object_total_mm"])
    lines = ["| Condition | " + " | ".join(names) + " |", "|---" * (1 + len(names)) + "|"]
    for cond, r in runs.items():
        cells = [fmt_ci(bootstrap_ci(r["object_total_mm"][n]).to_json()) for n in names]
        lines.append(f"| {cond} | " + " | ".join(cells) + " |")
    paper_cells = [_paper_total(n) if n in paper.RECON_RMSE_MM else "—" for n in names]
    lines.append("| paper (simulation, 32 envs) | " + " | ".join(paper_cells) + " |")
    lines += [
        "",
        "| A vs B (pooled over conditions and envs) | A mm | B mm | diff A−B [95%] | r | p (Bonferroni) |",
        "|---|---|---|---|---|---|",
    ]
    for t in tests:
        r = "n/a" if not np.isfinite(t["effect_r"]) else f"{t['effect_r']:+.2f}"
        lines.append(
            f"| {t['a']} vs {t['b']} | {t['mean_a']:.2f} | {t['mean_b']:.2f} | {fmt_ci(t['diff'])} | {r} | "
            f"{_fmt_p(t['p_bonferroni'])} |"
        )
    lines += ["", *(f"- {s}" for s in study_describe(runs, tests))]
    return "\n".join(lines)


def study_describe(runs: Mapping[str, dict], tests: list[dict]) -> list[str]:
    out = []
    means = {}
    for r in runs.values():
        for n, v in r["object_total_mm"].items():
            means.setdefault(n, []).append(np.mean(v))
    pooled = {n: float(np.mean(v)) for n, v in means.items()}
    order = sorted(pooled, key=pooled.get)
    out.append(
        f"Mean object-position RMSE over {len(runs)} condition(s), lowest first: "
        + " < ".join(f"{n} ({pooled[n]:.2f} mm)" for n in order)
        + "."
    )
    for t in tests:
        if t["b"] not in BASELINES:
            continue
        sig = np.isfinite(t["p_bonferroni"]) and t["p_bonferroni"] < 0.05
        if t["mean_a"] < t["mean_b"] and sig:
            word = "beats"
        elif t["mean_a"] > t["mean_b"] and sig:
            word = "is worse than"
        else:
            word = "is not distinguishable from"
        out.append(
            f"{t['a']} {word} the {t['b']} baseline ({t['mean_a']:.2f} vs {t['mean_b']:.2f} mm, "
            f"p = {_fmt_p(t['p_bonferroni'])} after Bonferroni)."
        )
    return out
