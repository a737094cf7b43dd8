"""Table I under the evaluation protocol, in the training world and in the reality proxy.

    python scripts/table1.py --out reports/table1      # 32 trials x 60 s per cell, seeds 12345+

One row per shipped policy of Table I (teacher, Proprio-PPO, Extero-PPO, PT-Motor, PT-Joint), cells
the 55 and 65 mm cubes at +1.5 rad/s in the training world and the 55 mm cube in the proxy; each
entry mean [95% bootstrap interval] over the trials. Cells come from the evaluation cache.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.eval.stats import fmt_ci
from orca_lerobot.eval.tables import TABLE_I_ROWS, policy_folders
from orca_lerobot.protocol import PROTOCOL

# (world, grid condition): the grid's cube_65 row, so these are the report's own cached cells
CELLS = {"sim 55 mm": ("sim", "nominal"), "sim 65 mm": ("sim", "cube_65"), "proxy 55 mm": ("proxy", "nominal")}
METRICS = (("rpm", 2), ("dfsr", 1), ("dc", 2))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policies", default="policies")
    p.add_argument("--trials", type=int, default=PROTOCOL.trials)
    p.add_argument("--seconds", type=float, default=PROTOCOL.seconds)
    p.add_argument("--out", default="reports/table1")
    a = p.parse_args()
    t0 = time.perf_counter()
    folders = policy_folders(a.policies, list(TABLE_I_ROWS.values()))
    base = dataclasses.replace(PROTOCOL, trials=a.trials, seconds=a.seconds)
    rows, lines = {}, []
    head = " | ".join(f"{c} {m.upper()}" for c in CELLS for m, _ in METRICS)
    lines += [f"| policy | {head} |", "|---|" + "---|" * (len(CELLS) * len(METRICS))]
    for title, name in TABLE_I_ROWS.items():
        if not (folders[name] / "config.json").is_file():
            continue
        cells = {}
        for cell, (world, condition) in CELLS.items():
            cells[cell] = evaluate_cell(folders[name], dataclasses.replace(base, world=world, condition=condition))[
                "ci95"
            ]
        rows[name] = cells
        lines.append(f"| {title} | " + " | ".join(fmt_ci(cells[c][m], d) for c in CELLS for m, d in METRICS) + " |")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    text = (
        f"Table I ({a.trials} trials x {a.seconds:g} s per cell, +{base.speed:g} rad/s, seeds {base.seed}+; "
        "mean [95% bootstrap interval]; DC per trial)\n\n" + "\n".join(lines) + "\n"
    )
    out.with_suffix(".md").write_text(text)
    out.with_suffix(".json").write_text(json.dumps(rows, indent=1, allow_nan=False) + "\n")
    print(text)
    print(f"wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
