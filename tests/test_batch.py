"""The batched task: N envs equal N single envs, randomization in range, a stability soak."""

import dataclasses

import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from orca_lerobot import hand
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.gym_env import OrcaCubeRotationEnv
from orca_lerobot.sim.model import combined_friction
from orca_lerobot.sim.randomize import RandomizationConfig


def test_batch_of_8_equals_8_single_envs_with_the_same_seeds():
    cfg = SimConfig(num_envs=8, nthread=2, seed=100)
    batch = CubeRotationBatch(cfg)
    singles = [CubeRotationBatch(dataclasses.replace(cfg, num_envs=1, nthread=1), seeds=[100 + i]) for i in range(8)]
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(hand.ROM_LOW, hand.ROM_HIGH, (8, hand.NUM_JOINTS))  # joint targets (rad)
        ob, rb, tb, _, _ = batch.step(a)
        for i, s in enumerate(singles):
            os_, rs, ts, _, _ = s.step(a[i : i + 1])
            for k in ("teacher", "critic", "observation.joint_pos", "observation.motor_pos", "observation.joint_vel"):
                np.testing.assert_array_equal(ob[k][i], os_[k][0], err_msg=k)
            assert rb[i] == pytest.approx(rs[0], rel=1e-12) and tb[i] == ts[0]  # numpy sums in another order


def test_randomization_stays_inside_its_ranges():
    cfg = SimConfig(num_envs=64, nthread=1, seed=5)
    env = CubeRotationBatch(cfg)
    r, c = env.randomizer, cfg.randomization
    p = r.params
    for key in (
        "hand_friction_scale",
        "link_mass_scale",
        "kp_scale",
        "damping_scale",
        "cube_friction",
        "cube_mass_scale",
    ):
        lo, hi = getattr(c, key)
        assert (p[key] >= lo).all() and (p[key] <= hi).all(), key
        assert np.ptp(p[key]) > 0.3 * (hi - lo), f"{key} barely varies"
    # the values reach the simulations
    cube = env.model.body("cube").id
    masses = env.batch.expanded("body_mass")[:, cube]
    assert np.allclose(masses, env.model.body_mass[cube] * p["cube_mass_scale"])
    kp = env.batch.expanded("actuator_gainprm")[:, :, 0]
    assert np.allclose(kp, env.model.actuator_gainprm[:, 0] * p["kp_scale"])
    contact_mu = combined_friction(p["cube_friction"], p["hand_friction_scale"])
    assert np.allclose(env.batch.expanded("geom_friction")[:, env.model.geom("cube").id, 0], contact_mu)


def test_a_slippery_cube_makes_a_slippery_contact():
    """MuJoCo's default combine is the maximum: a 0.3 cube on a 0.8 hand touched at 0.8. The
    contact must now carry the average of the two materials, below the hand's own friction."""
    rand = RandomizationConfig(cube_friction=(0.3, 0.3), hand_friction_scale=(0.8, 0.8))
    env = CubeRotationBatch(SimConfig(num_envs=2, nthread=1, randomization=rand))
    for _ in range(10):
        env.step(np.tile(env.home, (2, 1)))
    m, d = env.batch.get_model(0), env.batch.get_data(0)
    mujoco.mj_forward(m, d)
    cube = m.geom("cube").id
    mus = [d.contact.friction[i][0] for i in range(d.ncon) if cube in (d.contact.geom1[i], d.contact.geom2[i])]
    assert mus and np.allclose(mus, 0.55)


def test_soak_random_actions_no_warning_no_nan_no_tunnelling():
    cfg = SimConfig(num_envs=32, nthread=2, seed=7)
    env = CubeRotationBatch(cfg)
    rng = np.random.default_rng(1)
    episodes = 0
    a = rng.uniform(-1, 1, (32, hand.NUM_JOINTS))
    for _t in range(400):
        a = np.clip(a + rng.normal(0, 0.5, a.shape), -1, 1)  # random, with some persistence
        obs, r, term, trunc, info = env.step(hand.action_to_joint(a))
        episodes += int(term.sum() + trunc.sum())
        assert np.isfinite(obs["teacher"]).all() and np.isfinite(r).all()
        pos = env.qpos[:, env.cube_q.start : env.cube_q.start + 3]
        over_palm = (np.abs(pos[:, 0] + 0.01) < 0.03) & (np.abs(pos[:, 1]) < 0.04)
        # the cube's centre never goes below the palm surface while above the palm
        assert (pos[over_palm, 2] > env.palm_top).all()
    assert episodes >= 5
    assert int(np.asarray(env.batch.warning).sum()) == 0


def test_gym_env_is_n1_of_the_batch():
    env = OrcaCubeRotationEnv(SimConfig(nthread=1))
    obs, _ = env.reset(seed=3)
    assert set(obs) == {"joint_pos", "joint_vel", "motor_pos", "motor_vel", "prev_action", "prev_command", "goal"}
    assert env.observation_space.contains(obs)
    batch = CubeRotationBatch(dataclasses.replace(SimConfig(nthread=1, num_envs=1, auto_reset=False)), seeds=[3])
    rng = np.random.default_rng(0)
    for _ in range(10):
        a = rng.uniform(hand.ROM_LOW, hand.ROM_HIGH)
        o, r, term, trunc, info = env.step(a)
        ob, rb, *_ = batch.step(a[None])
        assert r == pytest.approx(rb[0])
        np.testing.assert_allclose(o["joint_pos"], ob["observation.joint_pos"][0].astype(np.float32))
    assert "is_success" in info and set(info["metrics"]) == {"rpm", "ra", "dfsr", "dc", "omega_z"}
    with pytest.raises(RuntimeError, match="reset"):
        OrcaCubeRotationEnv().step(np.zeros(17))
    check_env(OrcaCubeRotationEnv(SimConfig(nthread=1)), skip_render_check=True)
