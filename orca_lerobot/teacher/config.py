"""draccus configs of PPO training (the teacher and the two PPO baselines).

The paper trains 10,000 iterations of 8192 envs with lr 1e-4 on a GPU; these defaults are what
fits two CPU cores, and each departure says why.
"""

from __future__ import annotations

import copy
import dataclasses
import json
from dataclasses import dataclass, field

from orca_lerobot import hand
from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.sim.task import REWARD_TERMS, CurriculumConfig, RewardConfig
from orca_lerobot.teacher.finger_sweep import FingerSweepConfig
from orca_lerobot.teacher.palm_friction import PalmFrictionConfig
from orca_lerobot.teacher.speed_tracking import SpeedTrackingConfig


@dataclass
class PPOConfig:
    # 24 steps x 256 envs = 6,144 samples per iteration (paper: 8192 envs x 24 on a GPU):
    # one core steps about 5k env steps/s, so an iteration stays near one second.
    num_steps_per_env: int = 24
    # rsl_rl default 5. Learning costs epochs x samples x network size on a CPU, whatever the
    # mini-batch count: 3 epochs (and bf16, use_mixed_precision) keep it <= 40% of wall time.
    num_learning_epochs: int = 3
    num_mini_batches: int = 4
    # paper: 1e-4 fixed. With 30x fewer samples per iteration, the adaptive KL schedule starting
    # higher reaches a rotating gait within the CPU budget.
    learning_rate: float = 5e-4
    schedule: str = "adaptive"
    desired_kl: float = 0.01
    gamma: float = 0.99
    lam: float = 0.95
    entropy_coef: float = 0.002  # 0.01 let the action std grow to 2.6 on this machine (FACTS.md)
    clip_param: float = 0.2
    value_loss_coef: float = 1.0
    max_grad_norm: float = 1.0
    init_std: float = 0.5  # actions live in [-1, 1]; 1.0 starts near bang-bang
    actor_hidden_dims: list[int] = field(default_factory=lambda: [512, 512, 256, 128])  # the paper's
    critic_hidden_dims: list[int] = field(default_factory=lambda: [256, 256, 128])  # free to choose: cheaper
    # The critic also reads each env's randomized physics (teacher/critic_obs.py); the actor does not.
    # Measured on -z from scratch (reports/teacher_neg_experiments.md, seeds 8000 and 9000, 25 min each): 5.4
    # and 5.2 RPM on the curve, against 5.3 and 6.1 with the task's critic alone, so it stays off.
    critic_physics: bool = False
    activation: str = "elu"
    # rsl_rl's bf16 autocast of the update's forward passes and losses (its PPO use_mixed_precision;
    # weights, optimizer and rollouts stay fp32). Measured here (scripts/bench_ppo.py, one core, 256
    # envs): the update takes 0.42x the time, an iteration 0.72x, learning 28.5% of wall time
    # against 48.5% in fp32; -z from scratch at seeds 8000 and 9000 learned as in fp32 (7.6 and 6.7
    # RPM on the curve at iteration 400, reached at 19 min instead of 24.5; reports/teacher_neg_experiments.md).
    # On a CPU without native bf16 (AMX, AVX512-BF16) the runner trains in fp32 instead (orca_lerobot/bf16.py).
    use_mixed_precision: bool = True
    # The actor's own learning rate, the critic keeping learning_rate (two Adam parameter groups).
    # For a run from a shipped actor (init_from): after the critic warm-up, rsl_rl's adaptive
    # schedule sits at its 1e-5 floor and the actor still fell apart within 50-120 iterations, twice
    # (return 1,313 -> 592 and 1,072 -> 549; reports/teacher_neg_experiments.md). None: one rate for
    # both, as rsl_rl. Needs schedule "fixed" (the adaptive one writes one rate into every group).
    actor_learning_rate: float | None = None

    def __post_init__(self) -> None:
        if self.actor_learning_rate is None:
            return
        if not 0.0 < self.actor_learning_rate < float("inf"):
            raise ValueError(f"ppo.actor_learning_rate must be finite and > 0, got {self.actor_learning_rate}")
        if self.schedule != "fixed":
            raise ValueError(
                f"ppo.actor_learning_rate needs ppo.schedule=fixed (got {self.schedule!r}): rsl_rl's "
                "adaptive schedule sets one learning rate for the actor and the critic"
            )


