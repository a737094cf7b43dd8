"""What the metrics say about a policy that does nothing, or turns the cube the wrong way: it must
not score well."""

from pathlib import Path

import numpy as np
import pytest

from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
from orca_lerobot.rollout.trials import run_trials, trial_sim_config
from orca_lerobot.sim.observations import TEACHER_OBS

ROOT = Path(__file__).resolve().parents[1]


class HoldStill:
    """Holds the pre-grasp: the cube never turns and never falls."""

    actor = "teacher"
    groups = ("observation.goal",)

    def __init__(self, pose: np.ndarray):
        self.pose = pose  # joint targets (rad)

    def reset(self, ids=None) -> None:
        """Stateless."""

    def act(self, groups, raw) -> np.ndarray:
        return np.tile(self.pose, (len(raw["observation.goal"]), 1))


def test_a_policy_that_does_nothing_scores_nothing():
    cfg = trial_sim_config(55, 3, 10.0, 999, 1.5, nthread=1)
    from orca_lerobot.sim.task import TaskConfig

    r = run_trials(HoldStill(TaskConfig().home_pose()), cfg)
    assert abs(r["rpm"]["mean"]) < 0.3 and abs(r["omega_z"]["mean"]) < 0.05
    assert all(v is None or v != v for v in r["per_trial"]["dfsr"])  # n/a: no rotation, no drop
    assert r["dc"]["mean"] == 0


def test_a_policy_reading_an_observation_the_task_lacks_is_refused_by_name():
    class Tactile(HoldStill):
        groups = ("observation.goal", "observation.tactile")

    cfg = trial_sim_config(55, 2, 1.0, 999, 1.5, nthread=1)
    from orca_lerobot.sim.task import TaskConfig

    with pytest.raises(ValueError, match=r"policies/tactile: .* does not emit: observation\.tactile$"):
        run_trials(Tactile(TaskConfig().home_pose()), cfg, name="policies/tactile")


def _plus_z_specialist() -> Path:
    teacher = ROOT / "policies" / "teacher"
    return teacher / "pos" if (teacher / "pos").is_dir() else teacher


class SignBlind:
    """The +z specialist, always told +z: under a -z command it turns the cube the wrong way."""

    actor = "teacher"
    groups = ("teacher",)

    def __init__(self, policy: RslRlPolicy):
        self.policy = policy
        dims = dict(TEACHER_OBS)
        names = [n for n, _ in TEACHER_OBS]
        self.omega_z = sum(dims[n] for n in names[: names.index("goal")]) + 2

    def reset(self, ids=None) -> None:
        """Stateless."""

    def act(self, groups, raw) -> np.ndarray:
        groups = groups.clone()
        groups["teacher"][:, self.omega_z] = groups["teacher"][:, self.omega_z].abs()
        return self.policy.act(groups)


@pytest.mark.skipif(not (ROOT / "policies" / "teacher").is_dir(), reason="needs the shipped teacher")
def test_turning_the_wrong_way_scores_nothing():
    policy = SignBlind(RslRlPolicy.from_dir(_plus_z_specialist()))
    right = run_trials(policy, trial_sim_config(55, 3, 10.0, 999, 1.5, nthread=1))
    wrong = run_trials(policy, trial_sim_config(55, 3, 10.0, 999, -1.5, nthread=1))
    assert right["rpm"]["mean"] > 3 and right["omega_z"]["mean"] > 0.3
    assert wrong["rpm"]["mean"] < 0.5 and wrong["omega_z"]["mean"] < -0.1  # RPM floored at 0, omega_z signed
    assert wrong["ra"]["mean"] < 50
    assert all(v is None or v != v or v < 50 for v in wrong["per_trial"]["dfsr"])  # not a success
