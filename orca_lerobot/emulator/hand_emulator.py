"""An ORCA v1 hand behind two pseudo-terminals, with faults injected at the wire.

``HandEmulator`` opens two ptys (``os.openpty``, raw mode) whose slave paths orca-core opens as it
would open ``/dev/ttyUSB*``: the Dynamixel chain (17 motors, :mod:`.dynamixel`) and the
joint-encoder board (:mod:`.encoder_stream`).  Three threads: the physics (:mod:`.physics`, real
time), the bus (parse instruction packets, answer, apply wire faults) and the encoder stream.  A
motor answers only when the host's port runs at the motor's Baud Rate register (read from the pty's
termios), as a real chain stays silent at the wrong rate.

Faults (each a method; ``arm`` fires one after a number of goal-position writes):
``drop_status`` / ``delay_status`` / ``corrupt_crc`` (the next status packets), ``silence`` (a
motor loses power: limp and mute), ``overload`` (Hardware Error Status bit 5; torque drops by the
Shutdown mask, the Alert bit rides every status packet until a reboot), ``encoder_parity`` and
``encoder_angle_error`` (a slot's word), ``encoder_stall`` (the stream stops), ``vanish`` (the
port disappears: the pty master closes, the host's next read or write fails as after an unplug).
"""

from __future__ import annotations

import collections
import contextlib
import errno
import json
import logging
import math
import os
import select
import subprocess
import sys
import termios
import threading
import time
import tty
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import yaml

from orca_lerobot import hand as H

from .dynamixel import BAUD_RATES, HW_OVERLOAD, DynamixelBus, Motor, PacketParser
from .encoder_stream import FRAME_HZ, encoder_frame
from .faults import FAULTS, StatusFault, WireFaults
from .physics import SUBSTEPS, HandPhysics, model_number

logger = logging.getLogger(__name__)

ENCODER_BATCH = 4  # frames per write: 8.6 ms apart on average
SPEEDS = {getattr(termios, f"B{b}"): b for b in BAUD_RATES.values() if hasattr(termios, f"B{b}")}


def _open_pty() -> tuple[int, int, str]:
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, slave, os.ttyname(slave)


def encoder_slot(joint: str) -> int:
    from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

    return JOINT_TO_ENCODER_SLOT["thumb_cmc" if joint == "thumb_pip" else joint]


