"""Write datasets of the shared schema with LeRobot's own ``LeRobotDataset``.

LeRobot 0.6.1's ``DatasetWriter._save_episode_data`` runs ``embed_images`` (a row-by-row
``datasets.map``) on every episode, images or not: 3 ms per frame, a ceiling of about 300
frames/s.  ``StateDatasetWriter`` subclasses it and, for datasets without images or videos,
builds the same Arrow table directly; the chunk/file bookkeeping is LeRobot's, line for line.
Its ``save_episode`` is LeRobot's for state-only data with three per-frame costs taken out (a
pandas task lookup per frame, ``np.stack`` over rows, and per-column histogram statistics:
``episode_stats`` gives LeRobot's ``compute_episode_stats`` values bit for bit, vectorized), and
``info.json``/``stats.json``, which LeRobot rewrites whole after every episode, written once by
``finalize`` (the running totals and stats are LeRobot's, updated as it updates them).

A dataset is written beside its destination (``<root>.partial``) and moved into place only after
``finalize()``: an interrupted or failed write never leaves a folder that looks complete.  What may
be replaced, the lock on the ``.partial`` and the refusal to delete an interrupted one are
``orca_lerobot.data.destination``'s; with ``journal=True`` every episode is also saved whole in
``<root>.partial/orca_journal/`` before LeRobot writes it, so that a write killed at any point
(SIGKILL, a crash inside ``finalize``) is recovered by ``orca-lerobot recover-partial ROOT``.
Whole episodes go through ``save_episode(episode_data=...)``, LeRobot's own episode-buffer path,
so that writing costs one validation per episode instead of one per frame.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from lerobot.datasets.compute_stats import (
    DEFAULT_QUANTILES,
    RunningQuantileStats,
    aggregate_stats,
    get_feature_stats,
)
from lerobot.datasets.dataset_writer import DatasetWriter
from lerobot.datasets.feature_utils import get_hf_features_from_features, validate_episode_buffer
from lerobot.datasets.io_utils import get_file_size_in_mb, write_info, write_stats
from lerobot.datasets.utils import update_chunk_file_indices
from lerobot.utils.utils import flatten_dict

from orca_lerobot import schema
from orca_lerobot.data.destination import (
    JOURNAL,
    DatasetBusyError,
    DatasetExistsError,
    PartialLock,
    check_destination,
    check_partial_free,
    journal_episodes,
    move_into_place,
    partial_path,
    write_writer_info,
)

__all__ = ["DatasetExistsError", "OrcaDatasetWriter", "partial_path"]


class StateDatasetWriter(DatasetWriter):
    """LeRobot's writer, minus the per-frame image embedding that state-only data does not need."""

    def save_episode(self, episode_data: dict | None = None, parallel_encoding: bool = True) -> None:
        """LeRobot's ``save_episode`` for a whole state-only episode, minus its per-frame Python."""
        if episode_data is None or self._meta.image_keys or self._meta.video_keys:
            return super().save_episode(episode_data, parallel_encoding)
        buffer = episode_data
        validate_episode_buffer(buffer, self._meta.total_episodes, self._meta.features)
        length = buffer.pop("size")
        tasks = buffer.pop("task")
        episode_tasks = list(set(tasks))
        episode_index = buffer["episode_index"]
        buffer["index"] = np.arange(self._meta.total_frames, self._meta.total_frames + length)
        buffer["episode_index"] = np.full((length,), episode_index)
        self._meta.save_episode_tasks(episode_tasks)
        task_index = {task: self._meta.get_task_index(task) for task in episode_tasks}
        buffer["task_index"] = np.array([task_index[task] for task in tasks])
        for key, ft in self._meta.features.items():
            if key in ("index", "episode_index", "task_index"):
                continue
            values = buffer[key]
            values = values if isinstance(values, np.ndarray) else np.stack(values)  # stacking rows: a copy
            if tuple(ft["shape"]) == (1,) and ft["dtype"] != "string":
                values = values.reshape(length)
            buffer[key] = values
        ep_stats = episode_stats(buffer, self._meta.features)
        ep_metadata = self._save_episode_data(buffer)
        self._save_episode_meta(episode_index, length, episode_tasks, ep_stats, ep_metadata)

    def _save_episode_meta(
        self, episode_index: int, length: int, tasks: list[str], ep_stats: dict, ep_metadata: dict
    ) -> None:
        """``LeRobotDatasetMetadata.save_episode`` but for its info.json and stats.json writes."""
        meta = self._meta
        episode_dict = {"episode_index": episode_index, "tasks": tasks, "length": length}
        episode_dict.update(ep_metadata)
        episode_dict.update(flatten_dict({"stats": ep_stats}))
        meta._save_episode_metadata(episode_dict)
        meta.info.total_episodes += 1
        meta.info.total_frames += length
        meta.info.total_tasks = len(meta.tasks)
        meta.info.splits = {"train": f"0:{meta.info.total_episodes}"}
        meta.stats = aggregate_stats([meta.stats, ep_stats]) if meta.stats is not None else ep_stats
        self._meta_unwritten = True

    def finalize(self) -> None:
        """info.json and stats.json as LeRobot leaves them after the last episode, then LeRobot's finalize."""
        if getattr(self, "_meta_unwritten", False):
            write_info(self._meta.info, self._meta.root)
            write_stats(self._meta.stats, self._meta.root)
            self._meta_unwritten = False
        super().finalize()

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


