"""Write datasets of the shared schema with LeRobot's own ``LeRobotDataset``.

LeRobot 0.6.1's ``DatasetWriter._save_episode_data`` runs ``embed_images`` (a row-by-row
``datasets.map``) on every episode, images or not: 3 ms per frame, a ceiling of about 300
frames/s.  ``StateDatasetWriter`` subclasses it and, for datasets without images or videos,
builds the same Arrow table directly; the chunk/file bookkeeping is LeRobot's, line for line.

A dataset is written beside its destination (``<root>.partial``) and moved into place only after
``finalize()``: an interrupted or failed write never leaves a folder that looks complete.
Whole episodes go through ``save_episode(episode_data=...)``, LeRobot's own episode-buffer path,
so that writing costs one validation per episode instead of one per frame.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from lerobot.datasets.dataset_writer import DatasetWriter
from lerobot.datasets.feature_utils import get_hf_features_from_features
from lerobot.datasets.io_utils import get_file_size_in_mb
from lerobot.datasets.utils import update_chunk_file_indices

from orca_lerobot.data import schema


class StateDatasetWriter(DatasetWriter):
    """LeRobot's writer, minus the per-frame image embedding that state-only data does not need."""

    def _save_episode_data(self, episode_buffer: dict) -> dict:
        if self._meta.image_keys or self._meta.video_keys:
            return super()._save_episode_data(episode_buffer)
        hf_features = get_hf_features_from_features(self._meta.features)
        ep_dict = {key: episode_buffer[key] for key in hf_features}
        table = pa.Table.from_pydict({k: _arrow_column(v) for k, v in ep_dict.items()}, schema=hf_features.arrow_schema)
        ep_num_frames = table.num_rows

        if self._latest_episode is None:
            chunk_idx, file_idx = 0, 0
            global_frame_index = 0
            self._current_file_start_frame = 0
            if self._meta.episodes is not None and len(self._meta.episodes) > 0:
                latest_ep = self._meta.episodes[-1]
                global_frame_index = latest_ep["dataset_to_index"]
                chunk_idx = latest_ep["data/chunk_index"]
                file_idx = latest_ep["data/file_index"]
                chunk_idx, file_idx = update_chunk_file_indices(chunk_idx, file_idx, self._meta.chunks_size)
                self._current_file_start_frame = global_frame_index
        else:
            latest_ep = self._latest_episode
            chunk_idx = latest_ep["data/chunk_index"]
            file_idx = latest_ep["data/file_index"]
            global_frame_index = latest_ep["index"][-1] + 1
            latest_path = self._root / self._meta.data_path.format(chunk_index=chunk_idx, file_index=file_idx)
            latest_size_in_mb = get_file_size_in_mb(latest_path)
            frames_in_current_file = global_frame_index - self._current_file_start_frame
            av_size_per_frame = latest_size_in_mb / frames_in_current_file if frames_in_current_file > 0 else 0
            if latest_size_in_mb + av_size_per_frame * ep_num_frames >= self._meta.data_files_size_in_mb:
                chunk_idx, file_idx = update_chunk_file_indices(chunk_idx, file_idx, self._meta.chunks_size)
                self.close_writer()
                self._current_file_start_frame = global_frame_index

        ep_dict["data/chunk_index"] = chunk_idx
        ep_dict["data/file_index"] = file_idx
        path = self._root / self._meta.data_path.format(chunk_index=chunk_idx, file_index=file_idx)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not self._pq_writer:
            self._pq_writer = pq.ParquetWriter(path, schema=table.schema, compression="snappy", use_dictionary=True)
        self._pq_writer.write_table(table)
        metadata = {
            "data/chunk_index": chunk_idx,
            "data/file_index": file_idx,
            "dataset_from_index": global_frame_index,
            "dataset_to_index": global_frame_index + ep_num_frames,
        }
        self._latest_episode = {**ep_dict, **metadata}
        self._recorded_frames += ep_num_frames
        return metadata


