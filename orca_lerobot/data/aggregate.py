"""``orca-lerobot aggregate-datasets``: DAgger rounds (or any datasets of one schema) into one dataset.

The data, episode table, tasks and stats are merged by LeRobot's own ``aggregate_datasets`` (which
refuses sources whose fps, robot type or features differ).  Our sidecar ``meta/orca_episodes.jsonl``
is merged here in the order LeRobot aggregates (source by source, each source's episodes in order,
``episode_index`` shifted by the episodes before it), each row recording the dataset it came from
and its index there.  The result is checked against LeRobot's episode table (lengths, in order).

The merge is written beside the destination (``<out>.partial``) and moved into place at the end, so
a failed aggregation leaves no folder that looks complete.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow.parquet as pq

from orca_lerobot import schema
from orca_lerobot.data.destination import (
    DatasetBusyError,
    PartialLock,
    check_destination,
    check_partial_free,
    move_into_place,
    partial_path,
)
from orca_lerobot.data.episode_info import read_episode_info


class AggregateError(ValueError):
    pass


def aggregate(
    sources: list[str | Path],
    out: str | Path,
    repo_id: str,
    overwrite: bool = False,
    command: str | None = None,
) -> Path:
    """Merge ``sources`` (in this order) into a new dataset at ``out``."""
    from lerobot.datasets.aggregate import aggregate_datasets

    sources = [Path(s).resolve() for s in sources]
    out = Path(out)
    check_sources(sources, out)
    check_destination(out, overwrite, inputs=sources)
    check_partial_free(out)
    partial = partial_path(out)
    partial.parent.mkdir(parents=True, exist_ok=True)
    try:
        aggregate_datasets(  # creates the partial itself (and refuses one that exists)
            repo_ids=[f"local/{s.name}" for s in sources], aggr_repo_id=repo_id, roots=sources, aggr_root=partial
        )
    except FileExistsError:
        raise DatasetBusyError(f"{partial} was created by another process: wait for it") from None
    except BaseException as exc:
        shutil.rmtree(partial, ignore_errors=True)
        if isinstance(exc, ValueError):  # LeRobot's refusal of sources that differ
            raise AggregateError(f"LeRobot refused to aggregate: {exc}") from exc
        raise
    lock = PartialLock(partial).acquire()
    try:
        rows = merged_episode_info(sources)
        check_against_episodes(rows, partial)
        with (partial / schema.EPISODE_INFO).open("w") as f:
            for row in rows:
                f.write(json.dumps(row) + "\n")
        from orca_lerobot.data.card import write_card

        write_card(
            partial, repo_id, command=command, tool="orca-lerobot aggregate-datasets", sources=list(map(str, sources))
        )
        move_into_place(partial, out)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    finally:
        lock.release()
    return out


def check_sources(sources: list[Path], out: Path) -> None:
    if not sources:
        raise AggregateError("no source datasets given")
    for s in sources:
        if not (s / "meta/info.json").is_file():
            raise AggregateError(f"{s}: not a LeRobot dataset (meta/info.json not found)")
    if len(set(sources)) != len(sources):
        raise AggregateError("a source is given twice: its episodes would be in the result twice")
    if out.resolve() in sources:
        raise AggregateError(f"{out} is one of the sources")


def lerobot_episodes(root: Path) -> list[dict]:
    """LeRobot's episode table (index, length, tasks), in episode order."""
    files = sorted((root / "meta/episodes").rglob("*.parquet"))
    rows = [r for f in files for r in pq.read_table(f, columns=["episode_index", "length", "tasks"]).to_pylist()]
    return sorted(rows, key=lambda r: r["episode_index"])


def _row_from_episode(ep: dict) -> dict:
    return {"episode_index": ep["episode_index"], "length": ep["length"], "task": ep["tasks"][0]}


def merged_episode_info(sources: list[Path]) -> list[dict]:
    """The sidecar rows of all sources, re-indexed as LeRobot numbers the aggregated episodes.
    A source without a sidecar gets rows from its episode table (index, length, task)."""
    rows: list[dict] = []
    for src in sources:
        episodes = lerobot_episodes(src)
        info = read_episode_info(src)
        if info and len(info) != len(episodes):
            raise AggregateError(f"{src}: {len(info)} sidecar rows for {len(episodes)} episodes")
        if not info:
            info = [_row_from_episode(e) for e in episodes]
        offset = len(rows)
        for row in sorted(info, key=lambda r: r["episode_index"]):
            new = {**row, "episode_index": offset + row["episode_index"]}
            if "source_dataset" in row:  # already an aggregate: keep where it came from first
                new["source_history"] = [
                    *row.get("source_history", []),
                    {"dataset": row["source_dataset"], "episode_index": row["source_episode_index"]},
                ]
            new.update(source_dataset=str(src), source_episode_index=row["episode_index"])
            rows.append(new)
    return rows


def check_against_episodes(rows: list[dict], root: Path) -> None:
    """The merged sidecar must describe LeRobot's aggregated episodes one for one."""
    episodes = lerobot_episodes(root)
    if len(rows) != len(episodes):
        raise AggregateError(f"merged sidecar has {len(rows)} rows, LeRobot's result {len(episodes)} episodes")
    for row, ep in zip(rows, episodes, strict=True):
        if row["episode_index"] != ep["episode_index"] or row.get("length", ep["length"]) != ep["length"]:
            raise AggregateError(
                f"episode {ep['episode_index']}: sidecar row (from {row['source_dataset']} episode "
                f"{row['source_episode_index']}, length {row.get('length')}) does not match LeRobot's "
                f"(length {ep['length']}): the aggregation order is not what this merge assumes"
            )
