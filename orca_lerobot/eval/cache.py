"""Evaluation results on disk, keyed by what makes them: the policy's weights, the protocol cell
(condition, world, cube, command, trials, seconds, seed) and the simulation's code.

A report rerun then evaluates only what changed: new weights, a new cell, or a change to the
physics or the policy code (``CODE``: the task, its constants, the adapters, the grid), which
rightly invalidates every result. Records are small JSON (per-trial values, with the git commit and fingerprints) and
are committed under ``reports/evals/`` so the report regenerates without retraining.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import subprocess
import time
from functools import cache
from pathlib import Path

from orca_lerobot.data.fingerprint import files_sha256, read_training_data
from orca_lerobot.protocol import EvalProtocol

ROOT = Path(__file__).resolve().parents[2]
CACHE_DIR = ROOT / "reports" / "evals"
CARD_FILES = {"README.md", "eval.json", "learning_curve.csv", "learning_curve.png", "throughput.json"}
# What every evaluation's numbers depend on besides the weights: the task and its constants, the
# command path, the rollout, the grid. (Collection is not on the path: changing it must not
# invalidate every result.)
CODE = (
    "orca_lerobot/sim",
    "orca_lerobot/rollout",
    "orca_lerobot/command.py",
    "orca_lerobot/constants.py",
    "orca_lerobot/hand.py",
    "orca_lerobot/schema.py",
    "configs/eval/grid.yaml",
)
NOT_ON_THE_PATH = {"orca_lerobot/rollout/collect.py"}
# The adapter each kind of policy (its config.json "type") runs on top of CODE, so that a change to
# one kind's adapter re-evaluates that kind's records only.
ADAPTERS = {
    "orca_rsl_rl_mlp": ("orca_lerobot/rollout/rsl_rl_policy.py",),
    "orca_rsl_rl_pair": ("orca_lerobot/rollout/rsl_rl_policy.py", "orca_lerobot/rollout/pair_policy.py"),
    "pt": ("orca_lerobot/rollout/lerobot_policy.py", "orca_lerobot/policies"),
}


def fingerprint(policy_dir: str | Path) -> str:
    """sha256 of the policy's weights and configs (cards and plots left out), 16 hex digits."""
    root = Path(policy_dir)
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.name not in CARD_FILES)
    if not files:
        raise FileNotFoundError(f"{root}: no policy files to fingerprint")
    return files_sha256(root, files)


def policy_kind(policy_dir: str | Path) -> str:
    """The kind of a policy folder (its config.json "type"), one of ``ADAPTERS``."""
    cfg_file = Path(policy_dir) / "config.json"
    try:
        kind = json.loads(cfg_file.read_text()).get("type")
    except (OSError, json.JSONDecodeError, AttributeError) as exc:
        raise ValueError(f"{cfg_file}: no policy type to fingerprint its code by ({exc})") from exc
    if kind not in ADAPTERS:
        raise ValueError(f"{cfg_file}: policy type {kind!r} has no adapter in eval.cache.ADAPTERS")
    return kind


def _sources(rel: str) -> list[Path]:
    path = ROOT / rel
    return sorted(path.rglob("*.py")) if path.is_dir() else [path]


@cache
def code_fingerprint(kind: str | None = None) -> str:
    """sha256 of the source an evaluation of ``kind`` runs: ``CODE`` less every adapter, then the
    kind's own adapter (None: no policy, a scripted driver). Results depend on the physics."""
    if kind is not None and kind not in ADAPTERS:
        raise ValueError(f"unknown policy kind {kind!r}; known: {sorted(ADAPTERS)}")
    adapters = {f for rels in ADAPTERS.values() for rel in rels for f in _sources(rel)}
    common = [
        f
        for rel in CODE
        for f in _sources(rel)
        if f not in adapters and str(f.relative_to(ROOT)) not in NOT_ON_THE_PATH
    ]
    own = [f for rel in ADAPTERS.get(kind, ()) for f in _sources(rel)]
    return files_sha256(ROOT, common + own)


def is_current(record: dict, kind: str | None = None) -> bool:
    """Whether the current code made the record (its own ``policy_kind`` unless ``kind`` is given);
    a record that names no code or no kind is not."""
    kind = kind or record.get("policy_kind")
    return kind in ADAPTERS and record.get("code_fingerprint") == code_fingerprint(kind)


def git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def cell_key(policy_fp: str, protocol: EvalProtocol, kind: str) -> str:
    return spec_key({"policy": policy_fp, "code": code_fingerprint(kind), **dataclasses.asdict(protocol)})


