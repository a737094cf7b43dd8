"""Joint-sensor statistics, and the motor estimate's load-dependent error."""

import dataclasses

import numpy as np
import pytest

from orca_lerobot import hand
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.sensors import JointSensorConfig, JointSensors, quantize


def test_joint_sensor_statistics():
    cfg = JointSensorConfig()
    n, dt = 4000, 0.05
    rngs = [np.random.default_rng(i) for i in range(n)]
    s = JointSensors(cfg, n, dt)
    q = np.full((n, hand.NUM_JOINTS), 0.3)
    s.reset(np.arange(n), rngs, q)
    pos, vel = s.read(q, rngs)
    sensed = hand.SENSED_MASK
    assert np.isnan(pos[:, ~sensed]).all() and np.isnan(vel[:, ~sensed]).all()  # the wrist is not sensed
    err = pos[:, sensed] - 0.3
    step = 2 * np.pi / 4096
    assert np.allclose(pos[:, sensed] / step, np.round(pos[:, sensed] / step))  # 12-bit readings
    expected = np.hypot(cfg.bias_std, cfg.noise_std)
    assert err.std() == pytest.approx(expected, rel=0.05)
    assert np.abs(s.bias[:, sensed].std() - cfg.bias_std) < 0.05 * cfg.bias_std
    # the bias is fixed within an episode: successive readings differ by noise only
    pos2, vel2 = s.read(q, rngs)
    d = pos2[:, sensed] - pos[:, sensed]
    assert d.std() == pytest.approx(np.sqrt(2) * cfg.noise_std, rel=0.1)
    # velocity is the difference of readings at the control rate, plus its own noise
    assert np.allclose(vel2[:, sensed].mean(), 0.0, atol=0.01)
    assert vel2[:, sensed].std() == pytest.approx(np.hypot(d.std() / dt, cfg.vel_noise_std), rel=0.1)


def test_quantize():
    step = 2 * np.pi / 4096
    assert quantize(np.array([0.4 * step, 0.6 * step]), 12).tolist() == [0.0, step]


def _grasp_errors(cube):
    """Fingers closing on the cube (held in place: 5 kg) or on nothing: errors at the finger joints.
    "Nothing" leaves the hand-hand contacts out too: flexed hard, fingertips press into the palm."""
    cfg = SimConfig(num_envs=16, nthread=1, cube_size_mm=cube, seed=3, hand_contacts=cube is not None)
    env = CubeRotationBatch(
        dataclasses.replace(cfg, randomization=dataclasses.replace(cfg.randomization, enabled=False))
    )
    if cube is not None:
        env.batch.expand("body_mass")[:, env.model.body("cube").id] = 5.0
        env.batch.set_const()
    action = env.shaper.prev_action.copy()  # the reset pose's targets (rad)
    fingers = [hand.joint_index(f"{f}_{g}") for f in ("index", "middle", "ring") for g in ("mcp", "pip")]
    action[:, fingers] = hand.ROM_HIGH[fingers]  # flex fully: blocked by the cube, free without one
    motor, joint = [], []
    for t in range(40):
        obs, *_ = env.step(action)
        if t >= 20:
            clean = obs["observation.privileged.joint_pos"][:, fingers]
            motor.append(np.abs(obs["observation.motor_pos"][:, fingers] - clean).mean())
            joint.append(np.abs(obs["observation.joint_pos"][:, fingers] - clean).mean())
    return np.mean(motor), np.mean(joint)


def test_motor_estimate_error_grows_with_load_joint_sensor_does_not():
    motor_free, joint_free = _grasp_errors(None)
    motor_65, joint_65 = _grasp_errors(65)
    assert motor_65 > 1.5 * motor_free, (motor_free, motor_65)
    assert joint_65 == pytest.approx(joint_free, rel=0.15), (joint_free, joint_65)
