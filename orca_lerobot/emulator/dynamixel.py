"""Dynamixel Protocol 2.0 on the motor side: framing, CRC, control tables, instructions.

What orca-core 0.12 (``hardware/dynamixel_client.py`` over ``dynamixel_sdk`` 3.8) sends to an ORCA v1
hand, answered as an XC330-T288-T (fingers) or XC430-T240BB-T (wrist) answers it: ping, read, write,
sync read, sync write, fast sync read, reboot.  Packets are ``FF FF FD 00 ID LEN_L LEN_H INST
PARAMS CRC_L CRC_H`` with byte stuffing (``FF FF FD`` -> ``FF FF FD FD``) after the header and
the protocol's CRC-16 (polynomial 0x8005, the table of ``dynamixel_sdk``); status packets carry
instruction 0x55 and an error byte whose bit 7 (Alert) is set while a hardware error is latched.
A fast-sync-read reply is one packet from the broadcast id with a running CRC after each motor's
block and no byte stuffing (what the firmware sends and what ``dynamixel_sdk`` parses).

Not emulated (orca-core 0.12 sends none of them): bulk read/write, reg write/action, factory reset
and clear answer Instruction Error; broadcast ping and Status Return Level other than 2 are not
honoured; an overload is latched only when a fault injects it, never from the load itself.

No physics here: a :class:`Motor` holds its control table; the hand emulator reads goals from it
and writes present values into it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
INST_PING, INST_READ, INST_WRITE, INST_REBOOT = 0x01, 0x02, 0x03, 0x08
INST_STATUS, INST_SYNC_READ, INST_SYNC_WRITE, INST_FAST_SYNC_READ = 0x55, 0x82, 0x83, 0x8A
INST_NAMES = {
    INST_PING: "ping",
    INST_READ: "read",
    INST_WRITE: "write",
    INST_REBOOT: "reboot",
    INST_SYNC_READ: "sync_read",
    INST_SYNC_WRITE: "sync_write",
    INST_FAST_SYNC_READ: "fast_sync_read",
}
# Status error byte (the protocol's error numbers), bit 7 = Alert.
ERR_INSTRUCTION, ERR_CRC, ERR_DATA_RANGE, ERR_DATA_LENGTH, ERR_ACCESS = 0x02, 0x03, 0x04, 0x05, 0x07
ALERT = 0x80
# Hardware Error Status (70) bits.
HW_INPUT_VOLTAGE, HW_OVERHEATING, HW_ENCODER, HW_ELECTRICAL_SHOCK, HW_OVERLOAD = 0x01, 0x04, 0x08, 0x10, 0x20

MODEL_XC330_T288 = 1220
MODEL_XC430_T240BB = 1080
FIRMWARE_VERSION = 52  # fast sync read needs v46+ on the X series
BAUD_RATES = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000, 7: 4_500_000}


def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


CRC_TABLE = _crc_table()


def crc16(data: bytes | bytearray, crc: int = 0) -> int:
    """The protocol's CRC-16 (CRC-16/BUYPASS), continued from ``crc``."""
    for b in data:
        crc = ((crc << 8) ^ CRC_TABLE[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert 0xFD after every ``FF FF FD`` in the body (instruction onward), as the sender must."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """``FF FF FD FD`` -> ``FF FF FD`` (the receiver's side of :func:`stuff`, as ``removeStuffing``).

    An ``FF FF FD`` followed by anything else is kept as it is: ``dynamixel_sdk`` 3.8's
    ``txPacket`` drops ``addStuffing``'s result whenever a byte had to be inserted, so orca-core's
    instruction packets reach the wire unstuffed, with a length that counts no stuffing."""
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        stuffed = body[i] == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF
        i += 2 if stuffed and i + 1 < len(body) and body[i + 1] == 0xFD else 1
    return bytes(out)


def packet(dxl_id: int, body: bytes, stuffed: bool = True) -> bytes:
    """A complete packet: header, id, length, (stuffed) body, CRC over everything before it."""
    body = stuff(body) if stuffed else body
    head = HEADER + bytes([dxl_id]) + (len(body) + 2).to_bytes(2, "little")
    return head + body + crc16(head + body).to_bytes(2, "little")


def status_packet(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    return packet(dxl_id, bytes([INST_STATUS, error]) + params)


@dataclass(frozen=True)
class Instruction:
    dxl_id: int
    inst: int
    params: bytes
    size: int  # bytes on the wire, stuffing included


class PacketParser:
    """Instruction packets out of a byte stream: resynchronises on the header, drops bad CRCs."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.crc_errors = 0
        self.garbage_bytes = 0

    def feed(self, data: bytes) -> list[Instruction]:
        self.buf.extend(data)
        out: list[Instruction] = []
        while True:
            start = self.buf.find(HEADER[:3])
            if start < 0:
                keep = 2 if self.buf.endswith(b"\xff\xff") else 1 if self.buf.endswith(b"\xff") else 0
                self.garbage_bytes += len(self.buf) - keep
                del self.buf[: len(self.buf) - keep]
                return out
            if start:
                self.garbage_bytes += start
                del self.buf[:start]
            if len(self.buf) < 7:
                return out
            if self.buf[3] != 0x00:  # FF FF FD FD is a stuffed body, not a header
                self.garbage_bytes += 1
                del self.buf[:1]
                continue
            length = int.from_bytes(self.buf[5:7], "little")
            if length < 3 or length > 1024:
                self.garbage_bytes += 1
                del self.buf[:1]
                continue
            total = 7 + length
            if len(self.buf) < total:
                return out
            raw = bytes(self.buf[:total])
            del self.buf[:total]
            if crc16(raw[:-2]) != int.from_bytes(raw[-2:], "little"):
                self.crc_errors += 1
                continue
            body = unstuff(raw[7:-2])
            out.append(Instruction(raw[4], body[0], body[1:], total))


@dataclass(frozen=True)
class Register:
    address: int
    size: int
    default: int
    eeprom: bool = False
    writable: bool = True
    low: int = 0
    high: int | None = None


def _table(*regs: Register) -> dict[int, Register]:
    return {r.address: r for r in regs}


def _control_table(model: int) -> dict[int, Register]:
    """The registers of the XC330-T288-T / XC430-T240BB-T e-manual tables that orca-core touches,
    and their neighbours in the blocks it reads at once.  The XC430-T240BB-T has no current
    control: Current Limit (38) and Goal Current (102) do not exist on it, as orca-core knows."""
    ro = dict(writable=False)
    regs = [
        Register(0, 2, model, **ro),  # Model Number
        Register(2, 4, 0, **ro),  # Model Information
        Register(6, 1, FIRMWARE_VERSION, **ro),
        Register(7, 1, 1, eeprom=True, high=252),  # ID
        Register(8, 1, 5, eeprom=True, high=7),  # Baud Rate (the hand's chain runs at 3 Mbps)
        Register(9, 1, 10, eeprom=True, high=254),  # Return Delay Time, 2 us units (chain setup: 20 us)
        Register(10, 1, 0, eeprom=True, high=13),  # Drive Mode
        Register(11, 1, 3, eeprom=True, high=16),  # Operating Mode
        Register(12, 1, 255, eeprom=True, high=255),  # Secondary ID
        Register(13, 1, 2, eeprom=True, low=1, high=2),  # Protocol Type
        Register(20, 4, 0, eeprom=True, low=-1_044_479, high=1_044_479),  # Homing Offset
        Register(24, 4, 10, eeprom=True, high=1023),  # Moving Threshold
        Register(31, 1, 70, eeprom=True, high=100),  # Temperature Limit
        Register(32, 2, 140, eeprom=True, high=140),  # Max Voltage Limit
        Register(34, 2, 60, eeprom=True, high=140),  # Min Voltage Limit
        Register(36, 2, 885, eeprom=True, high=885),  # PWM Limit
        Register(40, 4, 32767, eeprom=True, high=32767),  # Acceleration Limit
        Register(44, 4, 445, eeprom=True, high=2047),  # Velocity Limit
        Register(48, 4, 4095, eeprom=True, high=4095),  # Max Position Limit
        Register(52, 4, 0, eeprom=True, high=4095),  # Min Position Limit
        Register(63, 1, 0x34, eeprom=True, high=0x3D),  # Shutdown: overload, electrical shock, overheating
        Register(64, 1, 0, high=1),  # Torque Enable
        Register(65, 1, 0, high=1),  # LED
        Register(68, 1, 2, high=2),  # Status Return Level
        Register(69, 1, 0, **ro),  # Registered Instruction
        Register(70, 1, 0, **ro),  # Hardware Error Status
        Register(76, 2, 1600, high=16383),  # Velocity I Gain
        Register(78, 2, 180, high=16383),  # Velocity P Gain
        Register(80, 2, 0, high=16383),  # Position D Gain
        Register(82, 2, 0, high=16383),  # Position I Gain
        Register(84, 2, 400, high=16383),  # Position P Gain
        Register(88, 2, 0, high=16383),  # Feedforward 2nd Gain
        Register(90, 2, 0, high=16383),  # Feedforward 1st Gain
        Register(98, 1, 0, high=127),  # Bus Watchdog
        Register(100, 2, 885, low=-885, high=885),  # Goal PWM
        Register(104, 4, 0, low=-445, high=445),  # Goal Velocity
        Register(108, 4, 0, high=32767),  # Profile Acceleration
        Register(112, 4, 0, high=32767),  # Profile Velocity
        Register(116, 4, 0, low=-1_048_575, high=1_048_575),  # Goal Position
        Register(120, 2, 0, **ro),  # Realtime Tick
        Register(122, 1, 0, **ro),  # Moving
        Register(123, 1, 0, **ro),  # Moving Status
        Register(124, 2, 0, **ro),  # Present PWM
        Register(126, 2, 0, **ro),  # Present Current (Present Load on the XC430-T240BB-T)
        Register(128, 4, 0, **ro),  # Present Velocity
        Register(132, 4, 0, **ro),  # Present Position
        Register(136, 4, 0, **ro),  # Velocity Trajectory
        Register(140, 4, 0, **ro),  # Position Trajectory
        Register(144, 2, 120, **ro),  # Present Input Voltage (0.1 V)
        Register(146, 1, 30, **ro),  # Present Temperature
    ]
    if model != MODEL_XC430_T240BB:
        regs += [Register(38, 2, 910, eeprom=True, high=910), Register(102, 2, 910, low=-910, high=910)]
    return _table(*regs)


TABLE_END = 147  # one past Present Temperature


@dataclass
class Motor:
    """One servo: its control table (as bytes), latched hardware error, and online state."""

    dxl_id: int
    model: int
    regs: dict[int, Register] = field(init=False)
    mem: bytearray = field(init=False)
    offline_until: float = 0.0  # a rebooting motor is off the bus (~340 ms on an XC330)
    reboots: int = 0

    def __post_init__(self) -> None:
        self.regs = _control_table(self.model)
        self.mem = bytearray(TABLE_END)
        for r in self.regs.values():
            self.poke(r.address, r.default)
        self.poke(7, self.dxl_id)
        self.boot_ram()

    def boot_ram(self) -> None:
        """RAM back to its defaults (power-up and reboot); EEPROM is kept."""
        for r in self.regs.values():
            if not r.eeprom and r.writable:
                self.poke(r.address, r.default)
        if 102 in self.regs:
            self.poke(102, self.peek(38))  # Goal Current starts at Current Limit
        self.poke(100, self.peek(36))  # Goal PWM at PWM Limit
        self.poke(70, 0)

    def peek(self, address: int) -> int:
        r = self.regs[address]
        return int.from_bytes(self.mem[address : address + r.size], "little", signed=r.low < 0 or r.size == 4)

    def poke(self, address: int, value: int) -> None:
        r = self.regs[address]
        self.mem[address : address + r.size] = int(value).to_bytes(r.size, "little", signed=value < 0)

    @property
    def torque(self) -> bool:
        return bool(self.mem[64])

    @property
    def hardware_error(self) -> int:
        return self.mem[70]

    def error_byte(self, error: int = 0) -> int:
        return error | (ALERT if self.mem[70] else 0)

    def latch(self, bits: int) -> None:
        """A hardware error: latched until reboot; torque drops if the Shutdown mask says so."""
        self.mem[70] |= bits
        if self.mem[63] & bits:
            self.mem[64] = 0

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        if length < 1 or address + length > TABLE_END:
            return ERR_ACCESS, b""
        return 0, bytes(self.mem[address : address + length])

    def write(self, address: int, data: bytes, on_write: Callable[[Motor, int, int], None] | None = None) -> int:
        """Protocol semantics of a write: whole registers only, read-only and EEPROM-with-torque
        refused (Data Access Error), range-checked (Data Range Error); all or nothing."""
        updates: list[tuple[int, int]] = []
        at = address
        end = address + len(data)
        while at < end:
            r = self.regs.get(at)
            if r is None or at + r.size > end:
                return ERR_ACCESS
            if not r.writable or (r.eeprom and self.torque):
                return ERR_ACCESS
            value = int.from_bytes(data[at - address : at - address + r.size], "little", signed=r.low < 0)
            if value < r.low or (r.high is not None and value > r.high):
                return ERR_DATA_RANGE
            updates.append((at, value))
            at += r.size
        for at, value in updates:
            if at == 64 and value == 1 and self.mem[70] & self.mem[63]:
                continue  # a latched fault keeps torque off; the write is still acknowledged
            self.poke(at, value)
            if on_write is not None:
                on_write(self, at, value)
        return 0


@dataclass
class BusStats:
    """Wire traffic, both directions, for the bench's per-tick budget."""

    host_bytes: int = 0
    device_bytes: int = 0
    transactions: int = 0
    per_instruction: dict[str, int] = field(default_factory=dict)
    crc_errors: int = 0

    def snapshot(self) -> dict:
        return {
            "host_bytes": self.host_bytes,
            "device_bytes": self.device_bytes,
            "transactions": self.transactions,
            "per_instruction": dict(self.per_instruction),
            "crc_errors": self.crc_errors,
        }


class DynamixelBus:
    """The motors of one chain answering instruction packets.

    ``handle`` returns the status bytes to put on the wire, each as ``(motor_id, bytes)`` so that
    the wire layer can drop, delay or corrupt one motor's answer.  ``on_write`` tells the physics
    about a register write (torque, goal, mode); ``lock`` guards the tables against the physics
    thread that writes present values.
    """

    def __init__(self, motors: list[Motor], on_write: Callable[[Motor, int, int], None] | None = None):
        self.motors = {m.dxl_id: m for m in motors}
        self.on_write = on_write
        self.lock = threading.RLock()
        self.stats = BusStats()
        self.log: list[tuple[str, int, int, int]] | None = None  # (instruction, id, address, length)

    def online(self, dxl_id: int, now: float) -> Motor | None:
        m = self.motors.get(dxl_id)
        return m if m is not None and now >= m.offline_until else None

    def handle(self, ins: Instruction, now: float) -> list[tuple[int, bytes]]:
        with self.lock:
            self.stats.transactions += 1
            name = INST_NAMES.get(ins.inst, f"0x{ins.inst:02X}")
            self.stats.per_instruction[name] = self.stats.per_instruction.get(name, 0) + 1
            return self._handle(ins, now)

    def _note(self, name: str, dxl_id: int, address: int = -1, length: int = 0) -> None:
        if self.log is not None:
            self.log.append((name, dxl_id, address, length))

    def _handle(self, ins: Instruction, now: float) -> list[tuple[int, bytes]]:
        p = ins.params
        if ins.inst in (INST_SYNC_WRITE, INST_SYNC_READ, INST_FAST_SYNC_READ):
            if ins.dxl_id != BROADCAST_ID or len(p) < 4:
                return []
            address, length = int.from_bytes(p[0:2], "little"), int.from_bytes(p[2:4], "little")
            if ins.inst == INST_SYNC_WRITE:
                self._note("sync_write", BROADCAST_ID, address, length)
                step = 1 + length
                for k in range(4, len(p) - step + 1, step):
                    m = self.online(p[k], now)
                    if m is not None:
                        m.write(address, p[k + 1 : k + step], self.on_write)
                return []  # a broadcast gets no status packet
            ids = list(p[4:])
            self._note(INST_NAMES[ins.inst], BROADCAST_ID, address, length)
            if ins.inst == INST_SYNC_READ:
                out = []
                for dxl_id in ids:
                    m = self.online(dxl_id, now)
                    if m is None:
                        continue
                    err, data = m.read(address, length)
                    out.append((dxl_id, status_packet(dxl_id, m.error_byte(err), data)))
                return out
            return self._fast_sync_read(ids, address, length, now)
        m = self.online(ins.dxl_id, now)
        if m is None:
            return []  # silence: a missing motor, a rebooting one, or a broadcast we do not answer
        self._note(INST_NAMES.get(ins.inst, hex(ins.inst)), ins.dxl_id, *self._addr_len(ins))
        if ins.inst == INST_PING:
            params = m.peek(0).to_bytes(2, "little") + bytes([m.mem[6]])
            return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(), params))]
        if ins.inst == INST_READ:
            if len(p) != 4:
                return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(ERR_DATA_LENGTH)))]
            address, length = int.from_bytes(p[0:2], "little"), int.from_bytes(p[2:4], "little")
            err, data = m.read(address, length)
            return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(err), data))]
        if ins.inst == INST_WRITE:
            if len(p) < 3:
                return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(ERR_DATA_LENGTH)))]
            err = m.write(int.from_bytes(p[0:2], "little"), p[2:], self.on_write)
            return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(err)))]
        if ins.inst == INST_REBOOT:
            reply = status_packet(m.dxl_id, m.error_byte())
            m.reboots += 1
            m.offline_until = now + 0.34
            m.boot_ram()
            if self.on_write is not None:
                self.on_write(m, -1, 0)  # -1: the motor rebooted
            return [(m.dxl_id, reply)]
        return [(m.dxl_id, status_packet(m.dxl_id, m.error_byte(ERR_INSTRUCTION)))]

    @staticmethod
    def _addr_len(ins: Instruction) -> tuple[int, int]:
        if ins.inst in (INST_READ, INST_WRITE) and len(ins.params) >= 2:
            address = int.from_bytes(ins.params[0:2], "little")
            length = int.from_bytes(ins.params[2:4], "little") if ins.inst == INST_READ else len(ins.params) - 2
            return address, length
        return -1, 0

    def _fast_sync_read(self, ids: list[int], address: int, length: int, now: float) -> list[tuple[int, bytes]]:
        """One packet from the broadcast id; each motor appends ``ERR ID DATA`` and the running CRC.
        A silent motor breaks the chain: the motors after it wait for it and never send."""
        blocks: list[tuple[int, bytes]] = []
        for dxl_id in ids:
            m = self.online(dxl_id, now)
            if m is None:
                break
            err, data = m.read(address, length)
            if err:
                data = bytes(length)
            blocks.append((dxl_id, bytes([m.error_byte(err), dxl_id]) + data))
        if not blocks:
            return []
        total_len = 1 + len(ids) * (length + 4)  # what the full reply's LEN says
        head = HEADER + bytes([BROADCAST_ID]) + total_len.to_bytes(2, "little") + bytes([INST_STATUS])
        out = bytearray(head)
        parts: list[tuple[int, bytes]] = []
        for dxl_id, block in blocks:
            start = len(out)
            out += block
            out += crc16(out).to_bytes(2, "little")
            parts.append((dxl_id, bytes(out[start:]) if parts else bytes(out)))
        return parts
