"""One command path: the batch, the gym env and the twin turn one action sequence into the same
joint commands, through the hand's CommandShaper (EMA, rate limit, wrist lock)."""

import numpy as np
import pytest

from orca_lerobot import hand as H
from orca_lerobot.command import CommandShaper
from orca_lerobot.robots import features
from orca_lerobot.robots.orca_twin import OrcaTwin, OrcaTwinConfig
from orca_lerobot.sim import task as T
from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.sim.gym_env import OrcaCubeRotationEnv

SEED = 7


def _targets(n: int = 12) -> np.ndarray:
    return H.action_to_joint(np.random.default_rng(0).uniform(-1, 1, (n, H.NUM_JOINTS)))


def test_batch_gym_env_and_twin_send_identical_commands(tmp_path):
    twin = OrcaTwin(OrcaTwinConfig(id="t", calibration_dir=tmp_path, seed=SEED, goal_speed=1.5, max_step_rad=0.3))
    twin.connect()
    task = T.TaskConfig(max_step_rad=0.3, command=T.CommandConfig(fixed_speed=1.5))
    cfg = SimConfig(num_envs=1, nthread=1, seed=SEED, trial_mode=True, auto_reset=False, task=task)
    batch = CubeRotationBatch(cfg, seeds=[SEED])
    env = OrcaCubeRotationEnv(cfg)
    env.reset(seed=SEED)
    batch.reset_all()  # the twin's connect starts a new episode once more; so do the others
    env.reset()
    shaper = CommandShaper(task.ema_alpha, 0.3, True)
    shaper.reset(batch.applied[0])
    np.testing.assert_array_equal(twin.batch.applied[0], batch.applied[0])
    np.testing.assert_array_equal(env.batch.applied[0], batch.applied[0])
    for q in _targets():
        sent = features.action_to_vector(twin.send_action(features.vector_to_action(q)))
        batch.step(q[None])
        env.step(q)
        expected = shaper(q)
        np.testing.assert_allclose(batch.applied[0], expected, atol=1e-12)
        np.testing.assert_allclose(env.batch.applied[0], expected, atol=1e-12)
        np.testing.assert_allclose(sent, expected, atol=1e-12)
    twin.disconnect()


def test_the_rate_limit_binds_in_the_sim_as_on_the_hand():
    task = T.TaskConfig(max_step_rad=0.3)
    batch = CubeRotationBatch(SimConfig(num_envs=2, nthread=1, task=task))
    before = batch.applied.copy()
    far = np.where(before < 0.5 * (H.ROM_LOW + H.ROM_HIGH), H.ROM_HIGH, H.ROM_LOW)
    batch.step(far)
    moved = np.abs(batch.applied - before)
    assert moved.max() == pytest.approx(0.3)
    assert np.all(batch.applied[:, H.WRIST_INDEX] == 0.0)
    free = CubeRotationBatch(SimConfig(num_envs=2, nthread=1, task=T.TaskConfig(max_step_rad=None)))
    free.step(far)
    assert np.abs(free.applied - before).max() > 0.5  # None keeps the first teacher's task


def test_an_evaluation_applies_the_hands_command_path(tmp_path):
    """The protocol's simulation limits each tick's command as the real hand and the twin do (an
    evaluation without the limit let the teacher fling the 65 mm cube that it holds on the hand)."""
    from orca_lerobot.eval.conditions import sim_config
    from orca_lerobot.protocol import EvalProtocol
    from orca_lerobot.robots.orca_hand import OrcaHandConfig

    cfg = sim_config(EvalProtocol(trials=2, cube_size_mm=65.0), nthread=1)
    real = OrcaHandConfig()
    twin = OrcaTwinConfig(id="t", calibration_dir=tmp_path)
    assert cfg.task.max_step_rad == real.max_step_rad == twin.max_step_rad is not None
    assert cfg.task.ema_alpha == real.ema_alpha and cfg.task.lock_wrist == real.hold_wrist_zero
    batch = CubeRotationBatch(cfg)
    before = batch.applied.copy()
    batch.step(np.where(before < 0.5 * (H.ROM_LOW + H.ROM_HIGH), H.ROM_HIGH, H.ROM_LOW))
    assert np.abs(batch.applied - before).max() == pytest.approx(real.max_step_rad)


def test_the_shaper_restarts_single_rows_of_a_batch():
    shaper = CommandShaper(0.8, None, True)
    shaper.reset(np.zeros((3, H.NUM_JOINTS)))
    shaper(np.full((3, H.NUM_JOINTS), 0.5))
    shaper.reset(np.full((1, H.NUM_JOINTS), 0.1), ids=np.array([1]))
    assert shaper.applied[1, 1] == pytest.approx(0.1) and shaper.applied[0, 1] == pytest.approx(0.4)
    with pytest.raises(ValueError, match="max_step_rad"):
        CommandShaper(0.8, 0.0, True)


def test_twin_rejects_a_bad_target_before_stepping(tmp_path):
    twin = OrcaTwin(OrcaTwinConfig(id="t", calibration_dir=tmp_path, seed=SEED))
    twin.connect()
    before = twin.batch.episode_step.copy()
    bad = features.vector_to_action(_targets(1)[0])
    bad["index_mcp.pos"] = float("inf")
    with pytest.raises(ValueError, match="index_mcp"):
        twin.send_action(bad)
    assert np.array_equal(twin.batch.episode_step, before)
    twin.disconnect()
