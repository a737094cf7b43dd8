"""The Proprioceptive Transformer's config: ``--policy.type=pt``.

One class covers the paper's student and its ablations: the encoder (``transformer``, ``mlp`` with
the same parameter count, ``lstm``), reconstruction on or off, the window ``n_obs_steps`` (T) and
the sensor source (``joint``: the joint encoders, ``motor``: the motor-side estimate).  Its inputs
are exactly the paper's and nothing privileged: the input features are derived from the sensor
source, and a privileged key among them is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs import FeatureType, NormalizationMode, PolicyFeature, PreTrainedConfig
from lerobot.optim import AdamWConfig
from lerobot.utils.constants import ACTION, OBS_PREFIX

from orca_lerobot import hand, schema

ENCODERS = ("transformer", "mlp", "lstm")
# The context and command inputs (the schema's keys; the joint history's come from SENSOR_SOURCES).
PREV_ACTION = OBS_PREFIX + "prev_action"
PREV_COMMAND = OBS_PREFIX + "prev_command"
GOAL = OBS_PREFIX + "goal"
RECON_TARGETS = {
    "object_pos": schema.PRIVILEGED_PREFIX + "object_pos",
    "joint_pos": schema.PRIVILEGED_PREFIX + "joint_pos",
    "joint_vel": schema.PRIVILEGED_PREFIX + "joint_vel",
}


def _state(dim: int) -> PolicyFeature:
    return PolicyFeature(type=FeatureType.STATE, shape=(dim,))


def student_inputs(sensor_source: str) -> dict[str, PolicyFeature]:
    """What the real hand gives the student: joint history, action context, command."""
    pos, vel = schema.SENSOR_SOURCES[sensor_source]
    keys = (pos, vel, PREV_ACTION, PREV_COMMAND, GOAL)
    return {k: _state(schema.REAL_FEATURES[k]["shape"][0]) for k in keys}


@PreTrainedConfig.register_subclass("pt")
@dataclass
class PTConfig(PreTrainedConfig):
    n_obs_steps: int = 10  # the window T (paper: 1, 3, 6, 10)
    sensor_source: str = "joint"  # joint | motor
    encoder: str = "transformer"  # transformer | mlp | lstm
    dim_model: int = 256
    n_heads: int = 4
    n_encoder_layers: int = 3
    dim_feedforward: int = 1024
    dropout: float = 0.0
    lstm_layers: int = 2
    reconstruction: bool = True
    lambda_obj: float = 0.5  # lambda_p
    lambda_q: float = 0.3
    lambda_v: float = 0.2
    # Paper: batch 256, lr 1e-5, weight decay 0.01, 6000 steps (batch and steps are lerobot-train's).
    optimizer_lr: float = 1e-5
    optimizer_weight_decay: float = 0.01
    optimizer_grad_clip_norm: float = 10.0
    # Inference outside training runs the network traced, frozen and optimized for inference
    # (oneDNN-prepacked weights; one trace per batch size): 1.7x faster at batch 1 on one thread
    # here (scripts/bench_pt.py), same outputs within 1e-5.
    optimized_inference: bool = True
    push_to_hub: bool = False  # datasets and policies are local unless asked (no network here)
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {"STATE": NormalizationMode.MEAN_STD, "ACTION": NormalizationMode.MEAN_STD}
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.encoder not in ENCODERS:
            raise ValueError(f"policy.encoder must be one of {ENCODERS}, got {self.encoder!r}")
        if self.sensor_source not in schema.SENSOR_SOURCES:
            raise ValueError(
                f"policy.sensor_source must be one of {tuple(schema.SENSOR_SOURCES)}, got {self.sensor_source!r}"
            )
        if self.n_obs_steps < 1:
            raise ValueError(f"policy.n_obs_steps must be >= 1, got {self.n_obs_steps}")
        if self.dim_model % self.n_heads:
            raise ValueError(f"policy.dim_model ({self.dim_model}) must be divisible by n_heads ({self.n_heads})")
        if not self.input_features:
            # lerobot fills empty input_features with every dataset key, privileged ones included
            self.input_features = student_inputs(self.sensor_source)

    def validate_features(self) -> None:
        privileged = [k for k in self.input_features if schema.is_privileged(k)]
        if privileged:
            raise ValueError(
                f"PT inputs may not include privileged keys (simulation-only ground truth): {', '.join(privileged)}. "
                "They are reconstruction targets, read from the batch during training only."
            )
        expected = student_inputs(self.sensor_source)
        if set(self.input_features) != set(expected):
            raise ValueError(
                f"PT with sensor_source={self.sensor_source!r} takes exactly {sorted(expected)} as inputs, "
                f"got {sorted(self.input_features)}"
            )
        if ACTION not in self.output_features:
            raise ValueError(f"PT needs an '{ACTION}' output feature (the {hand.NUM_JOINTS} joint targets)")
        if tuple(self.output_features[ACTION].shape) != (hand.NUM_JOINTS,):
            raise ValueError(
                f"PT's '{ACTION}' is one target per joint of the hand, shape ({hand.NUM_JOINTS},); "
                f"got {tuple(self.output_features[ACTION].shape)}"
            )

    @property
    def history_keys(self) -> tuple[str, str]:
        return schema.SENSOR_SOURCES[self.sensor_source]

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(1 - self.n_obs_steps, 1))

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(
            lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay, grad_clip_norm=self.optimizer_grad_clip_norm
        )

    def get_scheduler_preset(self) -> None:
        return None
