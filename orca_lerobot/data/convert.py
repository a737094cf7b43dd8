"""``orca-lerobot to-schema``: a ``lerobot-record`` / ``lerobot-rollout`` dataset of an ORCA robot
into the shared schema.

LeRobot records a robot's floats as one ``observation.state`` (108 named values, see
``orca_lerobot/robots/features.py``); the shared schema has one key per quantity.  This splits
the state episode by episode with LeRobot's own reader and writer (no parquet by hand).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orca_lerobot.data.episode_info import read_episode_info
from orca_lerobot.data.fast_dataset import FastWindowDataset
from orca_lerobot.data.writer import OrcaDatasetWriter


def to_schema(src: str | Path, out: str | Path, repo_id: str, overwrite: bool = False) -> Path:
    from orca_lerobot.robots.features import STATE_DIM, STATE_KEY, state_names, to_schema

    src = Path(src)
    ds = FastWindowDataset(repo_id, src)
    ft = ds.meta.features.get(STATE_KEY)
    if ft is None or tuple(ft["shape"]) != (STATE_DIM,):
        raise ValueError(f"{src}: '{STATE_KEY}' of shape ({STATE_DIM},) not found: not an ORCA robot recording")
    if list(ft.get("names") or []) != state_names():
        raise ValueError(f"{src}: '{STATE_KEY}' names differ from this version's ORCA robot layout")
    info = {row["episode_index"]: row for row in read_episode_info(src)}
    writer = OrcaDatasetWriter(repo_id, out, privileged=(), overwrite=overwrite, inputs=[src])
    try:
        for ep in np.unique(ds.data["episode_index"]):
            rows = np.flatnonzero(ds.data["episode_index"] == ep)
            frames = to_schema({STATE_KEY: ds.data[STATE_KEY][rows], "action": ds.data["action"][rows]})
            task = ds.task_names[int(ds.data["task_index"][rows[0]])]
            meta = {
                "source": "robot recording",
                "recorded_robot_type": ds.meta.robot_type,
                "source_dataset": str(src),
                "source_episode": int(ep),
                **info.get(int(ep), {}),
            }
            writer.add_episode(frames, task, meta)
        return writer.finalize()
    except BaseException:
        writer.abort()
        raise
