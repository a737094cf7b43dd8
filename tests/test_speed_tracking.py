"""The training-only speed-tracking term pays the cube's mean yaw rate for matching the command,
whatever the command's sign and speed, and starts each episode at rest."""

from types import SimpleNamespace

import numpy as np
import pytest

from orca_lerobot.teacher.speed_tracking import SpeedTrackingConfig, SpeedTrackingShaping


def settled_term(command: float, omega_z: float, steps: int = 200) -> float:
    """The term per step once the low-pass has settled on a cube turning at ``omega_z``."""
    sim = SimpleNamespace(n=1, speed=np.array([command]), omega=np.array([[0.0, 0.0, omega_z]]))
    shaping = SpeedTrackingShaping(SpeedTrackingConfig(weight=60.0), sim)
    for _ in range(steps):
        term = shaping.bonus(np.array([False]))
    return float(term[0])


@pytest.mark.parametrize("command", [0.5, 1.0, 1.5, -0.5, -1.0, -1.5])
def test_the_term_peaks_at_the_command_and_pays_little_at_twice_it(command):
    rates = np.linspace(0.0, 3.0, 61) * np.sign(command)
    terms = [settled_term(command, w) for w in rates]
    assert rates[int(np.argmax(terms))] == pytest.approx(command, abs=0.05)
    assert settled_term(command, 2 * command) < 0.1 * settled_term(command, command)
    assert settled_term(command, -command) < settled_term(command, 0.0)  # the wrong way pays least


def test_a_reset_env_starts_its_rate_at_rest():
    sim = SimpleNamespace(n=2, speed=np.array([0.5, 0.5]), omega=np.array([[0.0, 0.0, 0.5]] * 2))
    shaping = SpeedTrackingShaping(SpeedTrackingConfig(weight=60.0), sim)
    for _ in range(100):
        shaping.bonus(np.array([False, False]))
    shaping.bonus(np.array([False, True]))
    assert shaping.rate[0] == pytest.approx(0.5, abs=1e-3) and shaping.rate[1] == 0.0


def test_a_bad_config_names_its_field():
    with pytest.raises(ValueError, match="speed_tracking"):
        SpeedTrackingConfig(weight=1.0, sigma=0.0)
