"""The general task's physics: cube sizes per env, a reset that clears the cube, finger contacts,
pushes, latency and commands that change mid-episode."""

import dataclasses

import mujoco
import numpy as np
import pytest

from orca_lerobot import hand as H
from orca_lerobot.command import CommandShaper
from orca_lerobot.sim import task as T
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.model import CUBE_DENSITY, DECIMATION, ModelConfig, build_model, check_cube_size

NO_DR = dataclasses.replace(SimConfig(), randomization=dataclasses.replace(SimConfig().randomization, enabled=False))


def _batch(**kw) -> CubeRotationBatch:
    return CubeRotationBatch(dataclasses.replace(NO_DR, nthread=1, **kw))


def test_cube_sizes_are_drawn_per_env_with_their_mass_target_and_collision_size():
    b = _batch(num_envs=6, cube_size_range_mm=(45.0, 65.0), seed=3)
    size = b.cube_size_mm
    assert np.all((size >= 45) & (size <= 65)) and np.ptp(size) > 5
    cube = b.model.geom("cube").id
    half = b.batch.expanded("geom_size")[:, cube, 0]
    np.testing.assert_allclose(half, size / 2000.0)
    mass = b.batch.expanded("body_mass")[:, b.model.body("cube").id]
    np.testing.assert_allclose(mass, CUBE_DENSITY * (size / 1000.0) ** 3)
    # p* holds each env's cube resting on the palm, and the cube starts there
    np.testing.assert_allclose(b.target[:, 2], b.palm_top + size / 2000.0 + 0.001)
    obs = b.observations()
    np.testing.assert_allclose(obs["observation.goal"][:, 3:], b.target)
    for _ in range(20):  # 1 s holding the reset pose: every cube stays on the palm at its size
        _, _, _, _, info = b.step(b.applied)
        assert not info["drop"].any()
    z = b.qpos[:, b.cube_q.start + 2]
    np.testing.assert_allclose(z - b.palm_top, size / 2000.0, atol=0.004)


def test_every_reset_starts_with_the_fingers_clear_of_the_cube():
    """The 55 mm pre-grasp put a 65 mm cube inside the fingers and the thumb base; the reset pose
    and placement now clear every finger link for each size."""
    for size in (45.0, 55.0, 65.0, 70.0):
        b = _batch(num_envs=4, cube_size_mm=size, seed=1)
        m, d = b.batch.get_model(0), b.batch.get_data(0)
        for env in range(4):
            m, d = b.batch.get_model(env), b.batch.get_data(env)
            mujoco.mj_forward(m, d)
            cube, palm = m.geom("cube").id, {m.body("right_palm").id, m.body("right_tower").id}
            gap = min(
                mujoco.mj_geomDistance(m, d, g, cube, 0.05, np.zeros(6))
                for g in range(m.ngeom)
                if g != cube and m.geom_bodyid[g] not in palm
            )
            assert gap > 0.0, (size, env, gap)


def _closest_approach(m: mujoco.MjModel, d: mujoco.MjData, target: np.ndarray, pairs: list) -> float:
    """Drive the hand from its home pose to ``target`` through the hand's command path for 2 s; the
    smallest distance (m, negative inside) any geom pair of ``pairs`` reaches on the way."""
    shaper = CommandShaper(0.8, 0.3, True)
    shaper.reset(T.TaskConfig().home_pose())
    worst = np.inf
    for _ in range(40):
        d.ctrl[:] = shaper(target)
        for _ in range(DECIMATION):
            mujoco.mj_step(m, d)
        worst = min(worst, *(mujoco.mj_geomDistance(m, d, g1, g2, 0.05, np.zeros(6)) for g1, g2 in pairs))
    return worst


def test_fingers_collide_with_each_other_and_the_home_pose_is_free():
    m = build_model(ModelConfig(cube_size_mm=None))
    assert m.npair > 30
    d = mujoco.MjData(m)
    jq = [m.jnt_qposadr[m.joint(n).id] for n in H.JOINT_NAMES]
    d.qpos[jq] = T.TaskConfig().home_pose()
    mujoco.mj_forward(m, d)
    gaps = [mujoco.mj_geomDistance(m, d, m.pair_geom1[i], m.pair_geom2[i], 0.05, np.zeros(6)) for i in range(m.npair)]
    assert min(gaps) > 0.0  # the thumb no longer sits inside the index finger
    # drive the thumb across the index finger through the hand's command path: the contact stops it
    target = T.TaskConfig().home_pose()
    target[H.joint_index("thumb_abd")] = H.ROM_HIGH[H.joint_index("thumb_abd")]
    target[H.joint_index("index_mcp")] = np.deg2rad(80)
    worst = _closest_approach(m, d, target, list(zip(m.pair_geom1, m.pair_geom2, strict=True)))
    margin = ModelConfig().hand_contact_margin
    assert -0.002 < worst < margin + 0.0005  # they meet (within the contact margin), < 2 mm inside


def test_a_finger_first_link_stops_at_its_neighbour():
    """Middle and ring abducted together with the ring curled: the middle's first link (mp) lies
    4.5 mm inside the ring's pp without the mp pairs; with them it stops at the contact margin."""
    m = build_model(ModelConfig(cube_size_mm=None))
    d = mujoco.MjData(m)
    home = T.TaskConfig().home_pose()
    d.qpos[[m.jnt_qposadr[m.joint(n).id] for n in H.JOINT_NAMES]] = home
    mujoco.mj_forward(m, d)
    target = home.copy()
    for joint, deg in (("middle_abd", -37), ("ring_abd", -37), ("ring_mcp", 90)):
        target[H.joint_index(joint)] = np.deg2rad(deg)
    links = [("right_middle_mp", f"right_ring_{b}") for b in ("mp", "pp", "ip")]
    links += [(f"right_middle_{b}", "right_ring_mp") for b in ("pp", "ip")]
    body = {m.body(i).name: i for i in range(m.nbody)}
    pairs = [
        (g1, g2)
        for b1, b2 in links
        for g1 in np.flatnonzero(m.geom_bodyid == body[b1])
        for g2 in np.flatnonzero(m.geom_bodyid == body[b2])
    ]
    assert _closest_approach(m, d, target, pairs) > -0.002


