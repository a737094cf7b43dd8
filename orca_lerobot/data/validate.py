"""``orca-lerobot validate-dataset``: is a folder a dataset of the shared schema that LeRobot loads?

Checked, each problem naming its file, key, episode and frame:

* ``meta/info.json``: fps (``schema.FPS``), robot type, every ``REAL_FEATURES`` key with its dtype,
  shape and names; privileged keys all present (``sim``) or absent bar the object pose (``real``);
  no key outside the schema;
* the data parquet files: the columns and Arrow types of those features, NaN/inf anywhere, the global
  ``index`` contiguous, each episode's rows contiguous with ``frame_index`` 0, 1, ... and timestamps
  increasing and equal to ``frame_index / fps``, task indices known to ``meta/tasks.parquet``;
* ``meta/episodes``: one row per episode, lengths, ``dataset_from_index``/``to_index`` and the data file
  of each episode against the data; totals against ``info.json``;
* the sidecar ``meta/orca_episodes.jsonl`` (when present): one row per episode, in order, same lengths;
* ``meta/stats.json`` (what training normalizes with): present, finite, each feature's mean, std, min
  and max of its shape, and min, max and mean those of the data;
* finite but impossible values (``orca_lerobot.data.bounds``): joint angles beyond the ROM by more
  than a margin, velocities beyond a physical bound, episodes shorter than a minimum;
* LeRobot itself: ``LeRobotDataset(repo_id, root=...)`` with a 10-frame window (``-9/fps .. 0``) on the
  observation keys returns (10, d) per key.  Validation never downloads nor writes: should LeRobot want
  to fetch from the Hub (its answer to local files it cannot read), the load is reported as failed.

Tables are read with pyarrow and checked as whole numpy columns, so a large dataset takes seconds.
"""

from __future__ import annotations

import contextlib
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from orca_lerobot import schema
from orca_lerobot.data.bounds import ValueBounds, check_values, describe

INFO = "meta/info.json"
STATS = "meta/stats.json"
STATS_FIELDS = ("mean", "std", "min", "max")
TASKS = "meta/tasks.parquet"
INDEX_DTYPES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
WINDOW = 10  # frames of observation history a student reads
MAX_LISTED = 5  # per check, the episodes or rows named before "and N more"


@dataclass(frozen=True)
class Problem:
    where: str  # a file relative to the dataset root, or "LeRobotDataset"
    message: str
    key: str | None = None
    episode: int | None = None
    frame: int | None = None

    def __str__(self) -> str:
        at = [self.where]
        at += [f"key {self.key}"] if self.key else []
        at += [f"episode {self.episode}"] if self.episode is not None else []
        at += [f"frame {self.frame}"] if self.frame is not None else []
        return f"{', '.join(at)}: {self.message}"


class ValidationError(ValueError):
    def __init__(self, problems: list[Problem]):
        super().__init__("\n".join(map(str, problems)))
        self.problems = problems


def validate_dataset(
    root: str | Path,
    repo_id: str | None = None,
    expect: str | None = None,
    load: bool = True,
    bounds: ValueBounds | None = None,
) -> list[Problem]:
    """Every problem found (empty: valid).  ``expect``: ``sim``, ``real`` or None (inferred from the keys)."""
    bounds = bounds or ValueBounds()
    root = Path(root)
    if expect not in (None, "sim", "real"):
        raise ValueError(f"expect must be 'sim', 'real' or None, got {expect!r}")
    if not (root / INFO).is_file():
        return [Problem(str(root), f"not a LeRobot dataset: {INFO} not found")]
    try:
        info = json.loads((root / INFO).read_text())
    except json.JSONDecodeError as exc:
        return [Problem(INFO, f"not JSON: {exc}")]
    problems = check_info(info, expect)
    data, data_problems = read_data(root, info)
    problems += data_problems
    episodes, episode_problems = read_episodes(root)
    problems += episode_problems
    if data is not None:
        problems += check_frames(data, info)
        problems += check_bounds(data, bounds)
        problems += check_tasks(root, data)
        if episodes is not None:
            problems += check_episodes(data, episodes, info)
    problems += check_stats(root, info, data)
    if episodes is not None:
        problems += check_sidecar(root, episodes)
    files_there = any((root / "data").rglob("*.parquet")) and (root / TASKS).is_file() and episodes is not None
    if load and files_there:  # LeRobot's own reading is a check of its own, whatever was found above
        problems += check_lerobot_load(root, repo_id or f"local/{root.name}", info)
    return problems


