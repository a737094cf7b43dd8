"""``python -m orca_lerobot.emulator.serve R W KWARGS``: the emulator process of
:class:`~.hand_emulator.EmulatorProcess`, answering calls on two inherited pipe descriptors."""

from __future__ import annotations

import json
import os
import sys

from .hand_emulator import HandEmulator


def _serve_main(argv: list[str]) -> None:
    from multiprocessing.connection import Connection

    recv, send = Connection(int(argv[0]), writable=False), Connection(int(argv[1]), readable=False)
    emu = HandEmulator(**json.loads(argv[2])).start()
    send.send((emu.motor_port, emu.encoder_port))
    try:
        while True:
            try:
                name, args, kwargs = recv.recv()
            except (EOFError, OSError):
                return  # the host went away
            if name == "stop":
                return
            try:
                send.send(("ok", getattr(emu, name)(*args, **kwargs)))
            except Exception as e:  # the caller gets it as one line
                send.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        emu.stop()


if __name__ == "__main__":
    sys.setswitchinterval(0.0005)  # the bus thread answers within a fraction of a ms of a request
    if os.environ.get("ORCA_EMULATOR_NICE"):
        os.nice(int(os.environ["ORCA_EMULATOR_NICE"]))
    _serve_main(sys.argv[1:])
