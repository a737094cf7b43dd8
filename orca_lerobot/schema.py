"""The one dataset schema: simulated rollouts, real-hand recordings and converted ROS 2 logs.

Keys and units (every joint vector is 17 wide, in the joint table's order, radians):

* ``observation.joint_pos`` / ``joint_vel``: the joint encoders (16 finger joints; the wrist,
  which has none, carries the motor estimate as on the real hand); velocity by differencing at
  20 Hz.
* ``observation.motor_pos`` / ``motor_vel``: the joint angle inferred from the motors.
* ``observation.prev_action``: the previous joint targets the policy output.
* ``observation.prev_command``: the previous joint position command sent to the motors (after
  the EMA filter).
* ``observation.goal``: the 6-D command [omega* (rad/s), p* (m)].
* ``action``: the 17 joint targets the policy is trained to output.
* ``observation.privileged.*`` (simulation only): object position and orientation, clean joint
  positions and velocities.  A student may never take them as inputs; they are
  reconstruction targets.

Per-episode facts that LeRobot's episode table has no column for (cube size, randomized physics,
sensor parameters, who acted and who labelled, seed) live beside it in ``meta/orca_episodes.jsonl``.
"""

from __future__ import annotations

from orca_lerobot import hand
from orca_lerobot.constants import CONTROL_HZ

FPS = CONTROL_HZ  # one frame per control step
ROBOT_TYPE = hand.ROBOT_TYPE
PRIVILEGED_PREFIX = "observation.privileged."
EPISODE_INFO = "meta/orca_episodes.jsonl"
GOAL_NAMES = ["omega_x", "omega_y", "omega_z", "target_x", "target_y", "target_z"]


def _vec(names: list[str]) -> dict:
    return {"dtype": "float32", "shape": (len(names),), "names": list(names)}


JOINTS = list(hand.JOINT_NAMES)

REAL_FEATURES: dict[str, dict] = {
    "observation.joint_pos": _vec(JOINTS),
    "observation.joint_vel": _vec(JOINTS),
    "observation.motor_pos": _vec(JOINTS),
    "observation.motor_vel": _vec(JOINTS),
    "observation.prev_action": _vec(JOINTS),
    "observation.prev_command": _vec(JOINTS),
    "observation.goal": _vec(GOAL_NAMES),
    "action": _vec(JOINTS),
}

PRIVILEGED_FEATURES: dict[str, dict] = {
    PRIVILEGED_PREFIX + "object_pos": _vec(["x", "y", "z"]),
    PRIVILEGED_PREFIX + "object_quat": _vec(["w", "x", "y", "z"]),
    PRIVILEGED_PREFIX + "joint_pos": _vec(JOINTS),
    PRIVILEGED_PREFIX + "joint_vel": _vec(JOINTS),
}

OBSERVATION_PREFIX = "observation."
# What a robot (or the simulation) reports each step, without the privileged truth.
OBSERVATION_KEYS: tuple[str, ...] = tuple(k for k in REAL_FEATURES if k.startswith(OBSERVATION_PREFIX))


def env_key(key: str) -> str:
    """A schema key as a gymnasium env names it: without ``observation.``, which LeRobot's
    ``preprocess_observation`` adds back (``observation.privileged.object_pos`` ->
    ``privileged.object_pos``)."""
    return key.removeprefix(OBSERVATION_PREFIX)


# Which sensor source a student reads: the keys of its joint history.
SENSOR_SOURCES: dict[str, tuple[str, str]] = {
    "joint": ("observation.joint_pos", "observation.joint_vel"),
    "motor": ("observation.motor_pos", "observation.motor_vel"),
}


OBJECT_POSE_KEYS = (PRIVILEGED_PREFIX + "object_pos", PRIVILEGED_PREFIX + "object_quat")


def features(privileged: bool | tuple[str, ...]) -> dict[str, dict]:
    """LeRobot ``features`` for ``LeRobotDataset.create``: the real keys, plus all privileged keys
    (simulation: True) or some of them (a real log with a tracked cube: OBJECT_POSE_KEYS)."""
    keys = tuple(PRIVILEGED_FEATURES) if privileged is True else tuple(privileged or ())
    unknown = [k for k in keys if k not in PRIVILEGED_FEATURES]
    if unknown:
        raise KeyError(f"not privileged schema keys: {', '.join(unknown)}")
    return {**REAL_FEATURES, **{k: PRIVILEGED_FEATURES[k] for k in keys}}


def is_privileged(key: str) -> bool:
    return key.startswith(PRIVILEGED_PREFIX)


def task_string(speed: float) -> str:
    """The task of an episode states its command."""
    axis = "+z" if speed >= 0 else "-z"
    return f"rotate the cube about {axis} at {abs(speed):.2f} rad/s"
