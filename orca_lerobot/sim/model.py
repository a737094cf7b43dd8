"""The palm-up ORCA v1 right hand and a cube, built in code with ``mujoco.MjSpec``.

Kinematics and inertials are orca_sim's (``orca_v1_geometry``); collision shapes are capsules
and boxes fitted to its meshes, which is what makes thousands of steps per second possible on a
CPU.  Joint angles use orca-core's zero (``hand.py``), so the MJCF has no ``ref`` offsets.  The
low-level controller is joint-space PD (MuJoCo position actuators), as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from orca_lerobot import hand
from orca_lerobot.sim.orca_v1_geometry import BODIES, CONTACT_EXCLUDES, FINGERTIPS

PHYSICS_DT = 1.0 / 120.0
DECIMATION = 6
CONTROL_DT = PHYSICS_DT * DECIMATION
CUBE_SIZES_MM = (45, 55, 65)
CUBE_DENSITY = 500.0  # kg/m^3: a 3D-printed (PLA, sparse infill) or wooden cube; 55 mm -> 83 g

# Hand frame -> world: palm normal (+y of the hand) up, fingers (+z of the hand) along +x.
MOUNT_ROT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
MOUNT_POS = np.array([-0.19, -0.08, 0.0])  # puts the palm centre near the world origin

# Contact groups: hand geoms touch only the cube (finger-finger contacts are excluded for speed;
# palm-up rotation keeps fingers apart around the cube).
HAND_CONTYPE, HAND_CONAFFINITY = 1, 2
CUBE_CONTYPE, CUBE_CONAFFINITY = 2, 1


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
    cube_size_mm: int | None = 55  # 45, 55, 65 or None (no cube)
    actuator: ActuatorConfig = ActuatorConfig()
    hand_friction: float = 1.0
    cube_friction: float = 0.7


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, mat.reshape(9))
    return q


def cube_mass(size_mm: int) -> float:
    return CUBE_DENSITY * (size_mm / 1000.0) ** 3


def build_spec(cfg: ModelConfig = ModelConfig()) -> mujoco.MjSpec:
    if cfg.cube_size_mm is not None and cfg.cube_size_mm not in CUBE_SIZES_MM:
        raise ValueError(f"cube_size_mm must be one of {CUBE_SIZES_MM} or None, got {cfg.cube_size_mm}")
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
            friction=[cfg.cube_friction, 0.005, 0.0001],
            rgba=[0.9, 0.5, 0.1, 1],
            condim=3,
        )
        cube.add_site(name="cube_center", size=[0.002, 0, 0])
    return spec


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
