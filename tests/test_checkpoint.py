"""train-teacher's checkpoint runs no code when loaded, restores everything, and old runs resume."""

from __future__ import annotations

import dataclasses
import os
import pickle

import numpy as np
import pytest
import torch

from orca_lerobot.teacher.checkpoint import (
    CHECKPOINT,
    LEGACY_CHECKPOINT,
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)


def tiny_runner(run_dir):
    from orca_lerobot.rollout.action_space import ActionMap
    from orca_lerobot.rollout.vecenv import OrcaVecEnv
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.teacher.config import PPOConfig, TrainConfig
    from orca_lerobot.teacher.train import TeacherRunner

    ppo = dataclasses.replace(PPOConfig(), num_steps_per_env=4, actor_hidden_dims=[16], critic_hidden_dims=[16])
    cfg = TrainConfig(
        run_dir=str(run_dir), sim=SimConfig(num_envs=2, nthread=1), ppo=ppo, eval_envs=1, eval_seconds=0.1
    )
    env = OrcaVecEnv(
        cfg.sim, actor=cfg.actor, action_map=ActionMap.from_scale(cfg.action_scale, cfg.sim.task.home_pose())
    )
    return TeacherRunner(env, cfg)


def assert_same(a, b, where="state"):
    if isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype and torch.equal(a, b), where
    elif isinstance(a, dict):
        assert set(a) == set(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}/{i}")
    else:
        assert a == b or (a != a and b != b), where


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A runner after one PPO iteration (the optimizer has its moments), saved in the new format."""
    run = tmp_path_factory.mktemp("ckpt") / "run"
    runner = tiny_runner(run)
    runner.learn(num_learning_iterations=1)
    torch.manual_seed(123)  # the torch RNG state the checkpoint must bring back
    runner.save()
    return runner, run


def saved_state(runner) -> dict:
    state = runner.alg.save()
    state["rngs"] = [r.bit_generator.state for r in runner.env.sim.rngs]
    state["camera"] = runner.env.camera.rng.bit_generator.state
    return state


def test_the_checkpoint_is_safetensors_and_resume_restores_everything(trained, tmp_path):
    runner, run = trained
    assert (run / CHECKPOINT).is_file() and not (run / LEGACY_CHECKPOINT).exists()
    expected, torch_rng = saved_state(runner), torch.get_rng_state()
    other = tiny_runner(run)
    other.env.sim.reset_all = lambda: None  # resume resets the envs, which draws from the restored RNGs
    assert other.resume() == run / CHECKPOINT
    assert_same(expected, saved_state(other))
    assert torch.equal(torch.get_rng_state(), torch_rng)
    assert other.current_learning_iteration == runner.current_learning_iteration + 1


def test_round_trip_keeps_types_int_keys_tuples_and_non_finite_floats(tmp_path):
    state = {
        "opt": {
            "state": {0: {"step": torch.tensor(3.0), "exp_avg": torch.ones(2)}},
            "param_groups": [{"betas": (0.9, 0.999), "lr": float("inf")}],
        },
        "rng": np.random.default_rng(5).bit_generator.state,
        "byte": torch.get_rng_state(),
        "iter": 7,
    }
    back = load_checkpoint(save_checkpoint(state, tmp_path / CHECKPOINT))
    assert_same(state, back)


def test_a_legacy_checkpoint_pt_resumes_with_weights_only(trained, tmp_path):
    runner, run = trained
    legacy_run = tmp_path / "old"
    legacy_run.mkdir()
    state = load_checkpoint(run / CHECKPOINT)
    torch.save(state, legacy_run / LEGACY_CHECKPOINT)  # what the previous version wrote
    other = tiny_runner(legacy_run)
    other.env.sim.reset_all = lambda: None
    assert other.resume() == legacy_run / LEGACY_CHECKPOINT
    assert_same(saved_state(runner), saved_state(other))
    other.save()  # the next save is the new format, beside the old file
    assert other.resume() == legacy_run / CHECKPOINT


class _Payload:
    def __reduce__(self):
        return (os.mkdir, (str(_Payload.marker),))


def test_a_pickle_that_would_run_code_is_refused_naming_the_file(tmp_path):
    from orca_lerobot.teacher.train import TeacherRunner

    _Payload.marker = tmp_path / "pwned"
    path = tmp_path / LEGACY_CHECKPOINT
    with path.open("wb") as f:
        pickle.dump({"iter": 1, "x": _Payload()}, f)
    with pytest.raises(CheckpointError, match=str(path)):
        load_checkpoint(path)
    assert not _Payload.marker.exists()
    assert "weights_only=False" not in open(TeacherRunner.resume.__code__.co_filename).read()
