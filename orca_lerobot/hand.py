"""The one joint table of the ORCA v1 right hand.

Every other module (the MJCF builder, observations, the dataset schema, the robot plugin, the
policy heads) takes joint names, order, ranges and the orca-core / orca_sim mappings from here.

Order is the paper's: 0 wrist; 1-5 abduction (index, middle, pinky, ring, thumb); 6-10 MCP;
11-15 PIP (same finger order); 16 thumb DIP.  Angles in this project are radians measured as
orca-core measures them (orca-core degrees = degrees(angle)); orca_sim's MJCF angles carry a
``ref`` offset: ``mjcf_angle = angle + mjcf_ref``.

ROMs come from orca-core's ``models/v1/orcahand-right/config.yaml`` (degrees).  orca_sim's wrist
range differs ([-30, 60] deg after its ref, orca-core says [-50, 30]); orca-core is the source
of truth for what the real hand may be commanded to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

Group = Literal["wrist", "abd", "mcp", "pip", "dip"]
Finger = Literal["wrist", "thumb", "index", "middle", "ring", "pinky"]

HAND_VERSION = "v1"
ROBOT_TYPE = "orca_hand"


@dataclass(frozen=True)
class Joint:
    name: str  # orca-core joint id, also this project's name
    finger: Finger
    group: Group
    rom_deg: tuple[float, float]  # orca-core v1 ROM
    sensed: bool  # measured by a joint encoder (all but the wrist)
    mjcf_ref: float  # orca_sim ref offset in radians

    @property
    def mjcf_name(self) -> str:
        return f"right_{self.name}"

    @property
    def rom(self) -> tuple[float, float]:
        return (float(np.deg2rad(self.rom_deg[0])), float(np.deg2rad(self.rom_deg[1])))


JOINTS: tuple[Joint, ...] = (
    Joint("wrist", "wrist", "wrist", (-50, 30), False, -0.15),
    Joint("index_abd", "index", "abd", (-37, 37), True, -0.4),
    Joint("middle_abd", "middle", "abd", (-37, 37), True, 0.0),
    Joint("pinky_abd", "pinky", "abd", (-37, 37), True, 0.52333),
    Joint("ring_abd", "ring", "abd", (-37, 37), True, 0.17),
    Joint("thumb_abd", "thumb", "abd", (-20, 42), True, -0.73304),
    Joint("index_mcp", "index", "mcp", (-20, 95), True, 0.0),
    Joint("middle_mcp", "middle", "mcp", (-20, 91), True, 0.0),
    Joint("pinky_mcp", "pinky", "mcp", (-20, 98), True, 0.0),
    Joint("ring_mcp", "ring", "mcp", (-20, 91), True, 0.0),
    Joint("thumb_mcp", "thumb", "mcp", (-50, 50), True, 0.0),
    Joint("index_pip", "index", "pip", (-20, 108), True, 0.0),
    Joint("middle_pip", "middle", "pip", (-20, 107), True, 0.0),
    Joint("pinky_pip", "pinky", "pip", (-20, 108), True, 0.0),
    Joint("ring_pip", "ring", "pip", (-20, 107), True, 0.0),
    Joint("thumb_pip", "thumb", "pip", (-12, 108), True, -0.58496),
    Joint("thumb_dip", "thumb", "dip", (-20, 112), True, -0.50477),
)

NUM_JOINTS = len(JOINTS)
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
SENSED_MASK = np.array([j.sensed for j in JOINTS])
ROM_LOW = np.array([j.rom[0] for j in JOINTS])
ROM_HIGH = np.array([j.rom[1] for j in JOINTS])
MJCF_REF = np.array([j.mjcf_ref for j in JOINTS])
FINGERS: tuple[Finger, ...] = ("thumb", "index", "middle", "ring", "pinky")
GROUPS: tuple[Group, ...] = ("wrist", "abd", "mcp", "pip", "dip")
WRIST_INDEX = JOINT_NAMES.index("wrist")


def joint_index(name: str) -> int:
    try:
        return JOINT_NAMES.index(name)
    except ValueError:
        raise KeyError(f"unknown ORCA joint {name!r}; known: {', '.join(JOINT_NAMES)}") from None


def group_indices(group: Group) -> list[int]:
    return [i for i, j in enumerate(JOINTS) if j.group == group]


def action_to_joint(action: np.ndarray) -> np.ndarray:
    """Map normalized actions in [-1, 1] onto the ROM (radians)."""
    a = np.clip(action, -1.0, 1.0)
    return ROM_LOW + 0.5 * (a + 1.0) * (ROM_HIGH - ROM_LOW)


def joint_to_action(q: np.ndarray) -> np.ndarray:
    return 2.0 * (q - ROM_LOW) / (ROM_HIGH - ROM_LOW) - 1.0


def clamp_to_rom(q: np.ndarray) -> np.ndarray:
    return np.clip(q, ROM_LOW, ROM_HIGH)


def to_orca_degrees(q: np.ndarray) -> dict[str, float]:
    """Joint vector (radians, table order) to orca-core's ``{joint_id: degrees}``."""
    q = np.asarray(q, dtype=float).reshape(NUM_JOINTS)
    return {name: float(np.rad2deg(v)) for name, v in zip(JOINT_NAMES, q, strict=False)}


def from_orca_degrees(positions: dict[str, float]) -> np.ndarray:
    """orca-core ``{joint_id: degrees}`` to a joint vector; missing joints are an error."""
    missing = [n for n in JOINT_NAMES if n not in positions or positions[n] is None]
    if missing:
        raise KeyError(f"orca-core positions lack joints: {', '.join(missing)}")
    return np.deg2rad(np.array([float(positions[n]) for n in JOINT_NAMES]))


def to_mjcf(q: np.ndarray) -> np.ndarray:
    """Project angles to orca_sim MJCF joint angles (adds each joint's ``ref``)."""
    return np.asarray(q) + MJCF_REF