def _arrow_column(values) -> pa.Array:
    a = np.asarray(values)
    if a.ndim == 2:  # fixed-size vectors: a list column, as datasets' Sequence writes them
        return pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1)), a.shape[1])
    return pa.array(a)


class DatasetExistsError(FileExistsError):
    pass


def partial_path(root: Path) -> Path:
    return root.with_name(root.name + ".partial")


class OrcaDatasetWriter:
    def __init__(self, repo_id: str, root: str | Path, privileged: bool | tuple[str, ...], overwrite: bool = False):
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.root = Path(root)
        if self.root.exists():
            if not overwrite:
                raise DatasetExistsError(f"{self.root} exists; pass overwrite=True (--overwrite) to replace it")
        self.partial = partial_path(self.root)
        if self.partial.exists():
            shutil.rmtree(self.partial)  # the leftovers of an interrupted write
        self.partial.parent.mkdir(parents=True, exist_ok=True)
        self.features = schema.features(privileged)
        self.dataset = LeRobotDataset.create(
            repo_id=repo_id,
            fps=schema.FPS,
            features=self.features,
            root=self.partial,
            robot_type=schema.ROBOT_TYPE,
            use_videos=False,
        )
        d = self.dataset
        # keep LeRobot's own (unused) writer referenced: its __del__ would finalize the shared metadata
        self._unused_writer = d.writer
        d.writer = StateDatasetWriter(
            meta=d.meta, root=d.root, rgb_encoder=None, depth_encoder=None, encoder_threads=None, batch_encoding_size=1
        )
        self.episode_info: list[dict] = []
        self.overwrite = overwrite
        self.num_frames = 0

    @property
    def num_episodes(self) -> int:
        return len(self.episode_info)

    def add_episode(self, frames: dict[str, np.ndarray], task: str, info: dict | None = None) -> None:
        """One whole episode: every schema key as a (T, dim) array; ``info`` goes to the sidecar."""
        missing = [k for k in self.features if k not in frames]
        if missing:
            raise KeyError(f"episode lacks schema keys: {', '.join(missing)}")
        length = len(frames["action"])
        if length == 0:
            raise ValueError("an episode needs at least one frame")
        buffer: dict = {"size": length, "task": [task] * length, "episode_index": self.num_episodes}
        buffer["frame_index"] = np.arange(length)
        buffer["index"] = np.zeros(length, dtype=np.int64)  # both filled in by save_episode
        buffer["task_index"] = np.zeros(length, dtype=np.int64)
        buffer["timestamp"] = np.arange(length, dtype=np.float32) / schema.FPS
        for key, ft in self.features.items():
            v = np.asarray(frames[key], dtype=np.float32)
            if v.shape != (length, *ft["shape"]):
                raise ValueError(f"{key}: shape {v.shape}, expected {(length, *ft['shape'])}")
            if not np.isfinite(v).all():
                raise ValueError(f"{key}: NaN or inf in episode {self.num_episodes}")
            buffer[key] = v
        self.dataset.save_episode(episode_data=buffer)
        self.episode_info.append({"episode_index": self.num_episodes, "length": length, "task": task, **(info or {})})
        self.num_frames += length

    def finalize(self) -> Path:
        self.dataset.finalize()
        with (self.partial / schema.EPISODE_INFO).open("w") as f:
            for row in self.episode_info:
                f.write(json.dumps(row) + "\n")
        if self.root.exists():
            shutil.rmtree(self.root)
        self.partial.rename(self.root)
        return self.root

    def abort(self) -> None:
        """Drop what was written; the destination is left as it was."""
        # finalize first: LeRobot flushes buffered episode metadata when the dataset is collected,
        # which would re-create the folder after it was removed
        try:
            self.dataset.finalize()
        finally:
            shutil.rmtree(self.partial, ignore_errors=True)

    def __enter__(self) -> OrcaDatasetWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.finalize()
        else:
            self.abort()


def read_episode_info(root: str | Path) -> list[dict]:
    path = Path(root) / schema.EPISODE_INFO
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
