"""Content fingerprints of files and datasets, and the record of which dataset trained a student.

The dataset a student was trained on is fingerprinted when it trains (``dataset.json`` beside its
weights), not when it is evaluated: a dataset re-collected at the same root would otherwise be
credited with weights it never trained.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TRAINING_DATA = "dataset.json"  # beside the weights: what train-pt trained them on


def files_sha256(base: Path, files: list[Path]) -> str:
    """sha256 over each file's path (relative to ``base``) and bytes, in the given order, 16 hex digits."""
    h = hashlib.sha256()
    for p in files:
        h.update(str(p.relative_to(base)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def dataset_fingerprint(root: str | Path) -> str | None:
    """sha256 of a LeRobot dataset's files (data/ and meta/), 16 hex digits; None if it is not here.
    A relative root is the repository's."""
    base = Path(root) if Path(root).is_absolute() else ROOT / root
    files = sorted(p for sub in ("data", "meta") for p in (base / sub).rglob("*") if p.is_file())
    return files_sha256(base, files) if files else None


def write_training_data(folder: Path, repo_id: str, root: str | Path | None, fingerprint: str | None) -> Path:
    """``folder/dataset.json``: the dataset's repo id, root and content fingerprint at training time."""
    path = Path(folder) / TRAINING_DATA
    path.write_text(json.dumps({"repo_id": repo_id, "root": str(root) if root else None, "fingerprint": fingerprint}))
    return path


def read_training_data(folder: str | Path) -> dict | None:
    """What ``write_training_data`` recorded in ``folder``, None for weights trained before it existed."""
    path = Path(folder) / TRAINING_DATA
    return json.loads(path.read_text()) if path.is_file() else None
