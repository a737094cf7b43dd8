"""What the ORCA robots report and accept, and where it lands in the dataset schema.

lerobot 0.6.1 packs every float a robot reports into ONE ``observation.state`` vector and every
float action into ``action`` (``lerobot/utils/feature_utils.py::hw_to_dataset_features``, called by
``lerobot-record`` through ``aggregate_pipeline_dataset_features``); a robot cannot name other
dataset keys, and only 3-D tuples (cameras) get keys of their own.  So the robots report flat
``<group>.<joint>`` floats in the schema's group order, and :func:`state_layout` says which slice of
``observation.state`` is which schema key (``observation.joint_pos``, ...).  :func:`to_schema`
splits a recorded frame or batch into the shared schema; nothing else needs to know the layout.

The command path both robots apply is ``orca_lerobot.command.CommandShaper``, the one the
simulation steps with.
"""

from __future__ import annotations

import numpy as np

from orca_lerobot import hand, schema
from orca_lerobot.constants import goal_command, target_position

ACTION_SUFFIX = ".pos"

# (schema key without "observation.", element names), in the order of observation.state: the
# schema's real observation keys, in its order
STATE_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = tuple(
    (schema.env_key(k), tuple(schema.REAL_FEATURES[k]["names"])) for k in schema.OBSERVATION_KEYS
)
STATE_KEY = "observation.state"
ACTION_KEY = "action"


VELOCITY_GROUPS = ("joint_vel", "motor_vel")


def state_key(group: str, name: str) -> str:
    """A robot float's name: ``<group>.<joint>.pos`` or ``.vel``.  lerobot-rollout 0.6.1 keeps only
    robot floats whose names end in ``.pos`` or ``.vel`` (``rollout/context.py``), so every name
    ends in one, by what it measures."""
    vel = group in VELOCITY_GROUPS or name.startswith("omega")
    return f"{group}.{name}.{'vel' if vel else 'pos'}"


def state_names() -> list[str]:
    """Names of ``observation.state``: ``joint_pos.wrist.pos``, ..., ``goal.target_z.pos``."""
    return [state_key(group, name) for group, names in STATE_GROUPS for name in names]


def action_names() -> list[str]:
    """Names of ``action``: ``wrist.pos``, ..., ``thumb_dip.pos`` (radians, joint-table order)."""
    return [f"{name}{ACTION_SUFFIX}" for name in hand.JOINT_NAMES]


def observation_features() -> dict[str, type]:
    return dict.fromkeys(state_names(), float)


def action_features() -> dict[str, type]:
    return dict.fromkeys(action_names(), float)


def state_layout() -> dict[str, slice]:
    """Schema key -> its slice of ``observation.state`` (and ``action`` -> all of ``action``)."""
    layout: dict[str, slice] = {}
    start = 0
    for group, names in STATE_GROUPS:
        layout[f"observation.{group}"] = slice(start, start + len(names))
        start += len(names)
    layout[ACTION_KEY] = slice(0, hand.NUM_JOINTS)
    return layout


STATE_DIM = sum(len(names) for _, names in STATE_GROUPS)


def observation_from_groups(groups: dict[str, np.ndarray]) -> dict[str, float]:
    """Flat robot observation from one vector per group (the keys of ``STATE_GROUPS``)."""
    obs: dict[str, float] = {}
    for group, names in STATE_GROUPS:
        values = np.asarray(groups[group], dtype=float).reshape(len(names))
        obs.update({state_key(group, name): float(v) for name, v in zip(names, values, strict=True)})
    return obs


class OrcaFeaturesMixin:
    """The features both ORCA robots report and accept (one definition for the hand and the twin),
    and the empty ``cameras`` that lerobot-record sizes its image writers by."""

    cameras: dict = {}

    @property
    def observation_features(self) -> dict[str, type]:
        return observation_features()

    @property
    def action_features(self) -> dict[str, type]:
        return action_features()


class ScriptedTeleopMixin:
    """What the ORCA teleoperators that play a script (sweep, replay) share: the robots' action
    features, no feedback, nothing to calibrate or configure."""

    @property
    def action_features(self) -> dict[str, type]:
        return action_features()

    @property
    def feedback_features(self) -> dict[str, type]:
        return {}

    @property
    def is_calibrated(self) -> bool:
        return True

    def calibrate(self) -> None:
        """Nothing to calibrate: the actions are scripted or recorded."""

    def configure(self) -> None:
        """Nothing to configure."""

    def send_feedback(self, feedback: dict) -> None:
        """A script takes no feedback."""


def action_to_vector(action: dict[str, float]) -> np.ndarray:
    """A robot action dict to the 17 targets (radians).  Missing, unknown or non-finite entries raise
    ``ValueError`` naming the joints: a NaN target is never sent, and a typo is never ignored."""
    expected = action_names()
    missing = [k for k in expected if k not in action]
    unknown = [k for k in action if k not in expected]
    if missing or unknown:
        raise ValueError(f"action keys: missing {missing or 'none'}, unknown {unknown or 'none'}")
    q = np.array([float(action[k]) for k in expected])
    bad = [hand.JOINT_NAMES[i] for i in np.flatnonzero(~np.isfinite(q))]
    if bad:
        raise ValueError(f"non-finite joint target for {', '.join(bad)}; nothing was sent")
    return q


def vector_to_action(q: np.ndarray) -> dict[str, float]:
    q = np.asarray(q, dtype=float).reshape(hand.NUM_JOINTS)
    return {k: float(v) for k, v in zip(action_names(), q, strict=True)}


def to_schema(frame: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Split ``observation.state`` into the shared schema's keys (``observation.joint_pos``, ...).

    Works on one frame (``(108,)``) or a batch (``(T, 108)``); ``action`` passes through, since its
    17 columns are already the schema's ``action`` in the joint-table order.
    """
    state = np.asarray(frame[STATE_KEY])
    if state.shape[-1] != STATE_DIM:
        raise ValueError(f"{STATE_KEY} has {state.shape[-1]} columns, expected {STATE_DIM}")
    out = {key: state[..., sl] for key, sl in state_layout().items() if key != ACTION_KEY}
    if ACTION_KEY in frame:
        out[ACTION_KEY] = np.asarray(frame[ACTION_KEY])
    return out


def default_goal(speed: float, cube_size_mm: float = 55) -> tuple[float, ...]:
    """The task's goal command [omega* (rad/s), p* (m)] for a signed speed about +z, from the task's
    constants (the palm centre, the cube resting on it), so real and simulated episodes carry the
    same ``observation.goal`` and the robot needs no simulator to know it."""
    return tuple(float(v) for v in goal_command(np.array([speed]), target_position(cube_size_mm))[0])
