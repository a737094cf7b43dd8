"""The hand over its wire: unmodified orca-core and the ``orca_hand`` robot against an emulated ORCA v1
hand on two pseudo-terminals (Dynamixel Protocol 2.0 motors, the AA A9 joint-encoder stream), with
faults injected at the wire."""

from __future__ import annotations

import time

import numpy as np
import pytest

from orca_lerobot.emulator import dynamixel as dx
from orca_lerobot.emulator import emulated_hand
from orca_lerobot.emulator.encoder_stream import encoder_frame

# The emulated hand runs in real time beside the test: on a loaded 2-core machine a 100 ms stall
# reads as a silent motor. A timing miss is retried twice; a real defect fails every time.
pytestmark = pytest.mark.flaky(reruns=2, reruns_delay=1)

# ---------------------------------------------------------------------- the protocol, against dynamixel_sdk


def sdk():
    import dynamixel_sdk

    return dynamixel_sdk


def test_crc_is_dynamixel_sdks():
    rng = np.random.default_rng(0)
    handler = sdk().PacketHandler(2.0)
    for n in (1, 7, 64, 300):
        data = rng.integers(0, 256, n).tolist()
        assert dx.crc16(bytes(data)) == handler.updateCRC(0, data, n)


def test_stuffing_round_trips_and_the_parser_resyncs_past_garbage_and_bad_crcs():
    body = bytes([dx.INST_WRITE, 20, 0, 0xFF, 0xFF, 0xFD, 0xFF])
    raw = dx.packet(3, body)
    assert b"\xff\xff\xfd\xfd" in raw and dx.unstuff(dx.stuff(body)) == body
    bad = bytearray(raw)
    bad[-1] ^= 1
    parser = dx.PacketParser()
    got = parser.feed(b"\x00\xff\x13ORCA_ID?\n" + bytes(bad) + raw[:5]) + parser.feed(raw[5:])
    assert [(i.dxl_id, i.inst, i.params) for i in got] == [(3, dx.INST_WRITE, body[1:])]
    assert parser.crc_errors == 1


@pytest.fixture(scope="module")
def bus_hand():
    """A hand without cube or encoders, for the protocol tests (each leaves it as it found it)."""
    with emulated_hand(cube_size_mm=None, encoders=False) as emu:
        yield emu


def test_the_emulator_also_runs_in_threads_of_this_process():
    d = sdk()
    with emulated_hand(cube_size_mm=None, encoders=False, process=False) as emu:
        handler = d.PortHandler(emu.motor_port)
        assert handler.openPort() and handler.setBaudRate(3_000_000)
        try:
            for _ in range(3):  # a busy machine may starve one reply; a hand that never answers fails
                model, comm, _ = d.PacketHandler(2.0).ping(handler, 9)
                if comm == d.COMM_SUCCESS:
                    break
            assert model == dx.MODEL_XC330_T288 and emu.motor(9).peek(0) == model
        finally:
            handler.closePort()


@pytest.fixture
def port(bus_hand):
    d = sdk()
    handler = d.PortHandler(bus_hand.motor_port)
    assert handler.openPort() and handler.setBaudRate(3_000_000)
    yield handler, d.PacketHandler(2.0)
    handler.closePort()


def test_ping_read_write_and_stuffed_values_through_dynamixel_sdk(bus_hand, port):
    d = sdk()
    handler, packets = port
    assert packets.ping(handler, 5) == (dx.MODEL_XC330_T288, d.COMM_SUCCESS, 0)
    assert packets.ping(handler, 17)[0] == dx.MODEL_XC430_T240BB
    assert packets.ping(handler, 18)[1] == d.COMM_RX_TIMEOUT  # no such motor: silence
    # Homing Offset 0xFFFDFFFF puts FF FF FD in the data: the status packet comes back stuffed (the
    # SDK removes it); the SDK sends its own instruction unstuffed (its txPacket drops addStuffing).
    assert packets.write4ByteTxRx(handler, 4, 20, 0xFFFDFFFF) == (d.COMM_SUCCESS, 0)
    assert packets.read4ByteTxRx(handler, 4, 20) == (0xFFFDFFFF, d.COMM_SUCCESS, 0)
    assert bus_hand.register(4, 20) == -131073


