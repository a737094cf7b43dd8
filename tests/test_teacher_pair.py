"""The general teacher as a pair of direction specialists behind one loader."""

import json

import numpy as np
import pytest
import torch

from orca_lerobot.eval.evaluate import evaluate_policy
from orca_lerobot.protocol import EvalProtocol
from orca_lerobot.rollout.load import PolicyLoadError, load_policy
from orca_lerobot.rollout.pair_policy import DirectionPairPolicy, export_pair
from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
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


def test_a_large_cube_member_takes_its_sign_from_its_floor_up(pair, tmp_path):
    from orca_lerobot.constants import goal_command, target_position

    _, pos, neg = pair
    big = export_random_actor(tmp_path / "big_src", seed=3)
    path = export_pair(pos, neg, tmp_path / "teacher", {}, large={"pos_large": (big, 60.0)})
    policy = load_policy(path)
    goals = goal_command(np.array([1.5, 1.5, 1.5, -1.5, 0.5]), target_position(np.array([55, 59.9, 60, 65, 70])))
    assert list(policy.route(goals)) == ["pos", "pos", "pos_large", "neg", "pos_large"]
    env = OrcaVecEnv(SimConfig(num_envs=2, nthread=1, cube_size_mm=65))
    env.sim.speed[:] = [1.0, -1.0]
    env.refresh()
    groups, raw = env.get_observations(), env.raw
    a = policy.act(groups, raw)
    np.testing.assert_allclose(a[0], RslRlPolicy.from_dir(big).act(groups)[0])
    np.testing.assert_allclose(a[1], RslRlPolicy.from_dir(neg).act(groups)[1])
    with pytest.raises(ValueError, match="pos_ or neg_"):
        export_pair(pos, neg, tmp_path / "bad", {}, large={"up_large": (big, 60.0)})
    members = {
        name: RslRlPolicy.from_dir(src) for name, src in (("pos", pos), ("neg", neg), ("pos_a", big), ("pos_b", big))
    }
    cfg = json.loads((path / "config.json").read_text())
    (path / "config.json").write_text(json.dumps({**cfg, "members": {**cfg["members"], "pos_large": 2.0}}))
    with pytest.raises(PolicyLoadError, match="sign is 1.0"):
        load_policy(path)
    with pytest.raises(ValueError, match="the same floor and ceiling"):
        DirectionPairPolicy(
            members, signs={"pos": 1.0, "neg": -1.0, "pos_a": 1.0, "pos_b": 1.0}, min_cube_mm={"pos_a": 60, "pos_b": 60}
        )


def test_a_slow_member_takes_its_sign_up_to_its_ceiling_below_the_large_cubes(pair, tmp_path):
    from orca_lerobot.constants import goal_command, target_position

    _, pos, neg = pair
    big = export_random_actor(tmp_path / "big_src", seed=3)
    slow = export_random_actor(tmp_path / "slow_src", seed=4)
    slow_pos = export_random_actor(tmp_path / "slow_pos_src", seed=5)
    slower = {"neg_slow": (slow, 1.25, 0.0), "pos_slow": (slow_pos, 1.25, 50.0)}  # +z: from 50 mm only
    path = export_pair(pos, neg, tmp_path / "teacher", {}, large={"pos_63mm": (big, 63.0)}, slow=slower)
    policy = load_policy(path)
    speeds = np.array([-0.5, -1.25, -1.26, -1.5, 0.5, -0.5, 0.5, 1.0, 1.5, 1.0])
    goals = goal_command(speeds, target_position(np.array([55, 55, 55, 55, 65, 65, 45, 55, 55, 60])))
    routed = ["neg_slow", "neg_slow", "neg", "neg", "pos_63mm", "neg_slow", "pos", "pos_slow", "pos", "pos_slow"]
    assert list(policy.route(goals)) == routed
    cfg = json.loads((path / "config.json").read_text())
    assert cfg["max_speed"] == {"neg_slow": 1.25, "pos_slow": 1.25}
    assert cfg["min_cube_mm"] == {"pos_63mm": 63.0, "pos_slow": 50.0}
    members = {name: RslRlPolicy.from_dir(src) for name, src in (("pos", pos), ("neg", neg), ("neg_slow", slow))}
    with pytest.raises(ValueError, match="every cube and speed"):
        DirectionPairPolicy(
            members, signs={"pos": 1.0, "neg": -1.0, "neg_slow": -1.0}, max_speed={"neg": 1.25, "neg_slow": 1.25}
        )
