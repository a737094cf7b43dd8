"""Reward terms' signs and scales, commands, the EMA filter and drop detection on hand-made states."""

import numpy as np
import pytest

from orca_lerobot.constants import goal_command
from orca_lerobot.sim import task as T

CFG = T.RewardConfig()
TARGET = np.array([-0.01, 0.015, 0.052])


def terms(pos=TARGET, omega=(0, 0, 1.5), omega_prev=(0, 0, 1.5), cmd=(0, 0, 1.5), qvel=0.0, a=0.0, a_prev=0.0):
    arr = lambda x, n=3: np.broadcast_to(np.asarray(x, dtype=float), (1, n)).copy()  # noqa: E731
    return {
        k: float(v[0])
        for k, v in T.reward_terms(
            CFG, arr(pos), TARGET, arr(omega), arr(omega_prev), arr(cmd), arr(qvel, 17), arr(a, 17), arr(a_prev, 17)
        ).items()
    }


def test_perfect_tracking_earns_the_paper_weights():
    r = terms()
    assert r["pos"] == pytest.approx(10.0) and r["mag"] == pytest.approx(30.0) and r["dir"] == pytest.approx(60.0)
    assert r["smooth"] == 0 and r["vel"] == 0 and r["act"] == 0 and r["rate"] == 0 and r["drop"] == 0
    assert list(r) == list(T.REWARD_TERMS)


def test_drop_penalty_only_on_the_dropping_step():
    cfg = T.RewardConfig(scales={"drop": -100.0})
    args = [np.zeros((2, 3)) + TARGET, TARGET, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3))]
    args += [np.zeros((2, 17))] * 3
    r = T.reward_terms(cfg, *args, drop=np.array([True, False]))
    assert r["drop"].tolist() == [-100.0, 0.0]
    assert T.reward_terms(T.RewardConfig(), *args, drop=np.array([True, False]))["drop"].tolist() == [0.0, 0.0]


def test_position_kernel_scale():
    r = terms(pos=TARGET + [0.02, 0, 0])  # one sigma away
    assert r["pos"] == pytest.approx(10.0 * np.exp(-1))


def test_direction_is_a_cosine_and_reversal_is_punished():
    assert terms(omega=(0, 0, -1.5))["dir"] == pytest.approx(-60.0)
    assert terms(omega=(1.5, 0, 0))["dir"] == pytest.approx(0.0)
    # below the commanded speed the term is the projection: a fraction of the reward for a jitter
    assert terms(omega=(0, 0, 0.01))["dir"] == pytest.approx(60 * 0.01 / 1.5)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("command", [0.5, 1.0, 1.5])
def test_direction_and_magnitude_peak_at_the_command(command, sign):
    """r_dir + r_mag is largest at omega = omega* for every commanded speed and sign, rises
    steadily from rest towards it (PPO's gradient to start turning) and punishes the wrong way."""
    speeds = np.linspace(-3.0, 3.0, 601)
    total = [
        (lambda r: r["dir"] + r["mag"])(
            terms(omega=(0, 0, sign * w), omega_prev=(0, 0, sign * w), cmd=(0, 0, sign * command))
        )
        for w in speeds
    ]
    assert speeds[int(np.argmax(total))] == pytest.approx(command, abs=0.011)
    rising = [t for w, t in zip(speeds, total, strict=True) if 0 <= w <= command]
    assert np.all(np.diff(rising) > 0)
    assert total[0] < total[300] < max(total)  # the wrong direction scores below standing still


def test_magnitude_kernel():
    assert terms(omega=(0, 0, 1.0))["mag"] == pytest.approx(30 * np.exp(-0.5 / CFG.sigma_mag))


def test_regularizers_are_penalties_with_the_paper_weights():
    r = terms(omega_prev=(0, 0, 0.5), qvel=2.0, a=0.5, a_prev=-0.5)
    assert r["smooth"] == pytest.approx(-1.0 * 1.0)
    assert r["vel"] == pytest.approx(-1e-5 * 17 * 4.0)
    assert r["act"] == pytest.approx(-2e-4 * 17 * 0.25)
    assert r["rate"] == pytest.approx(-0.075 * 17 * 1.0)


def test_commands_are_signed_and_bounded():
    rng = np.random.default_rng(0)
    cfg = T.CommandConfig()
    s = np.array([T.sample_command(cfg, rng) for _ in range(2000)])
    assert np.abs(s).max() <= 1.5 and np.abs(s).min() >= 0.5
    assert 0.4 < (s > 0).mean() < 0.6
    assert T.sample_command(T.CommandConfig(fixed_speed=1.5), rng) == 1.5
    neg = [T.sample_command(T.CommandConfig(random_sign=False, direction=-1), rng) for _ in range(50)]
    assert max(neg) <= -0.5
    c = goal_command(np.array([1.5, -1.0]), TARGET)
    assert c.shape == (2, 6) and np.allclose(c[:, :2], 0) and np.allclose(c[:, 2], [1.5, -1.0])
    assert np.allclose(c[:, 3:], TARGET)


def test_drop_detection():
    cfg = T.TaskConfig()
    palm = 0.024
    pos = np.array([TARGET, TARGET + [0, 0, -0.04], TARGET + [0.1, 0, 0], [np.nan] * 3])
    assert T.dropped(cfg, pos, TARGET, palm).tolist() == [False, True, True, True]


def test_episode_is_32_seconds_at_20_hz():
    assert T.TaskConfig().max_episode_steps == 640