# ---------------------------------------------------------------------------------------------- info


def check_info(info: dict, expect: str | None) -> list[Problem]:
    problems = []
    if info.get("fps") != schema.FPS:
        problems.append(Problem(INFO, f"fps is {info.get('fps')!r}, the schema's is {schema.FPS}"))
    if info.get("robot_type") != schema.ROBOT_TYPE:
        problems.append(Problem(INFO, f"robot_type is {info.get('robot_type')!r}, expected {schema.ROBOT_TYPE!r}"))
    features = info.get("features") or {}
    for key, ft in schema.REAL_FEATURES.items():
        problems += _check_feature(features, key, ft)
    present = [k for k in features if schema.is_privileged(k)]
    # inferred: privileged keys beyond the object pose exist only in simulation
    kind = expect or ("sim" if set(present) - set(schema.OBJECT_POSE_KEYS) else "real")
    if kind == "sim":
        for key, ft in schema.PRIVILEGED_FEATURES.items():
            problems += _check_feature(features, key, ft, why=" (a simulated dataset has every privileged key)")
    else:
        for key in present:
            if key in schema.OBJECT_POSE_KEYS:
                problems += _check_feature(features, key, schema.PRIVILEGED_FEATURES[key])
            else:
                problems.append(Problem(INFO, "privileged key in a real dataset (only the object pose may be)", key))
        pose = [k for k in schema.OBJECT_POSE_KEYS if k in features]
        if len(pose) == 1:
            problems.append(Problem(INFO, "object pose incomplete: position and orientation go together", pose[0]))
    known = set(schema.REAL_FEATURES) | set(schema.PRIVILEGED_FEATURES) | set(INDEX_DTYPES)
    for key in features:
        if key not in known:
            problems.append(Problem(INFO, "not a key of the schema (orca_lerobot.schema)", key))
    for key, dtype in INDEX_DTYPES.items():
        if key not in features:
            problems.append(Problem(INFO, "LeRobot index feature missing", key))
        elif features[key].get("dtype") != dtype:
            problems.append(Problem(INFO, f"dtype {features[key].get('dtype')!r}, expected {dtype!r}", key))
    return problems


def _check_feature(features: dict, key: str, ft: dict, why: str = "") -> list[Problem]:
    if key not in features:
        return [Problem(INFO, "schema key missing" + why, key)]
    got = features[key]
    problems = []
    if got.get("dtype") != ft["dtype"]:
        problems.append(Problem(INFO, f"dtype {got.get('dtype')!r}, expected {ft['dtype']!r}", key))
    if tuple(got.get("shape") or ()) != tuple(ft["shape"]):
        problems.append(Problem(INFO, f"shape {got.get('shape')}, expected {list(ft['shape'])}", key))
    if list(got.get("names") or []) != list(ft["names"]):
        problems.append(Problem(INFO, f"names {got.get('names')}, expected {ft['names']}", key))
    return problems


# ---------------------------------------------------------------------------------------------- data


@dataclass
class Data:
    columns: dict[str, np.ndarray]  # every numeric feature, rows of all files in file order
    file: np.ndarray  # per row, the number of its file in ``files``
    files: list[str]  # relative paths
    chunk_file: list[tuple[int, int]]  # per file, (chunk index, file index) from its name

    def where(self, row: int) -> str:
        return self.files[self.file[row]]


def read_data(root: Path, info: dict) -> tuple[Data | None, list[Problem]]:
    files = sorted((root / "data").rglob("*.parquet"))
    if not files:
        return None, [Problem("data/", "no parquet file")]
    features = info.get("features") or {}
    problems: list[Problem] = []
    cols: dict[str, list[np.ndarray]] = {}
    owner, names, chunk_file = [], [], []
    for path in files:
        rel = str(path.relative_to(root))
        try:
            table = pq.read_table(path)
        except (OSError, pa.ArrowException) as exc:
            problems.append(Problem(rel, f"unreadable parquet: {exc}"))
            continue
        names.append(rel)
        m = re.search(r"chunk-(\d+)/file-(\d+)\.parquet$", rel)
        chunk_file.append((int(m[1]), int(m[2])) if m else (-1, -1))
        file_problems, file_cols = _read_table(table, rel, features)
        problems += file_problems
        if file_problems:
            continue
        for k, v in file_cols.items():
            cols.setdefault(k, []).append(v)
        owner.append(np.full(table.num_rows, len(names) - 1))
    if problems or not owner:
        return None, problems
    columns = {k: np.concatenate(v) for k, v in cols.items()}
    return Data(columns, np.concatenate(owner), names, chunk_file), problems


