"""The ``orca_hand`` robot on orca-core's in-memory mocks: features, command path, safety, encoders."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot import hand as H
from orca_lerobot import schema
from orca_lerobot.robots import features
from orca_lerobot.robots.orca_hand import (
    OrcaCalibrationError,
    OrcaEncoderError,
    OrcaHand,
    OrcaHandConfig,
    OrcaHandConnectionError,
)

MCP = H.joint_index("index_mcp")


@pytest.fixture(scope="module")
def calibration(tmp_path_factory) -> Path:
    """One calibration file for the module, written by the robot's own calibrate() (orca-core's
    routine on the mock, restricted to one joint so that it takes ~1 s instead of ~13 s)."""
    root = tmp_path_factory.mktemp("calibration")
    robot = OrcaHand(OrcaHandConfig(id="mock", calibration_dir=root, mock=True, calibrate_joints=["index_mcp"]))
    robot.connect(calibrate=False)
    try:
        robot.calibrate()
    finally:
        robot.disconnect()
    return root / "mock.yaml"


@pytest.fixture
def make_robot(calibration, tmp_path):
    robots: list[OrcaHand] = []

    def make(**overrides) -> OrcaHand:
        kwargs = dict(
            id="test",
            calibration_dir=tmp_path,
            calibration_path=calibration,
            mock=True,
            park_s=0.02,
            watchdog_s=None,
        )
        kwargs.update(overrides)
        robot = OrcaHand(OrcaHandConfig(**kwargs))
        robots.append(robot)
        return robot

    yield make
    for robot in robots:
        if robot.is_connected:
            robot.disconnect()


def spy(monkeypatch, obj, name: str, log: list):
    original = getattr(obj, name)

    def wrapper(*args, **kwargs):
        log.append((name, args, kwargs))
        return original(*args, **kwargs)

    monkeypatch.setattr(obj, name, wrapper)


def action(q: np.ndarray) -> dict[str, float]:
    return features.vector_to_action(q)


# ---------------------------------------------------------------------- features and config


def test_state_layout_reaches_every_schema_key_with_its_names():
    names = features.state_names()
    layout = features.state_layout()
    for key, sl in layout.items():
        if key == "action":
            assert [n.removesuffix(".pos") for n in features.action_names()] == schema.REAL_FEATURES[key]["names"]
            continue
        group = key.removeprefix("observation.")
        stripped = [n.removeprefix(group + ".").rsplit(".", 1)[0] for n in names[sl]]
        assert stripped == schema.REAL_FEATURES[key]["names"]
        assert all(n.endswith((".pos", ".vel")) for n in names[sl])  # what lerobot-rollout keeps
    assert set(layout) == set(schema.REAL_FEATURES)
    assert len(names) == features.STATE_DIM == 6 * 17 + 6
    state = np.arange(features.STATE_DIM, dtype=float)
    split = features.to_schema({"observation.state": state})
    np.testing.assert_array_equal(np.concatenate([split[k] for k in layout if k != "action"]), state)


def test_calibration_defaults_to_lerobots_dir(tmp_path):
    robot = OrcaHand(OrcaHandConfig(id="left_one", calibration_dir=tmp_path, mock=True))
    assert robot.calibration_path == tmp_path / "left_one.yaml"
    assert "site-packages" not in str(robot.calibration_path)
    with pytest.raises(ValueError, match="v1"):
        OrcaHandConfig(hand_version="v2")


def test_calibrate_wrote_orca_cores_calibration_to_the_configured_path(calibration):
    text = calibration.read_text()
    assert "motor_limits" in text and "joint_to_motor_ratios" in text


# ---------------------------------------------------------------------- round trip and command path


def test_connect_observe_act_round_trip(make_robot):
    robot = make_robot()
    robot.connect()
    assert robot.is_connected and robot.is_calibrated
    obs = robot.get_observation()
    assert list(obs) == list(robot.observation_features)
    neutral = H.from_orca_degrees(robot.hand.config.neutral_position)
    np.testing.assert_allclose([obs[features.state_key("joint_pos", n)] for n in H.JOINT_NAMES], neutral, atol=1e-9)
    assert obs[features.state_key("goal", "omega_z")] == pytest.approx(robot.config.goal_speed)

    target = neutral.copy()
    target[MCP] += 0.1  # inside the rate limit after the EMA
    sent = robot.send_action(action(target))
    assert set(sent) == set(robot.action_features)
    expected = neutral + robot.config.ema_alpha * (target - neutral)
    np.testing.assert_allclose(features.action_to_vector(sent), expected, atol=1e-12)

    obs = robot.get_observation()
    assert obs[features.state_key("joint_pos", "index_mcp")] == pytest.approx(
        expected[MCP], abs=1e-6
    )  # the mock tracks at once
    assert obs[features.state_key("motor_pos", "index_mcp")] == pytest.approx(expected[MCP], abs=1e-6)
    assert obs[features.state_key("joint_vel", "index_mcp")] == pytest.approx(
        (expected[MCP] - neutral[MCP]) * robot.config.control_hz
    )
    assert obs[features.state_key("prev_action", "index_mcp")] == pytest.approx(target[MCP])
    assert obs[features.state_key("prev_command", "index_mcp")] == pytest.approx(expected[MCP])  # the command last sent


def test_targets_are_clamped_to_the_rom_and_rate_limited(make_robot, monkeypatch):
    robot = make_robot(max_step_rad=0.15)
    robot.connect()
    sent: list = []
    spy(monkeypatch, robot.hand, "set_joint_positions", sent)
    target = H.from_orca_degrees(robot.hand.config.neutral_position)
    target[MCP] = 10.0  # far beyond the ROM
    prev = robot.shaper.applied.copy()
    for _ in range(20):
        q = features.action_to_vector(robot.send_action(action(target)))
        assert np.all(np.abs(q - prev) <= 0.15 + 1e-12)
        assert np.all(q <= H.ROM_HIGH + 1e-12) and np.all(q >= H.ROM_LOW - 1e-12)
        prev = q
    assert q[MCP] == pytest.approx(H.ROM_HIGH[MCP])
    degrees = sent[-1][1][0]
    assert degrees["index_mcp"] == pytest.approx(H.JOINTS[MCP].rom_deg[1])  # orca-core gets degrees


def test_a_nan_target_raises_naming_the_joint_and_nothing_is_sent(make_robot, monkeypatch):
    robot = make_robot()
    robot.connect()
    sent: list = []
    spy(monkeypatch, robot.hand, "set_joint_positions", sent)
    q = robot.shaper.applied.copy()
    q[H.joint_index("thumb_dip")] = np.nan
    with pytest.raises(ValueError, match="thumb_dip"):
        robot.send_action(action(q))
    with pytest.raises(ValueError, match="ring_pip.pos"):
        robot.send_action({k: v for k, v in action(robot.shaper.applied).items() if k != "ring_pip.pos"})
    assert sent == [] and robot.is_connected


@pytest.mark.parametrize("hold", [True, False])
def test_wrist_is_held_at_zero_when_configured(make_robot, monkeypatch, hold):
    robot = make_robot(hold_wrist_zero=hold)
    robot.connect()
    sent: list = []
    spy(monkeypatch, robot.hand, "set_joint_positions", sent)
    q = robot.shaper.applied.copy()
    q[H.WRIST_INDEX] = 0.4
    out = robot.send_action(action(q))
    if hold:
        assert out["wrist.pos"] == 0.0 and sent[-1][1][0]["wrist"] == 0.0
    else:
        assert out["wrist.pos"] == pytest.approx(min(robot.config.max_step_rad, 0.8 * 0.4))


# ---------------------------------------------------------------------- clear errors


def test_a_missing_calibration_file_is_a_clear_error(make_robot, tmp_path):
    missing = tmp_path / "nowhere" / "hand.yaml"
    robot = make_robot(calibration_path=missing)
    with pytest.raises(OrcaCalibrationError, match="lerobot-calibrate") as err:
        robot.connect()
    assert str(missing) in str(err.value)
    assert not robot.is_connected


def test_a_port_that_does_not_exist_fails_at_once_naming_it(make_robot):
    robot = make_robot(mock=False, port="/dev/ttyDOESNOTEXIST")
    t0 = time.monotonic()
    with pytest.raises(OrcaHandConnectionError, match="/dev/ttyDOESNOTEXIST") as err:
        robot.connect()
    assert time.monotonic() - t0 < 2.0
    assert err.value.port == "/dev/ttyDOESNOTEXIST"
    robot = make_robot(mock=False, port="/dev/null", use_joint_encoders=True, encoder_port="/dev/ttyNOENCODER")
    with pytest.raises(OrcaEncoderError, match="/dev/ttyNOENCODER"):
        robot.connect()


# ---------------------------------------------------------------------- safety


def test_disconnect_parks_at_neutral_then_releases_torque(make_robot, monkeypatch):
    robot = make_robot()
    robot.connect()
    robot.send_action(action(robot.shaper.applied + 0.05))
    calls: list = []
    spy(monkeypatch, robot.hand, "set_neutral_position", calls)
    spy(monkeypatch, robot.hand, "disable_torque", calls)
    client = robot.hand.motor_client
    assert all(client._torque_enabled.values())
    robot.disconnect()
    assert [c[0] for c in calls[:2]] == ["set_neutral_position", "disable_torque"]
    assert not any(client._torque_enabled.values())
    assert not robot.is_connected


def test_a_bus_that_stops_answering_mid_episode_parks_and_names_the_port(make_robot, monkeypatch):
    robot = make_robot()
    robot.connect()
    robot.get_observation()
    calls: list = []
    spy(monkeypatch, robot.hand, "set_neutral_position", calls)
    spy(monkeypatch, robot.hand, "disable_torque", calls)
    client = robot.hand.motor_client
    client.last_read_ok = False  # what orca-core's clients report when no status packet came back
    with pytest.raises(OrcaHandConnectionError, match="ORCA hand on mock: the motor bus stopped answering"):
        robot.get_observation()
    assert [c[0] for c in calls[:2]] == ["set_neutral_position", "disable_torque"]
    assert not robot.is_connected  # lerobot-record's finally will not touch it again


def test_ctrl_c_while_commanding_parks_and_releases_torque(make_robot, monkeypatch):
    robot = make_robot()
    robot.connect()
    core = robot.hand
    client = core.motor_client
    original = core.set_joint_positions
    state = {"raised": False}

    def interrupted(*args, **kwargs):
        if not state["raised"]:
            state["raised"] = True
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(core, "set_joint_positions", interrupted)
    calls: list = []
    spy(monkeypatch, core, "set_neutral_position", calls)
    with pytest.raises(KeyboardInterrupt):
        robot.send_action(action(robot.shaper.applied))
    assert calls and calls[0][0] == "set_neutral_position"
    assert not any(client._torque_enabled.values()) and not robot.is_connected


def test_the_watchdog_parks_a_silent_hand_and_the_next_action_resumes(make_robot):
    robot = make_robot(watchdog_s=0.15)
    robot.connect()
    client = robot.hand.motor_client
    time.sleep(0.3)
    assert not robot.is_parked  # not armed before the first action
    robot.send_action(action(robot.shaper.applied))
    deadline = time.monotonic() + 2.0
    while not robot.is_parked and time.monotonic() < deadline:
        time.sleep(0.02)
    assert robot.is_parked and not any(client._torque_enabled.values())
    pose = H.from_orca_degrees(robot.hand._motor_to_joint_pos(robot.hand.get_motor_pos()))
    target = pose.copy()
    target[MCP] = H.ROM_HIGH[MCP]
    out = features.action_to_vector(robot.send_action(action(target)))
    assert not robot.is_parked and all(client._torque_enabled.values())
    assert out[MCP] == pytest.approx(
        pose[MCP] + robot.config.max_step_rad
    )  # resumes from where it was parked, rate-limited


# ---------------------------------------------------------------------- joint encoders


def encoder_frame(words: np.ndarray) -> bytes:
    """An AA A9 frame as the sensing board sends it (header, reserved, length, error byte, 17 LE u16, LRC)."""
    from orca_core.hardware.sensing.constants import PROTOCOL_HEADER_AUTO_ENC, PROTOCOL_RESERVED
    from orca_core.hardware.sensing.framing import calculate_checksum

    payload = bytes([0]) + np.asarray(words, dtype="<u2").tobytes()
    body = PROTOCOL_HEADER_AUTO_ENC + bytes([PROTOCOL_RESERVED]) + len(payload).to_bytes(2, "little") + payload
    return body + bytes([calculate_checksum(body)])


@pytest.fixture
def encoder_config(tmp_path) -> Path:
    """orca-core's bundled v1 model plus the joint-encoder declaration it lacks."""
    import orca_core

    src = Path(orca_core.__file__).parent / "models" / "v1" / "orcahand-right" / "config.yaml"
    dst = tmp_path / "encoders" / "config.yaml"
    dst.parent.mkdir()
    shutil.copy(src, dst)
    from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

    # orca-core refuses joints without a protocol slot: v1's thumb_pip has none (slot 3 is v2's thumb_cmc)
    sensed = [n for n, s in zip(H.JOINT_NAMES, H.SENSED_MASK, strict=True) if s and n in JOINT_TO_ENCODER_SLOT]
    with dst.open("a") as f:
        f.write(f"\njoint_encoder_joints: [{', '.join(sensed)}]\n")
    return dst


