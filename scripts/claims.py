"""The paper's claims as tests (orca_lerobot/eval/claims.py) over the shipped policies.

    python scripts/claims.py --policies policies --out reports/claims      # the protocol: 32 x 60 s
    python scripts/claims.py --trials 8 --seconds 20 --out reports/quick/claims   # a smoke run

Writes <out>.md (the table) and <out>.json (every row with its cells); cells are read from and
written to the evaluation cache (reports/evals/), so a rerun evaluates only what changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from orca_lerobot.eval.claims import claims_table, markdown
from orca_lerobot.eval.tables import policy_folders
from orca_lerobot.protocol import PROTOCOL


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policies", default="policies")
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds)
    p.add_argument("--out", default="reports/claims")
    a = p.parse_args()
    t0 = time.perf_counter()
    found = {k: v for k, v in policy_folders(a.policies).items() if (v / "config.json").is_file()}
    base = dataclasses.replace(PROTOCOL, trials=a.trials, seconds=a.seconds)
    rows = claims_table(found, base)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        f"# The paper's claims, tested in simulation ({a.trials} trials x {a.seconds:g} s per cell, seeds "
        f"{base.seed}+, cells: the grid's hard conditions and the reality proxy; effect r > 0 is the "
        "paper's direction; Bonferroni across the table)\n\n"
    )
    out.with_suffix(".md").write_text(header + markdown(rows) + "\n")
    out.with_suffix(".json").write_text(json.dumps(rows, indent=1, allow_nan=False) + "\n")
    print(markdown(rows))
    print(f"wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
