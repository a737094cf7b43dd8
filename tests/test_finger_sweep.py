"""The training-only finger-sweep shaping: it pays a touching link's stroke in the commanded
direction, charges the opposite one, ignores links off the cube, and fades out."""

import numpy as np
import pytest
import torch

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.rollout.vecenv import OrcaVecEnv
from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.teacher.config import TrainConfig
from orca_lerobot.teacher.finger_sweep import FingerSweepConfig, box_distance, sweep_rates
from orca_lerobot.teacher.train import make_env


def test_a_link_moving_counter_clockwise_about_the_cube_has_a_positive_rate():
    centre = np.zeros((1, 3))
    pos = np.array([[[0.04, 0.0, 0.0], [0.0, 0.04, 0.0]]])  # east and north of the centre
    vel = np.array([[[0.0, 0.08, 0.0], [0.08, 0.0, 0.0]]])  # east moving north (+z), north moving east (-z)
    rate = sweep_rates(pos, vel, centre, np.zeros((1, 3)))
    assert np.allclose(rate, [[2.0, -2.0]])
    # riding along with a translating cube is no sweep
    assert np.allclose(sweep_rates(pos, vel, centre, np.array([[0.0, 0.08, 0.0]]))[0, 0], 0.0)


def test_box_distance_is_zero_inside_and_the_gap_outside_a_rotated_box():
    yaw45 = np.array([[[np.sqrt(0.5), -np.sqrt(0.5), 0], [np.sqrt(0.5), np.sqrt(0.5), 0], [0, 0, 1]]])
    points = np.array([[[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]])
    d = box_distance(points, np.zeros((1, 3)), yaw45, np.array([0.0275]))
    # on the x axis the 45-deg box reaches its corner at 0.0275 * sqrt(2) = 38.9 mm
    assert d[0, 0] == 0.0 and d[0, 1] == pytest.approx(np.sqrt(2) * (0.05 / np.sqrt(2) - 0.0275), abs=1e-9)


def test_the_weight_fades_to_zero_and_bad_configs_are_named():
    cfg = FingerSweepConfig(weight=10.0, fade_start=10, fade_end=20)
    assert [cfg.scale(i) for i in (0, 9, 15, 20, 99)] == [1.0, 1.0, 0.5, 0.0, 0.0]
    with pytest.raises(ValueError, match="fade_end"):
        FingerSweepConfig(weight=1.0, fade_start=20, fade_end=10)
    with pytest.raises(ValueError, match="finger_sweep"):
        FingerSweepConfig(weight=-1.0)


def test_the_training_env_adds_the_term_to_the_tasks_reward_only_when_it_is_on():
    sim = SimConfig(num_envs=2, nthread=1, seed=5)
    plain = make_env(TrainConfig(sim=sim))
    shaped = make_env(TrainConfig(sim=sim, finger_sweep=FingerSweepConfig(weight=50.0, margin_mm=1000.0)))
    assert type(plain) is OrcaVecEnv and not hasattr(plain, "finger_sweep")
    actions = torch.as_tensor(np.linspace(-0.8, 0.8, 17)[None].repeat(2, 0), dtype=torch.float32)
    diffs = []
    for k in range(6):  # the same actions in the same seeded worlds: only the term differs
        _, r0, _, _ = plain.step(actions * (-1) ** k)
        _, r1, _, extras = shaped.step(actions * (-1) ** k)
        diffs.append((r1 - r0).numpy())
        logged = extras["log"]["Episode_Reward/finger_sweep"]
        assert logged == pytest.approx(float(diffs[-1].mean()) / CONTROL_DT, rel=1e-4)
    assert np.all(diffs[0] == 0.0)  # no velocity on the first step
    assert np.abs(np.array(diffs[1:])).max() > 0.0  # with a margin that takes every link, moving links pay
    shaped.finger_sweep.set_progress(10_000)  # faded out: the task's reward alone
    _, r0, _, _ = plain.step(actions)
    _, r1, _, _ = shaped.step(actions)
    assert torch.equal(r0, r1)
