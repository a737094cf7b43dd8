"""``orca-lerobot emulate-hand``: the emulated ORCA v1 hand on two ptys until Ctrl-C.

Prints the motor-bus and joint-encoder device paths (pass them as ``--robot.port`` and
``--robot.encoder_port``), optionally writes the hand's calibration (``--calibration``), and arms
faults that fire after a number of goal-position writes, i.e. commanded ticks
(``--fault vanish@200``, ``--fault overload@100:15``, ``--fault encoder_parity@50:index_mcp``).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from .faults import FAULTS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="the hand's build: tendon ratios, offsets, magnets")
    p.add_argument("--cube", type=int, default=55, help="cube edge in mm resting on the palm; 0: no cube")
    p.add_argument("--baud", type=int, default=3_000_000, help="the motors' Baud Rate register (orca-core probes it)")
    p.add_argument("--no-encoders", action="store_true", help="no joint-encoder port")
    p.add_argument("--hand-contacts", action="store_true", help="the sim's finger-finger contacts")
    p.add_argument("--calibration", type=Path, help="write the hand's orca-core calibration.yaml here")
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="NAME@TICKS[:ARG,...]",
        help=f"fire a fault after TICKS goal writes; NAME one of {', '.join(FAULTS)}",
    )


def parse_fault(spec: str) -> tuple[str, int, list]:
    """``overload@100:15`` -> ``("overload", 100, [15])``; numbers become ints/floats."""
    head, _, rest = spec.partition(":")
    name, _, ticks = head.partition("@")
    if name not in FAULTS:
        raise ValueError(f"--fault {spec!r}: unknown fault {name!r}; known: {', '.join(FAULTS)}")
    args: list = []
    for a in filter(None, rest.split(",")):
        try:
            args.append(int(a))
        except ValueError:
            try:
                args.append(float(a))
            except ValueError:
                args.append(a)
    return name, int(ticks or 0), args


def run(args: argparse.Namespace) -> None:
    from .hand_emulator import HandEmulator

    faults = [parse_fault(f) for f in args.fault]
    emu = HandEmulator(
        seed=args.seed,
        cube_size_mm=args.cube or None,
        baud=args.baud,
        encoders=not args.no_encoders,
        hand_contacts=args.hand_contacts,
    )
    sys.setswitchinterval(0.0005)  # this process is the hand: its bus thread answers at once
    emu.start()
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        if args.calibration:
            print(f"calibration: {emu.truth_calibration(args.calibration)}", flush=True)
        for name, ticks, fargs in faults:
            emu.arm(ticks, name, *fargs)
        print(f"motor bus: {emu.motor_port}", flush=True)
        if emu.encoder_port:
            print(f"joint encoders: {emu.encoder_port}", flush=True)
        print(
            f"try: lerobot-calibrate --robot.type=orca_hand --robot.port={emu.motor_port} --robot.id=emulated"
            "  (Ctrl-C stops the hand)",
            flush=True,
        )
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
