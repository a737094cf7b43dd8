"""Training checkpoints that cannot execute code when loaded.

A pickle (``torch.load(weights_only=False)``) runs whatever its author put in it, so a checkpoint
from someone else could run their code.  Here a checkpoint is one safetensors file: every tensor
(actor, critic, optimizer moments, torch's RNG state) under a path-like key, and everything else
(optimizer hyperparameters, iteration, numpy RNG states, wall time, the config) as JSON in the
file's own header metadata, with each tensor's place marked ``{"__tensor__": key}``.  One file
keeps the write atomic (``os.replace``); nothing in it is code.

Runs started before this format have ``checkpoint.pt``.  It is read with
``torch.load(weights_only=True)``: PyTorch's restricted unpickler, which builds tensors and plain
containers only and refuses every other global.  What those checkpoints hold (tensors, numbers,
strings, the numpy bit generators' states as dicts of ints) passes it without an allow-list; the
next save writes the new format.
"""

from __future__ import annotations

import json
import math
import os
import pickle
from pathlib import Path

import torch

CHECKPOINT = "checkpoint.safetensors"
LEGACY_CHECKPOINT = "checkpoint.pt"
META_KEY = "orca_checkpoint"
FORMAT = "orca-checkpoint-1"


class CheckpointError(ValueError):
    """A checkpoint that cannot be read safely; the message names the file."""


def _encode(obj, tensors: dict[str, torch.Tensor], path: str):
    """``obj`` as JSON, its tensors moved into ``tensors`` under their path."""
    if isinstance(obj, torch.Tensor):
        tensors[path] = obj.detach().cpu().contiguous().clone()  # clone: safetensors refuses shared storage
        return {"__tensor__": path}
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else {"__float__": repr(obj)}
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v, tensors, f"{path}/{i}") for i, v in enumerate(obj)]}
    if isinstance(obj, list):
        return [_encode(v, tensors, f"{path}/{i}") for i, v in enumerate(obj)]
    if isinstance(obj, dict):
        if all(isinstance(k, str) and not k.startswith("__") for k in obj):
            return {k: _encode(v, tensors, f"{path}/{k}") for k, v in obj.items()}
        return {
            "__items__": [
                [_encode(k, tensors, f"{path}/k{i}"), _encode(v, tensors, f"{path}/{i}")]
                for i, (k, v) in enumerate(obj.items())
            ]
        }
    if hasattr(obj, "item") and getattr(obj, "shape", None) == ():  # a numpy scalar
        return _encode(obj.item(), tensors, path)
    raise TypeError(f"checkpoint: cannot store {type(obj).__name__} at {path or '/'}")


def _decode(obj, tensors: dict[str, torch.Tensor]):
    if isinstance(obj, list):
        return [_decode(v, tensors) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "__tensor__" in obj:
        return tensors[obj["__tensor__"]]
    if "__float__" in obj:
        return float(obj["__float__"])
    if "__tuple__" in obj:
        return tuple(_decode(v, tensors) for v in obj["__tuple__"])
    if "__items__" in obj:
        return {_decode(k, tensors): _decode(v, tensors) for k, v in obj["__items__"]}
    return {k: _decode(v, tensors) for k, v in obj.items()}


def save_checkpoint(state: dict, path: Path) -> Path:
    """Write ``state`` atomically (beside, then rename)."""
    from safetensors.torch import save_file

    path.parent.mkdir(parents=True, exist_ok=True)
    tensors: dict[str, torch.Tensor] = {}
    meta = json.dumps(_encode(state, tensors, ""), allow_nan=False)
    tmp = path.with_name(path.name + ".tmp")
    save_file(tensors, str(tmp), metadata={META_KEY: meta, "format": FORMAT})
    os.replace(tmp, path)
    return path


def is_safetensors(path: Path) -> bool:
    """A safetensors file starts with its header's length (8 bytes) and the JSON header; a
    ``torch.save`` file is a zip (``PK``) or a bare pickle."""
    with Path(path).open("rb") as f:
        head = f.read(9)
    return len(head) == 9 and head[8:9] == b"{"


def load_checkpoint(path: Path) -> dict:
    """A checkpoint of either format (told by its content, since rsl_rl names its snapshots
    ``model_<it>.pt``), read without running code."""
    if not is_safetensors(path):
        return load_legacy(path)
    from safetensors import safe_open

    try:
        with safe_open(str(path), framework="pt") as f:
            meta = (f.metadata() or {}).get(META_KEY)
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except Exception as exc:  # noqa: BLE001 - safetensors raises its own error types
        raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from exc
    if meta is None:
        raise CheckpointError(f"{path}: no {META_KEY} metadata: not a train-teacher checkpoint")
    return _decode(json.loads(meta), tensors)


def load_legacy(path: Path) -> dict:
    """An older run's ``checkpoint.pt`` through PyTorch's restricted unpickler."""
    try:
        return torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(
            f"{path}: refused: it holds objects beyond tensors, numbers and containers, which loading could "
            f"execute ({first})"
        ) from exc


def find_checkpoint(run_dir: Path) -> Path | None:
    """The run's checkpoint: the newer of the two formats when both exist (a legacy run resumed
    by this version writes the new one beside the old)."""
    found = [p for p in (run_dir / CHECKPOINT, run_dir / LEGACY_CHECKPOINT) if p.is_file()]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None
