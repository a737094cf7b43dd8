"""Where a dataset is written: what may be replaced, who is writing, and what an interrupt leaves.

* ``--overwrite`` replaces only a dataset written by this project (``meta/info.json`` and the
  ``meta/orca_episodes.jsonl`` sidecar that only our writers write); any other folder or file at
  the output path is refused, naming it.  An output equal to an input, inside one, or holding one
  is always refused: replacing it would delete the input.
* A write goes to ``<root>.partial``, and whoever writes holds an exclusive ``flock`` on
  ``<root>.partial/orca_journal/lock``: a second writer at the same root is refused (the kernel
  drops the lock when the first process dies, even by SIGKILL, so a stale lock never blocks).
* A ``.partial`` that nobody holds is an interrupted write: it is never deleted, the error says
  how many complete episodes its journal holds and that ``orca-lerobot recover-partial ROOT``
  turns them into the dataset.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path

from orca_lerobot import schema

JOURNAL = "orca_journal"  # inside <root>.partial: the lock, the writer's facts, one file an episode
LOCK = "lock"
WRITER_INFO = "writer.json"
EPISODE_GLOB = "episode_*.npz"


class DatasetExistsError(FileExistsError):
    """The output path holds something this command may not replace."""


class DatasetBusyError(DatasetExistsError):
    """Another process is writing the same dataset right now."""


def partial_path(root: Path) -> Path:
    return root.with_name(root.name + ".partial")


def is_our_dataset(path: Path) -> bool:
    """A folder our writers wrote: LeRobot's meta/info.json and our sidecar beside it."""
    return path.is_dir() and (path / "meta/info.json").is_file() and (path / schema.EPISODE_INFO).is_file()


def _related(a: Path, b: Path) -> bool:
    a, b = a.resolve(), b.resolve()
    return a == b or a.is_relative_to(b) or b.is_relative_to(a)


def check_destination(root: Path, overwrite: bool, inputs: tuple[Path, ...] | list[Path] = ()) -> None:
    """Refuse an output that would lose data: an input's path, something that is not our dataset
    (with or without ``--overwrite``), or an existing dataset without it."""
    for src in inputs:
        if _related(root, Path(src)):
            raise DatasetExistsError(
                f"output {root} and input {src} overlap (one is, or is inside, the other): writing would "
                "delete the input; choose another output"
            )
    if not root.exists() and not root.is_symlink():
        return
    if not overwrite:
        raise DatasetExistsError(f"{root} exists; pass overwrite=True (--overwrite) to replace it")
    if not is_our_dataset(root):
        what = "a file" if root.is_file() else "a folder that is not a dataset written by orca-lerobot"
        raise DatasetExistsError(
            f"{root} is {what} (no meta/info.json with {schema.EPISODE_INFO}): --overwrite replaces only "
            "our datasets; choose another output or remove it yourself"
        )


def journal_episodes(partial: Path) -> list[Path]:
    return sorted((partial / JOURNAL).glob(EPISODE_GLOB))


def describe_partial(partial: Path, root: Path) -> str:
    """What an unheld ``.partial`` holds and the command that recovers it."""
    if (partial / JOURNAL).is_dir():
        n = len(journal_episodes(partial))
        return (
            f"{partial} holds an interrupted write with {n} complete episode(s): recover them with "
            f"`orca-lerobot recover-partial {root}`, or remove {partial} yourself to start over"
        )
    return (
        f"{partial} exists (an interrupted write without a journal, or not ours): nothing here deletes it; "
        f"remove it yourself to write {root}"
    )


class PartialLock:
    """The exclusive lock of one ``.partial``; held from creation until it is moved into place."""

    def __init__(self, partial: Path):
        self.partial = partial
        self.path = partial / JOURNAL / LOCK
        self.fd: int | None = None

    def acquire(self) -> PartialLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise DatasetBusyError(
                f"{self.partial} is being written by another process ({holder(self.partial)})"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def holder(partial: Path) -> str:
    try:
        return f"pid {(partial / JOURNAL / LOCK).read_text().strip()}"
    except OSError:
        return "pid unknown"


def is_held(partial: Path) -> bool:
    """Whether a live process holds the partial's lock."""
    path = partial / JOURNAL / LOCK
    if not path.is_file():
        return False
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def check_partial_free(root: Path) -> None:
    """No ``.partial`` at ``root``: a held one is another writer, an unheld one is recoverable data."""
    partial = partial_path(root)
    if not partial.exists():
        return
    if is_held(partial):
        raise DatasetBusyError(f"{partial} is being written by another process ({holder(partial)}): wait for it")
    raise DatasetExistsError(describe_partial(partial, root))


def move_into_place(partial: Path, root: Path) -> Path:
    """``partial`` becomes ``root``; an existing ``root`` (checked to be ours) is replaced only after
    the new one is complete, by renames, so that a crash leaves one or the other whole."""
    if root.exists() and not is_our_dataset(root):
        raise DatasetExistsError(f"{root} appeared while writing and is not our dataset: left as it is")
    shutil.rmtree(partial / JOURNAL, ignore_errors=True)
    old = root.with_name(root.name + ".replaced")
    if root.exists():
        if old.exists():
            if not is_our_dataset(old):
                raise DatasetExistsError(f"{old} is in the way and is not our dataset: left as it is")
            shutil.rmtree(old)
        os.replace(root, old)
    os.replace(partial, root)
    if old.exists() and is_our_dataset(old):
        shutil.rmtree(old)
    return root


def write_writer_info(partial: Path, info: dict) -> None:
    path = partial / JOURNAL / WRITER_INFO
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(info, default=str) + "\n")
    os.replace(tmp, path)
