"""The MjSpec-built hand: fidelity to orca_sim, ROMs, masses, strength and stability."""

import importlib.util
from pathlib import Path

import mujoco
import numpy as np
import pytest

from orca_lerobot import hand
from orca_lerobot.sim.model import (
    CUBE_SIZES_MM,
    ModelConfig,
    build_model,
    cube_mass,
    joint_qpos_addr,
    palm_top,
)
from orca_lerobot.sim.orca_v1_geometry import FINGERTIPS


def test_fingertips_within_5mm_of_orca_sim_over_100_random_poses():
    pytest.importorskip("orca_sim")
    scene = Path(importlib.util.find_spec("orca_sim").origin).parent / "scene_right.xml"
    ref = mujoco.MjModel.from_xml_path(str(scene))
    ref_d = mujoco.MjData(ref)
    ours = build_model(ModelConfig(cube_size_mm=None))
    d = mujoco.MjData(ours)
    ref_adr = [ref.jnt_qposadr[ref.joint(j.mjcf_name).id] for j in hand.JOINTS]
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(100):
        q = rng.uniform(hand.ROM_LOW, hand.ROM_HIGH)
        d.qpos[joint_qpos_addr(ours)] = q
        ref_d.qpos[ref_adr] = hand.to_mjcf(q)
        mujoco.mj_kinematics(ours, d)
        mujoco.mj_kinematics(ref, ref_d)
        # compare in each model's tower frame: the mount (palm up) is ours alone
        t_o, t_r = ours.body("right_tower").id, ref.body("right_tower").id
        for finger, tip in FINGERTIPS.items():
            p_o = d.xmat[t_o].reshape(3, 3).T @ (d.site(f"{finger}_tip").xpos - d.xpos[t_o])
            b = ref.body(tip["body"]).id
            world = ref_d.xpos[b] + ref_d.xmat[b].reshape(3, 3) @ np.array(tip["pos"])
            p_r = ref_d.xmat[t_r].reshape(3, 3).T @ (world - ref_d.xpos[t_r])
            worst = max(worst, float(np.linalg.norm(p_o - p_r)))
    assert worst < 0.005, f"worst fingertip error {1000 * worst:.2f} mm"


def test_joint_ranges_and_actuators_are_the_roms():
    m = build_model(ModelConfig(cube_size_mm=None))
    for j in hand.JOINTS:
        assert np.allclose(m.jnt_range[m.joint(j.name).id], j.rom)
        assert np.allclose(m.actuator_ctrlrange[m.actuator(j.name).id], j.rom)
    assert m.opt.timestep == pytest.approx(1 / 120)


@pytest.mark.parametrize("size", CUBE_SIZES_MM)
def test_cube_size_and_mass(size):
    m = build_model(ModelConfig(cube_size_mm=size))
    assert np.allclose(m.geom_size[m.geom("cube").id], size / 2000)
    assert m.body_mass[m.body("cube").id] == pytest.approx(cube_mass(size))
    assert 0.04 < cube_mass(size) < 0.15  # a printed or wooden cube, 46 g to 137 g


def test_no_cube_model_has_no_free_body():
    m = build_model(ModelConfig(cube_size_mm=None))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "cube") == -1
    assert m.nq == hand.NUM_JOINTS


def test_fingers_carry_a_heavy_65mm_cube_against_gravity():
    """A 1.5x-mass 65 mm cube dropped on the extended fingers: the MCP actuators hold them level."""
    m = build_model(ModelConfig(cube_size_mm=65))
    m.body_mass[m.body("cube").id] *= 1.5
    d = mujoco.MjData(m)
    q = np.zeros(hand.NUM_JOINTS)
    q[hand.joint_index("thumb_mcp")] = np.deg2rad(-40)  # thumb out of the way
    jq = joint_qpos_addr(m)
    d.qpos[jq] = q
    d.ctrl[:] = q
    adr = m.jnt_qposadr[m.joint("cube").id]
    d.qpos[adr : adr + 3] = [0.09, 0.0, 0.075]  # above the middle phalanges
    mcp = hand.group_indices("mcp")[:4]
    sag = []
    for _ in range(180):  # 1.5 s
        mujoco.mj_step(m, d)
        sag.append(np.abs(d.qpos[jq][mcp] - q[mcp]).max())
    assert d.qpos[adr + 2] > palm_top(m) - 0.02, "the cube fell through the fingers"
    assert max(sag) > np.deg2rad(0.5), "the cube never loaded the fingers"
    assert max(sag) < np.deg2rad(10), f"an MCP sagged {np.rad2deg(max(sag)):.1f} deg under the cube"


def test_the_goals_palm_height_is_the_models():
    """The robots take p* from constants.PALM_TOP_Z; it must be the training model's palm surface."""
    from orca_lerobot.constants import PALM_TOP_Z, target_position

    for size in (None, 45, 65):
        assert palm_top(build_model(ModelConfig(cube_size_mm=size))) == pytest.approx(PALM_TOP_Z, abs=1e-9)
    assert target_position(55)[2] == pytest.approx(PALM_TOP_Z + 0.0275 + 0.001)
