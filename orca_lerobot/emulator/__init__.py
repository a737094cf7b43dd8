"""An emulated ORCA v1 hand on two pseudo-terminals, for the unmodified orca-core to drive.

Imported lazily: ``orca-lerobot --help`` must not pay for MuJoCo."""

from __future__ import annotations

__all__ = ["EmulatorProcess", "HandEmulator", "emulated_hand"]


def __getattr__(name: str):
    if name in __all__:
        from . import hand_emulator

        return getattr(hand_emulator, name)
    raise AttributeError(name)
