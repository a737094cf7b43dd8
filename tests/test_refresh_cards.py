"""scripts/refresh_cards.py: a shipped card's evaluation measured again, the rest of it kept."""

import json
import shutil
from pathlib import Path

import pytest

from orca_lerobot.protocol import EvalProtocol, target_protocols
from orca_lerobot.ship.common import refresh_evaluation

ROOT = Path(__file__).resolve().parents[1]


def test_a_cards_table_and_summary_are_measured_again_and_the_rest_kept(tmp_path):
    card = tmp_path / "proprio_ppo"
    shutil.copytree(ROOT / "policies" / "proprio_ppo", card)
    before = (card / "README.md").read_text().splitlines()
    results = refresh_evaluation(card, EvalProtocol(trials=2, seconds=0.5, seed=777), tmp_path / "evals")
    after = (card / "README.md").read_text().splitlines()
    heading = next(s for s in after if s.startswith("## Evaluation"))
    assert "2 trials x 0.5 s" in heading and "seeds 777+" in heading
    assert sum(s.startswith("## Evaluation") for s in after) == 1
    rows = [s for s in after if s.startswith("| ") and "mm |" in s]
    assert len(rows) == len(target_protocols()) == len(results)
    assert rows[0].startswith(f"| 45mm | +1.5 | {results['45mm_+z_1.5']['rpm']['mean']:.2f}")
    summary = next(s for s in after if s.startswith("Summary"))
    assert f"65mm -z 1.5 {results['65mm_-z_1.5']['rpm']['mean']:.2f}" in summary
    kept = [s for s in before if s.startswith(("Trained", "# ", "rsl_rl", "![", "Commands", "orca-lerobot train"))]
    assert kept and all(s in after for s in kept)
    saved = json.loads((card / "eval.json").read_text())
    assert saved["55mm_+z_1.5"]["protocol"]["trials"] == 2 and len(saved["55mm_+z_1.5"]["per_trial"]["rpm"]) == 2


def test_a_card_without_an_evaluation_table_is_refused(tmp_path):
    shutil.copytree(ROOT / "policies" / "proprio_ppo", tmp_path / "p")
    (tmp_path / "p" / "README.md").write_text("# a card\n\nno table\n")
    with pytest.raises(ValueError, match="README.md: no '## Evaluation'"):
        refresh_evaluation(tmp_path / "p", EvalProtocol(trials=1, seconds=0.5), tmp_path / "evals")
