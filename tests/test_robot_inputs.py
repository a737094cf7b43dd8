"""What the robot accepts as an action, and that nothing of ours listens on the network."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from test_robot_orca_hand import action, calibration, make_robot, spy  # noqa: F401 - fixtures

from orca_lerobot.robots.validation import is_real_number


@pytest.mark.parametrize(
    "bad",
    ["0.5", True, np.bool_(False), None, [0.1], b"1", complex(1, 0), object()],
    ids=lambda v: "object()" if type(v) is object else repr(v),  # no address: pytest-xdist workers agree
)
def test_send_action_refuses_what_is_not_a_real_number_naming_the_joint(make_robot, monkeypatch, bad):  # noqa: F811
    robot = make_robot()
    robot.connect()
    sent: list = []
    spy(monkeypatch, robot.hand, "set_joint_positions", sent)
    a = action(robot.shaper.applied.copy())
    a["ring_pip.pos"] = bad
    with pytest.raises(ValueError, match=r"ring_pip\.pos"):
        robot.send_action(a)
    assert sent == [] and robot.is_connected


def test_numpy_and_torch_scalars_are_real_numbers():
    import torch

    for good in (0, 0.5, np.float32(0.1), np.int64(1), np.array(0.2), torch.tensor(0.3), torch.tensor([0.3])):
        assert is_real_number(good), good
    for bad in (torch.tensor(True), np.array([0.1, 0.2]), torch.zeros(2), np.array("0.5")):
        assert not is_real_number(bad), bad


def _listening_inodes() -> set[str]:
    """Socket inodes in a listening (TCP) or bound (UDP) state, from the kernel's tables."""
    inodes = set()
    for table, state in (("tcp", "0A"), ("tcp6", "0A"), ("udp", "07"), ("udp6", "07")):
        path = Path("/proc/net") / table
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            cols = line.split()
            if cols[3] == state:
                inodes.add(cols[9])
    return inodes


def _family(pid: int) -> list[int]:
    """pid and its descendants."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        for d in Path("/proc").iterdir():
            if d.name.isdigit():
                try:
                    ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
                except (OSError, IndexError, ValueError):
                    continue
                if ppid == p:
                    todo.append(int(d.name))
    return out


def listeners() -> list[str]:
    """Network listeners held by this process or its children (``pid: socket:[inode]``)."""
    listening = _listening_inodes()
    found = []
    for pid in _family(os.getpid()):
        fd_dir = Path(f"/proc/{pid}/fd")
        try:
            fds = list(fd_dir.iterdir())
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:[") and target[8:-1] in listening:
                found.append(f"{pid}: {target}")
    return found


def test_the_detector_sees_a_listener():
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    try:
        assert listeners()
    finally:
        s.close()
    assert not listeners()


def test_the_robot_opens_no_network_listener(make_robot):  # noqa: F811
    robot = make_robot()
    robot.connect()
    robot.get_observation()
    robot.send_action(action(robot.shaper.applied.copy()))
    assert listeners() == []
    robot.disconnect()
    assert listeners() == []


def test_the_emulator_and_a_robot_on_it_open_no_network_listener(tmp_path):
    from orca_lerobot.emulator import emulated_hand
    from orca_lerobot.robots.orca_hand import OrcaHand, OrcaHandConfig

    with emulated_hand(encoders=False) as emu:
        cfg = OrcaHandConfig(
            id="wire",
            port=emu.motor_port,
            calibration_dir=tmp_path,
            calibration_path=emu.truth_calibration(tmp_path / "cal.yaml"),
            park_s=0.05,
            watchdog_s=None,
        )
        robot = OrcaHand(cfg)
        robot.connect()
        try:
            robot.get_observation()
            assert listeners() == []
        finally:
            robot.disconnect()
