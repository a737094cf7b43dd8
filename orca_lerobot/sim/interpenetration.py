"""How deep the hand's links sink into each other: the check that a gait is physically possible.

A pair counts if its geoms are links of two different fingers, or the palm and a fingertip link
(the palm pairs of ``model.hand_contact_pairs``: a fingertip curls onto the palm's face), and do
not already overlap at the zero pose. The palm's box is a loose hull of its mesh that the thumb's
proximal links sit in at rest, and the tower's box one of the motor housing that holds the thumb's
base: those pairs say nothing about the gait and are left out.
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

from orca_lerobot import hand
from orca_lerobot.sim.model import hand_contact_pairs


def _finger(model: mujoco.MjModel, body: int) -> str | None:
    """``"thumb"`` for ``right_thumb_pp``, ``"palm"`` for the palm, None for anything else."""
    parts = model.body(body).name.split("_")
    if parts[:2] == ["right", "palm"]:
        return "palm"
    return parts[1] if len(parts) == 3 and parts[0] == "right" and parts[1] in hand.FINGERS else None


def checked_pairs(model: mujoco.MjModel) -> list[tuple[int, int]]:
    """Hand geom pairs that a real hand keeps apart (see the module's rule)."""
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    owner = {g: _finger(model, int(model.geom_bodyid[g])) for g in range(model.ngeom)}
    palm_links = {b for a, b in hand_contact_pairs() if a == "right_palm"}
    pairs = []
    for g1, g2 in itertools.combinations([g for g, f in owner.items() if f is not None], 2):
        if owner[g1] == owner[g2]:
            continue
        names = {model.body(int(model.geom_bodyid[g])).name for g in (g1, g2)}
        if "right_palm" in names and not names & palm_links:
            continue
        if mujoco.mj_geomDistance(model, d, g1, g2, 0.01, np.zeros(6)) < 0:
            continue  # overlapping at the zero pose: the shapes' construction, not the gait
        pairs.append((g1, g2))
    return pairs


def deepest_overlap(model: mujoco.MjModel, data: mujoco.MjData, pairs: list[tuple[int, int]]) -> tuple[float, int]:
    """The largest overlap (m, >= 0) among ``pairs`` at ``data``'s qpos, and its pair index.
    Positions are recomputed first: a batch's per-env data need not hold them after a step."""
    mujoco.mj_kinematics(model, data)
    frame = np.zeros(6)
    depth = [-mujoco.mj_geomDistance(model, data, g1, g2, 0.01, frame) for g1, g2 in pairs]
    k = int(np.argmax(depth))
    return max(0.0, depth[k]), k
