"""The palm-up ORCA v1 right hand and a cube, built in code with ``mujoco.MjSpec``.

Kinematics and inertials are orca_sim's (``orca_v1_geometry``); collision shapes are capsules
and boxes fitted to its meshes, which is what makes thousands of steps per second possible on a
CPU.  Joint angles use orca-core's zero (``hand.py``), so the MJCF has no ``ref`` offsets.  The
low-level controller is joint-space PD (MuJoCo position actuators), as in the paper.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from orca_lerobot import hand
from orca_lerobot.constants import CONTROL_DT, DECIMATION, PHYSICS_DT  # noqa: F401  (defined in constants)
from orca_lerobot.sim.orca_v1_geometry import BODIES, CONTACT_EXCLUDES, FINGERTIPS

CUBE_SIZES_MM = (45, 55, 65)  # the paper's cubes
CUBE_SIZE_RANGE_MM = (40.0, 70.0)  # any size in between can be built or drawn per env
CUBE_DENSITY = 500.0  # kg/m^3: a 3D-printed (PLA, sparse infill) or wooden cube; 55 mm -> 83 g

# Hand frame -> world: palm normal (+y of the hand) up, fingers (+z of the hand) along +x.
MOUNT_ROT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
MOUNT_POS = np.array([-0.19, -0.08, 0.0])  # puts the palm centre near the world origin

# Contact groups: every hand geom touches the cube through these bits; hand-hand contacts are the
# explicit pairs of ``hand_contact_pairs`` (the ones the real hand can make), not every pair.
HAND_CONTYPE, HAND_CONAFFINITY = 1, 2
CUBE_CONTYPE, CUBE_CONAFFINITY = 2, 1
# Friction combine. MuJoCo takes the element-wise maximum of two geoms' friction unless their
# priorities differ; Isaac Lab (PhysX), where the paper randomized "object friction 0.3-1.0",
# averages the two materials. The cube has the higher priority, so a hand-cube contact takes the
# cube geom's friction, and that value is written as the average of the two materials
# (``combined_friction``; per env by the randomizer).
CUBE_PRIORITY = 1
FINGER_LINKS = ("pp", "ip")  # the proximal and distal links that can meet the thumb
THUMB_LINKS = ("pp", "ip", "dp")
NEIGHBOURS = (("index", "middle"), ("middle", "ring"), ("ring", "pinky"))
# A finger's first link (mp, the abduction knuckle) meets its neighbour's links when the two
# spread against each other: the -z gait pushed mp inside the neighbour's pp in a fifth of its
# over-2-mm frames while these pairs were missing. All 15 such body pairs are 4.5-50 mm apart at
# the zero pose.
NEIGHBOUR_LINKS = ("mp", "pp", "ip")


@dataclass(frozen=True)
class ActuatorConfig:
    """Joint-space PD of the low-level controller (Dynamixel current-based position mode)."""

    kp: float = 2.0  # N m / rad, as orca_sim
    damping: float = 0.1  # N m s / rad, as orca_sim
    armature: float = 0.002  # kg m^2: motor inertia reflected through the tendon
    force_limit: float = 1.0  # N m, as orca_sim
    frictionloss: float = 0.001
    # The wrist's XC430 carries the palm, fingers and cube: stiffer and stronger than the fingers.
    wrist_kp: float = 10.0
    wrist_damping: float = 0.5
    wrist_force_limit: float = 2.0


@dataclass(frozen=True)
class ModelConfig:
    cube_size_mm: float | None = 55  # within CUBE_SIZE_RANGE_MM, or None (no cube)
    actuator: ActuatorConfig = ActuatorConfig()
    hand_friction: float = 1.0
    cube_friction: float = 0.7  # the cube's material; the contact gets combined_friction
    # Finger-finger and finger-palm contacts (hand_contact_pairs). Off only reproduces the model of
    # the first teacher, whose gait needed fingers to pass through each other.
    hand_contacts: bool = True
    # The hand pairs engage this far apart (m) and are stiffer than MuJoCo's default (solimp 0.9-0.95),
    # so that the 1 N m finger motors pressing two links together leave them < 2 mm inside each other.
    hand_contact_margin: float = 0.002
    hand_contact_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)


def combined_friction(cube: float | np.ndarray, hand_: float | np.ndarray) -> float | np.ndarray:
    """The hand-cube contact's sliding friction: the average of the materials, as PhysX."""
    return 0.5 * (np.asarray(cube) + np.asarray(hand_))