class HandEmulator:
    """The emulated hand; ``start()`` opens the ports and runs it, ``stop()`` closes everything."""

    def __init__(
        self,
        seed: int = 0,
        cube_size_mm: int | None = 55,
        baud: int = 3_000_000,
        encoders: bool = True,
        hand_contacts: bool = False,
    ):
        if baud not in BAUD_RATES.values():
            raise ValueError(f"baud {baud} is not a Dynamixel rate ({sorted(BAUD_RATES.values())})")
        self.physics = HandPhysics(seed=seed, cube_size_mm=cube_size_mm, hand_contacts=hand_contacts)
        baud_index = next(k for k, v in BAUD_RATES.items() if v == baud)
        self.motors = [Motor(t.motor_id, model_number(t)) for t in self.physics.tx]
        for m in self.motors:
            m.mem[8] = baud_index
        self.bus = DynamixelBus(self.motors, on_write=self._on_write)
        self.faults = WireFaults()
        self.encoders = encoders
        self.goal_writes = 0  # sync writes to Goal Position (one per commanded tick)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._fds: dict[str, tuple[int, int]] = {}
        self.motor_port = self.encoder_port = ""
        self.frames_sent = 0
        self.ignored: dict[str, int] = {}  # instructions not answered for a reason of the emulator's
        self.latencies: collections.deque[float] = collections.deque(maxlen=4096)  # request -> reply (s)
        # One lock per port: a slow write to the encoder pty must never hold up a status packet.
        self._port_locks = {"motor": threading.Lock(), "encoder": threading.Lock()}
        self._publish_presents()

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> HandEmulator:
        m_master, m_slave, self.motor_port = _open_pty()
        self._fds["motor"] = (m_master, m_slave)
        threads = [("physics", self._physics_loop), ("bus", self._bus_loop)]
        if self.encoders:
            e_master, e_slave, self.encoder_port = _open_pty()
            self._fds["encoder"] = (e_master, e_slave)
            threads.append(("encoders", self._encoder_loop))
        self.physics.t = time.monotonic()
        for name, fn in threads:
            t = threading.Thread(target=fn, name=f"HandEmulator-{name}", daemon=True)
            t.start()
            self._threads.append(t)
        return self

    def stop(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2.0)
        for which in list(self._fds):
            self._close(which)

    def __enter__(self) -> HandEmulator:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _close(self, which: str) -> None:
        fds = self._fds.pop(which, None)
        if fds is not None:
            for fd in fds:
                with contextlib.suppress(OSError):
                    os.close(fd)

    # ------------------------------------------------------------------ faults
    def drop_status(self, n: int = 1, motor: int | None = None) -> None:
        """The next ``n`` status packets (of ``motor``, or any) never reach the host; -1: all."""
        with self.bus.lock:
            self.faults.status.append(StatusFault("drop", n, motor))

    def delay_status(self, seconds: float, n: int = 1, motor: int | None = None) -> None:
        """The next ``n`` status packets arrive ``seconds`` late (after the host has timed out)."""
        with self.bus.lock:
            self.faults.status.append(StatusFault("delay", n, motor, seconds))

    def corrupt_crc(self, n: int = 1, motor: int | None = None) -> None:
        """The next ``n`` status packets carry a wrong CRC (a noisy line); -1: all of them."""
        with self.bus.lock:
            self.faults.status.append(StatusFault("crc", n, motor))

    def clear_faults(self) -> None:
        with self.bus.lock:
            self.faults.status.clear()
            self.faults.parity.clear()
            self.faults.angle_error.clear()
            self.faults.stall_until = 0.0

    def silence(self, motor: int) -> None:
        """The motor loses power: it stops answering and goes limp."""
        with self.bus.lock:
            m = self.motor(motor)
            m.offline_until = math.inf
            m.mem[64] = 0
            self.physics.command(motor - 1, 64, 0, m)

    def overload(self, motor: int) -> None:
        """The motor latches an overload (Hardware Error Status 0x20) as after a sustained stall."""
        with self.bus.lock:
            m = self.motor(motor)
            m.latch(HW_OVERLOAD)
            if not m.torque:
                self.physics.command(motor - 1, 64, 0, m)

    def encoder_parity(self, joint: str, frames: int = -1) -> None:
        """``joint``'s encoder word fails parity in the next ``frames`` frames (-1: until cleared)."""
        with self.bus.lock:
            self.faults.parity[encoder_slot(joint)] = frames

    def encoder_angle_error(self, joint: str, frames: int = -1) -> None:
        with self.bus.lock:
            self.faults.angle_error[encoder_slot(joint)] = frames

    def encoder_stall(self, seconds: float) -> None:
        """The encoder board sends nothing for ``seconds``."""
        with self.bus.lock:
            self.faults.stall_until = time.monotonic() + seconds

    def vanish(self, which: str = "motor") -> None:
        """``"motor"``, ``"encoder"`` or ``"both"`` ports disappear, as when a USB cable is pulled."""
        for w in ("motor", "encoder") if which == "both" else (which,):
            with self._port_locks[w]:
                self._close(w)

    def arm(self, after_goal_writes: int, fault: str, *args) -> None:
        """Fire fault method ``fault(*args)`` once the host has written goal positions
        ``after_goal_writes`` more times (a tick-counted trigger, independent of start-up time)."""
        if fault not in FAULTS:
            raise ValueError(f"unknown fault {fault!r}; known: {', '.join(FAULTS)}")
        action = getattr(self, fault)
        with self.bus.lock:
            self.faults.triggers.append((self.goal_writes + after_goal_writes, lambda: action(*args)))

    # ------------------------------------------------------------------ inspection
    def motor(self, motor_id: int) -> Motor:
        return self.bus.motors[motor_id]

    def joint_positions(self) -> np.ndarray:
        """The true joint angles (rad, joint-table order)."""
        return self.physics.q_now.copy()

    def register(self, motor_id: int, address: int) -> int:
        """One control-table register's value, as the motor holds it."""
        with self.bus.lock:
            return self.motor(motor_id).peek(address)

    def torque_enabled(self) -> dict[int, bool]:
        with self.bus.lock:
            return {m.dxl_id: m.torque for m in self.motors}

    def stats(self) -> dict:
        """Wire traffic and counters (bench, tests)."""
        with self.bus.lock:
            out = self.bus.stats.snapshot()
            out.update(
                goal_writes=self.goal_writes,
                encoder_frames=self.frames_sent,
                physics_steps=self.physics.steps,
                physics_lag_steps=self.physics.lag_steps,
                reboots={m.dxl_id: m.reboots for m in self.motors if m.reboots},
                ignored=dict(self.ignored),
                hardware_errors={m.dxl_id: m.hardware_error for m in self.motors if m.hardware_error},
            )
        lat = np.array(self.latencies) * 1e3
        out["reply_latency_ms"] = {
            "p50": float(np.percentile(lat, 50)) if lat.size else None,
            "p99": float(np.percentile(lat, 99)) if lat.size else None,
            "max": float(lat.max()) if lat.size else None,
        }
        return out

    def record_instructions(self, on: bool = True) -> list[tuple[str, int, int, int]]:
        """Start (``on``) or stop logging ``(instruction, id, address, length)``; returns the log so far."""
        with self.bus.lock:
            log = list(self.bus.log or [])
            self.bus.log = [] if on else None
        return log

    def truth_calibration(self, path: Path) -> Path:
        """An orca-core calibration.yaml from the emulator's own transmissions: the shaft angles of
        the relaxed tendon at each joint's hard stops (what a perfect hard-stop sweep finds), so
        tests need not drive all 28 calibration steps."""
        ph = self.physics
        me = ph.motor_enc
        limits, ratios, anchors = {}, {}, {}
        for t in ph.tx:
            j = t.joint_index
            stops = np.array([H.ROM_LOW[j], H.ROM_HIGH[j]])
            seen = me.offset[0, j] + (1.0 + me.gain[0, j]) * stops  # the tendon's view of the stops
            ends = sorted(t.theta0 + t.sign * t.ratio * seen)
            limits[t.motor_id] = [float(e) for e in ends]
            ratios[t.motor_id] = float((ends[1] - ends[0]) / np.rad2deg(stops[1] - stops[0]))
            if t.joint not in ("wrist", "thumb_pip"):
                anchors[t.joint] = {"enc_at_anchor_count": int(t.anchor_count)}
        doc = {
            "motor_limits": limits,
            "joint_to_motor_ratios": ratios,
            "joint_encoder_calibration": anchors,
            "calibrated": True,
            "wrist_calibrated": True,
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(yaml.safe_dump(doc))
        return path

    # ------------------------------------------------------------------ threads
    def _on_write(self, motor: Motor, address: int, value: int) -> None:
        self.physics.command(motor.dxl_id - 1, address, value, motor)

    def _publish_presents(self) -> None:
        p = self.physics.presents()
        with self.bus.lock:
            for i, m in enumerate(self.motors):
                mem = m.mem
                mem[122] = int(p["moving"][i])
                mem[126:128] = int(p["current"][i]).to_bytes(2, "little", signed=True)
                mem[128:132] = int(p["velocity"][i]).to_bytes(4, "little", signed=True)
                mem[132:136] = int(p["position"][i]).to_bytes(4, "little", signed=True)
                mem[146] = int(min(255, max(0, p["temperature"][i])))
                mem[120:122] = (int(time.monotonic() * 1000) % 32768).to_bytes(2, "little")

    def _physics_loop(self) -> None:
        while not self._stop.is_set():
            steps = self.physics.steps
            self.physics.advance_to(time.monotonic())
            if self.physics.steps != steps:
                self._publish_presents()
            # Woken once per sim PHYSICS_DT (two substeps): fewer wakeups keep the process a
            # sleeper in the scheduler's eyes, so the bus thread is run at once when a request lands.
            time.sleep(max(0.0, self.physics.t + SUBSTEPS * self.physics.dt - time.monotonic()))

    def _host_baud(self, master: int) -> int | None:
        try:
            return SPEEDS.get(termios.tcgetattr(master)[5])
        except termios.error:
            return None

    def _bus_loop(self) -> None:
        parser = PacketParser()
        master = self._fds["motor"][0]
        while not self._stop.is_set() and "motor" in self._fds:
            try:
                ready, _, _ = select.select([master], [], [], 0.05)
                if not ready:
                    continue
                data = os.read(master, 4096)
            except OSError as e:
                if e.errno in (errno.EAGAIN, errno.EINTR):
                    continue
                self.ignored["bus loop ended"] = e.errno
                return  # the port vanished
            t_in = time.monotonic()
            self.bus.stats.host_bytes += len(data)
            baud = self._host_baud(master)
            for ins in parser.feed(data):
                now = time.monotonic()
                if baud is None or any(BAUD_RATES.get(m.mem[8]) != baud for m in self.motors):
                    self.ignored[f"baud {baud}"] = self.ignored.get(f"baud {baud}", 0) + 1
                    continue  # a motor at another rate sees noise and stays silent
                replies = self.bus.handle(ins, now)
                self._after_instruction(ins)
                self._send_replies(master, replies)
                if replies:
                    self.latencies.append(time.monotonic() - t_in)
            self.bus.stats.crc_errors = parser.crc_errors

    def _after_instruction(self, ins) -> None:
        if ins.inst == 0x83 and int.from_bytes(ins.params[0:2], "little") == 116:
            with self.bus.lock:
                self.goal_writes += 1
                due = [f for at, f in self.faults.triggers if at <= self.goal_writes]
                self.faults.triggers = [(at, f) for at, f in self.faults.triggers if at > self.goal_writes]
            for fault in due:
                fault()

    def _send_replies(self, master: int, replies: list[tuple[int, bytes]]) -> None:
        if not replies:
            return
        delay = 2e-6 * self.motors[0].mem[9]  # Return Delay Time before the first reply
        if delay > 5e-4:
            time.sleep(delay)
        else:  # a sleep this short would hand the CPU away for a scheduler tick on a busy machine
            end = time.perf_counter() + delay
            while time.perf_counter() < end:
                pass
        out = bytearray()
        for motor_id, raw in replies:
            with self.bus.lock:
                fault = self.faults.take_status(motor_id)
            if fault is None:
                out += raw
            elif fault.kind == "crc":
                out += raw[:-1] + bytes([raw[-1] ^ 0x5A])
            elif fault.kind == "delay":
                timer = threading.Timer(fault.delay_s, self._write, args=("motor", raw))
                timer.daemon = True
                timer.start()
            # "drop": nothing goes out
        self._write("motor", bytes(out))

    def _write(self, port: str, data: bytes) -> None:
        """Bytes onto ``port`` (looked up under its lock: a vanished port's descriptor is gone)."""
        if not data:
            return
        with self._port_locks[port]:
            fds = self._fds.get(port)
            if fds is None:
                return
            try:
                os.write(fds[0], data)
            except OSError as e:
                if e.errno != errno.EAGAIN:  # no reader: the bytes are lost, as on a wire
                    logger.debug("emulator write failed: %s", e)
                return
        if port == "motor":
            self.bus.stats.device_bytes += len(data)

    def _encoder_loop(self) -> None:
        """Frames at FRAME_HZ on average, written ENCODER_BATCH at a time (as a USB-serial adapter
        delivers them, in bursts): 466 wakeups a second would cost the bus thread its latency."""
        master = self._fds["encoder"][0]
        period = ENCODER_BATCH / FRAME_HZ
        next_t = time.monotonic()
        while not self._stop.is_set() and "encoder" in self._fds:
            now = time.monotonic()
            if now < next_t:
                time.sleep(next_t - now)
                continue
            next_t = max(next_t + period, now - period)
            frames = bytearray()
            for _ in range(ENCODER_BATCH):
                with self.bus.lock:
                    if now < self.faults.stall_until:
                        break
                    parity = self.faults.take_slots(self.faults.parity)
                    angle = self.faults.take_slots(self.faults.angle_error)
                frames += encoder_frame(self.physics.encoder_counts(), parity, angle)
            if not frames:
                continue
            with self._port_locks["encoder"]:
                if "encoder" not in self._fds:
                    return
                try:
                    os.write(master, bytes(frames))
                    self.frames_sent += len(frames) // len(encoder_frame(np.zeros(17)))
                except OSError as e:
                    if e.errno != errno.EAGAIN:
                        self.ignored["encoder stream ended"] = e.errno
                        return


REMOTE = (
    *FAULTS,
    "arm",
    "joint_positions",
    "register",
    "torque_enabled",
    "stats",
    "record_instructions",
    "truth_calibration",
)


class EmulatorProcess:
    """:class:`HandEmulator` in a process of its own, as a hand is a device of its own: the host's
    threads (orca-core's busy-polling reads, its 200 Hz loop) do not share an interpreter with the
    hand's.  Fault and inspection methods are forwarded over a pair of pipes (no sockets)."""

    def __init__(self, **kwargs):
        self._kwargs = kwargs
        self._lock = threading.Lock()
        self._proc: subprocess.Popen | None = None
        self.motor_port = self.encoder_port = ""

    def start(self, timeout: float = 60.0) -> EmulatorProcess:
        from multiprocessing.connection import Connection

        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        serve = f"{__package__}.serve"
        cmd = [sys.executable, "-m", serve, str(to_child_r), str(from_child_w), json.dumps(self._kwargs)]
        env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
        self._proc = subprocess.Popen(cmd, pass_fds=(to_child_r, from_child_w), env=env)
        os.close(to_child_r)
        os.close(from_child_w)
        self._send = Connection(to_child_w, readable=False)
        self._recv = Connection(from_child_r, writable=False)
        if not self._recv.poll(timeout):
            self.stop()
            raise RuntimeError(f"the hand emulator did not start within {timeout:.0f} s")
        self.motor_port, self.encoder_port = self._recv.recv()
        self._warm_up()
        return self

    def _warm_up(self, budget_s: float = 3.0) -> None:
        """Ping until the new process answers promptly three times running: a host's first probe
        (orca-core pings two motors once per rate) must not meet an interpreter still warming up."""
        import dynamixel_sdk

        baud = self._kwargs.get("baud", 3_000_000)
        handler, packets = dynamixel_sdk.PortHandler(self.motor_port), dynamixel_sdk.PacketHandler(2.0)
        if not (handler.openPort() and handler.setBaudRate(baud)):
            return
        try:
            prompt, deadline = 0, time.monotonic() + budget_s
            while prompt < 3 and time.monotonic() < deadline:
                t0 = time.monotonic()
                ok = packets.ping(handler, 1)[1] == dynamixel_sdk.COMM_SUCCESS
                prompt = prompt + 1 if ok and time.monotonic() - t0 < 0.005 else 0
        finally:
            handler.closePort()

    def call(self, name: str, *args, **kwargs):
        with self._lock:
            self._send.send((name, args, kwargs))
            status, value = self._recv.recv()
        if status == "error":
            raise RuntimeError(f"hand emulator {name}: {value}")
        return value

    def __getattr__(self, name: str):
        if name in REMOTE:
            return lambda *args, **kwargs: self.call(name, *args, **kwargs)
        raise AttributeError(name)

    def stop(self) -> None:
        proc, self._proc = self._proc, None
        if proc is None:
            return
        with contextlib.suppress(OSError, EOFError):
            self._send.send(("stop", (), {}))
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.terminate()
            proc.wait(timeout=2.0)
        self._send.close()
        self._recv.close()


@contextlib.contextmanager
def emulated_hand(
    seed: int = 0,
    cube_size_mm: int | None = 55,
    baud: int = 3_000_000,
    encoders: bool = True,
    process: bool = True,
) -> Iterator[HandEmulator | EmulatorProcess]:
    """``with emulated_hand() as hand: ... hand.motor_port, hand.encoder_port, hand.overload(15) ...``

    ``process=True`` (default) runs the hand in its own process; ``False`` in threads of this one."""
    kwargs = dict(seed=seed, cube_size_mm=cube_size_mm, baud=baud, encoders=encoders)
    emu = EmulatorProcess(**kwargs) if process else HandEmulator(**kwargs)
    emu.start()
    try:
        yield emu
    finally:
        emu.stop()
