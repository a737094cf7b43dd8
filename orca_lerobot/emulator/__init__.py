"""An emulated ORCA v1 hand on two pseudo-terminals, for the unmodified orca-core to drive."""

from .hand_emulator import HandEmulator, emulated_hand

__all__ = ["HandEmulator", "emulated_hand"]