def test_control_table_refuses_what_a_dynamixel_refuses(bus_hand, port):
    d = sdk()
    handler, packets = port
    assert packets.write1ByteTxRx(handler, 2, 64, 1) == (d.COMM_SUCCESS, 0)  # torque on
    assert packets.write1ByteTxRx(handler, 2, 11, 5) == (d.COMM_SUCCESS, dx.ERR_ACCESS)  # EEPROM, torque on
    assert packets.write1ByteTxRx(handler, 2, 132, 0)[1] == dx.ERR_ACCESS  # Present Position is read-only
    assert packets.write1ByteTxRx(handler, 2, 64, 7)[1] == dx.ERR_DATA_RANGE
    assert packets.write2ByteTxRx(handler, 17, 102, 100)[1] == dx.ERR_ACCESS  # the XC430 has no Goal Current
    assert bus_hand.register(2, 11) == 3 and bus_hand.torque_enabled()[2]
    assert packets.write1ByteTxRx(handler, 2, 64, 0) == (d.COMM_SUCCESS, 0)


def test_a_motor_at_another_baud_rate_stays_silent(bus_hand):
    d = sdk()
    handler = d.PortHandler(bus_hand.motor_port)
    assert handler.openPort() and handler.setBaudRate(1_000_000)
    try:
        assert d.PacketHandler(2.0).ping(handler, 1)[1] == d.COMM_RX_TIMEOUT
    finally:
        handler.closePort()


def test_overload_latches_the_alert_bit_drops_torque_and_a_reboot_clears_it(bus_hand, port):
    d = sdk()
    handler, packets = port
    packets.write1ByteTxRx(handler, 15, 64, 1)
    bus_hand.overload(15)
    model, comm, error = packets.ping(handler, 15)
    assert comm == d.COMM_SUCCESS and error & dx.ALERT
    assert packets.read1ByteTxRx(handler, 15, 70)[0] == dx.HW_OVERLOAD
    assert packets.write1ByteTxRx(handler, 15, 64, 1) == (d.COMM_SUCCESS, dx.ALERT)  # acked, not energized
    assert not bus_hand.torque_enabled()[15]
    assert packets.reboot(handler, 15) == (d.COMM_SUCCESS, dx.ALERT)
    assert packets.ping(handler, 15)[1] == d.COMM_RX_TIMEOUT  # off the bus while it boots
    time.sleep(0.4)
    assert packets.ping(handler, 15) == (dx.MODEL_XC330_T288, d.COMM_SUCCESS, 0)
    assert packets.read1ByteTxRx(handler, 15, 70)[0] == 0


def test_encoder_frames_parse_in_orca_cores_codec_with_the_flags_we_set():
    from orca_core.hardware.sensing.encoder_protocol import parse_encoder_frame

    counts = np.arange(17) * 911 % 16384
    reading = parse_encoder_frame(encoder_frame(counts, parity_bad={5}, angle_error={2}))
    np.testing.assert_array_equal(reading.raw_counts & 0x3FFF, counts)
    assert list(np.flatnonzero(~reading.parity_ok)) == [5]
    assert list(np.flatnonzero(reading.angle_error)) == [2]


