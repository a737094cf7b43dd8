"""ROS 2 MCAP bags of the real hand to a LeRobot dataset of the shared schema (``orca-lerobot ingest-mcap``).

A bag holds ``sensor_msgs/msg/JointState`` topics for the joint sensors, the motors and the commands
(the joint position targets sent to the hand) and, optionally, a ``geometry_msgs/msg/PoseStamped``
cube pose.  Each bag becomes one episode (or several with ``episode_seconds``) on the 20 Hz control
clock (``schema.FPS``).

Resampling is sample-and-hold: at each tick every key holds the last message at or before the tick,
which is what a controller running at 20 Hz would have read.  Interpolation would put values into
the dataset that no controller ever saw (and would look into the future by up to one message).
Ticks start when every topic has sent a message and end with the topic that stops first, and no
held value is older than ``max_gap_s`` because longer gaps are refused.

Velocities come from differencing the resampled positions at 20 Hz, as the real hand and the
simulation do; the velocity fields of the messages, if any, are not read.

Decoding goes through ``mcap_ros2``'s decoder for the first message of each topic (and for any
message whose layout differs from it).  The others have the same byte layout (same frame id, joint
names and array lengths), so their numbers are read at fixed offsets from one numpy array of
all the messages of the topic.  The first message checks those offsets against the decoder's values.
This keeps ingest near the rate of raw MCAP iteration (``scripts/bench_mcap.py``).

Bad input is refused with :class:`McapIngestError`, naming the file and the topic, field or time.
All bags are checked before anything is written, and a failed write is aborted, so a failed ingest
leaves neither the destination nor a ``.partial`` behind.
"""

from __future__ import annotations

import struct
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orca_lerobot import hand, schema
from orca_lerobot.constants import target_position
from orca_lerobot.data.bounds import ValueBounds, check_values, describe
from orca_lerobot.messages import capped
from orca_lerobot.protocol import PROTOCOL

JOINT_STATE = "sensor_msgs/msg/JointState"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
FLOAT64_MULTIARRAY = "std_msgs/msg/Float64MultiArray"  # commands as a bare array (ORCA ROS 2 bridges)
TICK_NS = 1_000_000_000 // schema.FPS
ROLES = ("joint_sensors", "motors", "commands")
_U32 = struct.Struct("<I")

