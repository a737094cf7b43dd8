"""PT's processor pipelines: LeRobot's default (batch, device, mean/std normalization from the
dataset's stats; the action unnormalized on the way out), behind one step of ours that lets the
same policy run on the ORCA robots: ``lerobot-record`` / ``lerobot-rollout`` pack a robot's floats
into one ``observation.state``, which :class:`OrcaStateSplitterStep` splits into the schema's keys.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.processor import (
    ObservationProcessorStep,
    PolicyAction,
    PolicyProcessorPipeline,
    ProcessorStepRegistry,
    make_default_policy_processor_steps,
    make_policy_processor_pipelines,
)

from orca_lerobot.policies.pt.configuration_pt import PTConfig


@ProcessorStepRegistry.register("orca_state_splitter")
@dataclass
class OrcaStateSplitterStep(ObservationProcessorStep):
    """``observation.state`` of an ORCA robot (108 floats) -> ``observation.joint_pos``, ... ;
    observations that already carry the schema's keys (datasets, the simulation) pass through."""

    def observation(self, observation: dict) -> dict:
        from orca_lerobot.robots.features import STATE_DIM, STATE_KEY, state_layout

        state = observation.get(STATE_KEY)
        if state is None or "observation.joint_pos" in observation:
            return observation
        if state.shape[-1] != STATE_DIM:
            raise ValueError(f"{STATE_KEY} has {state.shape[-1]} values; an ORCA robot reports {STATE_DIM}")
        out = {k: v for k, v in observation.items() if k != STATE_KEY}
        out.update({k: state[..., sl] for k, sl in state_layout().items() if k.startswith("observation.")})
        return out

    def get_config(self) -> dict[str, Any]:
        return {}

    def transform_features(
        self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]
    ) -> dict[PipelineFeatureType, dict[str, PolicyFeature]]:
        return features


def make_pt_pre_post_processors(
    config: PTConfig, dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None, **kwargs
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]], PolicyProcessorPipeline[PolicyAction, PolicyAction]
]:
    s = make_default_policy_processor_steps(config, dataset_stats)
    return make_policy_processor_pipelines(
        input_steps=[s.rename_observations, OrcaStateSplitterStep(), s.add_batch_dim, s.to_device, s.normalize],
        output_steps=[s.unnormalize, s.to_cpu],
    )