def test_encoder_parity_error_holds_the_last_reading_then_stops_naming_joint_and_port(make_robot, encoder_config):
    from orca_core.hardware.sensing.constants import AUTO_ENC_NUM_JOINTS, JOINT_TO_ENCODER_SLOT
    from orca_core.hardware.sensing.encoder_protocol import parse_encoder_frame

    robot = make_robot(use_joint_encoders=True, config_path=encoder_config, max_encoder_error_ticks=2)
    robot.connect()
    good = robot.get_observation()
    # the mock encoders read count 0 = the calibration anchor, i.e. the ROM upper end
    assert good[features.state_key("joint_pos", "index_mcp")] == pytest.approx(H.ROM_HIGH[MCP], abs=1e-6)
    assert (
        good[features.state_key("joint_pos", "wrist")] == good[features.state_key("motor_pos", "wrist")]
    )  # no encoder: the motor estimate
    assert "thumb_pip" not in robot._encoder_joints  # orca-core's protocol has no thumb_pip slot

    slot = JOINT_TO_ENCODER_SLOT["index_mcp"]
    words = np.zeros(AUTO_ENC_NUM_JOINTS, dtype=np.uint16)
    words[slot] = 0x8000 | 0x0123  # parity bit set over an odd popcount: the word fails parity
    frame = encoder_frame(words)
    reading = parse_encoder_frame(frame)  # orca-core's own parser agrees
    assert not reading.parity_ok[slot] and reading.parity_ok.sum() == AUTO_ENC_NUM_JOINTS - 1
    robot.hand._encoder_pump._frame = frame
    time.sleep(0.05)
    for _ in range(2):  # held, not decoded from the corrupt word
        obs = robot.get_observation()
        assert obs[features.state_key("joint_pos", "index_mcp")] == good[features.state_key("joint_pos", "index_mcp")]
    with pytest.raises(OrcaEncoderError, match=r"ORCA hand on mock: encoder parity/angle error on index_mcp"):
        robot.get_observation()
    assert not robot.is_connected


