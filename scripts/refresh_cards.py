"""Measure the shipped PPO and PT cards' evaluation tables again under the current protocol.

``python scripts/refresh_cards.py policies/proprio_ppo policies/extero_ppo policies/pt_joint policies/pt_motor``:
each folder's ``eval.json``, table and summary line from ``orca-lerobot evaluate`` on the target cells; the
rest of the card (how it was trained, its commands) stays. For a change of the protocol, when the
runs that shipped them are not here (``ship-policy`` rewrites a whole card from its run).
"""

from __future__ import annotations

import argparse
import dataclasses

from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.rollout.trials import format_metrics
from orca_lerobot.ship.common import refresh_evaluation


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", help="shipped policy folders with a card (README.md)")
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds)
    p.add_argument("--seed", type=int, default=PROTOCOL.seed)
    args = p.parse_args(argv)
    protocol = dataclasses.replace(PROTOCOL, trials=args.trials, seconds=args.seconds, seed=args.seed)
    for folder in args.folders:
        for key, r in refresh_evaluation(folder, protocol).items():
            print(f"{folder} {key}: {format_metrics(r)}")


if __name__ == "__main__":
    main()
