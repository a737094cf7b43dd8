"""The paper's metrics on synthetic yaw trajectories with known answers."""

import numpy as np
import pytest

from orca_lerobot.sim.metrics import RotationMetrics

DT = 0.05


def run(yaw_rate, seconds=60.0, direction=1.0, drops_at=()):
    steps = int(round(seconds / DT))
    m = RotationMetrics(1, DT, direction)
    rate = np.broadcast_to(np.asarray(yaw_rate, dtype=float), (steps,))
    for t in range(steps):
        m.update(np.array([rate[t] * DT]), np.array([t in drops_at]))
    return {k: float(v[0]) for k, v in m.summary().items()}


def test_one_rad_per_second_for_a_minute_is_9_55_rpm():
    s = run(1.0)
    assert s["rpm"] == pytest.approx(60 / (2 * np.pi), abs=1e-6)
    assert s["ra"] == 100.0 and s["dfsr"] == 100.0 and s["dc"] == 0


def test_wrong_direction_scores_zero_rpm_and_zero_accuracy():
    s = run(-1.0)
    assert s["rpm"] == 0.0 and s["ra"] == 0.0


def test_negative_command_counts_negative_yaw():
    s = run(-1.0, direction=-1.0)
    assert s["rpm"] == pytest.approx(9.549, abs=1e-3) and s["ra"] == 100.0


def test_reversal_halfway():
    steps = int(60 / DT)
    rate = np.where(np.arange(steps) < steps // 2, 1.0, -1.0)
    s = run(rate)
    assert s["rpm"] == pytest.approx(0.0, abs=1e-6)  # net rotation is zero
    assert s["ra"] == pytest.approx(50.0, abs=3.0)  # as many quarter turns each way


def test_oscillation_earns_no_rotation():
    rate = 3.0 * np.sign(np.sin(np.arange(int(60 / DT)) * DT * 2 * np.pi))  # +-3 rad/s, 1 Hz
    s = run(rate)
    assert s["rpm"] < 0.1


def test_a_drop_mid_rotation():
    # 1 rad/s; one drop at 30 s: 60 rad of yaw is 9 complete rotations, plus one lost attempt
    s = run(1.0, drops_at=(600,))
    assert s["dc"] == 1
    assert s["dfsr"] == pytest.approx(100 * 9 / 10)
    assert s["rpm"] == pytest.approx(9.549, abs=1e-3)


def test_no_motion_is_not_a_success_but_not_a_failure():
    s = run(0.0)
    assert s["rpm"] == 0.0 and np.isnan(s["ra"]) and np.isnan(s["dfsr"])  # DFSR n/a, not 100%


def test_omega_z_is_the_mean_yaw_rate_signed_by_the_command():
    assert run(1.0)["omega_z"] == pytest.approx(1.0)
    assert run(-1.0, direction=-1.0)["omega_z"] == pytest.approx(1.0)  # the commanded way
    assert run(1.0, direction=-1.0)["omega_z"] == pytest.approx(-1.0)


def test_dfsr_mean_skips_trials_without_rotation_or_drop():
    from orca_lerobot.sim.metrics import mean_std

    assert mean_std(np.array([np.nan, 50.0, 100.0])) == (75.0, 25.0)


def test_strict_json_has_no_bare_nan():
    import json

    from orca_lerobot.sim.metrics import strict_json

    text = json.dumps(strict_json({"a": float("nan"), "b": [np.float32(1.5), np.inf], "c": np.arange(2)}))
    assert json.loads(text) == {"a": None, "b": [1.5, None], "c": [0, 1]}