# The message definitions as rosbag2 stores them in a bag's schema records (for writing test bags).
_TIME_MSGDEF = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER_MSGDEF = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
_SEP = "=" * 80 + "\n"
JOINT_STATE_MSGDEF = _SEP.join(
    [
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        _HEADER_MSGDEF,
        _TIME_MSGDEF,
    ]
)
POSE_STAMPED_MSGDEF = _SEP.join(
    [
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        _HEADER_MSGDEF,
        _TIME_MSGDEF,
        "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n",
        "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    ]
)


FLOAT64_MULTIARRAY_MSGDEF = _SEP.join(
    [
        "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
        "MSG: std_msgs/MultiArrayLayout\nMultiArrayDimension[] dim\nuint32 data_offset\n",
        "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n",
    ]
)


class McapIngestError(ValueError):
    """A bag this ingest refuses; the message names the file and the topic, field or time."""


@dataclass
class McapTopics:
    # Placeholders: set them to the topics of the hand's ROS 2 driver (``ros2 bag info BAG``).
    joint_sensors: str = "/orca_hand/joint_states"
    motors: str = "/orca_hand/motor_states"
    commands: str = "/orca_hand/joint_commands"  # the joint position targets sent: the dataset's action
    cube_pose: str | None = None  # geometry_msgs/msg/PoseStamped; privileged keys only when set and present
    # "joint_state": commands are a JointState; "float64_multiarray": a bare std_msgs/Float64MultiArray of
    # radians in McapIngestConfig.command_joint_order (what ORCA ROS 2 bridges subscribe to).
    command_type: str = "joint_state"


@dataclass
class McapIngestConfig:
    repo_id: str = "orca/real_mcap"
    topics: McapTopics = field(default_factory=McapTopics)
    # bag joint name -> project joint name (orca_lerobot.hand.JOINT_NAMES); a name not listed is used as it is.
    joint_name_map: dict[str, str] = field(default_factory=dict)
    # "log": the recorder's receive time, one clock for every topic and always set.
    # "header": header.stamp, the publisher's time (several clocks, sometimes left at zero).
    time_source: str = "log"
    max_gap_s: float = 0.25  # a topic silent for longer is refused: a held value would be stale
    speed: float = PROTOCOL.speed  # omega* about z (rad/s, signed): observation.goal and the task string
    # p* (m): the task's for the protocol's cube
    target: list[float] = field(default_factory=lambda: target_position(PROTOCOL.cube_size_mm).tolist())
    episode_seconds: float | None = None  # split a bag into episodes of at most this long; None: one per bag
    bounds: ValueBounds = field(default_factory=ValueBounds)  # finite but impossible values (data/bounds.py)
    # The joints of a float64_multiarray command, in array order (project names, all 17).
    command_joint_order: list[str] = field(default_factory=list)


@dataclass
class Series:
    """One topic, in file order: times (ns) and its numbers (N, k) as float64."""

    topic: str
    t: np.ndarray
    values: np.ndarray
    columns: list[str]  # what each column is, for error messages


@dataclass
class Episode:
    frames: dict[str, np.ndarray]
    task: str
    info: dict
    privileged: bool


# ---------------------------------------------------------------------------------------------- errors


class _Clock:
    """Formats times for error messages: seconds into the bag and the raw timestamp."""

    def __init__(self, t0: int):
        self.t0 = t0

    def at(self, t: int) -> str:
        return f"t={(int(t) - self.t0) / 1e9:.3f} s (stamp {int(t)} ns)"


# ------------------------------------------------------------------------------------- byte layouts


@dataclass(frozen=True)
class _Layout:
    """Where a message's numbers lie when its other bytes equal the first message's."""

    length: int
    const: tuple[tuple[int, int], ...]  # byte ranges (frame id, names, array lengths) that must match
    values: tuple[int, int]  # offset and count of the float64 values read


def _align(p: int, n: int) -> int:
    return p + (-(p - 4)) % n  # CDR aligns relative to the end of the 4-byte encapsulation header


def _skip_string(data: bytes, p: int) -> int:
    p = _align(p, 4)
    return p + 4 + _U32.unpack_from(data, p)[0]


def _joint_state_layout(data: bytes) -> _Layout | None:
    """Offsets of JointState.position in little-endian CDR, or None if this is not that."""
    if data[:2] != b"\x00\x01":
        return None
    try:
        p = _skip_string(data, 12)  # after header.stamp: header.frame_id
        p = _align(p, 4)
        (n_names,) = _U32.unpack_from(data, p)
        p += 4
        for _ in range(n_names):
            p = _skip_string(data, p)
        p = _align(p, 4)
        (n_pos,) = _U32.unpack_from(data, p)
        counts_end = p + 4
        pos = _align(counts_end, 8) if n_pos else counts_end
        p = pos + 8 * n_pos
        const = [(12, counts_end)]
        for _ in ("velocity", "effort"):
            p = _align(p, 4)
            (n,) = _U32.unpack_from(data, p)
            const.append((p, p + 4))
            p = (_align(p + 4, 8) if n else p + 4) + 8 * n
    except struct.error:
        return None
    if p > len(data) or n_pos != n_names:
        return None
    return _Layout(len(data), tuple(const), (pos, n_pos))


def _pose_layout(data: bytes) -> _Layout | None:
    """Offsets of PoseStamped.pose (position xyz, orientation xyzw) in little-endian CDR."""
    if data[:2] != b"\x00\x01":
        return None
    try:
        frame_end = _skip_string(data, 12)
    except struct.error:
        return None
    pos = _align(frame_end, 8)
    if pos + 56 > len(data):
        return None
    return _Layout(len(data), ((12, frame_end),), (pos, 7))


def _fast_rows(datas: list[bytes], layout: _Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(which messages fit the layout, their header stamps (ns), their values) without a per-message loop."""
    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas))
    fits = lengths == layout.length
    if not fits.any():
        return None
    same = datas if fits.all() else [d for d, ok in zip(datas, fits, strict=True) if ok]
    rows = np.frombuffer(b"".join(same), dtype=np.uint8).reshape(len(same), layout.length)
    template = rows[0]
    ok = np.ones(len(same), dtype=bool)
    for a, b in layout.const:
        ok &= (rows[:, a:b] == template[a:b]).all(axis=1)
    if not ok.all():
        fits[np.flatnonzero(fits)[~ok]] = False
        rows = rows[ok]
    stamps = rows[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64) * 1_000_000_000
    stamps += rows[:, 8:12].copy().view("<u4")[:, 0]
    off, n = layout.values
    values = rows[:, off : off + 8 * n].copy().view("<f8")
    return fits, stamps, values


# --------------------------------------------------------------------------------------------- topics


def _project_name(name: str, name_map: dict[str, str]) -> str:
    return name_map.get(name, name)


def _joint_columns(
    names: tuple[str, ...], required: list[int], cfg: McapIngestConfig, where: str
) -> tuple[np.ndarray, list[str]]:
    """Message columns of the required joints (table order); unknown, repeated or missing names refused."""
    mapped = [_project_name(n, cfg.joint_name_map) for n in names]
    unknown = [n for n, m in zip(names, mapped, strict=True) if m not in hand.JOINT_NAMES]
    if unknown:
        raise McapIngestError(
            f"{where}: unknown joint names {capped(unknown, quote=True)} (add them to joint_name_map; "
            f"project joints: {', '.join(hand.JOINT_NAMES)})"
        )
    repeated = sorted(m for m, n in Counter(mapped).items() if n > 1)
    if repeated:
        raise McapIngestError(f"{where}: joints named more than once (after joint_name_map): {capped(repeated)}")
    column = {m: i for i, m in enumerate(mapped)}
    missing = [hand.JOINT_NAMES[j] for j in required if hand.JOINT_NAMES[j] not in column]
    if missing:
        raise McapIngestError(f"{where}: missing joint names {capped(missing)}")
    labels = [
        f"field position, joint {hand.JOINT_NAMES[j]} (bag name {names[column[hand.JOINT_NAMES[j]]]!r})"
        for j in required
    ]
    return np.array([column[hand.JOINT_NAMES[j]] for j in required]), labels


def _stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


class _TopicDecoder:
    """Turns one topic's raw messages into a :class:`Series`: fast layout first, the decoder for the rest."""

    def __init__(self, path: Path, topic: str, kind: str, required: list[int], cfg: McapIngestConfig, decode: Callable):
        self.path, self.topic, self.kind, self.required, self.cfg = path, topic, kind, required, cfg
        self.decode = decode
        self.columns_by_names: dict[tuple[str, ...], tuple[np.ndarray, list[str]]] = {}
        pose_fields = [f"pose.position.{a}" for a in "xyz"] + [f"pose.orientation.{a}" for a in "xyzw"]
        self.labels: list[str] = [f"field {f}" for f in pose_fields] if kind == "pose" else []

    def where(self, t: int | None = None, clock: _Clock | None = None) -> str:
        at = f" at {clock.at(t)}" if t is not None and clock is not None else ""
        return f"{self.path}: topic {self.topic}{at}"

    def _decode_one(self, data: bytes, t_log: int, clock: _Clock) -> tuple[int, np.ndarray]:
        try:
            msg = self.decode(data)
        except Exception as exc:  # the decoder raises struct, index and runtime errors on bad bytes
            raise McapIngestError(f"{self.where(t_log, clock)}: message cannot be decoded ({exc})") from exc
        if self.kind == "pose":
            p, q = msg.pose.position, msg.pose.orientation
            return _stamp_ns(msg), np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w], dtype=np.float64)
        names = tuple(msg.name)
        if names not in self.columns_by_names:
            self.columns_by_names[names] = _joint_columns(names, self.required, self.cfg, self.where(t_log, clock))
            self.labels = self.labels or self.columns_by_names[names][1]
        if len(msg.position) != len(names):
            raise McapIngestError(
                f"{self.where(t_log, clock)}: field position has {len(msg.position)} values for {len(names)} names"
            )
        return _stamp_ns(msg), np.asarray(msg.position, dtype=np.float64)[self.columns_by_names[names][0]]

    def series(self, t_log: np.ndarray, datas: list[bytes], clock: _Clock) -> Series:
        n = len(datas)
        stamps = np.empty(n, dtype=np.int64)
        width = 7 if self.kind == "pose" else len(self.required)
        values = np.empty((n, width), dtype=np.float64)
        stamps[0], values[0] = self._decode_one(datas[0], int(t_log[0]), clock)
        done = np.zeros(n, dtype=bool)
        done[0] = True
        layout = (_pose_layout if self.kind == "pose" else _joint_state_layout)(datas[0])
        fast = _fast_rows(datas, layout) if layout is not None else None
        if fast is not None:
            fits, fast_stamps, fast_values = fast
            if self.kind == "joint":
                cols, _ = self.columns_by_names[next(iter(self.columns_by_names))]
                fast_values = fast_values[:, cols]
            # the decoder's reading of the first message vouches for the offsets
            if fits[0] and fast_stamps[0] == stamps[0] and np.array_equal(fast_values[0], values[0], equal_nan=True):
                stamps[fits], values[fits] = fast_stamps, fast_values
                done |= fits
        for i in np.flatnonzero(~done):
            stamps[i], values[i] = self._decode_one(datas[i], int(t_log[i]), clock)
        t = t_log if self.cfg.time_source == "log" else stamps
        return Series(self.topic, t, values, self.labels)