@dataclass
class TrainConfig:
    actor: str = "teacher"  # teacher | proprio | extero
    run_dir: str = "runs/teacher"
    sim: SimConfig = field(default_factory=lambda: SimConfig(num_envs=256, nthread=1))
    ppo: PPOConfig = field(default_factory=PPOConfig)
    max_iterations: int = 20000
    wall_minutes: float | None = None  # stop this chunk after so many minutes (then --resume)
    # Start the actor from a shipped policy folder's weights (its observation normalizer included;
    # the critic and the optimizer start fresh): how a run continues on a machine without the run's
    # local checkpoint, e.g. --init_from policies/teacher/neg. The run goes on with the folder's
    # iteration count, wall time, env steps and learning curve (train.continue_run). Ignored by --resume.
    init_from: str | None = None
    # With init_from, the first this many iterations train the critic only (the actor is put back
    # after each update): the fresh critic's advantages otherwise rewrite a trained actor. Measured
    # here, one update from the shipped +z actor took the 20-s curve's 55 mm column from 14.6 to 6.6
    # RPM (runs/teacher_pos_big), from a fine-tuned one to 0.02 (runs/teacher_pos_big2).
    # Continuing Proprio- and Extero-PPO from their shipped actors for 29 min, the value loss was still
    # falling after 50 iterations, but 300 did not keep their speed either (README, Results).
    critic_warmup_iterations: int = 50
    checkpoint_minutes: float = 3.0
    eval_interval: int = 50  # iterations between deterministic evaluations (the learning curve)
    eval_envs: int = 8
    eval_seconds: float = 20.0
    # Deprecated spellings of sim.task.curriculum (iterations, terms), read so that older configs and
    # the configs stored in older checkpoints still load; __post_init__ moves them there.
    ramp_iterations: int | None = None
    ramp_terms: list[str] | None = None
    # The actor's action space (teacher.action_space). None: the paper's absolute mapping over the
    # ROM. A float: a residual of that many radians around the pre-grasp home pose, as MuJoCo
    # Playground's LEAP-hand rotate-z (0.6). Measured here, the paper's mapping learned a 7 RPM
    # gait (about -z) in 34 min; the residual turned the cube < 0.3 RPM in 8-min runs.
    action_scale: float | None = None
    # Joints held at the task's home pose (teacher/joint_lock.py) until iteration lock_iterations
    # (None: the whole run), e.g. --lock_joints='[thumb_abd,thumb_mcp,thumb_pip,thumb_dip]'.
    # Measured on -z from scratch (seed 8000), the thumb held: 0.06-0.14 RPM over 16 min, against
    # 8.2 at 2 min without the lock (reports/teacher_neg_experiments.md); the thumb's abduction alone held,
    # 0.02-0.05 RPM over 11 min; the thumb held under the first task's easier physics, 0.04-0.23 RPM
    # over 25 min at two seeds. With finger_sweep as well, seed 8000 found a -z finger gait: the
    # shipped -z (configs/teacher_neg_fingers.yaml).
    lock_joints: list[str] = field(default_factory=list)
    lock_iterations: int | None = None
    # The held joints' exploration std from the release on (None: the actor's std as it stands then).
    # Measured on that gait's release: at the actor's 0.49 it fell to 0.6-3.1 RPM on the curve, at
    # 0.1 it went on to 11.2 RPM under the protocol (reports/teacher_neg_experiments.md).
    lock_release_std: float | None = None
    # A slippery palm early in training, ramped to the model's friction (teacher/palm_friction.py;
    # training only: the evaluation's world is the model's). Measured on -z (seed 9000, 0.2 ramped
    # over iterations 850-1350): the slippery palm's 13 RPM gait fell to 4.4-5.4 RPM on the curve once
    # in the model's world, 3.69 under the protocol (reports/teacher_neg_experiments.md). Off by default.
    palm_friction: PalmFrictionConfig = field(default_factory=PalmFrictionConfig)
    # A shaping term paying the fingers' links for sweeping around the cube in the commanded
    # direction while they touch it, faded out over fade_start-fade_end (teacher/finger_sweep.py;
    # training only). Off by default (weight 0). With the thumb held (lock_joints), it gave seed 8000
    # the first -z finger gait found here, seed 9000 none (reports/teacher_neg_experiments.md).
    finger_sweep: FingerSweepConfig = field(default_factory=FingerSweepConfig)
    # A term paying the cube's low-passed yaw rate for matching the commanded speed
    # (teacher/speed_tracking.py; training only). Off by default (weight 0).
    speed_tracking: SpeedTrackingConfig = field(default_factory=SpeedTrackingConfig)
    torch_threads: int = 1
    quiet: bool = True  # one progress line per iteration instead of rsl_rl's block

    def __post_init__(self) -> None:
        for name in self.lock_joints:
            hand.joint_index(name)  # a one-line error naming the unknown joint
        if self.lock_release_std is not None and not 0.0 < self.lock_release_std < float("inf"):
            raise ValueError(f"lock_release_std must be finite and > 0, got {self.lock_release_std}")
        if self.ramp_iterations is None and self.ramp_terms is None:
            return
        task = self.sim.task
        old = task.curriculum
        legacy = CurriculumConfig(
            iterations=old.iterations if self.ramp_iterations is None else self.ramp_iterations,
            terms=old.terms if self.ramp_terms is None else tuple(self.ramp_terms),
        )
        if old != CurriculumConfig() and old != legacy:
            raise ValueError(
                f"ramp_iterations/ramp_terms ({legacy}) contradict sim.task.curriculum ({old}): "
                "keep only sim.task.curriculum"
            )
        self.sim = dataclasses.replace(self.sim, task=dataclasses.replace(task, curriculum=legacy))
        self.ramp_iterations = self.ramp_terms = None