def _read_table(table: pa.Table, rel: str, features: dict) -> tuple[list[Problem], dict[str, np.ndarray]]:
    problems, cols = [], {}
    numeric = {k: ft for k, ft in features.items() if ft.get("dtype") not in ("string", "image", "video")}
    for key in sorted(set(numeric) - set(table.column_names)):
        problems.append(Problem(rel, "column missing (in meta/info.json's features)", key))
    for key in sorted(set(table.column_names) - set(features)):
        problems.append(Problem(rel, "column not in meta/info.json's features", key))
    for key, ft in numeric.items():
        if key not in table.column_names:
            continue
        values, problem = _column(table.column(key).combine_chunks(), ft)
        if problem:
            problems.append(Problem(rel, problem, key))
        else:
            cols[key] = values
    return problems, cols


def _column(c: pa.Array, ft: dict) -> tuple[np.ndarray | None, str | None]:
    """A column as numpy, (rows,) or (rows, d), or what is wrong with its Arrow type."""
    dtype = ft.get("dtype")
    shape = tuple(ft.get("shape") or ())
    if pa.types.is_fixed_size_list(c.type) or pa.types.is_list(c.type) or pa.types.is_large_list(c.type):
        inner = c.type.value_type
        if str(inner.to_pandas_dtype().__name__) != dtype:
            return None, f"stored as lists of {inner}, expected {dtype}"
        lengths = np.asarray(c.value_lengths().fill_null(-1))
        d = int(np.prod(shape)) if shape else 1
        if (lengths != d).any():
            row = int(np.flatnonzero(lengths != d)[0])
            return None, f"{int((lengths != d).sum())} rows not {d} wide (first: row {row}, {lengths[row]})"
        return np.asarray(c.flatten()).reshape(len(c), d), None
    if shape not in ((1,), ()):
        return None, f"a scalar column ({c.type}), expected {list(shape)} vectors"
    if c.null_count:
        return None, f"{c.null_count} null values"
    values = c.to_numpy(zero_copy_only=False)
    if values.dtype.name != dtype:
        return None, f"stored as {c.type}, expected {dtype}"
    return values, None


def check_frames(data: Data, info: dict) -> list[Problem]:
    """NaN/inf; index order; per episode: contiguous rows, frame_index 0.., timestamps."""
    problems = _check_finite(data)
    cols = data.columns
    if not {"index", "episode_index", "frame_index", "timestamp"} <= set(cols):
        return problems
    index = cols["index"]
    n = len(index)
    if not np.array_equal(index, np.arange(n)):
        row = int(np.flatnonzero(index != np.arange(n))[0])
        problems.append(Problem(data.where(row), f"index is not 0..{n - 1} in file order (row {row}: {index[row]})"))
    ep, fi, ts = cols["episode_index"], cols["frame_index"], cols["timestamp"].astype(np.float64)
    start = np.r_[True, ep[1:] != ep[:-1]]
    runs, times = np.unique(ep[start], return_counts=True)
    if (times > 1).any():
        again = runs[times > 1][:MAX_LISTED]
        problems.append(Problem("data/", f"rows of an episode are not contiguous (episodes {again.tolist()})"))
        return problems
    first = np.flatnonzero(start)
    position = np.arange(n) - np.repeat(first, np.diff(np.r_[first, n]))
    problems += _per_episode(data, ep, fi != position, "frame_index", "frame_index is not 0, 1, ... within the episode")
    fps = info.get("fps") or schema.FPS
    step = np.r_[np.inf, np.diff(ts)]
    problems += _per_episode(data, ep, ~start & (step <= 0), "timestamp", "timestamps do not increase")
    tol = 1e-4 + 1e-7 * np.abs(ts)
    off = np.abs(ts - fi / fps) > tol
    problems += _per_episode(data, ep, off, "timestamp", f"timestamp != frame_index / fps ({fps})", values=ts)
    return problems


def _check_finite(data: Data) -> list[Problem]:
    problems = []
    for key, v in data.columns.items():
        if v.dtype.kind != "f":
            continue
        bad = ~np.isfinite(v.reshape(len(v), -1)).all(axis=1)
        if bad.any():
            ep = data.columns.get("episode_index")
            problems += _per_episode(data, ep, bad, key, "NaN or inf")
    return problems