def record_path(
    policy_dir: str | Path, protocol: EvalProtocol, cache_dir: Path = CACHE_DIR, name: str | None = None
) -> Path:
    """``<cache_dir>/<name>/<condition>_<world>_<key>.json``; ``name`` defaults to the folder's name
    (the report's policy name, so its records stay findable after its weights leave the tree)."""
    name = name or Path(policy_dir).resolve().name
    key = cell_key(fingerprint(policy_dir), protocol, policy_kind(policy_dir))
    return cache_dir / name / f"{protocol.condition}_{protocol.world}_{key}.json"


def spec_key(spec: dict) -> str:
    """20 hex digits of sha256 over a record's spec (what made it), keys sorted."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:20]


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None  # a damaged record is re-evaluated, never trusted


def read_record(path: Path) -> dict | None:
    """The record at ``path``; None when there is none or it is damaged."""
    return _read(path) if path.is_file() else None


def write_record(path: Path, record: dict, indent: int | None = 1) -> None:
    """Write a record atomically (a killed run leaves no half-written result that looks valid)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(record, indent=indent, allow_nan=False) + "\n")
    os.replace(tmp, path)


def load(
    policy_dir: str | Path, protocol: EvalProtocol, cache_dir: Path = CACHE_DIR, name: str | None = None
) -> dict | None:
    return read_record(record_path(policy_dir, protocol, cache_dir, name))


def find_by_name(name: str, protocol: EvalProtocol, cache_dir: Path = CACHE_DIR) -> dict | None:
    """The committed record of a policy whose weights are not here (an ablation rebuilt by
    ``make students``): same protocol cell, preferring the current code; the newest such record.
    A record made by other code is returned with ``"stale": true`` (the report says so)."""
    want = dataclasses.asdict(protocol)
    hits = []
    for path in sorted((cache_dir / name).glob(f"{protocol.condition}_{protocol.world}_*.json")):
        rec = _read(path)
        if rec is not None and rec.get("protocol") == want:
            hits.append(rec)
    return newest_current(hits)


def newest_current(hits: list[dict], kind: str | None = None) -> dict | None:
    """Of the records that match a cell, the current code's if any, else any; the newest of those,
    with ``"stale"`` saying whether other code made it (a record that names no code counts so).
    ``kind``: the policy kind the records are of, when they do not say (``is_current``)."""
    if not hits:
        return None
    current = [r for r in hits if is_current(r, kind)]
    best = max(current or hits, key=lambda r: r.get("created", 0))
    return {**best, "stale": not current}


def training(policy_dir: str | Path) -> dict | None:
    """What trained the weights: a PT student's dataset (repo id and root from its
    ``train_config.json``, the content fingerprint train-pt recorded in ``dataset.json``: None for
    weights trained before it did) and seed; a PPO actor's simulation seed from its ``config.json``;
    None for a folder that says neither (a pair of specialists)."""
    root = Path(policy_dir)
    if (root / "train_config.json").is_file():
        cfg = json.loads((root / "train_config.json").read_text())
        ds = cfg.get("dataset") or {}
        fp = (read_training_data(root) or {}).get("fingerprint")
        return {
            "dataset": ds.get("repo_id"),
            "dataset_root": ds.get("root"),
            "dataset_fingerprint": fp,
            "seed": cfg.get("seed"),
        }
    if (root / "config.json").is_file():
        sim = (json.loads((root / "config.json").read_text()).get("train_config") or {}).get("sim") or {}
        if "seed" in sim:
            return {"seed": sim["seed"]}
    return None


def store(
    policy_dir: str | Path,
    protocol: EvalProtocol,
    result: dict,
    cache_dir: Path = CACHE_DIR,
    name: str | None = None,
) -> dict:
    """Write the record atomically; returns it: the result with the protocol, fingerprints, what
    trained the weights and the git commit."""
    record = {
        **result,
        "protocol": dataclasses.asdict(protocol),
        "policy_fingerprint": fingerprint(policy_dir),
        "policy_kind": (kind := policy_kind(policy_dir)),
        "training": training(policy_dir),
        "code_fingerprint": code_fingerprint(kind),
        "git_commit": git_commit(),
        "created": round(time.time(), 1),
    }
    write_record(record_path(policy_dir, protocol, cache_dir, name), record)
    return record


def prune_stale(names: list[str], cache_dir: Path = CACHE_DIR) -> int:
    """Remove the records of these policies (their weights are here, so any cell they need is
    re-evaluated) that other code made: they can never be served again. Returns how many."""
    removed = 0
    for name in names:
        for path in (cache_dir / name).glob("*.json"):
            rec = _read(path)
            if rec is not None and not is_current(rec):
                path.unlink()
                removed += 1
    return removed
