"""The general teacher as a pair of direction specialists behind one loader."""

import json

import numpy as np
import pytest
import torch

from orca_lerobot.eval.evaluate import evaluate_policy
from orca_lerobot.protocol import EvalProtocol
from orca_lerobot.rollout.load import PolicyLoadError, load_policy
from orca_lerobot.rollout.rsl_rl_policy import DirectionPairPolicy, RslRlPolicy, export_pair
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.teacher.policy import export_random_actor


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    root = tmp_path_factory.mktemp("pair")
    pos = export_random_actor(root / "pos_src", seed=1)
    neg = export_random_actor(root / "neg_src", seed=2)
    return export_pair(pos, neg, root / "teacher", {"note": "test"}), pos, neg


def test_each_env_gets_the_specialist_of_its_commands_sign(pair):
    path, pos, neg = pair
    policy = load_policy(path)
    assert isinstance(policy, DirectionPairPolicy) and policy.actor == "teacher"
    env = OrcaVecEnv(SimConfig(num_envs=4, nthread=1))
    env.sim.speed[:] = [1.0, -1.0, -0.5, 1.5]
    env.refresh()  # the goal now carries these commands
    groups, raw = env.get_observations(), env.raw
    a = policy.act(groups, raw)
    a_pos, a_neg = RslRlPolicy.from_dir(pos).act(groups), RslRlPolicy.from_dir(neg).act(groups)
    np.testing.assert_allclose(a[[0, 3]], a_pos[[0, 3]])
    np.testing.assert_allclose(a[[1, 2]], a_neg[[1, 2]])
    assert not np.allclose(a_pos, a_neg)


def test_a_pair_evaluates_in_both_directions(pair):
    path, _, _ = pair
    torch.manual_seed(0)
    for speed in (1.5, -1.5):
        protocol = EvalProtocol(
            trials=2, seconds=1.0, seed=123, speed=abs(speed), direction="+z" if speed > 0 else "-z"
        )
        r = evaluate_policy(path, protocol, progress=False)
        assert len(r["per_trial"]["rpm"]) == 2


def test_a_damaged_member_is_named(pair, tmp_path):
    path, pos, neg = pair
    bad = export_pair(pos, neg, tmp_path / "teacher", {})
    (bad / "neg" / "model.safetensors").write_bytes(b"not a tensor file")
    with pytest.raises(PolicyLoadError, match="neg/model.safetensors"):
        load_policy(bad)
    cfg = json.loads((bad / "config.json").read_text())
    assert cfg["members"] == {"pos": 1.0, "neg": -1.0}