def test_cube_size_outside_the_range_is_refused():
    with pytest.raises(ValueError, match="40-70 mm"):
        check_cube_size(80)
    build_model(ModelConfig(cube_size_mm=62.5))  # any size inside is built


def test_pushes_change_the_cube_velocity_within_their_bounds():
    push = T.PushConfig(prob=0.5, linear=0.05, angular=0.5)
    b = _batch(num_envs=16, seed=4, task=T.TaskConfig(push=push))
    before = b.qvel[:, b.cube_d].copy()
    b._push()
    dv = b.qvel[:, b.cube_d] - before
    hit = np.abs(dv).sum(-1) > 0
    assert 2 <= hit.sum() <= 14  # about half the envs
    assert np.all(np.abs(dv[:, :3]) <= 0.05) and np.all(np.abs(dv[:, 3:]) <= 0.5)
    assert np.abs(dv[hit, 3:]).max() > 0.1
    quiet = _batch(num_envs=16, seed=4)
    before = quiet.qvel.copy()
    quiet._push()
    np.testing.assert_array_equal(quiet.qvel, before)  # off by default


def test_latency_delivers_the_previous_reading():
    late = _batch(num_envs=8, seed=5, task=T.TaskConfig(latency_steps=1))
    assert 0 < late.latency.sum() < 8  # drawn per episode: some envs late, some not
    readings = []
    rng = np.random.default_rng(0)
    for _ in range(3):
        noisy = np.clip(H.joint_to_action(late.applied) + rng.normal(0, 0.3, (8, 17)), -1, 1)
        obs, *_ = late.step(H.action_to_joint(noisy))
        readings.append((obs["observation.joint_pos"].copy(), late.history[0]["joint_pos"].copy()))
    (_, fresh1), (seen2, _) = readings[0], readings[1]
    on = late.latency > 0
    np.testing.assert_array_equal(seen2[on], fresh1[on])
    assert not np.allclose(seen2[~on], fresh1[~on])
    with pytest.raises(ValueError, match="latency"):
        T.TaskConfig(latency_steps=1, latency_min=2)
    two = _batch(num_envs=2, seed=5, task=T.TaskConfig(latency_steps=2, latency_min=2))
    fresh = []
    for _ in range(3):
        obs, *_ = two.step(two.applied)
        fresh.append(two.history[0]["joint_pos"].copy())
    np.testing.assert_array_equal(obs["observation.joint_pos"], fresh[0])


def test_a_command_can_change_once_mid_episode():
    cmd = T.CommandConfig(resample_prob=1.0)
    b = _batch(num_envs=4, seed=6, cube_size_mm=None, task=T.TaskConfig(command=cmd, episode_seconds=4.0))
    first = b.speed.copy()
    assert np.all((b.resample_step >= 20) & (b.resample_step < 60))
    for _ in range(60):
        b.step(b.applied)
    assert np.all(b.speed != first)


def test_interpenetration_check_sees_fingers_inside_each_other():
    from orca_lerobot.sim.interpenetration import checked_pairs, deepest_overlap

    m = build_model(ModelConfig(cube_size_mm=None))
    pairs = checked_pairs(m)
    names = {(m.geom(a).name, m.geom(b).name) for a, b in pairs}
    assert ("right_thumb_dp_col0", "right_index_ip_col0") in names
    assert not any("tower" in a or "tower" in b for a, b in names)  # a loose hull, left out
    d = mujoco.MjData(m)
    assert deepest_overlap(m, d, pairs)[0] == 0.0  # the zero pose is free by construction of the set
    jq = [m.jnt_qposadr[m.joint(n).id] for n in H.JOINT_NAMES]
    d.qpos[jq] = T.TaskConfig().home_pose()
    d.qpos[m.jnt_qposadr[m.joint("thumb_abd").id]] = np.deg2rad(14)  # the first teacher's home
    depth, k = deepest_overlap(m, d, pairs)
    assert depth > 0.005 and "thumb" in m.geom(pairs[k][0]).name


def test_drive_torque_script_sees_the_palm_carry_the_cube_and_resist_its_spin():
    import importlib.util
    from pathlib import Path

    from orca_lerobot.sim.model import palm_top

    path = Path(__file__).resolve().parents[1] / "scripts" / "measure_drive_torque.py"
    spec = importlib.util.spec_from_file_location("measure_drive_torque", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    m = build_model(ModelConfig())
    d, owner = mujoco.MjData(m), script.owners(m)
    qpos, qvel = m.jnt_qposadr[m.joint("cube").id], m.jnt_dofadr[m.joint("cube").id]
    d.qpos[qpos : qpos + 3] = [-0.01, 0.0, palm_top(m) + 0.0285]
    for _ in range(500):  # settles on the palm
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    force, torque = script.cube_wrench_by_owner(m, d, owner)["palm"]
    weight = m.body_mass[m.body("cube").id] * -m.opt.gravity[2]
    np.testing.assert_allclose(force, [0.0, 0.0, weight], atol=0.02 * weight)
    d.qvel[qvel + 5] = 3.0  # spun about +z: the palm's friction turns it back
    mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    assert script.cube_wrench_by_owner(m, d, owner)["palm"][1][2] < -1e-3