def _per_episode(
    data: Data, ep: np.ndarray | None, bad: np.ndarray, key: str, message: str, values: np.ndarray | None = None
) -> list[Problem]:
    """One problem per episode with bad rows (the first of them named), at most MAX_LISTED."""
    rows = np.flatnonzero(bad)
    if not len(rows):
        return []
    fi = data.columns.get("frame_index")
    if ep is None:
        return [Problem(data.where(rows[0]), f"{message} ({len(rows)} rows, first: row {rows[0]})", key)]
    episodes, first = np.unique(ep[rows], return_index=True)
    out = []
    for e, r in zip(episodes[:MAX_LISTED], rows[first[:MAX_LISTED]], strict=True):
        count = int((ep[rows] == e).sum())
        detail = f" (got {values[r]:.6g})" if values is not None else ""
        frame = int(fi[r]) if fi is not None else None
        out.append(Problem(data.where(r), f"{message}{detail}; {count} frame(s) in this episode", key, int(e), frame))
    if len(episodes) > MAX_LISTED:
        out.append(Problem(data.where(rows[0]), f"{message}: and {len(episodes) - MAX_LISTED} more episodes", key))
    return out


def check_bounds(data: Data, bounds: ValueBounds) -> list[Problem]:
    """Finite but impossible: joints beyond the ROM margin or too fast, episodes too short."""
    problems = []
    ep, fi = data.columns.get("episode_index"), data.columns.get("frame_index")
    if ep is not None:
        ids, first, count = np.unique(ep, return_index=True, return_counts=True)
        short = count < bounds.min_episode_frames
        for e, n in list(zip(ids[short], count[short], strict=True))[:MAX_LISTED]:
            problems.append(
                Problem(
                    "data/",
                    f"{n} frame(s), fewer than min_episode_frames ({bounds.min_episode_frames})",
                    episode=int(e),
                )
            )
        if short.sum() > MAX_LISTED:
            problems.append(Problem("data/", f"too short: and {int(short.sum()) - MAX_LISTED} more episodes"))
    for key, values in data.columns.items():
        found = check_values(key, values, bounds) if values.ndim == 2 else None
        if found is None:
            continue
        bad_rows = found[0].any(axis=1)
        for r in _first_rows_per_episode(ep, bad_rows)[:MAX_LISTED]:
            _, msg = describe(key, values[r : r + 1], found[0][r : r + 1], found[1])
            episode = int(ep[r]) if ep is not None else None
            frame = int(fi[r]) if fi is not None else None
            problems.append(Problem(data.where(r), msg, key, episode, frame))
    return problems


def _first_rows_per_episode(ep: np.ndarray | None, bad: np.ndarray) -> list[int]:
    rows = np.flatnonzero(bad)
    if ep is None or not len(rows):
        return rows[:1].tolist()
    _, first = np.unique(ep[rows], return_index=True)
    return rows[np.sort(first)].tolist()


def check_stats(root: Path, info: dict, data: Data | None) -> list[Problem]:
    """meta/stats.json: what train-pt normalizes with; NaN there or a missing file trains a broken policy."""
    path = root / STATS
    if not path.is_file():
        return [Problem(STATS, "missing: training would normalize with nothing (LeRobot writes it with the data)")]
    try:
        stats = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        return [Problem(STATS, f"not JSON: {exc}")]
    if not isinstance(stats, dict):
        return [Problem(STATS, "not a JSON object")]
    problems = []
    features = info.get("features") or {}
    for key, ft in features.items():
        if ft.get("dtype") != "float32" or key in INDEX_DTYPES:
            continue
        if key not in stats or not isinstance(stats[key], dict):
            problems.append(Problem(STATS, "no statistics for this feature", key))
            continue
        problems += _check_feature_stats(stats[key], key, ft, data)
    return problems


