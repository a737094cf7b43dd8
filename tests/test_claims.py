"""The claims table: the paper's direction, Bonferroni over the rows that ran, honest verdicts."""

import zlib
from pathlib import Path

import numpy as np

from orca_lerobot.eval.claims import claims_table, comparisons, markdown
from orca_lerobot.protocol import EvalProtocol

RATES = {"pt_joint": 12.0, "proprio_ppo": 4.0, "extero_ppo": 11.9}


def fake_cell(policy_dir: Path, protocol: EvalProtocol) -> dict:
    """Per-trial RPM around a policy's rate, drawn from the cell's seed and condition."""
    name = policy_dir.name
    rng = np.random.default_rng(zlib.crc32(f"{name}/{protocol.condition}/{protocol.world}".encode()))
    rpm = rng.normal(RATES[name], 1.0, protocol.trials)
    return {"per_trial": {"rpm": rpm.tolist(), "dc": [0.0] * protocol.trials, "dfsr": [None] * protocol.trials}}


def test_claim_1_agrees_where_the_gap_is_real_and_is_inconclusive_where_it_is_not():
    policies = {k: Path(k) for k in RATES}
    rows = claims_table(policies, EvalProtocol(trials=8), run=fake_cell)
    assert [r["worse"] for r in rows] == ["proprio_ppo", "extero_ppo"]  # only the pairs that exist
    by = {r["worse"]: r for r in rows}
    assert by["proprio_ppo"]["verdict"] == "agrees" and by["proprio_ppo"]["effect_r"] > 0.9
    assert by["extero_ppo"]["verdict"] == "inconclusive"
    assert by["proprio_ppo"]["p_bonferroni"] == min(1.0, 2 * by["proprio_ppo"]["p"])
    assert len(by["proprio_ppo"]["cells"]) == 8  # 7 conditions and the proxy
    assert "| 1 | PT-Joint rotates faster than Proprio-PPO |" in markdown(rows)


def test_every_claim_of_the_paper_that_compares_policies_is_in_the_table():
    claims = {c.claim for c in comparisons()}
    assert claims == {1, 2, 3, 5}
    assert any(c.metric == "dc" and not c.higher_is_better for c in comparisons())