_BINS = RunningQuantileStats()._num_quantile_bins  # LeRobot's histogram resolution (5000)


def episode_stats(buffer: dict, features: dict) -> dict[str, dict[str, np.ndarray]]:
    """``compute_episode_stats`` for numeric features, the same values and dtypes."""
    return {k: vector_stats(v) for k, v in buffer.items() if features[k]["dtype"] not in ("string", "language")}


def vector_stats(array: np.ndarray, quantiles: list[float] | None = None) -> dict[str, np.ndarray]:
    """``get_feature_stats(array, axis=0, keepdims=array.ndim == 1)`` for (T,) or (T, d) arrays, all
    columns at once: one histogram of 5000 bins per column as ``RunningQuantileStats`` builds it, and
    its quantiles interpolated within a bin, in the same float arithmetic."""
    quantiles = DEFAULT_QUANTILES if quantiles is None else quantiles
    if array.shape[0] < 2 or array.ndim > 2:
        return get_feature_stats(array, axis=0, keepdims=array.ndim == 1, quantile_list=quantiles)
    x = array.reshape(-1, 1) if array.ndim == 1 else array
    x = x.astype(np.result_type(x.dtype, np.float32), copy=False)
    count, d = x.shape
    lo, hi = np.min(x, axis=0), np.max(x, axis=0)
    mean, mean_sq = np.mean(x, axis=0), np.mean(x**2, axis=0)
    # one linspace per column, with scalar ends, as LeRobot (a vectorized linspace rounds differently)
    edges = np.stack([np.linspace(lo[i] - 1e-10, hi[i] + 1e-10, _BINS + 1) for i in range(d)])
    bins = _histogram_bins(x, edges)
    if bins is None:
        return get_feature_stats(array, axis=0, keepdims=array.ndim == 1, quantile_list=quantiles)
    inside = (bins >= 0) & (bins < _BINS)
    hist = np.bincount((bins + np.arange(d) * _BINS)[inside], minlength=d * _BINS).reshape(d, _BINS)
    cum = np.cumsum(hist.astype(np.float64), axis=1)
    stats = {
        "min": lo.copy(),
        "max": hi.copy(),
        "mean": mean.copy(),
        "std": np.sqrt(np.maximum(0, mean_sq - mean**2)),
        "count": np.array([count]),
    }
    targets = [q * count for q in quantiles]
    at = np.stack([np.searchsorted(cum[i], targets) for i in range(d)], axis=1)  # (quantile, column)
    for q, target, i in zip(quantiles, targets, at, strict=True):
        stats[f"q{int(q * 100):02d}"] = _quantile(cum, edges, target, i)
    if array.ndim == 1:
        stats = {k: v if k == "count" else v.reshape(1) for k, v in stats.items()}
    return stats


def _histogram_bins(x: np.ndarray, edges: np.ndarray) -> np.ndarray | None:
    """Each value's bin as ``np.histogram(x[:, i], bins=edges[i])`` counts it (-1 or _BINS: outside):
    a linear estimate, moved until ``edges[b] <= x < edges[b + 1]`` holds (the last bin is closed)."""
    first, last = edges[:, 0], edges[:, -1]
    span = (last - first).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        estimate = np.where(span > 0, np.floor((x - first) / np.where(span > 0, span, 1.0) * _BINS), _BINS - 1)
    b = np.clip(estimate, -1, _BINS).astype(np.intp)
    cols = np.broadcast_to(np.arange(x.shape[1]), x.shape)
    for _ in range(8):
        down = (b >= 0) & (x < edges[cols, np.clip(b, 0, _BINS)])
        up = (b < _BINS) & (x >= edges[cols, np.clip(b + 1, 0, _BINS)])
        if not (down.any() or up.any()):
            b[(b == _BINS) & (x == last)] = _BINS - 1
            return b
        b = b - down + up
    return None  # not settled: the caller falls back to LeRobot's own


