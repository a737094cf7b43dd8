"""The reward curriculum lives in the task's config and the task applies it from the training's
progress: the per-iteration scales are the rule the teachers were trained with, older configs and
checkpoints (top-level ``ramp_iterations`` / ``ramp_terms``, ``reward.w_<term>``) still load, and the
runner's checkpoints go where ``save`` is told."""

from __future__ import annotations

import dataclasses
import json

import draccus
import numpy as np
import pytest
import torch

from orca_lerobot.constants import CONTROL_DT
from orca_lerobot.sim import task as T
from orca_lerobot.teacher.checkpoint import CHECKPOINT, LEGACY_CHECKPOINT, load_checkpoint, save_checkpoint
from orca_lerobot.teacher.config import TrainConfig, reward_of, upgrade_config

RAMPED = ("pos", "mag", "smooth", "vel", "act", "rate")


def old_rule(iteration: int, ramp: int) -> float:
    """What teacher/train.py wrote into the sim before: 0 at the start, min(1, (it + 1) / ramp)
    after learning iteration it, min(1, next iteration / ramp) on resume."""
    return min(1.0, iteration / ramp) if ramp > 0 else 1.0


@pytest.mark.parametrize("ramp", [0, 1, 7, 1000])
def test_the_curriculum_scales_are_the_old_rule_at_every_iteration(ramp):
    cur = T.CurriculumConfig(iterations=ramp, terms=RAMPED)
    assert cur.scales(0) == {k: (0.0 if ramp > 0 and k in RAMPED else 1.0) for k in T.REWARD_TERMS}
    for it in range(2 * max(ramp, 3)):
        during_next = min(1.0, (it + 1) / ramp) if ramp > 0 else 1.0  # set after iteration it
        assert cur.ramp(it + 1) == during_next  # exactly, not approximately
        assert cur.scales(it + 1) == {k: (during_next if k in RAMPED else 1.0) for k in T.REWARD_TERMS}
    assert cur.scales(None) == dict.fromkeys(T.REWARD_TERMS, 1.0)  # outside training: the full task


def test_unknown_terms_are_refused():
    with pytest.raises(ValueError, match="unknown reward terms"):
        T.CurriculumConfig(terms=("pos", "spin"))
    with pytest.raises(ValueError, match="unknown reward terms"):
        T.RewardConfig(scales={"spin": 1.0})


def test_reward_scales_keep_the_paper_weights_and_a_partial_override_keeps_the_rest():
    paper = [10.0, 30.0, 60.0, -1.0, -1e-5, -2e-4, -0.075, 0.0]
    assert T.RewardConfig().scales == dict(zip(T.REWARD_TERMS, paper, strict=True))
    assert T.RewardConfig(scales={"drop": -100.0}).scales == {**T.REWARD_SCALES, "drop": -100.0}


OLD_YAML = """actor: teacher
sim:
  num_envs: 8
  task:
    max_step_rad: 0.3
ramp_iterations: 500
ramp_terms: [pos, mag, smooth]
"""
NEW_YAML = """actor: teacher
sim:
  num_envs: 8
  task:
    max_step_rad: 0.3
    curriculum:
      iterations: 500
      terms: [pos, mag, smooth]
"""


def parse(tmp_path, text: str) -> TrainConfig:
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return draccus.parse(config_class=TrainConfig, config_path=str(path), args=[])


def test_an_old_config_with_top_level_ramp_keys_loads_as_the_new_one(tmp_path):
    old, new = parse(tmp_path, OLD_YAML), parse(tmp_path, NEW_YAML)
    assert old == new
    assert new.sim.task.curriculum == T.CurriculumConfig(500, ("pos", "mag", "smooth"))
    assert old.ramp_iterations is None and old.ramp_terms is None
    # the old default (no ramp keys at all) is still the default
    assert TrainConfig().sim.task.curriculum == T.CurriculumConfig(1000, ("pos", "mag", "vel", "act", "rate"))
    with pytest.raises(draccus.utils.ParsingError) as err:
        parse(tmp_path, NEW_YAML + "ramp_iterations: 200\n")
    assert "contradict sim.task.curriculum" in str(err.value.__cause__)


def old_stored_config(cfg: TrainConfig) -> dict:
    """``cfg`` as a checkpoint of the previous version stored it (w_<term>, top-level ramp keys)."""
    d = json.loads(json.dumps(dataclasses.asdict(cfg), default=str))
    task = d["sim"]["task"]
    reward = task["reward"]
    reward.update({f"w_{k}": v for k, v in reward.pop("scales").items()})
    cur = task.pop("curriculum")
    d["ramp_iterations"], d["ramp_terms"] = cur["iterations"], cur["terms"]
    return d