def hand_contact_pairs() -> list[tuple[str, str]]:
    """Body pairs of the hand that can touch: the thumb against every finger, neighbouring fingers
    (their first links included), and each fingertip link against the palm (the proximal links
    overlap the palm at the zero pose by construction of the fitted shapes, so they are left out;
    adjacent links stay excluded)."""
    pairs = [
        (f"right_thumb_{a}", f"right_{f}_{b}")
        for a in THUMB_LINKS
        for f in ("index", "middle", "ring", "pinky")
        for b in FINGER_LINKS
    ]
    pairs += [
        (f"right_{f1}_{a}", f"right_{f2}_{b}")
        for f1, f2 in NEIGHBOURS
        for a in NEIGHBOUR_LINKS
        for b in NEIGHBOUR_LINKS
    ]
    pairs += [("right_palm", f"right_{f}_{'dp' if f == 'thumb' else 'ip'}") for f in hand.FINGERS]
    return pairs


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, mat.reshape(9))
    return q


def cube_mass(size_mm: float) -> float:
    return CUBE_DENSITY * (size_mm / 1000.0) ** 3


# The fields of a cube's collision extent; ``mujoco.batch.Batch.expand`` needs them written together.
CUBE_GEOMETRY_FIELDS = ("geom_size", "geom_rbound", "geom_aabb")


def write_cube_size(
    fields: Mapping[str, np.ndarray],
    rows: np.ndarray | list[int],
    size_mm: np.ndarray | list[float],
    geom: int,
    body: int,
    mass_scale: np.ndarray | float = 1.0,
    geometry: bool = True,
) -> None:
    """Write cubes of edges ``size_mm`` (one per row) into per-row model fields: a batch's expanded
    fields, or one model's as ``{name: getattr(model, name)[None]}``.  The mass is the density's
    times ``mass_scale``, the inertia a solid cube's; ``geometry``: the collision extent too (False:
    the model's extent stays, only mass and inertia follow a rescaled density).  One function, so a
    drawn size and the pre-grasp search's sized copy cannot disagree."""
    size = np.asarray(size_mm, dtype=float)
    if geometry:
        half = size / 2000.0
        fields["geom_size"][rows, geom] = half[:, None]
        fields["geom_rbound"][rows, geom] = np.sqrt(3.0) * half
        fields["geom_aabb"][rows, geom, 3:] = half[:, None]
    edge = size / 1000.0
    mass = CUBE_DENSITY * edge**3 * mass_scale
    fields["body_mass"][rows, body] = mass
    fields["body_inertia"][rows, body] = (mass * edge**2 / 6.0)[:, None]  # a solid cube


