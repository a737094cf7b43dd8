"""What every actor of the task observes: the dataset schema's keys, the PPO policies' vectors and
the camera pose model of Extero-PPO.

One step's observation is one dict.  Its schema keys (``observation.joint_pos``, ...,
``observation.privileged.object_pos``) are what a dataset records and a ``pt`` student reads, in
radians; the policy groups below are what the rsl_rl actors and critic read, with joint positions
normalized to [-1, 1] over the ROM, as they were trained.  The names and widths of every group are
declared here (the schema's keys in ``orca_lerobot.schema``), and each policy names the groups it
reads (``ACTOR_GROUPS``, a ``pt`` policy's ``input_features``).
"""

from __future__ import annotations

import numpy as np

from orca_lerobot import hand, schema

PRIVILEGED = schema.PRIVILEGED_PREFIX
JOINT_POS = "observation.joint_pos"
JOINT_VEL = "observation.joint_vel"
PREV_ACTION = "observation.prev_action"
PREV_COMMAND = "observation.prev_command"
GOAL = "observation.goal"
OBJECT_POS = PRIVILEGED + "object_pos"
OBJECT_QUAT = PRIVILEGED + "object_quat"
JOINT_POS_CLEAN = PRIVILEGED + "joint_pos"
JOINT_VEL_CLEAN = PRIVILEGED + "joint_vel"


# Observation groups, in the order of the paper's 81-D teacher vector.
TEACHER_OBS = (
    ("joint_pos", 17),  # normalized to [-1, 1] over the ROM
    ("joint_vel", 17),
    ("object_pos", 3),  # privileged
    ("object_quat", 4),  # privileged, w >= 0
    ("goal", 6),
    ("prev_action", 17),
    ("prev_command", 17),  # previous joint position command (after the EMA), normalized
)
assert sum(d for _, d in TEACHER_OBS) == 81

# Proprio-PPO's vector: what the hand's sensors give, no object state (joint positions and the
# previous action and command normalized, as in TEACHER_OBS).
PROPRIO_OBS = (("joint_pos", 17), ("joint_vel", 17), ("prev_action", 17), ("prev_command", 17), ("goal", 6))
# The critic's privileged extras after the teacher's vector.
CRITIC_EXTRA_OBS = (("object_linvel", 3), ("object_angvel", 3), ("tips_to_object", 15))
# Extero-PPO's extra group: the object pose as a camera pipeline reports it (CameraPoseModel).
CAMERA_OBS = (("object_pos", 3), ("object_quat", 4))

POLICY_GROUPS: dict[str, tuple[tuple[str, int], ...]] = {
    "teacher": TEACHER_OBS,  # the paper's 81-D privileged vector
    "critic": TEACHER_OBS + CRITIC_EXTRA_OBS,
    "proprio": PROPRIO_OBS,
    "object_camera": CAMERA_OBS,
}

# The groups each PPO actor reads (the critic reads "critic").
ACTOR_GROUPS: dict[str, tuple[str, ...]] = {
    "teacher": ("teacher",),
    "proprio": ("proprio",),
    "extero": ("proprio", "object_camera"),
}


class CameraPoseModel:
    """Object pose as a vision pipeline reports it: noisy, a few control steps late, sometimes lost.

    A lost frame repeats the last delivered pose, as a tracker that holds its estimate does.
    """

    def __init__(
        self,
        num_envs: int,
        rng: np.random.Generator,
        pos_std: float = 0.004,
        rot_std: float = 0.05,
        latency_steps: int = 2,
        drop_prob: float = 0.1,
    ):
        self.rng, self.pos_std, self.rot_std, self.drop_prob = rng, pos_std, rot_std, drop_prob
        self.buffer = np.zeros((latency_steps + 1, num_envs, 7))
        self.buffer[..., 3] = 1.0
        self.last = self.buffer[0].copy()

    def reset(self, ids: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> None:
        self.buffer[:, ids] = np.concatenate([pos[ids], quat[ids]], -1)
        self.last[ids] = self.buffer[0, ids]

    def observe(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        n = len(pos)
        noisy_q = quat + self.rng.normal(0.0, self.rot_std / 2, quat.shape)
        noisy_q /= np.linalg.norm(noisy_q, axis=-1, keepdims=True)
        noisy_q = np.where(noisy_q[:, :1] < 0, -noisy_q, noisy_q)
        self.buffer = np.roll(self.buffer, 1, axis=0)
        self.buffer[0] = np.concatenate([pos + self.rng.normal(0.0, self.pos_std, pos.shape), noisy_q], -1)
        delivered = self.rng.random(n) >= self.drop_prob
        self.last[delivered] = self.buffer[-1, delivered]
        return self.last.copy()


def normalized_joints(frame: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The frame's joint positions (radians) normalized over the ROM: the policies' joint unit."""
    keys = (JOINT_POS, JOINT_POS_CLEAN, PREV_ACTION, PREV_COMMAND)
    return {k: hand.joint_to_action(frame[k]) for k in keys}


def teacher_vector(frame: dict[str, np.ndarray], norm: dict[str, np.ndarray]) -> np.ndarray:
    """The paper's 81-D teacher observation (TEACHER_OBS): clean joint state, object pose, goal,
    previous action and command."""
    pieces = {
        "joint_pos": norm[JOINT_POS_CLEAN],
        "joint_vel": frame[JOINT_VEL_CLEAN],
        "object_pos": frame[OBJECT_POS],
        "object_quat": frame[OBJECT_QUAT],
        "goal": frame[GOAL],
        "prev_action": norm[PREV_ACTION],
        "prev_command": norm[PREV_COMMAND],
    }
    return np.concatenate([pieces[name] for name, _ in TEACHER_OBS], axis=-1)


def proprio_vector(frame: dict[str, np.ndarray], norm: dict[str, np.ndarray]) -> np.ndarray:
    """Proprio-PPO's observation (PROPRIO_OBS): the joint sensors, previous action and command, goal."""
    pieces = {
        "joint_pos": norm[JOINT_POS],
        "joint_vel": frame[JOINT_VEL],
        "prev_action": norm[PREV_ACTION],
        "prev_command": norm[PREV_COMMAND],
        "goal": frame[GOAL],
    }
    return np.concatenate([pieces[name] for name, _ in PROPRIO_OBS], axis=-1)


def policy_groups(
    frame: dict[str, np.ndarray],
    object_linvel: np.ndarray,
    object_angvel: np.ndarray,
    tips: np.ndarray,
    camera: np.ndarray,
) -> dict[str, np.ndarray]:
    """Every group of POLICY_GROUPS from one step's schema frame and the critic's and camera's extras
    (``tips``: (N, 5, 3) fingertip positions, world frame)."""
    norm = normalized_joints(frame)
    teacher = teacher_vector(frame, norm)
    to_object = (tips - frame[OBJECT_POS][:, None, :]).reshape(len(teacher), -1)
    return {
        "teacher": teacher,
        "critic": np.concatenate([teacher, object_linvel, object_angvel, to_object], axis=-1),
        "proprio": proprio_vector(frame, norm),
        "object_camera": camera,
    }
