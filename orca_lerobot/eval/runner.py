"""The report's work list, run in parallel over the machine's cores, every result through the cache.

A ``Cell`` is one evaluation (a policy name, its folder, a protocol cell). The report first lists
every cell it needs, reads what the cache already holds, estimates the rest (``estimate``: the
measured cost of a 32 x 60 s cell for the policy's kind, scaled by trials x seconds) and runs it on a
process pool of ``os.cpu_count()`` workers, each single-threaded (OMP_NUM_THREADS=1, one torch
thread): a cell is one batched simulation, so the cores are best used a cell each. The cache makes
the results independent of the order the pool finishes them in; the report then reads every cell
from the cache. A cell whose weights are absent (an ablation that ``make students`` rebuilds into
``outputs/students/``) is read from its committed record by name, never evaluated.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from orca_lerobot.eval import cache
from orca_lerobot.protocol import EvalProtocol

# Measured seconds of one core for a 32 x 60 s cell (scripts/make_report.py prints and README keeps the
# estimate; a cell's record holds its own wall_s): PPO actors and PT students, on a loaded 2-core host.
CELL_COST_S = {"ppo": 14.0, "pt": 28.0}
CELL_OVERHEAD_S = {"ppo": 1.5, "pt": 3.0}  # loading the policy and building the batch, whatever the cell
PROTOCOL_TRIAL_SECONDS = 32 * 60.0


@dataclass(frozen=True)
class Cell:
    name: str  # the report's policy name: the record's folder under the cache
    folder: str | None  # the weights; None: the committed record (find_by_name)
    protocol: EvalProtocol

    @property
    def label(self) -> str:
        p = self.protocol
        return f"{self.name} {p.world}:{p.condition}"


def kind(folder: str | Path | None) -> str:
    if folder is None:
        return "record"
    try:
        return "pt" if json.loads((Path(folder) / "config.json").read_text()).get("type") == "pt" else "ppo"
    except (OSError, json.JSONDecodeError):
        return "ppo"  # a teacher pair folder: PPO actors


def cell_cost_s(cell: Cell) -> float:
    k = kind(cell.folder)
    if k == "record":
        return 0.0
    p = cell.protocol
    return CELL_OVERHEAD_S[k] + CELL_COST_S[k] * p.trials * p.seconds / PROTOCOL_TRIAL_SECONDS


def lookup(cell: Cell, cache_dir: Path) -> dict | None:
    """The cell's record if the cache holds it (or, weights absent, the committed one by name)."""
    if cell.folder is None:
        return cache.find_by_name(cell.name, cell.protocol, cache_dir)
    return cache.load(cell.folder, cell.protocol, cache_dir, cell.name)


def _exit_with_parent(parent: int, every_s: float = 1.0) -> None:
    """A worker whose report process is gone stops: a killed ``make report`` (SIGTERM, SIGKILL)
    left a worker evaluating on its own for over an hour."""
    while os.getppid() == parent:
        time.sleep(every_s)
    os._exit(1)


def _init_worker(parent: int) -> None:
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ["MKL_NUM_THREADS"] = "1"
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    import torch

    torch.set_num_threads(1)


def _eval_cell(cell: Cell, cache_dir: str) -> dict:
    from orca_lerobot.eval.cell import evaluate_cell

    return evaluate_cell(cell.folder, cell.protocol, use_cache=True, cache_dir=Path(cache_dir), name=cell.name)


@dataclass
class Job:
    """A unit of work for the pool besides cells (a reconstruction condition, the tracking study):
    a module-level function and its keyword arguments, with its estimated cost."""

    label: str
    fn: Callable
    kwargs: dict
    cost_s: float


def workers_default() -> int:
    return max(1, os.cpu_count() or 1)


def run(
    cells: Iterable[Cell],
    jobs: Iterable[Job] = (),
    cache_dir: Path = cache.CACHE_DIR,
    workers: int | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Evaluate the cells the cache lacks and run the jobs, longest first, on a process pool.
    Returns {"cells": {Cell: record or None}, "jobs": {label: result}, "evaluated": n, "wall_s": s}."""
    t0 = time.perf_counter()
    cells = list(dict.fromkeys(cells))
    jobs = list(jobs)
    have = {c: lookup(c, cache_dir) for c in cells}
    todo = [c for c in cells if have[c] is None and c.folder is not None]
    absent = [c for c in cells if have[c] is None and c.folder is None]
    workers = workers or workers_default()
    work = sorted(
        [(cell_cost_s(c), "cell", c) for c in todo] + [(j.cost_s, "job", j) for j in jobs],
        key=lambda t: -t[0],
    )
    total = sum(w[0] for w in work)
    log(
        f"plan: {len(cells)} cells ({len(cells) - len(todo) - len(absent)} cached, {len(todo)} to evaluate, "
        f"{len(absent)} with neither weights nor a record) and {len(jobs)} studies; estimate {total:.0f} core-s "
        f"= {total / workers / 60:.1f} min on {workers} worker(s)"
    )
    results: dict = {"cells": dict(have), "jobs": {}, "evaluated": 0}
    if work:
        ctx = mp.get_context("spawn")  # a clean interpreter per worker: no forked torch/OpenMP state
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker, initargs=(os.getpid(),)) as pool:
            futures = {}
            for _, what, item in work:
                if what == "cell":
                    futures[pool.submit(_eval_cell, item, str(cache_dir))] = ("cell", item)
                else:
                    futures[pool.submit(item.fn, **item.kwargs)] = ("job", item)
            for i, fut in enumerate(as_completed(futures), 1):
                what, item = futures[fut]
                label = item.label
                try:
                    value = fut.result()
                except Exception as exc:  # one failure is reported and the rest goes on
                    log(f"[{i}/{len(work)}] {label}: FAILED: {type(exc).__name__}: {exc}")
                    value = None
                else:
                    log(f"[{i}/{len(work)}] {label} done ({time.perf_counter() - t0:.0f} s)")
                if what == "cell":
                    results["cells"][item] = value
                    results["evaluated"] += value is not None
                else:
                    results["jobs"][label] = value
    results["wall_s"] = round(time.perf_counter() - t0, 1)
    return results
