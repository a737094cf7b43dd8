"""What both model cards (PPO and PT) share: the protocol's cube cells, their table and commands."""

from __future__ import annotations

import json
from pathlib import Path

from orca_lerobot.command import EMA_ALPHA, MAX_STEP_RAD
from orca_lerobot.eval.evaluate import evaluate_policy
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.rollout.trials import format_metrics, mean_pm_std
from orca_lerobot.sim.metrics import strict_json

CUBES = (55, 65)
SPEED = PROTOCOL.speed  # rad/s about +z
# What every evaluation applies to a policy's targets, as the hand does (the cards say it: before
# 2026-12-24 evaluations went without the rate limit).
COMMAND_PATH = f"the hand's command path (EMA {EMA_ALPHA:g}, at most {MAX_STEP_RAD:g} rad a tick)"


def evaluate_cubes(out: Path, trials: int, seconds: float, seed: int) -> dict[int, dict]:
    """The protocol on each cube, as ``orca-lerobot evaluate`` runs it; written to ``out/eval.json``."""
    results = {
        cube: evaluate_policy(
            out, EvalProtocol(cube_size_mm=cube, trials=trials, seconds=seconds, seed=seed, speed=SPEED), False
        )
        for cube in CUBES
    }
    (out / "eval.json").write_text(json.dumps(strict_json(results), indent=2, allow_nan=False) + "\n")
    return results


def eval_section(results: dict, trials: int, seconds: float, seed: int) -> list[str]:
    """The card's evaluation heading and table: one row per cube, mean ± std over the trials."""
    lines = [
        f"## Evaluation (simulation; deterministic actions, {trials} trials x {seconds:g} s, +{SPEED:g} rad/s "
        f"about +z, {COMMAND_PATH}, domain randomization and sensor models on, seed {seed})",
        "",
        "| cube | RPM | RA (%) | DFSR (%) | DC |",
        "|---|---|---|---|---|",
    ]
    for cube, r in results.items():
        lines.append(f"| {cube} mm | " + " | ".join(mean_pm_std(r, k) for k in ("rpm", "ra", "dfsr", "dc")) + " |")
    return lines


def eval_commands(out: Path, trials: int, seconds: float, seed: int) -> list[str]:
    """The ``orca-lerobot evaluate`` lines that reproduce the table (the lines of a bash block)."""
    return [
        f"orca-lerobot evaluate --policy {out} --cube {cube} --trials {trials} --seconds {seconds:g} --seed {seed}"
        for cube in CUBES
    ]


def summary_line(results: dict) -> str:
    return "Summary: " + "; ".join(f"{cube} mm: {format_metrics(r)}" for cube, r in results.items())


def refresh_evaluation(folder: str | Path, trials: int, seconds: float, seed: int) -> dict[int, dict]:
    """A shipped PPO or PT card's evaluation table, ``eval.json`` and summary line measured again
    under the current protocol, the rest of the card (training, commands) kept: for a protocol
    change, when the run that shipped it is not on this machine. The card is written last, whole."""
    folder = Path(folder)
    card_path = folder / "README.md"
    lines = card_path.read_text().splitlines()
    heading = next((i for i, s in enumerate(lines) if s.startswith("## Evaluation")), None)
    summary = next((i for i, s in enumerate(lines) if s.startswith("Summary: ")), None)
    if heading is None or summary is None:
        raise ValueError(f"{card_path}: no '## Evaluation' table or 'Summary:' line to refresh")
    after = range(heading + 1, len(lines))
    end = next((i for i in after if lines[i].startswith(("Commands", "Summary: ", "## "))), len(lines))
    results = evaluate_cubes(folder, trials, seconds, seed)
    new = eval_section(results, trials, seconds, seed)
    lines[summary] = summary_line(results)
    lines[heading:end] = [*new, ""]
    card_path.write_text("\n".join(lines) + "\n")
    return results
