"""The reality proxy: orca_sim's mesh hand, angles in the training model's convention, its own
mismatches, and a world the training model is not."""

import dataclasses

import mujoco
import numpy as np
import pytest

from orca_lerobot import hand as H
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.model import ActuatorConfig, ModelConfig, build_model
from orca_lerobot.sim.proxy import PROXY, build_proxy_model


@pytest.fixture(scope="module")
def proxy():
    return build_proxy_model(55)


def test_the_proxy_uses_the_training_models_joint_angles(proxy):
    ours = build_model(ModelConfig(cube_size_mm=55))
    for j in H.JOINTS:
        assert proxy.joint(j.name).id >= 0 and proxy.actuator(j.name).id >= 0
    assert [proxy.actuator(i).name for i in range(proxy.nu)] == list(H.JOINT_NAMES)
    # the same angles put the fingertips where the training model puts them (same kinematics)
    q = H.clamp_to_rom(np.random.default_rng(0).uniform(H.ROM_LOW, H.ROM_HIGH))
    tips = []
    for m in (ours, proxy):
        d = mujoco.MjData(m)
        d.qpos[[m.jnt_qposadr[m.joint(n).id] for n in H.JOINT_NAMES]] = q
        mujoco.mj_kinematics(m, d)
        tips.append(np.array([d.site_xpos[m.site(f"{f}_tip").id] for f in H.FINGERS]))
    np.testing.assert_allclose(tips[0], tips[1], atol=1e-6)


def test_the_proxy_has_mesh_collisions_and_its_mismatches(proxy):
    assert any(proxy.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and proxy.geom_contype[g] for g in range(proxy.ngeom))
    kp = proxy.actuator_gainprm[proxy.actuator("index_mcp").id, 0]
    assert kp == pytest.approx(ActuatorConfig().kp * PROXY.kp_scale)


def test_a_proxy_episode_runs_with_readings_one_step_late():
    cfg = dataclasses.replace(SimConfig(num_envs=2, nthread=1, world="proxy"))
    b = CubeRotationBatch(cfg)
    assert np.all(b.latency == PROXY.latency_steps)
    for _ in range(10):
        obs, _, _, _, info = b.step(b.applied)
    assert np.isfinite(obs["observation.joint_pos"]).all() and not info["drop"].any()
    with pytest.raises(ValueError, match="world"):
        CubeRotationBatch(dataclasses.replace(cfg, world="real"))