def build_spec(cfg: ModelConfig = ModelConfig()) -> mujoco.MjSpec:
    check_cube_size(cfg.cube_size_mm)
    spec = mujoco.MjSpec()
    spec.modelname = "orca_v1_right_palm_up"
    spec.option.timestep = PHYSICS_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.iterations = 20
    spec.option.ls_iterations = 8
    spec.compiler.autolimits = True
    spec.compiler.degree = False  # every angle here is in radians

    mount = spec.worldbody.add_body(name="mount", pos=MOUNT_POS, quat=mat_to_quat(MOUNT_ROT))
    bodies: dict[str, mujoco.MjsBody] = {"world": mount}
    rom = {j.mjcf_name: j.rom for j in hand.JOINTS}
    act = cfg.actuator
    for b in BODIES:
        parent = bodies["world" if b["parent"] == "world" else b["parent"]]
        body = parent.add_body(
            name=b["name"],
            pos=b["pos"],
            quat=b["quat"],
            mass=b["mass"],
            ipos=b["ipos"],
            iquat=b["iquat"],
            inertia=b["inertia"],
            explicitinertial=True,
        )
        bodies[b["name"]] = body
        common = dict(
            contype=HAND_CONTYPE,
            conaffinity=HAND_CONAFFINITY,
            friction=[cfg.hand_friction, 0.005, 0.0001],
            rgba=[0.9, 0.9, 0.9, 1],
            density=0,
            condim=3,
        )
        for k, g in enumerate(b["geoms"]):
            name = f"{b['name']}_col{k}"
            if g["type"] == "box":
                body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=g["pos"], size=g["size"], **common)
            else:
                body.add_geom(
                    name=name,
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    fromto=g["fromto"],
                    size=[g["radius"], 0, 0],
                    **common,
                )
        if b["joint"] is not None:
            jn = b["joint"]["name"]
            wrist = jn == "right_wrist"
            body.add_joint(
                name=jn.removeprefix("right_"),
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=b["joint"]["axis"],
                pos=b["joint"]["pos"],
                range=rom[jn],
                armature=act.armature,
                damping=act.wrist_damping if wrist else act.damping,
                frictionloss=act.frictionloss,
            )
    for finger, tip in FINGERTIPS.items():
        bodies[tip["body"]].add_site(name=f"{finger}_tip", pos=tip["pos"], size=[0.003, 0, 0])
    spec.worldbody.add_camera(name="overview", pos=[0.18, -0.22, 0.25], xyaxes=[0.77, 0.64, 0, -0.35, 0.42, 0.84])
    spec.worldbody.add_light(pos=[0, 0, 0.6], dir=[0, 0, -1])
    for b1, b2 in CONTACT_EXCLUDES:
        spec.add_exclude(bodyname1=b1, bodyname2=b2)
    if cfg.hand_contacts:
        geoms = {b["name"]: [f"{b['name']}_col{k}" for k in range(len(b["geoms"]))] for b in BODIES}
        for b1, b2 in hand_contact_pairs():
            for g1 in geoms[b1]:
                for g2 in geoms[b2]:
                    # frictionless (condim 1): these contacts keep fingers apart; they carry no load
                    pair = spec.add_pair(geomname1=g1, geomname2=g2, condim=1)
                    pair.margin = cfg.hand_contact_margin
                    pair.solimp = [*cfg.hand_contact_solimp, 0.5, 2.0]
    for j in hand.JOINTS:
        a = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        wrist = j.name == "wrist"
        a.set_to_position(kp=act.wrist_kp if wrist else act.kp)
        a.ctrlrange = j.rom
        limit = act.wrist_force_limit if wrist else act.force_limit
        a.forcerange = [-limit, limit]

    if cfg.cube_size_mm is not None:
        half = cfg.cube_size_mm / 2000.0
        cube = spec.worldbody.add_body(name="cube", pos=[0.0, 0.0, 0.1])
        cube.add_freejoint(name="cube")
        cube.add_geom(
            name="cube",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half] * 3,
            mass=cube_mass(cfg.cube_size_mm),
            contype=CUBE_CONTYPE,
            conaffinity=CUBE_CONAFFINITY,
            friction=[float(combined_friction(cfg.cube_friction, cfg.hand_friction)), 0.005, 0.0001],
            priority=CUBE_PRIORITY,
            rgba=[0.9, 0.5, 0.1, 1],
            condim=3,
        )
        cube.add_site(name="cube_center", size=[0.002, 0, 0])
    return spec


def check_cube_size(size_mm: float | None) -> None:
    lo, hi = CUBE_SIZE_RANGE_MM
    if size_mm is not None and not lo <= size_mm <= hi:
        raise ValueError(f"cube size must be {lo:g}-{hi:g} mm or None (no cube), got {size_mm}")


def build_model(cfg: ModelConfig = ModelConfig()) -> mujoco.MjModel:
    return build_spec(cfg).compile()


def palm_top(m: mujoco.MjModel) -> float:
    """World height of the palm's surface at the zero pose (the wrist is held at zero)."""
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    g = m.geom("right_palm_col0").id
    extent = np.abs(d.geom_xmat[g].reshape(3, 3)) @ m.geom_size[g]
    return float(d.geom_xpos[g][2] + extent[2])


def joint_qpos_addr(m: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of the 17 hand joints, in the joint table's order."""
    return np.array([m.jnt_qposadr[m.joint(n).id] for n in hand.JOINT_NAMES])


def joint_dof_addr(m: mujoco.MjModel) -> np.ndarray:
    return np.array([m.jnt_dofadr[m.joint(n).id] for n in hand.JOINT_NAMES])
