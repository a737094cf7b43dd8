"""ROS 2 MCAP bags -> LeRobot dataset: real bags written with mcap_ros2, read back with LeRobotDataset."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from mcap_ros2.writer import Writer

from orca_lerobot import hand, schema
from orca_lerobot.data import mcap_ingest as M
from orca_lerobot.data.writer import OrcaDatasetWriter, partial_path

REPO = Path(__file__).resolve().parents[1]
T0 = 1_700_000_000_000_000_000
MS = 1_000_000
SENSORS, MOTORS, COMMANDS, POSE = (
    "/orca_hand/joint_states",
    "/orca_hand/motor_states",
    "/orca_hand/joint_commands",
    "/cube",
)
SENSED = [n for n, s in zip(hand.JOINT_NAMES, hand.SENSED_MASK, strict=True) if s]
# topic -> (rate Hz, phase ns, project joints): out of phase with the ticks, commands on them
TOPICS = {
    SENSORS: (100, 3 * MS, SENSED),
    MOTORS: (50, 7 * MS, list(hand.JOINT_NAMES)),
    COMMANDS: (20, 11 * MS, list(hand.JOINT_NAMES)),
    POSE: (30, 1 * MS, None),
}
OFFSET = {SENSORS: 0.0, MOTORS: 0.3, COMMANDS: -0.3}


def value(topic: str, k: int, joint: str) -> float:
    """What message k of a topic says about a joint: distinct per topic, message and joint."""
    return OFFSET[topic] + 0.001 * k + 0.02 * hand.joint_index(joint)  # within every ROM (bounds)


def quat_xyzw(k: int) -> list[float]:
    a = 0.05 * k
    return [0.0, 0.0, math.sin(a / 2), math.cos(a / 2)]


def make_messages(seconds: float = 2.0, pose: bool = False, prefix: str = "right_") -> list[dict]:
    """Messages as dicts (topic, t, msg), in time order; tests edit them before writing."""
    out = []
    for topic, (rate, phase, joints) in TOPICS.items():
        if topic == POSE and not pose:
            continue
        for k in range(int(seconds * rate)):
            t = T0 + phase + k * (1_000_000_000 // rate)
            header = {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "hand"}
            if joints is None:
                p = [0.01 * k, -0.02, 0.03 + 0.001 * k]
                msg = {"header": header, "pose": {"position": dict(zip("xyz", p, strict=True)), "orientation": {}}}
                msg["pose"]["orientation"] = dict(zip("xyzw", quat_xyzw(k), strict=True))
            else:
                msg = {
                    "header": header,
                    "name": [prefix + j for j in joints],
                    "position": [value(topic, k, j) for j in joints],
                    "velocity": [0.0] * len(joints),
                    "effort": [],
                }
            out.append({"topic": topic, "t": t, "msg": msg})
    return sorted(out, key=lambda m: m["t"])


def write_bag(path: Path, messages: list[dict]) -> Path:
    """A real MCAP file, messages in the given (file) order."""
    with path.open("wb") as f:
        writer = Writer(f)
        schemas = {
            "js": writer.register_msgdef(M.JOINT_STATE, M.JOINT_STATE_MSGDEF),
            "pose": writer.register_msgdef(M.POSE_STAMPED, M.POSE_STAMPED_MSGDEF),
        }
        for m in messages:
            s = schemas["pose" if m["topic"] == POSE else "js"]
            writer.write_message(m["topic"], s, m["msg"], log_time=m["t"], publish_time=m["t"])
        writer.finish()
    return path


def config(pose: bool = False, **kw) -> M.McapIngestConfig:
    topics = M.McapTopics(SENSORS, MOTORS, COMMANDS, POSE if pose else None)
    return M.McapIngestConfig(
        repo_id="test/mcap", topics=topics, joint_name_map={"right_" + j: j for j in hand.JOINT_NAMES}, **kw
    )


def held_index(topic: str, messages: list[dict], tick: int) -> int:
    """Index of the last message of a topic at or before a tick (a plain loop, not searchsorted)."""
    times = [m["t"] for m in messages if m["topic"] == topic]
    return max(k for k, t in enumerate(times) if t <= tick)


def load(root: Path, repo_id: str = "test/mcap") -> tuple:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root)
    keys = [k for k in ds.features if k.startswith(("observation.", "action"))]
    frames = {k: np.stack([ds[i][k].numpy() for i in range(len(ds))]) for k in keys}
    return ds, frames


# ------------------------------------------------------------------------------------------- good bags


def test_cli_ingest_matches_what_was_written(tmp_path, capsys):
    """Through the CLI and the shipped config: values at the ticks are the last ones sent before them."""
    from orca_lerobot.cli import main

    messages = make_messages()
    # halfway, the sensor topic changes its name order: the decoder's slow path takes over
    order = list(reversed(SENSED))
    for m in messages:
        if m["topic"] == SENSORS and m["t"] >= T0 + 1_000_000_000:
            m["msg"]["name"] = ["right_" + j for j in order]
            m["msg"]["position"] = [m["msg"]["position"][SENSED.index(j)] for j in order]
    bag = write_bag(tmp_path / "run1.mcap", messages)
    out = tmp_path / "ds"
    main(["ingest-mcap", str(bag), "--out", str(out), "--config", str(REPO / "configs/mcap_ingest.yaml")])
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["episodes"] == 1

    ds, f = load(out, "orca/real_mcap")
    start = T0 + 11 * MS  # the last topic to start: the commands
    ticks = [start + i * 50 * MS for i in range(len(ds))]
    assert len(ds) == 40  # until the first topic to stop (the commands, 1.961 s)
    assert ds.fps == schema.FPS
    assert all(k not in ds.features for k in schema.PRIVILEGED_FEATURES)
    for i, tick in enumerate(ticks):
        ks, km, kc = (held_index(t, messages, tick) for t in (SENSORS, MOTORS, COMMANDS))
        for j, name in enumerate(hand.JOINT_NAMES):
            if name != "wrist":
                assert f["observation.joint_pos"][i, j] == pytest.approx(value(SENSORS, ks, name), abs=1e-6)
            assert f["observation.motor_pos"][i, j] == pytest.approx(value(MOTORS, km, name), abs=1e-6)
            assert f["action"][i, j] == pytest.approx(value(COMMANDS, kc, name), abs=1e-6)
    wrist = hand.WRIST_INDEX
    np.testing.assert_allclose(f["observation.joint_pos"][:, wrist], f["observation.motor_pos"][:, wrist])
    for pos, vel in (("joint_pos", "joint_vel"), ("motor_pos", "motor_vel")):
        p, v = f[f"observation.{pos}"], f[f"observation.{vel}"]
        np.testing.assert_allclose(v[0], 0.0)
        np.testing.assert_allclose(v[1:], np.diff(p, axis=0) * 20, atol=1e-4)
    np.testing.assert_allclose(f["observation.prev_command"][0], f["action"][0])
    np.testing.assert_allclose(f["observation.prev_command"][1:], f["action"][:-1])
    np.testing.assert_allclose(f["observation.prev_action"], f["observation.prev_command"])
    np.testing.assert_allclose(f["observation.goal"], np.tile([0, 0, 1.5, -0.01, 0.015, 0.052308], (40, 1)), atol=1e-7)
    assert ds[0]["task"] == schema.task_string(1.5)
    info = [json.loads(line) for line in (out / schema.EPISODE_INFO).read_text().splitlines()]
    assert info[0]["source"] == "run1.mcap"
    assert info[0]["messages"] == {SENSORS: 200, MOTORS: 100, COMMANDS: 40}
    assert info[0]["topics"]["commands"] == COMMANDS and info[0]["duration_s"] == pytest.approx(1.95)
    assert not partial_path(out).exists()


def test_pose_gives_privileged_keys_and_bags_give_episodes(tmp_path):
    (tmp_path / "rosbag2").mkdir()  # a rosbag2 folder stands for its .mcap files
    for i in range(2):
        write_bag(tmp_path / "rosbag2" / f"b{i}.mcap", make_messages(seconds=1.0 + i, pose=True))
    out = M.ingest_mcap([tmp_path / "rosbag2"], tmp_path / "ds", config(pose=True, speed=-1.0))
    ds, f = load(out)
    assert ds.num_episodes == 2 and len(ds) == 20 + 40
    # the object pose only: a real hand has no clean joint state to reconstruct
    assert [k for k in ds.features if schema.is_privileged(k)] == list(schema.OBJECT_POSE_KEYS)
    quat, pos = f[schema.PRIVILEGED_PREFIX + "object_quat"], f[schema.PRIVILEGED_PREFIX + "object_pos"]
    messages = make_messages(seconds=1.0, pose=True)
    for i in range(20):  # episode 0: 1 s of the pose at 30 Hz
        k = held_index(POSE, messages, T0 + 11 * MS + i * 50 * MS)
        x, y, z, w = quat_xyzw(k)
        np.testing.assert_allclose(quat[i], [w, x, y, z], atol=1e-6)  # stored w, x, y, z
        np.testing.assert_allclose(pos[i], [0.01 * k, -0.02, 0.03 + 0.001 * k], atol=1e-6)
    assert f["observation.goal"][0, 2] == pytest.approx(-1.0)
    assert ds[0]["task"] == schema.task_string(-1.0)


def test_pose_topic_configured_but_absent_gives_no_privileged_keys(tmp_path):
    bag = write_bag(tmp_path / "b.mcap", make_messages())
    (ep,) = M.read_episodes(bag, config(pose=True))
    assert not ep.privileged and not any(schema.is_privileged(k) for k in ep.frames)


def test_bags_with_and_without_pose_are_refused(tmp_path):
    bags = [
        write_bag(tmp_path / "pose.mcap", make_messages(pose=True)),
        write_bag(tmp_path / "none.mcap", make_messages()),
    ]
    with pytest.raises(M.McapIngestError, match=r"none\.mcap: no messages on cube_pose topic /cube"):
        M.ingest_mcap(bags, tmp_path / "ds", config(pose=True))
    assert not (tmp_path / "ds").exists() and not partial_path(tmp_path / "ds").exists()


def test_fast_path_equals_the_decoder_and_episodes_split(tmp_path, monkeypatch):
    bag = write_bag(tmp_path / "b.mcap", make_messages(pose=True))
    (fast,) = M.read_episodes(bag, config(pose=True))
    pieces = M.read_episodes(bag, config(pose=True, episode_seconds=0.5))
    monkeypatch.setattr(M, "_fast_rows", lambda datas, layout: None)  # every message through mcap_ros2
    (slow,) = M.read_episodes(bag, config(pose=True))
    for k in fast.frames:
        np.testing.assert_array_equal(fast.frames[k], slow.frames[k])
        np.testing.assert_array_equal(np.concatenate([p.frames[k] for p in pieces]), fast.frames[k])
    assert [len(p.frames["action"]) for p in pieces] == [10, 10, 10, 10]


def test_header_time_source(tmp_path):
    """With header stamps 2 ms behind the log times, ticks follow the stamps."""
    messages = make_messages()
    for m in messages:
        t = m["t"] - 2 * MS
        m["msg"]["header"]["stamp"] = {"sec": t // 10**9, "nanosec": t % 10**9}
    bag = write_bag(tmp_path / "b.mcap", messages)
    (ep,) = M.read_episodes(bag, config(time_source="header"))
    assert ep.info["start_ns"] == T0 + 9 * MS


def test_shipped_config_maps_every_joint():
    import draccus

    cfg = draccus.parse(M.McapIngestConfig, config_path=str(REPO / "configs/mcap_ingest.yaml"), args=[])
    assert sorted(cfg.joint_name_map.values()) == sorted(hand.JOINT_NAMES)
    M.check_config(cfg)


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    bags = [write_bag(tmp_path / f"b{i}.mcap", make_messages(seconds=1.0)) for i in range(2)]
    calls = []

    def add_episode(self, frames, task, info=None):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("disk full")
        return original(self, frames, task, info)

    original = OrcaDatasetWriter.add_episode
    monkeypatch.setattr(OrcaDatasetWriter, "add_episode", add_episode)
    with pytest.raises(RuntimeError, match="disk full"):
        M.ingest_mcap(bags, tmp_path / "ds", config())
    assert not (tmp_path / "ds").exists() and not partial_path(tmp_path / "ds").exists()


# -------------------------------------------------------------------------------------------- bad bags


def refused(tmp_path: Path, bag: Path, *parts: str, cfg: M.McapIngestConfig | None = None) -> str:
    """Ingest must fail naming the file and every part; nothing may be left at the destination."""
    out = tmp_path / "ds"
    with pytest.raises(M.McapIngestError) as err:
        M.ingest_mcap([bag], out, cfg or config())
    message = str(err.value)
    for part in (bag.name, *parts):
        assert part in message, f"{part!r} not in {message!r}"
    assert not out.exists() and not partial_path(out).exists()
    return message


@pytest.mark.parametrize("damage", ["truncated", "corrupt"])
def test_truncated_or_corrupt_file(tmp_path, damage):
    bag = write_bag(tmp_path / "b.mcap", make_messages())
    data = bag.read_bytes()
    mid = len(data) // 2
    if damage == "truncated":
        bag.write_bytes(data[:mid])
    else:
        bag.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid : mid + 64]) + data[mid + 64 :])
    refused(tmp_path, bag, "truncated or corrupt")


def test_missing_topic(tmp_path):
    bag = write_bag(tmp_path / "b.mcap", [m for m in make_messages() if m["topic"] != MOTORS])
    refused(tmp_path, bag, "missing topic", MOTORS)


def test_unknown_joint_names(tmp_path):
    messages = make_messages()
    for m in messages:
        if m["topic"] == MOTORS:
            m["msg"]["name"][3] = "right_pinky_abduction"
    refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), MOTORS, "unknown joint names", "right_pinky_abduction")


def test_missing_joint_names(tmp_path):
    messages = make_messages()
    for m in messages:
        if m["topic"] == COMMANDS:
            del m["msg"]["name"][-1], m["msg"]["position"][-1]  # thumb_dip
    refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), COMMANDS, "missing joint names", "thumb_dip")


def test_timestamps_going_backwards(tmp_path):
    messages = make_messages()
    sensors = [m for m in messages if m["topic"] == SENSORS]
    sensors[50]["t"], sensors[51]["t"] = sensors[51]["t"], sensors[50]["t"]  # file order kept, times swapped
    late = str(sensors[50]["t"])
    refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), SENSORS, "backwards", late, str(sensors[51]["t"]))


def test_nan_value(tmp_path):
    messages = make_messages()
    m = [m for m in messages if m["topic"] == SENSORS][30]
    m["msg"]["position"][SENSED.index("index_mcp")] = float("nan")
    refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), SENSORS, "nan", "index_mcp", str(m["t"]))


def test_duplicated_message(tmp_path):
    messages = make_messages()
    i = next(i for i, m in enumerate(messages) if m["topic"] == COMMANDS and m["t"] > T0 + 500 * MS)
    messages.insert(i + 1, messages[i])
    refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), COMMANDS, "duplicated", str(messages[i]["t"]))


def test_gap_longer_than_max_gap(tmp_path):
    messages = [m for m in make_messages() if not (m["topic"] == MOTORS and T0 + 500 * MS < m["t"] < T0 + 900 * MS)]
    last_before = max(m["t"] for m in messages if m["topic"] == MOTORS and m["t"] < T0 + 500 * MS)
    message = refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), MOTORS, "gap of 0.420 s", str(last_before))
    assert "t=0.484 s" in message  # seconds into the bag, from its first message (sensors, 3 ms)
