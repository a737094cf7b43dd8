"""The faults an emulated hand can put on its wire (names, and the state the wire layer keeps)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

FAULTS = (
    "drop_status",
    "delay_status",
    "corrupt_crc",
    "silence",
    "overload",
    "encoder_parity",
    "encoder_angle_error",
    "encoder_stall",
    "vanish",
    "clear_faults",
)


@dataclass
class StatusFault:
    kind: str  # "drop" | "delay" | "crc"
    remaining: int  # packets left; -1: every packet from now on
    motor: int | None = None  # None: any motor
    delay_s: float = 0.0


@dataclass
class WireFaults:
    status: list[StatusFault] = field(default_factory=list)
    parity: dict[int, int] = field(default_factory=dict)  # slot -> frames left (-1: until cleared)
    angle_error: dict[int, int] = field(default_factory=dict)
    stall_until: float = 0.0
    triggers: list[tuple[int, Callable[[], None]]] = field(default_factory=list)  # (goal writes, fault)

    def take_status(self, motor: int) -> StatusFault | None:
        for f in self.status:
            if f.remaining != 0 and (f.motor is None or f.motor == motor):
                if f.remaining > 0:
                    f.remaining -= 1
                return f
        return None

    @staticmethod
    def take_slots(table: dict[int, int]) -> set[int]:
        out = set()
        for slot, left in list(table.items()):
            if left == 0:
                del table[slot]
                continue
            out.add(slot)
            if left > 0:
                table[slot] = left - 1
        return out
