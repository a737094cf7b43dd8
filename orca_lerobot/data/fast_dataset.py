"""A windowed reader of state-only LeRobot v3 datasets, with ``LeRobotDataset``'s item layout.

LeRobot 0.6.1 serves a 10-step window of this schema in about 40 ms per sample (Hugging Face
``datasets`` row formatting, measured here): 25 samples/s against the thousands a CPU training
step consumes.  This reader loads the parquet tables once into numpy and returns the very same
items (every feature, ``<key>_is_pad`` for windowed keys, the index columns and ``task``), with
``batch(indices)`` to build a collated batch without per-sample Python.  ``meta`` is LeRobot's own
``LeRobotDatasetMetadata``; windows clamp to the episode's first/last frame and flag the padding,
as LeRobot does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import torch

INDEX_KEYS = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def _column(table: pa.Table, key: str) -> np.ndarray:
    c = table.column(key).combine_chunks()
    if pa.types.is_list(c.type) or pa.types.is_fixed_size_list(c.type):
        return np.asarray(c.flatten()).reshape(len(c), -1)
    return c.to_numpy()


class FastWindowDataset(torch.utils.data.Dataset):
    def __init__(
        self,
        repo_id: str,
        root: str | Path,
        delta_indices: dict[str, list[int]] | None = None,
        episodes: list[int] | None = None,
    ):
        from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

        self.root = Path(root)
        self.meta = LeRobotDatasetMetadata(repo_id, root=self.root)
        if self.meta.video_keys or self.meta.image_keys:
            raise ValueError(f"{self.root}: FastWindowDataset reads state-only datasets (this one has images)")
        files = sorted((self.root / "data").rglob("*.parquet"))
        if not files:
            raise FileNotFoundError(f"{self.root}/data holds no parquet file")
        tables = [pq.read_table(f) for f in files]
        self.features = [
            k for k, ft in self.meta.features.items() if ft["dtype"] not in ("string",) and k not in INDEX_KEYS
        ]
        cols: dict[str, list[np.ndarray]] = {k: [] for k in (*self.features, *INDEX_KEYS)}
        for t in tables:
            for k in cols:
                cols[k].append(_column(t, k))
        self.data = {k: np.concatenate(v) for k, v in cols.items()}
        order = np.argsort(self.data["index"], kind="stable")
        self.data = {k: v[order] for k, v in self.data.items()}
        for k in self.features:
            self.data[k] = self.data[k].astype(np.float32).reshape(len(order), *self.meta.features[k]["shape"])
        ep = self.data["episode_index"]
        if episodes is not None:
            keep = np.isin(ep, episodes)
            self.data = {k: v[keep] for k, v in self.data.items()}
            ep = self.data["episode_index"]
        # first/last row of each row's episode, for clamping windows
        change = np.flatnonzero(np.diff(ep)) + 1
        starts = np.concatenate([[0], change])
        ends = np.concatenate([change, [len(ep)]]) - 1
        run = np.repeat(np.arange(len(starts)), np.diff(np.concatenate([starts, [len(ep)]])))
        self.ep_first, self.ep_last = starts[run], ends[run]
        self.delta_indices = {k: np.asarray(v, dtype=int) for k, v in (delta_indices or {}).items()}
        tasks = self.meta.tasks
        self.task_names = {int(i): name for name, i in zip(tasks.index, tasks["task_index"], strict=True)}

    @property
    def num_frames(self) -> int:
        return len(self.data["index"])

    @property
    def num_episodes(self) -> int:
        return len(np.unique(self.data["episode_index"]))

    def __len__(self) -> int:
        return self.num_frames

    def batch(self, rows: np.ndarray) -> dict:
        """A collated batch: (B, T, ...) for windowed keys with ``<key>_is_pad`` (B, T), (B, ...) else."""
        rows = np.asarray(rows)
        out: dict = {}
        for k in self.features:
            v = self.data[k]
            if k in self.delta_indices:
                want = rows[:, None] + self.delta_indices[k][None]
                got = np.clip(want, self.ep_first[rows][:, None], self.ep_last[rows][:, None])
                out[k] = torch.from_numpy(v[got])
                out[f"{k}_is_pad"] = torch.from_numpy(got != want)
            else:
                out[k] = torch.from_numpy(v[rows])
        for k in INDEX_KEYS:
            out[k] = torch.from_numpy(self.data[k][rows])
        out["task"] = [self.task_names[int(i)] for i in self.data["task_index"][rows]]
        return out

    def __getitem__(self, idx: int) -> dict:
        b = self.batch(np.array([idx]))
        return {k: v[0] for k, v in b.items()}
