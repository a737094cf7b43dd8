"""The hand over its wire: unmodified orca-core and the ``orca_hand`` robot against an emulated ORCA v1
hand on two pseudo-terminals (Dynamixel Protocol 2.0 motors, the AA A9 joint-encoder stream), with
faults injected at the wire."""

from __future__ import annotations

import time

import numpy as np
import pytest

from orca_lerobot.robots.orca_hand.emulator import dynamixel as dx
from orca_lerobot.robots.orca_hand.emulator import emulated_hand
from orca_lerobot.robots.orca_hand.emulator.encoder_stream import encoder_frame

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


@pytest.fixture
def local_hand():
    """The emulator in threads of this process, for tests that look inside its control tables."""
    with emulated_hand(cube_size_mm=None, encoders=False, process=False) as emu:
        yield emu


@pytest.fixture
def port(local_hand):
    d = sdk()
    handler = d.PortHandler(local_hand.motor_port)
    assert handler.openPort() and handler.setBaudRate(3_000_000)
    yield handler, d.PacketHandler(2.0)
    handler.closePort()


def test_ping_read_write_and_stuffed_values_through_dynamixel_sdk(local_hand, port):
    d = sdk()
    handler, packets = port
    assert packets.ping(handler, 5) == (dx.MODEL_XC330_T288, d.COMM_SUCCESS, 0)
    assert packets.ping(handler, 17)[0] == dx.MODEL_XC430_T240BB
    assert packets.ping(handler, 18)[1] == d.COMM_RX_TIMEOUT  # no such motor: silence
    # Homing Offset 0xFFFDFFFF puts FF FF FD in the data: the status packet comes back stuffed (the
    # SDK removes it); the SDK sends its own instruction unstuffed (its txPacket drops addStuffing).
    assert packets.write4ByteTxRx(handler, 4, 20, 0xFFFDFFFF) == (d.COMM_SUCCESS, 0)
    assert packets.read4ByteTxRx(handler, 4, 20) == (0xFFFDFFFF, d.COMM_SUCCESS, 0)
    assert local_hand.motor(4).peek(20) == -131073


def test_control_table_refuses_what_a_dynamixel_refuses(local_hand, port):
    d = sdk()
    handler, packets = port
    assert packets.write1ByteTxRx(handler, 2, 64, 1) == (d.COMM_SUCCESS, 0)  # torque on
    assert packets.write1ByteTxRx(handler, 2, 11, 5) == (d.COMM_SUCCESS, dx.ERR_ACCESS)  # EEPROM, torque on
    assert packets.write1ByteTxRx(handler, 2, 132, 0)[1] == dx.ERR_ACCESS  # Present Position is read-only
    assert packets.write1ByteTxRx(handler, 2, 64, 7)[1] == dx.ERR_DATA_RANGE
    assert packets.write2ByteTxRx(handler, 17, 102, 100)[1] == dx.ERR_ACCESS  # the XC430 has no Goal Current
    assert local_hand.motor(2).mem[11] == 3 and local_hand.torque_enabled()[2]


def test_a_motor_at_another_baud_rate_stays_silent(local_hand):
    d = sdk()
    handler = d.PortHandler(local_hand.motor_port)
    assert handler.openPort() and handler.setBaudRate(1_000_000)
    try:
        assert d.PacketHandler(2.0).ping(handler, 1)[1] == d.COMM_RX_TIMEOUT
    finally:
        handler.closePort()


def test_overload_latches_the_alert_bit_drops_torque_and_a_reboot_clears_it(local_hand, port):
    d = sdk()
    handler, packets = port
    packets.write1ByteTxRx(handler, 15, 64, 1)
    local_hand.overload(15)
    model, comm, error = packets.ping(handler, 15)
    assert comm == d.COMM_SUCCESS and error & dx.ALERT
    assert packets.read1ByteTxRx(handler, 15, 70)[0] == dx.HW_OVERLOAD
    assert packets.write1ByteTxRx(handler, 15, 64, 1) == (d.COMM_SUCCESS, dx.ALERT)  # acked, not energized
    assert not local_hand.torque_enabled()[15]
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
