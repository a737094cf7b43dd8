"""The reality proxy: a world no policy was trained in, standing in for the paper's real hand.

orca_sim's official v1 MJCF with its mesh collisions (every hand-hand contact its model allows),
mounted palm up as the training model, the same cube, the same sensors and command path, plus a
fixed set of mismatches (``ProxyConfig``) that the training randomization does not cover or only
reaches at its edge. Nothing here is ever used in training.

orca_sim's joints carry a ``ref`` offset (orca-core angle = MJCF angle - ref); the proxy sets each
ref to 0 and shifts the joint's range by it, so that qpos is the orca-core angle as in the
training model, and replaces orca_sim's actuators by the training model's, in the joint table's
order, with the mismatched gains.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import mujoco

from orca_lerobot import hand
from orca_lerobot.sim.model import (
    CUBE_PRIORITY,
    MOUNT_POS,
    MOUNT_ROT,
    PHYSICS_DT,
    ActuatorConfig,
    check_cube_size,
    combined_friction,
    cube_mass,
    mat_to_quat,
)
from orca_lerobot.sim.orca_v1_geometry import FINGERTIPS
from orca_lerobot.sim.sensors import MotorEncoderConfig


@dataclass(frozen=True)
class ProxyConfig:
    """The proxy's mismatches, each a thing the real hand does that training does not model."""

    kp_scale: float = 0.8  # motors 20% softer than nominal (the training range's low end is 0.75)
    force_limit_scale: float = 0.8  # current limit: 0.8 N m instead of 1 N m (never randomized)
    damping_scale: float = 1.5
    latency_steps: int = 1  # every reading one control step late (training draws 0 or 1 per episode)
    tendon_stiffness_scale: float = 0.6  # cables stretch more under load than the training range
    backlash_scale: float = 1.5
    hand_friction: float = 1.0  # orca_sim's material
    cube_friction: float = 0.7


PROXY = ProxyConfig()
PREFIX = "orca_sim_"  # orca_sim's body and geom names, prefixed in the proxy


def orca_sim_scene() -> Path:
    spec = importlib.util.find_spec("orca_sim")
    if spec is None or spec.origin is None:
        raise RuntimeError("the reality proxy needs orca_sim (pip install orca_sim==0.1.0, in the dev extra)")
    return Path(spec.origin).parent / "scene_right.xml"


def build_proxy_model(cube_size_mm: float | None, cfg: ProxyConfig = PROXY) -> mujoco.MjModel:
    """orca_sim's mesh hand on the training mount, with the training cube and actuators."""
    check_cube_size(cube_size_mm)
    child = mujoco.MjSpec.from_file(str(orca_sim_scene()))
    for a in list(child.actuators):
        child.delete(a)
    spec = mujoco.MjSpec()
    spec.modelname = "orca_v1_right_palm_up_orca_sim_meshes"
    spec.option.timestep = PHYSICS_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.compiler.autolimits = True
    mount = spec.worldbody.add_body(name="mount", pos=MOUNT_POS, quat=mat_to_quat(MOUNT_ROT))
    mount.add_frame().attach_body(child.body("right_tower"), PREFIX, "")
    act = ActuatorConfig()
    for j in hand.JOINTS:
        joint = spec.joint(PREFIX + j.mjcf_name)
        ref = float(joint.ref)
        joint.range = [float(joint.range[0]) - ref, float(joint.range[1]) - ref]
        joint.ref = 0.0
        joint.name = j.name
        wrist = j.name == "wrist"
        joint.damping[0] = (act.wrist_damping if wrist else act.damping) * cfg.damping_scale
        joint.armature = act.armature
        joint.frictionloss = act.frictionloss
        a = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=(act.wrist_kp if wrist else act.kp) * cfg.kp_scale)
        a.ctrlrange = j.rom
        limit = (act.wrist_force_limit if wrist else act.force_limit) * cfg.force_limit_scale
        a.forcerange = [-limit, limit]
    for g in spec.geoms:
        if g.contype or g.conaffinity:
            g.friction = [cfg.hand_friction, 0.005, 0.0001]
    for finger, tip in FINGERTIPS.items():
        spec.body(PREFIX + tip["body"]).add_site(name=f"{finger}_tip", pos=tip["pos"], size=[0.003, 0, 0])
    spec.worldbody.add_camera(name="overview", pos=[0.18, -0.22, 0.25], xyaxes=[0.77, 0.64, 0, -0.35, 0.42, 0.84])
    spec.worldbody.add_light(pos=[0, 0, 0.6], dir=[0, 0, -1])
    if cube_size_mm is not None:
        cube = spec.worldbody.add_body(name="cube", pos=[0.0, 0.0, 0.1])
        cube.add_freejoint(name="cube")
        cube.add_geom(
            name="cube",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[cube_size_mm / 2000.0] * 3,
            mass=cube_mass(cube_size_mm),
            friction=[float(combined_friction(cfg.cube_friction, cfg.hand_friction)), 0.005, 0.0001],
            priority=CUBE_PRIORITY,
            rgba=[0.9, 0.5, 0.1, 1],
            condim=3,
        )
        cube.add_site(name="cube_center", size=[0.002, 0, 0])
    return spec.compile()


def proxy_motor_encoder(base: MotorEncoderConfig, cfg: ProxyConfig = PROXY) -> MotorEncoderConfig:
    lo, hi = base.stiffness_range
    blo, bhi = base.backlash_range
    return dataclasses.replace(
        base,
        stiffness_range=(lo * cfg.tendon_stiffness_scale, hi * cfg.tendon_stiffness_scale),
        backlash_range=(blo * cfg.backlash_scale, bhi * cfg.backlash_scale),
    )