def test_an_old_stored_config_upgrades_to_the_same_reward():
    cfg = TrainConfig()
    old = old_stored_config(cfg)
    assert "w_pos" in old["sim"]["task"]["reward"] and old["ramp_iterations"] == 1000
    assert reward_of(old) == (cfg.sim.task.reward, cfg.sim.task.curriculum)
    assert upgrade_config(old) == json.loads(json.dumps(dataclasses.asdict(cfg), default=str))


# ---------------------------------------------------------------------- the runner drives the task


def tiny_runner(run_dir, ramp: int = 4):
    from orca_lerobot.rollout.action_space import ActionMap
    from orca_lerobot.rollout.vecenv import OrcaVecEnv
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.teacher.config import PPOConfig
    from orca_lerobot.teacher.train import TeacherRunner

    ppo = dataclasses.replace(PPOConfig(), num_steps_per_env=4, actor_hidden_dims=[16], critic_hidden_dims=[16])
    task = T.TaskConfig(curriculum=T.CurriculumConfig(iterations=ramp, terms=RAMPED))
    cfg = TrainConfig(
        run_dir=str(run_dir),
        sim=SimConfig(num_envs=2, nthread=1, task=task),
        ppo=ppo,
        eval_interval=1000,
        eval_envs=1,
        eval_seconds=0.1,
        checkpoint_minutes=1000.0,
        max_iterations=50,
    )
    env = OrcaVecEnv(cfg.sim, actor=cfg.actor, action_map=ActionMap.from_scale(None, cfg.sim.task.home_pose()))
    return TeacherRunner(env, cfg)


def test_the_runner_sets_the_progress_and_the_reward_follows_it(tmp_path, capsys):
    runner = tiny_runner(tmp_path / "run")
    sim = runner.env.sim
    seen: list[dict] = []
    step = sim.step

    def recording_step(action):
        out = step(action)
        seen.append({"scales": dict(sim.curriculum_scales), "reward": out[1], "info": out[4]})
        return out

    sim.step = recording_step
    runner.learn(num_learning_iterations=3)
    per_iteration = [s["scales"]["pos"] for s in seen[:: runner.cfg["num_steps_per_env"]]]
    assert per_iteration == [old_rule(it, 4) for it in range(3)] == [0.0, 0.25, 0.5]
    assert sim.curriculum_scales["dir"] == 1.0 and sim.curriculum_scales["pos"] == 0.75
    for s in seen:  # the reward is the scaled terms' sum, as before
        terms, drop = s["info"]["reward_terms"], s["info"]["drop"]
        paid = sum(v * s["scales"][k] for k, v in terms.items() if k != "drop")
        expect = CONTROL_DT * (np.where(drop, 0.0, paid) + terms["drop"] * s["scales"]["drop"])
        np.testing.assert_array_equal(s["reward"], expect)
    out = capsys.readouterr().out
    assert "Learning iteration" not in out and "] it 2 |" in out  # quiet: our line, not rsl_rl's block

    path = runner.save()
    assert path == tmp_path / "run" / CHECKPOINT
    other = tiny_runner(tmp_path / "run")
    other.resume()
    assert other.current_learning_iteration == 3
    assert other.env.sim.curriculum_scales == T.CurriculumConfig(4, RAMPED).scales(3)  # the resume rule


def test_save_honours_its_path_and_old_checkpoints_with_old_names_resume(tmp_path, capsys):
    runner = tiny_runner(tmp_path / "run")
    runner.learn(num_learning_iterations=1)
    elsewhere = runner.save(tmp_path / "snap" / "model_0.pt", infos={"note": "rsl_rl's name"})
    assert elsewhere == tmp_path / "snap" / "model_0.pt" and not (tmp_path / "run" / CHECKPOINT).exists()
    state = load_checkpoint(elsewhere)  # safetensors, whatever the name
    assert state["infos"]["note"] == "rsl_rl's name" and state["iter"] == 0

    # a previous version's checkpoint, in either format, with the old field names in its header
    old_state = {**state, "infos": {**state["infos"], "config": json.dumps(old_stored_config(runner.train_cfg))}}
    for name, write in ((LEGACY_CHECKPOINT, torch.save), (CHECKPOINT, save_checkpoint)):
        run = tmp_path / f"old_{name}"
        run.mkdir()
        write(old_state, run / name)
        other = tiny_runner(run)
        assert other.resume() == run / name
        assert other.current_learning_iteration == 1
        assert other.env.sim.curriculum_scales["pos"] == 0.25
    assert "note:" not in capsys.readouterr().out  # same reward: nothing to say

    changed = tiny_runner(tmp_path / f"old_{CHECKPOINT}", ramp=8)
    changed.resume()
    assert "trained with reward" in capsys.readouterr().out
    assert changed.env.sim.curriculum_scales["pos"] == 1 / 8  # this config's curriculum goes on