# ---------------------------------------------------------------------- inside lerobot-record

FLAKY_RECORD = """
import sys
from lerobot.scripts import lerobot_record
from orca_lerobot.robots.orca_hand import OrcaHand

original = OrcaHand.get_observation
calls = {"n": 0}
fail_at = int(sys.argv[1])

def flaky(self):
    calls["n"] += 1
    if calls["n"] == fail_at:
        self.hand.motor_client.last_read_ok = False  # the bus goes silent in the second episode
    return original(self)

OrcaHand.get_observation = flaky
sys.argv = ["lerobot-record", *sys.argv[2:]]
lerobot_record.main()
"""


def test_a_bus_failure_inside_lerobot_record_keeps_the_saved_episodes(calibration, tmp_path):
    """lerobot-record, unchanged, on the mock hand: the error propagates, the episode saved before it
    survives in a dataset that loads, and the hand was parked and released on the way out."""
    import os
    import subprocess
    import sys

    root = tmp_path / "dataset"
    args = [
        "--robot.type=orca_hand",
        "--robot.mock=true",
        "--robot.park_s=0.05",
        f"--robot.calibration_path={calibration}",
        f"--robot.calibration_dir={tmp_path}",
        "--teleop.type=orca_sweep",
        f"--teleop.calibration_dir={tmp_path}",
        "--dataset.repo_id=local/flaky",
        f"--dataset.root={root}",
        "--dataset.fps=20",
        "--dataset.episode_time_s=1",
        "--dataset.reset_time_s=0",
        "--dataset.num_episodes=2",
        "--dataset.single_task=sweep",
        "--dataset.push_to_hub=false",
        "--dataset.video=false",
        "--dataset.no_stamp=true",
        "--play_sounds=false",
    ]
    env = {**os.environ, "HF_LEROBOT_HOME": str(tmp_path / "home"), "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, "-c", FLAKY_RECORD, "30", *args], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode != 0
    assert "OrcaHandConnectionError: ORCA hand on mock: the motor bus stopped answering" in proc.stderr
    assert "parking and releasing torque" in proc.stderr

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/flaky", root=root)
    assert ds.num_episodes == 1 and 15 <= ds.num_frames <= 21
    assert ds.features["observation.state"]["names"] == features.state_names()