def _array_series(
    path: Path, topic: str, raw: tuple[list[int], list[bytes]], decode: Callable, cfg: McapIngestConfig, clock: _Clock
) -> Series:
    """Float64MultiArray commands (radians in ``command_joint_order``) to joint-table columns.  The
    array has no header: its time is the log time whatever ``time_source`` says."""
    order = [cfg.command_joint_order.index(n) for n in hand.JOINT_NAMES]
    times, datas = raw
    values = np.empty((len(datas), hand.NUM_JOINTS))
    for i, (t, data) in enumerate(zip(times, datas, strict=True)):
        try:
            array = np.asarray(decode(data).data, dtype=np.float64)
        except Exception as exc:  # the decoder raises struct, index and runtime errors on bad bytes
            raise McapIngestError(f"{path}: topic {topic} at {clock.at(t)}: message cannot be decoded ({exc})") from exc
        if array.shape != (hand.NUM_JOINTS,):
            raise McapIngestError(
                f"{path}: topic {topic} at {clock.at(t)}: field data has {array.size} values, "
                f"expected {hand.NUM_JOINTS} (command_joint_order)"
            )
        values[i] = array[order]
    labels = [f"field data[{cfg.command_joint_order.index(n)}], joint {n}" for n in hand.JOINT_NAMES]
    return Series(topic, np.array(times, dtype=np.int64), values, labels)


