"""``orca-lerobot recover-partial ROOT``: the complete episodes of an interrupted write, as a dataset.

A collect killed at any point (SIGKILL, a crash inside finalize, a power cut after the page cache
reached the disk) leaves ``ROOT.partial`` with ``orca_journal/``: one ``.npz`` per complete episode,
each renamed into place whole, and ``writer.json`` (repo id, keys, how it was made).  Recovery
writes those episodes with the same writer into ``ROOT.recovering``, moves it to ``ROOT`` and only
then removes the ``.partial``.  A ``.partial`` without a journal is left alone.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from orca_lerobot.data.destination import (
    JOURNAL,
    WRITER_INFO,
    DatasetExistsError,
    PartialLock,
    journal_episodes,
    partial_path,
)


class RecoverError(ValueError):
    """Nothing recoverable at the path given; the message says what is there."""


def read_journal_episode(path: Path) -> tuple[dict[str, np.ndarray], str, dict]:
    with np.load(path, allow_pickle=False) as z:
        frames = {k: z[k] for k in z.files if not k.startswith("__")}
        return frames, str(z["__task__"]), json.loads(str(z["__info__"]))


def _privileged(value) -> bool | tuple[str, ...]:
    return tuple(value) if isinstance(value, list) else bool(value)


def recover_partial(root: str | Path, command: str | None = None) -> dict:
    """Write the journal's episodes of ``<root>.partial`` as the dataset ``root``; remove the partial."""
    from orca_lerobot.data.writer import OrcaDatasetWriter

    root = Path(root)
    partial = partial_path(root)
    if not partial.is_dir():
        raise RecoverError(f"{partial} not found: nothing to recover at {root}")
    if not (partial / JOURNAL / WRITER_INFO).is_file():
        raise RecoverError(
            f"{partial} has no {JOURNAL}/{WRITER_INFO}: not a journaled write of orca-lerobot; left as it is"
        )
    if root.exists():
        raise DatasetExistsError(f"{root} exists: recover-partial writes a new dataset there; move it away first")
    lock = PartialLock(partial).acquire()  # refuses while the writer still runs
    try:
        info = json.loads((partial / JOURNAL / WRITER_INFO).read_text())
        files = journal_episodes(partial)
        if not files:
            raise RecoverError(f"{partial}: its journal holds no complete episode; nothing to recover")
        staging = root.with_name(root.name + ".recovering")
        writer = OrcaDatasetWriter(info["repo_id"], root, _privileged(info["privileged"]), partial=staging)
        try:
            for f in files:
                frames, task, ep_info = read_journal_episode(f)
                writer.add_episode(frames, task, ep_info)
            card = {k: info.get(k) for k in ("tool", "command", "config")}
            writer.finalize(card_info={**card, "recovered_by": command or f"orca-lerobot recover-partial {root}"})
        except BaseException:
            writer.abort()
            raise
    finally:
        lock.release()
    shutil.rmtree(partial)
    return {"dataset": str(root), "episodes": len(files), "frames": writer.num_frames, "from": str(partial)}
