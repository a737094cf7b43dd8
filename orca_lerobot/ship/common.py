"""What every model card (PPO, PT and the teacher pair) shares: the issues' target cells under the
evaluation protocol, their table, the commands that measure them and the summary line."""

from __future__ import annotations

import json
from pathlib import Path

from orca_lerobot.command import EMA_ALPHA, MAX_STEP_RAD
from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.eval.cell import evaluate_cell
from orca_lerobot.eval.stats import fmt_ci
from orca_lerobot.protocol import PROTOCOL, TARGET_CELLS, EvalProtocol, cell_key, target_protocols

# What every evaluation applies to a policy's targets, as the hand does (the cards say it: before
# 2026-12-24 evaluations went without the rate limit).
COMMAND_PATH = f"the hand's command path (EMA {EMA_ALPHA:g}, at most {MAX_STEP_RAD:g} rad a tick)"
TARGET_KEYS = [cell_key(*cell) for cell in TARGET_CELLS]  # the summary's cells


def evaluate_targets(out: Path, protocol: EvalProtocol = PROTOCOL, cache_dir: Path = CACHE_DIR) -> dict[str, dict]:
    """Every target and tracking cell, as ``orca-lerobot evaluate`` runs it (records cached in
    ``cache_dir``, shared with the report); written to ``out/eval.json``."""
    cells = {
        key: evaluate_cell(out, p, progress=False, cache_dir=cache_dir) for key, p in target_protocols(protocol).items()
    }
    (out / "eval.json").write_text(json.dumps(cells, indent=1, allow_nan=False) + "\n")
    return cells


def eval_section(cells: dict[str, dict], out: Path, protocol: EvalProtocol = PROTOCOL) -> list[str]:
    """The card's evaluation heading and table, one row per cell (mean [95% bootstrap interval]),
    and the command that measures a row."""
    lines = [
        f"## Evaluation (simulation, training world; deterministic actions, {protocol.trials} trials x "
        f"{protocol.seconds:g} s per cell, seeds {protocol.seed}+, {COMMAND_PATH}, DR and sensor models on; "
        "mean [95% bootstrap interval])",
        "",
        "| cube | command (rad/s) | RPM | omega_z (rad/s) | RA (%) | DFSR (%) | DC per trial |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in cells.items():
        cube, d, speed = name.split("_")
        ci = r["ci95"]
        lines.append(
            f"| {cube} | {d[0]}{float(speed):.1f} | {fmt_ci(ci['rpm'], 2)} | {fmt_ci(ci['omega_z'], 3)} | "
            f"{fmt_ci(ci['ra'], 1)} | {fmt_ci(ci['dfsr'], 1)} | {fmt_ci(ci['dc'], 2)} |"
        )
    command = (
        f"orca-lerobot evaluate --policy {out} --cube C --speed S --direction D --trials {protocol.trials} "
        f"--seconds {protocol.seconds:g} --seed {protocol.seed} --json F"
    )
    return [*lines, "", f"Each row: `{command}` (cached in reports/evals/)."]


def summary_line(cells: dict[str, dict]) -> str:
    """The six target cells in one line: mean RPM and drops a trial."""
    return "Summary (RPM, drops a trial): " + "; ".join(
        f"{key.replace('_', ' ')} {cells[key]['rpm']['mean']:.2f}, {cells[key]['dc']['mean']:.2f}"
        for key in TARGET_KEYS
        if key in cells
    )


def refresh_evaluation(
    folder: str | Path, protocol: EvalProtocol = PROTOCOL, cache_dir: Path = CACHE_DIR
) -> dict[str, dict]:
    """A shipped PPO or PT card's evaluation table, ``eval.json`` and summary line measured again
    under the current protocol, the rest of the card (training, commands) kept: for a protocol
    change, when the run that shipped it is not on this machine. The card is written last, whole."""
    folder = Path(folder)
    card_path = folder / "README.md"
    lines = card_path.read_text().splitlines()
    heading = next((i for i, s in enumerate(lines) if s.startswith("## Evaluation")), None)
    summary = next((i for i, s in enumerate(lines) if s.startswith("Summary")), None)
    if heading is None or summary is None:
        raise ValueError(f"{card_path}: no '## Evaluation' table or 'Summary' line to refresh")
    after = range(heading + 1, len(lines))
    end = next((i for i in after if lines[i].startswith(("Commands", "Summary", "## "))), len(lines))
    cells = evaluate_targets(folder, protocol, cache_dir)
    lines[summary] = summary_line(cells)
    lines[heading:end] = [*eval_section(cells, folder, protocol), ""]
    old = f"orca-lerobot evaluate --policy {folder} "  # an older card's one line per cube: the table's line says it now
    card_path.write_text("\n".join(s for s in lines if not s.startswith(old)) + "\n")
    return cells