def _check_feature_stats(st: dict, key: str, ft: dict, data: Data | None) -> list[Problem]:
    shape = tuple(ft.get("shape") or ())
    values = {}
    for field in STATS_FIELDS:
        if field not in st:
            return [Problem(STATS, f"{field} missing", key)]
        try:
            v = np.asarray(st[field], dtype=np.float64)
        except (TypeError, ValueError):
            return [Problem(STATS, f"{field} is not numeric", key)]
        if v.shape != shape:
            return [Problem(STATS, f"{field} of shape {list(v.shape)}, the feature's is {list(shape)}", key)]
        if not np.isfinite(v).all():
            names = ft.get("names") or list(range(int(np.prod(shape))))
            bad = [str(names[i]) for i in np.flatnonzero(~np.isfinite(v.reshape(-1)))]
            return [Problem(STATS, f"NaN or inf in {field} ({', '.join(bad[:MAX_LISTED])})", key)]
        values[field] = v.reshape(-1)
    if (values["std"] < 0).any():
        return [Problem(STATS, "negative std", key)]
    col = data.columns.get(key) if data is not None else None
    if col is None or not len(col):
        return []
    col = col.reshape(len(col), -1).astype(np.float64)
    span = 1.0 + col.max(axis=0) - col.min(axis=0)
    wrong = []
    for field, got in (("min", col.min(axis=0)), ("max", col.max(axis=0)), ("mean", col.mean(axis=0))):
        off = np.abs(values[field] - got) > 1e-3 * span
        if off.any():
            j = int(np.flatnonzero(off)[0])
            wrong.append(f"{field} {values[field][j]:.6g} but the data's is {got[j]:.6g} (column {j})")
    return [Problem(STATS, "not the data's statistics: " + "; ".join(wrong), key)] if wrong else []


def check_tasks(root: Path, data: Data) -> list[Problem]:
    if not (root / TASKS).is_file():
        return [Problem(TASKS, "missing")]
    tasks = pq.read_table(root / TASKS)
    if "task_index" not in tasks.column_names:
        return [Problem(TASKS, "no task_index column")]
    known = set(tasks.column("task_index").to_pylist())
    used = np.unique(data.columns.get("task_index", np.zeros(0, int)))
    unknown = [int(t) for t in used if int(t) not in known]
    return [Problem(TASKS, f"task_index {unknown[:MAX_LISTED]} used in data/ but not listed")] if unknown else []


# ------------------------------------------------------------------------------------------ episodes

EPISODE_COLUMNS = (
    "episode_index",
    "length",
    "dataset_from_index",
    "dataset_to_index",
    "data/chunk_index",
    "data/file_index",
)


def read_episodes(root: Path) -> tuple[dict[str, np.ndarray] | None, list[Problem]]:
    files = sorted((root / "meta/episodes").rglob("*.parquet"))
    if not files:
        return None, [Problem("meta/episodes/", "no parquet file")]
    parts: dict[str, list] = {k: [] for k in EPISODE_COLUMNS}
    parts["tasks"] = []
    for path in files:
        rel = str(path.relative_to(root))
        try:
            table = pq.read_table(path, columns=[*EPISODE_COLUMNS, "tasks"])
        except (OSError, pa.ArrowException, KeyError) as exc:
            return None, [Problem(rel, f"unreadable or incomplete episode table: {exc}")]
        for k in parts:
            parts[k].append(table.column(k).to_numpy(zero_copy_only=False))
    episodes = {k: np.concatenate(v) for k, v in parts.items()}
    order = np.argsort(episodes["episode_index"], kind="stable")
    return {k: v[order] for k, v in episodes.items()}, []


def check_episodes(data: Data, episodes: dict[str, np.ndarray], info: dict) -> list[Problem]:
    """meta/episodes against the rows of data/ and the totals of info.json."""
    where = "meta/episodes/"
    e = episodes["episode_index"]
    problems = []
    n_ep, n_frames = len(e), len(data.file)
    if not np.array_equal(e, np.arange(n_ep)):
        problems.append(Problem(where, f"episode_index is not 0..{n_ep - 1} (one row each)"))
    if info.get("total_episodes") != n_ep:
        problems.append(Problem(INFO, f"total_episodes {info.get('total_episodes')}, meta/episodes has {n_ep}"))
    if info.get("total_frames") != n_frames:
        problems.append(Problem(INFO, f"total_frames {info.get('total_frames')}, data/ has {n_frames} rows"))
    ep, index = data.columns.get("episode_index"), data.columns.get("index")
    if ep is None or index is None:
        return problems
    ids, first, count = np.unique(ep, return_index=True, return_counts=True)
    missing = sorted(set(e.tolist()) - set(ids.tolist()))
    extra = sorted(set(ids.tolist()) - set(e.tolist()))
    if missing:
        problems.append(Problem(where, f"episodes without rows in data/: {missing[:MAX_LISTED]}"))
    if extra:
        problems.append(Problem("data/", f"rows of episodes not in meta/episodes: {extra[:MAX_LISTED]}"))
    meta_row = {int(k): i for i, k in enumerate(e)}
    listed = 0
    for k, f, c in zip(ids, first, count, strict=True):
        i = meta_row.get(int(k))
        if i is None:
            continue
        got = (int(index[f]), int(index[f]) + int(c), int(c))
        want = (
            int(episodes["dataset_from_index"][i]),
            int(episodes["dataset_to_index"][i]),
            int(episodes["length"][i]),
        )
        chunk_file = data.chunk_file[data.file[f]]
        want_file = (int(episodes["data/chunk_index"][i]), int(episodes["data/file_index"][i]))
        wrong = []
        if got != want:
            wrong.append(f"[from, to) and length {want} in meta/episodes, data/ has {got}")
        if chunk_file != want_file or len(np.unique(data.file[ep == k])) != 1:
            wrong.append(f"data file (chunk, file) {want_file} in meta/episodes, rows are in {data.where(f)}")
        if wrong and listed < MAX_LISTED:
            problems.append(Problem(where, "; ".join(wrong), episode=int(k)))
        listed += bool(wrong)
    if listed > MAX_LISTED:
        problems.append(Problem(where, f"episode boundaries: and {listed - MAX_LISTED} more episodes"))
    return problems


