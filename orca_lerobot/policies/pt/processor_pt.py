"""PT's processor pipelines: LeRobot's default (batch, device, mean/std normalization from the
dataset's stats; the action unnormalized on the way out)."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline, make_default_pre_post_processors

from orca_lerobot.policies.pt.configuration_pt import PTConfig


def make_pt_pre_post_processors(
    config: PTConfig, dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None, **kwargs
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]], PolicyProcessorPipeline[PolicyAction, PolicyAction]
]:
    return make_default_pre_post_processors(config, dataset_stats)
