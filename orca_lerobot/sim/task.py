"""Continuous cube rotation about z: the paper's task, written once over arrays of N envs.

Goal command (6-D): c = [omega*, p*], the commanded cube angular velocity (0, 0, +-m) in rad/s
(world frame) and the target cube position (world frame, metres).  The paper says the command is
6-D but not what its last three numbers are; a position target is what its r_pos term tracks, so
that is what they hold here.

Reward (the paper's seven terms and weights, each logged by name) is summed and multiplied by
the control period, as Isaac Lab's reward manager does, so returns stay O(100).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from orca_lerobot import hand
from orca_lerobot.command import EMA_ALPHA, MAX_STEP_RAD
from orca_lerobot.constants import CONTROL_DT

REWARD_TERMS = ("pos", "mag", "dir", "smooth", "vel", "act", "rate", "drop")
# Each term's scale, keyed by the names reward_terms returns (Playground's reward_config.scales): the
# paper's seven weights, and the drop penalty.
REWARD_SCALES: dict[str, float] = {
    "pos": 10.0,
    "mag": 30.0,
    "dir": 60.0,
    "smooth": -1.0,  # angular acceleration, (rad/s per control step)^2
    "vel": -1e-5,
    "act": -2e-4,
    "rate": -0.075,
    # Not one of the paper's seven: a penalty on the step that drops the cube, as MuJoCo
    # Playground's rotate-z has (termination -100). 0, the paper's reward, where a drop costs the
    # episode's remaining rewards, is what the shipped teacher uses; -4000 did not help here.
    "drop": 0.0,
}


@dataclass(frozen=True)
class RewardConfig:
    """The terms' scales by name and the kernels' widths. A config naming some scales
    (``scales: {drop: -100}``) keeps the defaults of the others, as a draccus override would not."""

    scales: dict[str, float] = field(default_factory=lambda: dict(REWARD_SCALES))
    sigma_pos: float = 0.02  # m
    sigma_mag: float = 0.5  # rad/s (not given by the paper)
    # cos(omega, omega*) is undefined at omega = 0 and a coin flip near it, so below the commanded
    # speed the term is the projection omega . omega* / |omega*|^2 (0 at rest, 1 at the command: a
    # gradient towards turning at all) and above it the paper's cosine. r_dir is then flat from the
    # command up while r_mag falls, so r_dir + r_mag peaks at omega = omega* for every commanded
    # speed and sign. (The first teacher's fixed 1 rad/s knee put the 0.5 rad/s optimum at 1 rad/s.)
    # dir_min_speed only keeps the knee above 0 for a zero command.
    dir_min_speed: float = 0.05  # rad/s

    def __post_init__(self):
        unknown = sorted(set(self.scales) - set(REWARD_TERMS))
        if unknown:
            raise ValueError(f"reward.scales: unknown reward terms {unknown}; known: {list(REWARD_TERMS)}")
        full = {k: float(self.scales.get(k, REWARD_SCALES[k])) for k in REWARD_TERMS}
        object.__setattr__(self, "scales", full)


@dataclass(frozen=True)
class CurriculumConfig:
    """A reward curriculum as per-term scales over training (Isaac Lab's curriculum terms): each
    term in ``terms`` is multiplied by min(1, iteration / iterations), the others by 1.

    Measured on this machine: with every term at full weight PPO settles on holding the cube still
    (r_pos and r_mag pay ~14/step for it); ramping the holding rewards and the regularizers in lets
    it find turning first. ``iterations`` 0: the full scales from the start."""

    iterations: int = 1000
    terms: tuple[str, ...] = ("pos", "mag", "vel", "act", "rate")

    def __post_init__(self):
        unknown = [t for t in self.terms if t not in REWARD_TERMS]
        if unknown:
            raise ValueError(f"curriculum.terms: unknown reward terms {unknown}; known: {list(REWARD_TERMS)}")
        if self.iterations < 0:
            raise ValueError(f"curriculum.iterations must be >= 0, got {self.iterations}")
        object.__setattr__(self, "terms", tuple(self.terms))

    def ramp(self, iteration: int) -> float:
        """The ramped terms' scale while learning iteration ``iteration`` (0-based) collects its
        rollouts; 1 once the ramp is over."""
        return min(1.0, iteration / self.iterations) if self.iterations > 0 else 1.0

    def scales(self, iteration: int | None) -> dict[str, float]:
        """Every term's curriculum scale at ``iteration``; None (not training): all 1."""
        ramp = 1.0 if iteration is None else self.ramp(iteration)
        return {k: ramp if k in self.terms else 1.0 for k in REWARD_TERMS}


@dataclass(frozen=True)
class CommandConfig:
    speed_range: tuple[float, float] = (0.5, 1.5)  # |omega*| sampled per episode, rad/s
    random_sign: bool = True
    direction: int = 1  # the sign when random_sign is off (+1: about +z, -1: about -z)
    fixed_speed: float | None = None  # evaluation: a fixed signed speed about +z
    # Probability that an episode re-samples its command once, at a uniform time in its middle
    # half, so a policy learns to follow the command rather than a habit (0: never).
    resample_prob: float = 0.0

    def __post_init__(self):
        if self.direction not in (-1, 1):
            raise ValueError(f"command.direction must be +1 or -1, got {self.direction}")


@dataclass(frozen=True)
class PushConfig:
    """Random pushes on the cube, as HORA and the LEAP hand sim: now and then the cube's velocity
    gets a random increment (Isaac Lab's push-by-setting-velocity)."""

    prob: float = 0.0  # per control step and env (0.01: about one push per 5 s)
    linear: float = 0.05  # m/s, largest linear-velocity increment per axis
    angular: float = 0.5  # rad/s, largest angular-velocity increment per axis


@dataclass(frozen=True)
class TaskConfig:
    episode_seconds: float = 32.0
    ema_alpha: float = EMA_ALPHA  # a_applied = alpha * a + (1 - alpha) * a_applied_prev
    lock_wrist: bool = True  # the paper holds the wrist at zero on the real hand
    # Largest joint command change per control tick (rad), as the hand's CommandShaper applies it
    # (command.MAX_STEP_RAD, the hand's and the twin's default). None: no limit (the first teacher's
    # training task; evaluations before 2026-12-24 ran so).
    max_step_rad: float | None = MAX_STEP_RAD
    # The sensors' readings reach the policy latency_min..latency_steps control steps late, drawn
    # per episode (the hand's USB serial and bus reads; 0: none).
    latency_steps: int = 0
    latency_min: int = 0
    # The cube starts on a random face with its sides within this yaw of square to the fingers, as
    # a person sets it in the hand (a random yaw put its corners up to 11 mm inside the fingers),
    # and within reset_xy_jitter (m) of p*.
    reset_yaw_deg: float = 10.0
    reset_xy_jitter: float = 0.002
    # Larger cubes start from a pre-grasp this much more open (flexion joints scaled towards 0)
    # until every finger clears the cube by open_clearance (m): home_pose_for.
    open_flexion_scale: float = 0.3
    open_clearance: float = 0.005  # > the placement jitter (2 mm per axis) and the pose noise
    drop_below: float = 0.0  # cube centre below the palm surface + this (m) is a drop
    drop_radius: float = 0.08  # cube centre farther than this from the target in xy (m) is a drop
    # A pre-grasp: every fingertip about 4 mm from the resting 55 mm cube's sides (found by a
    # search over the ROM with MuJoCo's geom distance), so that exploration touches the cube. The
    # thumb was moved (abduction 14 -> 0 deg) so that it no longer sits 8 mm inside the index
    # finger once hand-hand contacts exist. Larger cubes start from a more open pose (home_pose_for).
    home_pose_deg: dict[str, float] = field(
        default_factory=lambda: {
            "wrist": 0,
            "thumb_abd": 0,
            "thumb_mcp": -16,
            "thumb_pip": 55,
            "thumb_dip": 83,
            "index_abd": 10,
            "middle_abd": 10,
            "ring_abd": 5,
            "pinky_abd": -10,
            "index_mcp": 72,
            "middle_mcp": 75,
            "ring_mcp": 66,
            "pinky_mcp": 51,
            "index_pip": 75,
            "middle_pip": 75,
            "ring_pip": 72,
            "pinky_pip": 51,
        }
    )
    reward: RewardConfig = field(default_factory=RewardConfig)
    # Applied only while training reports its progress (CubeRotationBatch.set_progress).
    curriculum: CurriculumConfig = CurriculumConfig()
    command: CommandConfig = CommandConfig()
    push: PushConfig = PushConfig()

    def __post_init__(self):
        if not 0 <= self.latency_min <= self.latency_steps <= 4:
            raise ValueError(
                f"task latency must satisfy 0 <= latency_min <= latency_steps <= 4 control steps, "
                f"got {self.latency_min}..{self.latency_steps}"
            )

    @property
    def max_episode_steps(self) -> int:
        return int(round(self.episode_seconds / CONTROL_DT))

    def home_pose(self) -> np.ndarray:
        return hand.clamp_to_rom(np.deg2rad([self.home_pose_deg[n] for n in hand.JOINT_NAMES]))

    def open_pose(self) -> np.ndarray:
        """The pre-grasp with every flexion joint scaled towards 0 (abduction kept)."""
        flex = np.isin([j.group for j in hand.JOINTS], ("mcp", "pip", "dip"))
        home = self.home_pose()
        return np.where(flex, home * self.open_flexion_scale, home)


def sample_command(cfg: CommandConfig, rng: np.random.Generator) -> float:
    """Signed commanded speed about +z for one episode."""
    if cfg.fixed_speed is not None:
        return float(cfg.fixed_speed)
    m = rng.uniform(*cfg.speed_range)
    return float(m * (rng.choice([-1.0, 1.0]) if cfg.random_sign else cfg.direction))


def reward_terms(
    cfg: RewardConfig,
    cube_pos: np.ndarray,
    target: np.ndarray,
    omega: np.ndarray,
    omega_prev: np.ndarray,
    omega_cmd: np.ndarray,
    qvel: np.ndarray,
    action: np.ndarray,
    action_prev: np.ndarray,
    drop: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The paper's seven terms and the drop penalty, each times its scale (``cfg.scales``),
    unscaled by dt; omega is measured at the control rate."""
    dist = np.linalg.norm(cube_pos - target, axis=-1)
    speed = np.linalg.norm(omega, axis=-1)
    speed_cmd = np.linalg.norm(omega_cmd, axis=-1)
    knee = np.maximum(speed_cmd, cfg.dir_min_speed)
    cos = np.sum(omega * omega_cmd, axis=-1) / (np.maximum(speed, knee) * knee)
    w = cfg.scales
    return {
        "pos": w["pos"] * np.exp(-dist / cfg.sigma_pos),
        "mag": w["mag"] * np.exp(-np.abs(speed - speed_cmd) / cfg.sigma_mag),
        "dir": w["dir"] * cos,
        "smooth": w["smooth"] * np.sum((omega - omega_prev) ** 2, axis=-1),
        "vel": w["vel"] * np.sum(qvel**2, axis=-1),
        "act": w["act"] * np.sum(action**2, axis=-1),
        "rate": w["rate"] * np.sum((action - action_prev) ** 2, axis=-1),
        "drop": w["drop"] * (np.zeros(len(dist)) if drop is None else drop.astype(float)),
    }


def dropped(cfg: TaskConfig, cube_pos: np.ndarray, target: np.ndarray, palm_top: float) -> np.ndarray:
    off = np.linalg.norm(cube_pos[:, :2] - target[..., :2], axis=-1)
    low = cube_pos[:, 2] < palm_top + cfg.drop_below
    return low | (off > cfg.drop_radius) | ~np.isfinite(cube_pos).all(-1)