def _check_series(s: Series, path: Path, max_gap_ns: int, clock: _Clock) -> None:
    """Refuse time going backwards, repeated timestamps, gaps and non-finite values."""
    d = np.diff(s.t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0])
        if d[i] == 0:
            raise McapIngestError(f"{path}: topic {s.topic}: duplicated message at {clock.at(s.t[i])}")
        raise McapIngestError(
            f"{path}: topic {s.topic}: timestamps go backwards at message index {i + 1}: "
            f"{clock.at(s.t[i + 1])} after {clock.at(s.t[i])}"
        )
    gaps = np.flatnonzero(d > max_gap_ns)
    if gaps.size:
        i = int(gaps[0])
        raise McapIngestError(
            f"{path}: topic {s.topic}: gap of {d[i] / 1e9:.3f} s (max_gap_s {max_gap_ns / 1e9:g}) "
            f"starting at {clock.at(s.t[i])}"
        )
    finite = np.isfinite(s.values)
    if not finite.all():
        i, j = map(int, np.argwhere(~finite)[0])
        what = "NaN" if np.isnan(s.values[i, j]) else str(s.values[i, j])
        raise McapIngestError(f"{path}: topic {s.topic}: {what} in {s.columns[j]} at {clock.at(s.t[i])}")


# ----------------------------------------------------------------------------------------------- bags


def check_config(cfg: McapIngestConfig) -> None:
    """Refuse a config that would write a dataset of the wrong shape or check nothing."""
    if cfg.time_source not in ("log", "header"):
        raise McapIngestError(f"config: time_source must be 'log' or 'header', not {cfg.time_source!r}")
    if len(cfg.target) != 3:
        raise McapIngestError(f"config: target must be x, y, z in metres, got {cfg.target}")
    if not cfg.max_gap_s > 0:
        raise McapIngestError(f"config: max_gap_s must be positive, got {cfg.max_gap_s}")
    if cfg.episode_seconds is not None and not cfg.episode_seconds > 0:
        raise McapIngestError(f"config: episode_seconds must be positive or null, got {cfg.episode_seconds}")
    wrong = sorted({v for v in cfg.joint_name_map.values() if v not in hand.JOINT_NAMES})
    if wrong:
        raise McapIngestError(f"config: joint_name_map maps to unknown project joints {capped(wrong)}")
    if cfg.topics.command_type not in ("joint_state", "float64_multiarray"):
        raise McapIngestError(
            "config: topics.command_type must be 'joint_state' or 'float64_multiarray', "
            f"not {cfg.topics.command_type!r}"
        )
    if cfg.topics.command_type == "float64_multiarray" and sorted(cfg.command_joint_order) != sorted(hand.JOINT_NAMES):
        raise McapIngestError(
            f"config: command_joint_order must name each of the {hand.NUM_JOINTS} joints once "
            f"(got {capped(cfg.command_joint_order)}; joints: {', '.join(hand.JOINT_NAMES)})"
        )


