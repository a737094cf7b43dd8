"""scripts/takeover.py: the three arms differ only in whose action is executed, and the metrics
count only the window after the switch."""

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.rollout.load import load_policy
from orca_lerobot.sim.observations import PREV_COMMAND

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("takeover", ROOT / "scripts" / "takeover.py")
takeover = importlib.util.module_from_spec(spec)
spec.loader.exec_module(takeover)

# +z: the +z specialist turns the 55 mm cube steadily from the start (1.7-1.9 rad/s here), so a
# window that wrongly began at step 0 would show its first second (about 10x the holding's).
PROTO = dataclasses.replace(PROTOCOL, trials=2, seconds=2.0, direction="+z")


class Frozen:
    """A policy that sends the command last sent: the hand holds still where it is and the cube
    stops (repeating its first action instead sent the hand back home at the rate limit, turning the
    cube on the way)."""

    def __init__(self, policy):
        self.actor, self.groups = policy.actor, policy.groups

    def reset(self, ids=None):
        pass

    def act(self, groups, raw):
        return raw[PREV_COMMAND].copy()


def test_same_policy_gives_the_same_arms():
    teacher = load_policy(ROOT / "policies" / "teacher")
    switch = int(round(1.0 / CONTROL_DT))
    arms = {arm: takeover.run_arm(teacher, teacher, PROTO, switch, arm, False) for arm in takeover.ARMS}
    for k in takeover.METRICS:
        np.testing.assert_array_equal(arms["takeover"][k], arms["teacher"][k])
        np.testing.assert_array_equal(arms["takeover"][k], arms["student"][k])


def test_metrics_count_only_after_the_switch():
    teacher = load_policy(ROOT / "policies" / "teacher")
    still = Frozen(teacher)  # reads only its actor kind and groups
    switch = int(round(1.0 / CONTROL_DT))
    arms = {arm: takeover.run_arm(teacher, still, PROTO, switch, arm, False) for arm in takeover.ARMS}
    # the teacher turns for the first second, then holds still: the window sees only the holding
    assert np.abs(arms["takeover"]["omega_z"]).max() < 0.2 * np.abs(arms["student"]["omega_z"]).mean()
    assert np.all(np.isfinite(arms["takeover"]["cube_x_mm"]))


def test_switch_outside_the_trial_is_refused():
    with pytest.raises(SystemExit):
        takeover.main(["--first", "a", "--then", "b", "--seconds", "10", "--switch", "10"])


def test_a_missing_policy_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        takeover.main(["--first", str(tmp_path / "nope"), "--then", "policies/teacher"])
    assert "nope" in capsys.readouterr().err