def check_sidecar(root: Path, episodes: dict[str, np.ndarray]) -> list[Problem]:
    path = root / schema.EPISODE_INFO
    if not path.is_file():
        return []
    rows, problems = [], []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as exc:
            problems.append(Problem(schema.EPISODE_INFO, f"line {n} is not JSON: {exc}"))
    if problems:
        return problems
    n_ep = len(episodes["episode_index"])
    if len(rows) != n_ep:
        problems.append(Problem(schema.EPISODE_INFO, f"{len(rows)} rows for {n_ep} episodes (one row each)"))
    for n, (row, e, length, tasks) in enumerate(
        zip(rows, episodes["episode_index"], episodes["length"], episodes["tasks"], strict=False)
    ):
        wrong = []
        if row.get("episode_index") != int(e):
            wrong.append(f"row {n} has episode_index {row.get('episode_index')}, expected {int(e)}")
        if "length" in row and row["length"] != int(length):
            wrong.append(f"length {row['length']}, meta/episodes says {int(length)}")
        if "task" in row and row["task"] not in list(tasks):
            wrong.append(f"task {row['task']!r}, meta/episodes says {list(tasks)}")
        if wrong:
            problems.append(Problem(schema.EPISODE_INFO, "; ".join(wrong), episode=int(e)))
        if len(problems) >= MAX_LISTED:
            break
    return problems


# ------------------------------------------------------------------------------------------- LeRobot


class _WouldDownload(RuntimeError):
    pass


@contextlib.contextmanager
def local_only():
    """LeRobot answers local files it cannot read by fetching from the Hub (into the same folder):
    here that is refused, so that validating never touches the network or the dataset."""
    from lerobot.datasets import dataset_metadata, lerobot_dataset

    def refuse(*args, **kwargs):
        raise _WouldDownload("LeRobot could not read the local files and would fetch them from the Hub")

    patched = [
        (dataset_metadata, "get_safe_version"),
        (lerobot_dataset, "get_safe_version"),
        (dataset_metadata.LeRobotDatasetMetadata, "_pull_from_repo"),
        (lerobot_dataset.LeRobotDataset, "_download"),
    ]
    saved = [(obj, name, getattr(obj, name)) for obj, name in patched]
    try:
        for obj, name in patched:
            setattr(obj, name, refuse)
        yield
    finally:
        for obj, name, value in saved:
            setattr(obj, name, value)


def observation_window(info: dict) -> dict[str, list[float]]:
    fps = schema.FPS
    keys = [k for k, ft in (info.get("features") or {}).items() if k.startswith("observation.")]
    return {k: [i / fps for i in range(-(WINDOW - 1), 1)] for k in keys}


def check_lerobot_load(root: Path, repo_id: str, info: dict) -> list[Problem]:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    where = "LeRobotDataset"
    delta = observation_window(info)
    try:
        with local_only():
            ds = LeRobotDataset(repo_id, root=root, delta_timestamps=delta)
            if len(ds) == 0:
                return [Problem(where, "loads with no frames")]
            item = ds[min(WINDOW - 1, len(ds) - 1)]
    except Exception as exc:  # noqa: BLE001 - whatever LeRobot raises is the finding
        return [Problem(where, f"does not load with a {WINDOW}-frame window: {type(exc).__name__}: {exc}")]
    problems = []
    for key in delta:
        d = int(np.prod(info["features"][key]["shape"]))
        got = tuple(item[key].shape) if key in item else None
        if got != (WINDOW, d):
            problems.append(Problem(where, f"window of shape {got}, expected {(WINDOW, d)}", key))
    return problems