def _shared_state(cfg: McapIngestConfig) -> bool:
    """One JointState topic for both the joint sensors and the motors (a bridge publishing one state)."""
    return cfg.topics.joint_sensors == cfg.topics.motors


def _topic_roles(cfg: McapIngestConfig) -> dict[str, str]:
    names = [r for r in ROLES if not (r == "joint_sensors" and _shared_state(cfg))]
    roles = {getattr(cfg.topics, r): r for r in names}
    if len(roles) != len(names):
        raise McapIngestError(f"config: topics must differ: {', '.join(getattr(cfg.topics, r) for r in ROLES)}")
    if cfg.topics.cube_pose:
        roles[cfg.topics.cube_pose] = "cube_pose"
    return roles


def _read_raw(path: Path, topics: list[str]) -> tuple[dict, dict[str, tuple[list[int], list[bytes]]], list[str]]:
    """One pass over the file in file order: (channel and schema per topic, raw messages, topics in the bag)."""
    from mcap.reader import make_reader

    raw: dict[str, tuple[list[int], list[bytes]]] = {t: ([], []) for t in topics}
    channels: dict[str, tuple] = {}
    try:
        with path.open("rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            in_bag = sorted({c.topic for c in summary.channels.values()}) if summary is not None else []
            for schema_, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
                times, datas = raw[channel.topic]
                times.append(message.log_time)
                datas.append(message.data)
                if channel.topic not in channels:
                    channels[channel.topic] = (channel, schema_)
    except OSError as exc:
        raise McapIngestError(f"{path}: cannot read the file ({exc})") from exc
    except Exception as exc:  # mcap raises McapError, struct.error, CRC and decompression errors
        raise McapIngestError(
            f"{path}: truncated or corrupt MCAP file ({type(exc).__name__}: {exc}); `mcap recover` may salvage it"
        ) from exc
    return channels, raw, in_bag


def _decoder(path: Path, topic: str, channel, schema_, expected: str) -> Callable:
    from mcap_ros2.decoder import DecoderFactory

    name = schema_.name if schema_ is not None else None
    if name not in (expected, expected.replace("/msg/", "/")):
        raise McapIngestError(f"{path}: topic {topic} carries {name}, expected {expected}")
    try:
        decode = DecoderFactory().decoder_for(channel.message_encoding, schema_)
    except Exception as exc:
        raise McapIngestError(f"{path}: topic {topic}: schema {name} cannot be parsed ({exc})") from exc
    if decode is None:
        raise McapIngestError(f"{path}: topic {topic}: no ROS 2 decoder for encoding {channel.message_encoding!r}")
    return decode


def read_bag(path: str | Path, cfg: McapIngestConfig) -> tuple[dict[str, Series], dict]:
    """Checked series per role ("joint_sensors", "motors", "commands", maybe "cube_pose") and bag facts."""
    path = Path(path)
    check_config(cfg)
    roles = _topic_roles(cfg)
    channels, raw, in_bag = _read_raw(path, list(roles))
    missing = [t for t in roles if not raw[t][0] and roles[t] != "cube_pose"]
    if missing:
        seen = f"; the bag has {capped(in_bag)}" if in_bag else ""
        raise McapIngestError(f"{path}: missing topic {', '.join(missing)} (no messages){seen}")
    present = {t: r for t, r in roles.items() if raw[t][0]}
    clock = _Clock(min(raw[t][0][0] for t in present))
    all_joints = list(range(hand.NUM_JOINTS))
    sensed = [i for i in all_joints if hand.SENSED_MASK[i]]
    series: dict[str, Series] = {}
    for topic, role in present.items():
        channel, schema_ = channels[topic]
        if role == "commands" and cfg.topics.command_type == "float64_multiarray":
            decode = _decoder(path, topic, channel, schema_, FLOAT64_MULTIARRAY)
            series[role] = _array_series(path, topic, raw[topic], decode, cfg, clock)
            continue
        kind = "pose" if role == "cube_pose" else "joint"
        decode = _decoder(path, topic, channel, schema_, POSE_STAMPED if kind == "pose" else JOINT_STATE)
        required = sensed if role == "joint_sensors" else all_joints
        times, datas = raw[topic]
        dec = _TopicDecoder(path, topic, kind, required, cfg, decode)
        series[role] = dec.series(np.array(times, dtype=np.int64), datas, clock)
    if _shared_state(cfg):
        m = series["motors"]
        series["joint_sensors"] = Series(m.topic, m.t, m.values[:, sensed], [m.columns[i] for i in sensed])
    if cfg.time_source == "header":
        clock = _Clock(min(int(s.t.min()) for s in series.values()))
    for s in series.values():
        _check_series(s, path, int(round(cfg.max_gap_s * 1e9)), clock)
    facts = {
        "source": path.name,
        "bag_duration_s": (max(int(s.t.max()) for s in series.values()) - clock.t0) / 1e9,
        "source_path": str(path.resolve()),
        "topics": {r: t for t, r in present.items()},
        "messages": {t: len(raw[t][0]) for t in present},
        "time_source": cfg.time_source,
    }
    return series, facts


# ------------------------------------------------------------------------------------------- resample


def _hold(s: Series, ticks: np.ndarray) -> np.ndarray:
    """Sample-and-hold: the last message at or before each tick (ticks never precede the first one)."""
    return s.values[np.searchsorted(s.t, ticks, side="right") - 1]


def _velocity(pos: np.ndarray) -> np.ndarray:
    """Differencing at the control rate, zero at the first tick (as after a reset in simulation)."""
    vel = np.zeros_like(pos)
    vel[1:] = np.diff(pos, axis=0) * schema.FPS
    return vel


def _on_table(values: np.ndarray, columns: list[int]) -> np.ndarray:
    out = np.zeros((len(values), hand.NUM_JOINTS))
    out[:, columns] = values
    return out


def resample(series: dict[str, Series], facts: dict, cfg: McapIngestConfig, path: Path) -> dict[str, np.ndarray]:
    """The schema's keys on the 20 Hz clock.

    ``observation.prev_action`` equals ``observation.prev_command``: on the real hand the logged
    command is the target that was sent, and no separate policy output is recorded.  At the first
    tick both hold the first command itself, as a reset does in simulation.
    """
    start = max(int(s.t[0]) for s in series.values())
    end = min(int(s.t[-1]) for s in series.values())
    if end < start:
        spans = ", ".join(f"{s.topic} [{s.t[0]}, {s.t[-1]}] ns" for s in series.values())
        raise McapIngestError(f"{path}: the topics do not overlap in time: {spans}")
    ticks = start + np.arange((end - start) // TICK_NS + 1, dtype=np.int64) * TICK_NS
    sensed = [i for i in range(hand.NUM_JOINTS) if hand.SENSED_MASK[i]]
    motor_pos = _hold(series["motors"], ticks)
    joint_pos = _on_table(_hold(series["joint_sensors"], ticks), sensed)
    joint_pos[:, hand.WRIST_INDEX] = motor_pos[:, hand.WRIST_INDEX]  # the wrist has no joint sensor
    action = _hold(series["commands"], ticks)
    prev = np.concatenate([action[:1], action[:-1]])
    goal = np.tile([0.0, 0.0, cfg.speed, *cfg.target], (len(ticks), 1))
    frames = {
        "observation.joint_pos": joint_pos,
        "observation.joint_vel": _velocity(joint_pos),
        "observation.motor_pos": motor_pos,
        "observation.motor_vel": _velocity(motor_pos),
        "observation.prev_action": prev,
        "observation.prev_command": prev.copy(),
        "observation.goal": goal,
        "action": action,
    }
    if "cube_pose" in series:
        pose = _hold(series["cube_pose"], ticks)
        frames[schema.PRIVILEGED_PREFIX + "object_pos"] = pose[:, :3]
        frames[schema.PRIVILEGED_PREFIX + "object_quat"] = pose[:, [6, 3, 4, 5]]  # ROS x,y,z,w -> w,x,y,z
    facts.update(start_ns=start, ticks=len(ticks))
    return frames


def read_episodes(path: str | Path, cfg: McapIngestConfig) -> list[Episode]:
    """One bag to its episodes (one, or pieces of ``episode_seconds``), checked and resampled.

    Pieces are cut after resampling, so each piece's first velocity and previous command are the
    bag's (from the tick before), not a reset's.
    """
    path = Path(path)
    series, facts = read_bag(path, cfg)
    frames = resample(series, facts, cfg, path)
    privileged = "cube_pose" in series  # the object pose only: a real hand has no clean joint state
    n = facts["ticks"]
    step = n if cfg.episode_seconds is None else max(1, int(round(cfg.episode_seconds * schema.FPS)))
    episodes = []
    for k, a in enumerate(range(0, n, step)):
        piece = {key: v[a : a + step] for key, v in frames.items()}
        info = {**facts, "duration_s": (len(piece["action"]) - 1) / schema.FPS}
        if step < n:
            info.update(segment=k, segment_start_s=a / schema.FPS)
        check_episode_bounds(piece, cfg.bounds, path, a)
        episodes.append(Episode(piece, schema.task_string(cfg.speed), info, privileged))
    return episodes


def check_episode_bounds(frames: dict[str, np.ndarray], bounds: ValueBounds, path: Path, start: int) -> None:
    """Refuse an episode too short, or with a joint outside its ROM or too fast, naming joint and frame
    (``start``: the episode's first tick in the bag)."""
    length = len(frames["action"])
    if length < bounds.min_episode_frames:
        raise McapIngestError(
            f"{path}: episode at tick {start} has {length} frame(s), fewer than bounds.min_episode_frames "
            f"({bounds.min_episode_frames})"
        )
    for key, values in frames.items():
        found = check_values(key, values, bounds)
        if found is not None:
            frame, msg = describe(key, values, *found)
            raise McapIngestError(
                f"{path}: {key}: {msg} at tick {start + frame} ({(start + frame) / schema.FPS:.2f} s)"
            )


def expand_bags(bags: list[str | Path]) -> list[Path]:
    """A rosbag2 folder stands for its .mcap files (in name order), each its own episode."""
    out: list[Path] = []
    for bag in map(Path, bags):
        if bag.is_dir():
            files = sorted(bag.glob("*.mcap"))
            if not files:
                raise McapIngestError(f"{bag}: a folder without .mcap files")
            out.extend(files)
        else:
            out.append(bag)
    return out


def ingest_mcap(
    bags: list[str | Path],
    out: str | Path,
    cfg: McapIngestConfig | None = None,
    overwrite: bool = False,
    command: str | None = None,
) -> Path:
    """Bags to one dataset at ``out``: every bag is checked before anything is written (``command``:
    the command line, for the dataset card)."""
    from orca_lerobot.data.destination import check_destination, check_partial_free
    from orca_lerobot.data.writer import OrcaDatasetWriter

    cfg = cfg or McapIngestConfig()
    out = Path(out)
    if not bags:
        raise McapIngestError("no bags given")
    sources = expand_bags(bags)
    check_destination(out, overwrite, inputs=[Path(b) for b in bags])  # before reading any bag
    check_partial_free(out)
    episodes = [ep for bag in sources for ep in read_episodes(bag, cfg)]
    with_pose = {ep.info["source_path"] for ep in episodes if ep.privileged}
    if with_pose and len(with_pose) < len({ep.info["source_path"] for ep in episodes}):
        lacking = sorted({ep.info["source"] for ep in episodes if not ep.privileged})
        raise McapIngestError(
            f"{capped(lacking)}: no messages on cube_pose topic {cfg.topics.cube_pose} while other bags have "
            "them; one dataset has one set of keys (set topics.cube_pose to null to drop the pose)"
        )
    writer = OrcaDatasetWriter(
        cfg.repo_id,
        out,
        privileged=schema.OBJECT_POSE_KEYS if with_pose else (),
        overwrite=overwrite,
        inputs=[Path(b) for b in bags],
    )
    try:
        for ep in episodes:
            writer.add_episode(ep.frames, ep.task, ep.info)
        return writer.finalize(card_info={"tool": "orca-lerobot ingest-mcap", "command": command, "config": cfg})
    except BaseException:
        writer.abort()
        raise
