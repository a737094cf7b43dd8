"""Vectorized quaternion helpers (w, x, y, z), MuJoCo's convention."""

from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, angle in [0, pi]) of unit quaternions."""
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-12), 2.0)
    return v * scale


def angular_velocity(q_prev: np.ndarray, q_now: np.ndarray, dt: float) -> np.ndarray:
    """World-frame angular velocity taking q_prev to q_now over dt (finite rotation)."""
    return quat_to_rotvec(quat_mul(q_now, quat_conj(q_prev))) / dt


def canonical(q: np.ndarray) -> np.ndarray:
    """q and -q are one rotation: keep w >= 0 so observations are continuous."""
    return np.where(q[..., :1] < 0, -q, q)


def random_quat(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Uniform on SO(3) (Shoemake's method)."""
    u1, u2, u3 = rng.random(3 if n is None else (3, n))
    q = np.stack(
        [
            np.sqrt(u1) * np.cos(2 * np.pi * u3),
            np.sqrt(1 - u1) * np.sin(2 * np.pi * u2),
            np.sqrt(1 - u1) * np.cos(2 * np.pi * u2),
            np.sqrt(u1) * np.sin(2 * np.pi * u3),
        ],
        axis=-1,
    )
    return canonical(q)


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(*q.shape[:-1], 3, 3)


def level_to_nearest_face(q: np.ndarray) -> np.ndarray:
    """Rotate each cube orientation minimally so that its face nearest to down lies flat.

    A cube dropped in any orientation comes to rest on a face; doing that analytically keeps the
    uniform yaw of an SO(3) draw without a settling phase that rolls the cube off the palm.
    """
    r = quat_to_mat(q)
    k = np.argmax(np.abs(r[..., 2, :]), axis=-1)
    a = np.take_along_axis(r, k[..., None, None].repeat(3, -2), -1)[..., 0]
    a = a * np.sign(a[..., 2:3])
    ez = np.array([0.0, 0.0, 1.0])
    axis = np.cross(a, ez)
    s = np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.arctan2(s, a[..., 2:3])
    axis = np.where(s > 1e-12, axis / np.maximum(s, 1e-12), np.array([1.0, 0.0, 0.0]))
    fix = np.concatenate([np.cos(angle / 2), axis * np.sin(angle / 2)], axis=-1)
    return canonical(quat_mul(fix, q))


def face_yaw(q: np.ndarray) -> np.ndarray:
    """Yaw of a levelled cube modulo its 90-degree symmetry, in [-pi/4, pi/4): 0 when its side
    faces are square to the world axes."""
    r = quat_to_mat(q)
    k = np.argmin(np.abs(r[..., 2, :]), axis=-1)  # a horizontal local axis
    a = np.take_along_axis(r, k[..., None, None].repeat(3, -2), -1)[..., 0]
    yaw = np.arctan2(a[..., 1], a[..., 0])
    return (yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """Rotations about world z by ``yaw`` (N,) as (N, 4) quaternions."""
    yaw = np.asarray(yaw, dtype=float)
    return np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], axis=-1)