def test_orca_lerobot_emulate_hand_prints_its_ports_serves_them_and_stops_on_sigterm(tmp_path):
    import signal
    import subprocess
    import sys
    from pathlib import Path

    cli = Path(sys.executable).parent / "orca-lerobot"
    cmd = [str(cli), "emulate-hand", "--cube", "0", "--calibration", str(tmp_path / "cal.yaml")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        ports = {line.split(": ")[0]: line.split(": ")[1].strip() for line in lines}
        assert set(ports) == {"calibration", "motor bus", "joint encoders"}
        assert "motor_limits" in (tmp_path / "cal.yaml").read_text()
        d = sdk()
        handler = d.PortHandler(ports["motor bus"])
        assert handler.openPort() and handler.setBaudRate(3_000_000)
        try:
            answers = [d.PacketHandler(2.0).ping(handler, 17) for _ in range(3)]
        finally:
            handler.closePort()
        assert (dx.MODEL_XC430_T240BB, d.COMM_SUCCESS, 0) in answers
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0, proc.stderr.read()[-2000:]


# ---------------------------------------------------------------------- orca-core and the robot on the emulated hand

MCP = "index_mcp"


@pytest.fixture(scope="module")
def hand():
    """One emulated hand (its own process) for the tests that leave it as they found it."""
    with emulated_hand() as emu:
        yield emu


@pytest.fixture
def fresh_hand():
    """A hand of its own, for a fault that leaves it broken."""
    with emulated_hand() as emu:
        yield emu


PINNED = "\nmotor_type: dynamixel\nbaudrate: 3000000\n"  # the chain's rate: orca-core sweeps the rest only if silent


def v1_config(dst, extra: str = ""):
    """orca-core's bundled v1 model with the driver pinned, as the config's own comment suggests: a
    connect pings at 3 Mbps first and still sweeps every rate if that stays silent."""
    import shutil
    from pathlib import Path

    import orca_core

    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(Path(orca_core.__file__).parent / "models" / "v1" / "orcahand-right" / "config.yaml", dst)
    with dst.open("a") as f:
        f.write(PINNED + extra)
    return dst


@pytest.fixture
def encoder_config(tmp_path):
    """The v1 model plus the joint-encoder declaration it lacks."""
    from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

    from orca_lerobot import hand as H

    sensed = [n for n, s in zip(H.JOINT_NAMES, H.SENSED_MASK, strict=True) if s and n in JOINT_TO_ENCODER_SLOT]
    return v1_config(tmp_path / "encoders" / "config.yaml", f"joint_encoder_joints: [{', '.join(sensed)}]\n")


@pytest.fixture
def make_robot(tmp_path):
    from orca_lerobot.robots.orca_hand import OrcaHand, OrcaHandConfig

    robots = []

    def make(emu, **overrides):
        kwargs = dict(
            id="wire",
            port=emu.motor_port,
            encoder_port=emu.encoder_port,
            calibration_dir=tmp_path,
            calibration_path=emu.truth_calibration(tmp_path / f"cal{len(robots)}.yaml"),
            config_path=v1_config(tmp_path / "pinned" / "config.yaml"),
            park_s=0.05,
            watchdog_s=None,
        )
        kwargs.update(overrides)
        robot = OrcaHand(OrcaHandConfig(**kwargs))
        robots.append(robot)
        connect = robot.connect

        def connect_logged(*args, **kw):  # what the wire saw, when a connect fails
            emu.record_instructions(True)
            try:
                connect(*args, **kw)
            except Exception:
                print("EMULATOR", emu.stats(), emu.record_instructions(False)[:40])
                raise
            emu.record_instructions(False)

        robot.connect = connect_logged
        return robot

    yield make
    for robot in robots:
        if robot.is_connected:
            robot.disconnect()


def joints(obs: dict, group: str) -> np.ndarray:
    from orca_lerobot import hand as H
    from orca_lerobot.robots import features

    return np.array([obs[features.state_key(group, n)] for n in H.JOINT_NAMES])


def act(robot, q: np.ndarray) -> np.ndarray:
    from orca_lerobot.robots import features

    return features.action_to_vector(robot.send_action(features.vector_to_action(q)))


def released(emu) -> bool:
    return not any(emu.torque_enabled().values())


def test_the_robot_connects_observes_and_moves_the_emulated_hand(hand, make_robot):
    from orca_lerobot import hand as H

    robot = make_robot(hand)
    robot.connect()
    obs = robot.get_observation()
    true_q = hand.joint_positions()
    # motor_pos is orca-core's map of the shaft angles: the tendon's stretch and dead band, a few degrees
    np.testing.assert_allclose(joints(obs, "motor_pos"), true_q, atol=np.deg2rad(6))
    neutral = H.from_orca_degrees(robot.hand.config.neutral_position)
    np.testing.assert_allclose(joints(obs, "motor_pos"), neutral, atol=np.deg2rad(4))
    i = H.joint_index(MCP)
    target = joints(obs, "motor_pos")
    target[i] += 0.6
    for _ in range(20):
        t0 = time.monotonic()
        act(robot, target)
        obs = robot.get_observation()
        time.sleep(max(0.0, 0.05 - (time.monotonic() - t0)))
    assert hand.joint_positions()[i] == pytest.approx(target[i], abs=np.deg2rad(5))  # the joint got there
    assert joints(obs, "motor_pos")[i] == pytest.approx(target[i], abs=np.deg2rad(3))
    before = hand.stats()
    robot.disconnect()
    assert released(hand)
    assert hand.stats()["goal_writes"] > before["goal_writes"]  # parked on the way out


def test_with_joint_encoders_the_observation_comes_from_the_encoder_stream(hand, make_robot, encoder_config):
    from orca_lerobot import hand as H

    robot = make_robot(hand, use_joint_encoders=True, config_path=encoder_config)
    robot.connect()
    frames = hand.stats()["encoder_frames"]
    obs = robot.get_observation()
    true_q = hand.joint_positions()
    enc = [H.joint_index(n) for n in robot._encoder_joints]
    assert len(enc) == 15  # every sensed joint but thumb_pip (no v1 slot in orca-core)
    # 14-bit counts with the sim's per-hand bias (0.01 rad) and noise: well inside a degree or two
    np.testing.assert_allclose(joints(obs, "joint_pos")[enc], true_q[enc], atol=np.deg2rad(2.5))
    time.sleep(0.05)
    assert hand.stats()["encoder_frames"] >= frames + 15  # ~466 frames/s
    assert robot.hand.get_loop_stats()["cycles_ok"] > 0  # orca-core's 200 Hz joint loop runs on it
    robot.disconnect()
    assert released(hand)


# ---------------------------------------------------------------------- faults at the wire


def tick(robot, n: int = 1) -> dict:
    """``n`` 20 Hz ticks holding the pose: an action, then an observation."""
    obs = None
    for _ in range(n):
        t0 = time.monotonic()
        act(robot, robot.shaper.prev_command)
        obs = robot.get_observation()
        time.sleep(max(0.0, 0.05 - (time.monotonic() - t0)))
    return obs


@pytest.mark.parametrize("fault", ["drop_status", "delay_status", "corrupt_crc"])
def test_one_lost_late_or_corrupt_status_packet_is_retried_and_the_tick_goes_on(hand, make_robot, fault):
    robot = make_robot(hand)
    robot.connect()
    good = tick(robot)
    if fault == "delay_status":
        hand.delay_status(0.08)  # after the SDK's 34 ms timeout: it arrives during the next transaction
    else:
        getattr(hand, fault)(1)
    obs = tick(robot, 3)
    assert robot.is_connected and not robot.is_parked
    np.testing.assert_allclose(joints(obs, "motor_pos"), joints(good, "motor_pos"), atol=np.deg2rad(2))
    if fault == "corrupt_crc":
        assert hand.stats()["per_instruction"]["fast_sync_read"] > 0
    robot.disconnect()


def test_a_motor_with_a_persistent_crc_error_stops_the_robot_naming_it(fresh_hand, make_robot):
    from orca_lerobot.robots.orca_hand import OrcaHandConnectionError

    robot = make_robot(fresh_hand)
    robot.connect()
    tick(robot)
    fresh_hand.corrupt_crc(-1, motor=7)
    with pytest.raises(OrcaHandConnectionError, match=r"motor 7 \(ring_mcp\)") as err:
        tick(robot, 3)
    assert fresh_hand.motor_port in str(err.value)
    assert not robot.is_connected and released_but(fresh_hand, 7)


def released_but(emu, *motors: int) -> bool:
    """Every motor but ``motors`` (which no longer answer) has torque off."""
    return not any(on for m, on in emu.torque_enabled().items() if m not in motors)


def test_a_motor_that_stops_answering_parks_the_hand_and_names_the_motor(fresh_hand, make_robot):
    from orca_lerobot.robots.orca_hand import OrcaHandConnectionError

    robot = make_robot(fresh_hand)
    robot.connect()
    tick(robot)
    fresh_hand.silence(9)
    with pytest.raises(OrcaHandConnectionError, match=r"motor 9 \(middle_pip\)"):
        tick(robot, 3)
    assert not robot.is_connected and released(fresh_hand)


def test_an_overload_stops_the_robot_and_orca_cores_fault_policy_reboots_the_motor(fresh_hand, make_robot):
    from orca_lerobot.robots.orca_hand import OrcaHandConnectionError

    robot = make_robot(fresh_hand)
    robot.connect()
    tick(robot)
    fresh_hand.overload(15)
    with pytest.raises(OrcaHandConnectionError, match=r"motor 15 \(index_mcp\).*overload"):
        tick(robot, 3)
    assert not robot.is_connected and released(fresh_hand)
    assert fresh_hand.stats()["hardware_errors"] == {15: dx.HW_OVERLOAD}
    robot.connect()  # orca-core's connect reboots an overloaded motor (check_overload_and_reboot)
    assert fresh_hand.stats()["reboots"] == {15: 1} and fresh_hand.stats()["hardware_errors"] == {}
    tick(robot, 2)
    assert all(fresh_hand.torque_enabled().values())
    robot.disconnect()


def test_the_motor_port_vanishing_mid_episode_stops_the_robot_naming_the_port(fresh_hand, make_robot):
    from orca_lerobot.robots.orca_hand import OrcaHandConnectionError

    robot = make_robot(fresh_hand)
    robot.connect()
    tick(robot)
    fresh_hand.vanish("motor")
    t0 = time.monotonic()
    # the read names it "the motor port failed"; a command that meets the dead port first, its EIO
    port_error = rf"{fresh_hand.motor_port}: (the motor port failed|command failed: .*Input/output error)"
    with pytest.raises(OrcaHandConnectionError, match=port_error):
        tick(robot, 3)
    assert time.monotonic() - t0 < 3.0 and not robot.is_connected  # no futile park on a port that is gone


def encoder_robot(make_robot, emu, encoder_config, **kw):
    robot = make_robot(emu, use_joint_encoders=True, config_path=encoder_config, **kw)
    robot.connect()
    return robot


def test_an_encoder_parity_error_holds_the_last_reading_3_ticks_then_stops_naming_joint_and_port(
    hand, make_robot, encoder_config
):
    from orca_lerobot import hand as H
    from orca_lerobot.robots.orca_hand import OrcaEncoderError

    robot = encoder_robot(make_robot, hand, encoder_config)
    i = H.joint_index(MCP)
    tick(robot, 2)
    hand.encoder_parity(MCP, frames=30)  # ~65 ms of frames: one or two ticks
    time.sleep(0.01)
    held = joints(tick(robot), "joint_pos")[i]
    tick(robot, 4)  # recovers: no error
    assert robot.is_connected
    good = joints(tick(robot), "joint_pos")[i]
    hand.encoder_parity(MCP)  # from now on
    time.sleep(0.01)
    for _ in range(robot.config.max_encoder_error_ticks):
        assert joints(tick(robot), "joint_pos")[i] == good  # the last good reading, held
    with pytest.raises(OrcaEncoderError, match=rf"{hand.encoder_port}: encoder parity/angle error on {MCP}"):
        tick(robot)
    assert not robot.is_connected and released(hand)
    hand.clear_faults()
    assert np.isfinite(held)


def test_an_encoder_stream_stall_walks_orca_cores_watchdog_and_stops_past_200_ms(
    hand, make_robot, encoder_config, caplog
):
    from orca_lerobot.robots.orca_hand import OrcaEncoderError

    robot = encoder_robot(make_robot, hand, encoder_config)
    tick(robot, 2)
    loop = robot.hand.get_loop_stats
    held, base = loop()["cycles_held"], loop()["cycles_held_base"]
    with caplog.at_level("WARNING", logger="orca_core"):
        hand.encoder_stall(0.12)
        time.sleep(0.15)
    assert loop()["cycles_held"] > held and loop()["cycles_held_base"] == base  # 50 ms tier: integrator frozen
    assert "exceeds 15 ms warn threshold" in caplog.text  # 15 ms tier
    tick(robot, 2)  # the stream is back: nothing to stop for
    hand.encoder_stall(0.5)
    time.sleep(0.3)
    assert loop()["cycles_held_base"] > base and not loop()["fallback_active"]  # 200 ms tier: base target only
    with pytest.raises(OrcaEncoderError, match=rf"{hand.encoder_port}: last encoder frame \d+ ms ago"):
        robot.get_observation()
    assert not robot.is_connected and released(hand)


def test_an_encoder_stream_dead_for_a_second_e_stops_orca_cores_loop_and_the_robot(hand, make_robot, encoder_config):
    from orca_lerobot.robots.orca_hand import OrcaEncoderError

    robot = encoder_robot(make_robot, hand, encoder_config, encoder_timeout_ms=5000.0)
    tick(robot, 2)
    hand.encoder_stall(1.4)
    time.sleep(1.2)
    stats = robot.hand.get_loop_stats()
    assert stats["e_stops"] == 1 and stats["fallback_active"]  # 1000 ms tier: the loop stopped
    with pytest.raises(OrcaEncoderError, match="joint loop e-stopped"):
        robot.get_observation()
    assert not robot.is_connected and released(hand)


def test_the_encoder_port_vanishing_stops_the_robot_naming_it(fresh_hand, make_robot, encoder_config):
    from orca_lerobot.robots.orca_hand import OrcaEncoderError

    robot = encoder_robot(make_robot, fresh_hand, encoder_config)
    tick(robot, 2)
    fresh_hand.vanish("encoder")
    time.sleep(0.1)
    with pytest.raises(OrcaEncoderError, match=rf"{fresh_hand.encoder_port}: encoder serial link died"):
        tick(robot, 2)
    assert not robot.is_connected and released(fresh_hand)  # the motor bus still parked and released


def test_orca_cores_hard_stop_calibration_finds_the_emulated_stops(hand, make_robot, tmp_path):
    import yaml

    truth = yaml.safe_load(hand.truth_calibration(tmp_path / "truth.yaml").read_text())
    robot = make_robot(hand, calibrate_joints=[MCP, "middle_abd"])
    robot.connect(calibrate=False)
    t0 = time.monotonic()
    robot.calibrate()
    took = time.monotonic() - t0
    found = yaml.safe_load(robot.calibration_path.read_text())
    for motor in (15, 13):  # index_mcp, middle_abd
        # within the tendon's dead band and friction hysteresis (a few hundredths of a radian)
        np.testing.assert_allclose(found["motor_limits"][motor], truth["motor_limits"][motor], atol=0.06)
        assert found["joint_to_motor_ratios"][motor] == pytest.approx(truth["joint_to_motor_ratios"][motor], rel=0.04)
    assert found["motor_limits"][9] == truth["motor_limits"][9]  # a joint not calibrated keeps its limits
    assert released(hand) and took < 20
    robot.disconnect()
    robot.connect()  # the new calibration is the one the robot runs on
    tick(robot)
    robot.disconnect()


def test_calibration_with_joint_encoders_anchors_the_joint_on_its_emulated_magnet(hand, make_robot, encoder_config):
    import yaml

    robot = make_robot(hand, use_joint_encoders=True, config_path=encoder_config, calibrate_joints=[MCP])
    truth = yaml.safe_load(robot.calibration_path.read_text())["joint_encoder_calibration"][MCP]["enc_at_anchor_count"]
    robot.connect(calibrate=False)
    robot.calibrate()  # orca-core samples the encoder at each hard stop (200 frames, cosine mean)
    found = yaml.safe_load(robot.calibration_path.read_text())
    # the emulated encoder carries the sim's per-joint bias (0.01 rad ~ 26 counts) and noise
    assert abs(found["joint_encoder_calibration"][MCP]["enc_at_anchor_count"] - truth) < 60
    lo, hi = found["joint_roms_measured"][MCP]
    assert hi == 95.0 and lo == pytest.approx(-20.0, abs=2.5)  # the span the encoder saw between the stops
    robot.disconnect()
    assert released(hand)


# ---------------------------------------------------------------------- LeRobot's own CLIs on the emulated hand


def test_lerobot_calibrate_runs_orca_cores_calibration_on_the_emulated_hand(lerobot_cli, tmp_path):
    import shutil

    import yaml

    with emulated_hand() as emu:
        truth = emu.truth_calibration(tmp_path / "truth.yaml")
        cal = tmp_path / "calibration" / "emulated.yaml"
        cal.parent.mkdir()
        shutil.copy(truth, cal)
        r = lerobot_cli(
            "lerobot-calibrate",
            "--robot.type=orca_hand",
            f"--robot.port={emu.motor_port}",
            "--robot.id=emulated",
            f"--robot.calibration_path={cal}",
            f"--robot.calibration_dir={tmp_path}",
            f"--robot.config_path={v1_config(tmp_path / 'pinned' / 'config.yaml')}",
            "--robot.calibrate_joints=[index_pip]",
            timeout=120,
        )
        assert r.returncode == 0, r.stderr[-3000:]
        assert f"Calibration saved to {cal}" in r.stdout
        found, want = yaml.safe_load(cal.read_text()), yaml.safe_load(truth.read_text())
        np.testing.assert_allclose(found["motor_limits"][16], want["motor_limits"][16], atol=0.06)
        assert released(emu)


def test_lerobot_record_on_the_emulated_hand_keeps_its_saved_episode_when_the_port_vanishes(lerobot_cli, tmp_path):
    """The issue's recording case, over the wire: the motor port disappears in the second episode;
    lerobot-record stops with the robot's error, the first episode is kept and loads."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from orca_lerobot.robots import features

    root = tmp_path / "dataset"
    with emulated_hand() as emu:
        cal = emu.truth_calibration(tmp_path / "cal.yaml")
        # connect: orca-core's 50-step move to neutral; episode 1: 20 ticks; vanish 10 ticks into episode 2
        emu.arm(50 + 20 + 10, "vanish", "motor")
        r = lerobot_cli(
            "lerobot-record",
            "--robot.type=orca_hand",
            f"--robot.port={emu.motor_port}",
            "--robot.id=emulated",
            f"--robot.calibration_path={cal}",
            f"--robot.calibration_dir={tmp_path}",
            f"--robot.config_path={v1_config(tmp_path / 'pinned' / 'config.yaml')}",
            "--robot.park_s=0.05",
            "--teleop.type=orca_sweep",
            f"--teleop.calibration_dir={tmp_path}",
            "--dataset.repo_id=local/wire",
            f"--dataset.root={root}",
            "--dataset.fps=20",
            "--dataset.episode_time_s=1",
            "--dataset.reset_time_s=0",
            "--dataset.num_episodes=2",
            "--dataset.single_task=sweep",
            "--dataset.push_to_hub=false",
            "--dataset.video=false",
            "--play_sounds=false",
            timeout=180,
        )
        assert emu.stats()["goal_writes"] >= 80
    assert r.returncode != 0
    assert f"OrcaHandConnectionError: ORCA hand on {emu.motor_port}" in r.stderr, r.stderr[-3000:]
    ds = LeRobotDataset("local/wire", root=root)
    assert ds.num_episodes == 1 and 15 <= ds.num_frames <= 21
    assert ds.features["observation.state"]["names"] == features.state_names()


# ---------------------------------------------------------------------- ROS 2 logs in the ORCA bridges' layout


def test_a_recording_of_the_emulated_hand_as_an_orca_ros2_bag_ingests_to_the_same_frames(hand, make_robot, tmp_path):
    """Record the hand directly, write it as ORCA's ROS 2 bridges publish it (/orca_hand/joint_states
    JointState and /orca_hand/command Float64MultiArray, orca-core names and order, radians), ingest
    it with the preset, validate it: every frame is the recording's, sample-and-hold at 20 Hz."""
    from pathlib import Path

    import draccus
    from mcap_ros2.writer import Writer

    from orca_lerobot import hand as H
    from orca_lerobot.data import mcap_ingest as M
    from orca_lerobot.data.validate import validate_dataset
    from orca_lerobot.emulator.physics import orca_v1_config

    ids = orca_v1_config()["joint_ids"]
    order = [H.joint_index(n) for n in ids]
    robot = make_robot(hand)
    robot.connect()
    q0, i = robot.shaper.prev_command.copy(), H.joint_index(MCP)
    commands, states = [], []  # (log time ns, joint-table radians)
    for k in range(40):
        t0 = time.monotonic()
        target = q0.copy()
        target[i] += 0.3 * np.sin(2 * np.pi * k / 20)
        commands.append((time.time_ns(), act(robot, target)))
        states.append((time.time_ns(), joints(robot.get_observation(), "motor_pos")))
        time.sleep(max(0.0, 0.05 - (time.monotonic() - t0)))
    robot.disconnect()
    bag = tmp_path / "orca_ros2.mcap"
    with bag.open("wb") as f:
        writer = Writer(f)
        js = writer.register_msgdef(M.JOINT_STATE, M.JOINT_STATE_MSGDEF)
        arr = writer.register_msgdef(M.FLOAT64_MULTIARRAY, M.FLOAT64_MULTIARRAY_MSGDEF)
        for (tc, cmd), (ts, state) in zip(commands, states, strict=True):
            msg = {"layout": {"dim": [], "data_offset": 0}, "data": cmd[order].tolist()}
            writer.write_message("/orca_hand/command", arr, msg, log_time=tc, publish_time=tc)
            stamp = {"sec": ts // 1_000_000_000, "nanosec": ts % 1_000_000_000}
            msg = {"header": {"stamp": stamp, "frame_id": ""}, "name": ids, "position": state[order].tolist()}
            writer.write_message("/orca_hand/joint_states", js, {**msg, "velocity": [], "effort": []}, ts, ts)
        writer.finish()
    preset = Path(__file__).parent.parent / "configs" / "mcap_ingest_orca_ros2.yaml"
    cfg = draccus.parse(M.McapIngestConfig, config_path=str(preset), args=[])
    out = M.ingest_mcap([bag], tmp_path / "dataset", cfg)
    assert validate_dataset(out, repo_id="orca/real_ros2") == []

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("orca/real_ros2", root=out)
    action = np.stack([ds[k]["action"].numpy() for k in range(len(ds))])
    motor = np.stack([ds[k]["observation.motor_pos"].numpy() for k in range(len(ds))])
    joint = np.stack([ds[k]["observation.joint_pos"].numpy() for k in range(len(ds))])
    start = max(commands[0][0], states[0][0])
    ticks = start + np.arange(len(ds)) * 50_000_000

    def held(rows):
        t = np.array([r[0] for r in rows])
        return np.stack([r[1] for r in rows])[np.searchsorted(t, ticks, side="right") - 1]

    assert len(ds) >= 37  # ~2 s at 20 Hz
    np.testing.assert_allclose(action, held(commands), atol=1e-6)
    np.testing.assert_allclose(motor, held(states), atol=1e-6)
    np.testing.assert_array_equal(joint, motor)  # one state topic: the bridge's motor-derived angles
    assert np.ptp(action[:, i]) > 0.3  # the sweep made it through, in the right column