def upgrade_config(config: dict) -> dict:
    """A TrainConfig as a dict in older field names (a checkpoint's stored config, a shipped
    policy's ``train_config``) in today's: ``sim.task.reward.w_<term>`` -> ``reward.scales``, the
    top-level ``ramp_iterations`` / ``ramp_terms`` -> ``sim.task.curriculum``."""
    out = copy.deepcopy(config)
    task = out.setdefault("sim", {}).setdefault("task", {})
    reward = task.get("reward")
    if isinstance(reward, dict) and "scales" not in reward:
        reward["scales"] = {t: reward.pop(f"w_{t}") for t in REWARD_TERMS if f"w_{t}" in reward}
    ramp_iterations, ramp_terms = out.pop("ramp_iterations", None), out.pop("ramp_terms", None)
    if ramp_iterations is not None or ramp_terms is not None:
        default = CurriculumConfig()
        curriculum = task.setdefault("curriculum", {"iterations": default.iterations, "terms": list(default.terms)})
        if ramp_iterations is not None:
            curriculum["iterations"] = ramp_iterations
        if ramp_terms is not None:
            curriculum["terms"] = list(ramp_terms)
    out["ramp_iterations"] = out["ramp_terms"] = None
    return out


def reward_of(config: dict) -> tuple[RewardConfig, CurriculumConfig]:
    """The reward and its curriculum that a stored TrainConfig dict (either spelling) trained with."""
    task = upgrade_config(config)["sim"]["task"]
    curriculum = task.get("curriculum", {})
    return RewardConfig(**task.get("reward", {})), CurriculumConfig(
        **{k: tuple(v) if k == "terms" else v for k, v in curriculum.items()}
    )


def as_json(cfg: TrainConfig) -> dict:
    """A config as a run exports it (``train_config`` in its policy's config.json)."""
    return json.loads(json.dumps(dataclasses.asdict(cfg), default=str))