def _quantile(cum: np.ndarray, edges: np.ndarray, target: float, at: np.ndarray) -> np.ndarray:
    """``RunningQuantileStats._compute_single_quantile`` for every column; its dtype too (float32 when
    every column is a bare float32 bin edge)."""
    rows = np.arange(len(cum))
    safe = np.clip(at, 1, _BINS - 1)
    before = cum[rows, safe - 1]
    in_bin = cum[rows, safe] - before
    low, high = edges[rows, safe], edges[rows, safe + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = low + (target - before) / in_bin * (high - low)
    value = np.where(at == 0, edges[:, 0], np.where(at >= _BINS, edges[:, -1], np.where(in_bin == 0, low, inside)))
    bare_edge = (at == 0) | (at >= _BINS) | (in_bin == 0)
    return value.astype(np.float32) if bare_edge.all() and edges.dtype == np.float32 else value


def _arrow_column(values) -> pa.Array:
    a = np.asarray(values)
    if a.ndim == 2:  # fixed-size vectors: a list column, as datasets' Sequence writes them
        return pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1)), a.shape[1])
    return pa.array(a)


class OrcaDatasetWriter:
    def __init__(
        self,
        repo_id: str,
        root: str | Path,
        privileged: bool | tuple[str, ...],
        overwrite: bool = False,
        inputs: tuple[Path, ...] | list[Path] = (),
        journal: bool = False,
        journal_info: dict | None = None,
        partial: Path | None = None,
    ):
        """``inputs``: paths the output must not touch; ``journal``: keep each episode recoverable
        (``journal_info``: how it was made, for the recovered card); ``partial``: where to write
        instead of ``<root>.partial`` (recovery)."""
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.root = Path(root)
        check_destination(self.root, overwrite, inputs)
        if partial is None:
            check_partial_free(self.root)
        elif Path(partial).exists():
            raise DatasetExistsError(f"{partial} exists (an earlier attempt?): remove it yourself to go on")
        self.partial = Path(partial) if partial is not None else partial_path(self.root)
        self.partial.parent.mkdir(parents=True, exist_ok=True)
        self.features = schema.features(privileged)
        try:
            self.dataset = LeRobotDataset.create(
                repo_id=repo_id,
                fps=schema.FPS,
                features=self.features,
                root=self.partial,
                robot_type=schema.ROBOT_TYPE,
                use_videos=False,
            )
        except FileExistsError:  # created by another writer since the check above
            raise DatasetBusyError(f"{self.partial} was created by another process: wait for it") from None
        self.lock = PartialLock(self.partial).acquire()
        self.journal = journal
        if journal:
            write_writer_info(
                self.partial,
                {"repo_id": repo_id, "privileged": privileged, "root": str(self.root), **(journal_info or {})},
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
        if self.journal:
            self._journal_episode({k: buffer[k] for k in self.features}, task, info or {})
        self.dataset.save_episode(episode_data=buffer)
        self.episode_info.append({"episode_index": self.num_episodes, "length": length, "task": task, **(info or {})})
        self.num_frames += length

    def _journal_episode(self, frames: dict[str, np.ndarray], task: str, info: dict) -> None:
        """The whole episode in one file, renamed into place: it is complete or absent."""
        path = self.partial / JOURNAL / f"episode_{self.num_episodes:06d}.npz"
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("wb") as f:
            np.savez(f, **frames, __task__=np.array(task), __info__=np.array(json.dumps(info, default=str)))
        os.replace(tmp, path)

    def finalize(self, card_info: dict | None = None) -> Path:
        """Close the dataset, write the sidecar and, with ``card_info`` (``command``, ``config``: how it
        was made), the dataset card README.md; then move it into place."""
        self.dataset.finalize()
        with (self.partial / schema.EPISODE_INFO).open("w") as f:
            for row in self.episode_info:
                f.write(json.dumps(row) + "\n")
        if card_info is not None:
            from orca_lerobot.data.card import write_card

            write_card(self.partial, self.dataset.repo_id, **card_info)
        move_into_place(self.partial, self.root)
        self.lock.release()
        return self.root

    def abort(self) -> None:
        """Drop what was written; the destination is left as it was."""
        # finalize first: LeRobot flushes buffered episode metadata when the dataset is collected,
        # which would re-create the folder after it was removed
        try:
            self.dataset.finalize()
        finally:
            shutil.rmtree(self.partial, ignore_errors=True)
            self.lock.release()

    def keep_partial(self) -> str:
        """After a failure: keep the journaled complete episodes instead of deleting them (a
        journal-less write is aborted); the sentence that tells the user how to recover them."""
        if not self.journal or not self.num_episodes:
            self.abort()
            return ""
        try:
            self.dataset.finalize()  # close LeRobot's files; the journal is what recovery reads
        except Exception:  # noqa: BLE001 - the failure being handled may have broken them
            pass
        finally:
            self.lock.release()
        n = len(journal_episodes(self.partial))
        return (
            f"the {n} complete episode(s) written before the failure are kept in {self.partial}: "
            f"`orca-lerobot recover-partial {self.root}` makes them the dataset"
        )

    def __enter__(self) -> OrcaDatasetWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.finalize()
        else:
            self.abort()
