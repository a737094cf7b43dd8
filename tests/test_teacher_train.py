"""PPO training in resumable chunks; the evaluation command on a PPO folder."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from orca_lerobot import bf16
from orca_lerobot.teacher.checkpoint import CHECKPOINT, load_checkpoint

CLI = str(Path(sys.executable).parent / "orca-lerobot")
TINY = [
    "--sim.num_envs=8",
    "--sim.nthread=1",
    "--ppo.num_steps_per_env=8",
    "--eval_interval=1000",
    "--checkpoint_minutes=0",
    "--ppo.actor_hidden_dims=[32,32]",
    "--ppo.critic_hidden_dims=[32,32]",
]


def tiny_runner(run_dir: Path, *args: str):
    """A TeacherRunner at the TINY sizes (and ``args``), in-process."""
    import draccus

    from orca_lerobot.teacher.config import TrainConfig
    from orca_lerobot.teacher.train import TeacherRunner, make_env

    cfg = draccus.parse(TrainConfig, args=[f"--run_dir={run_dir}", *TINY, *args])
    return TeacherRunner(make_env(cfg), cfg)


def iterations(log: Path) -> list[int]:
    return [int(m) for m in re.findall(r"\] it (\d+) \|", log.read_text())] if log.exists() else []


def test_sigkill_then_resume_loses_at_most_one_checkpoint_interval(tmp_path):
    run = tmp_path / "run"
    log = tmp_path / "train.log"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    with log.open("w") as f:
        p = subprocess.Popen(
            [CLI, "train-teacher", f"--run_dir={run}", "--max_iterations=100000", *TINY],
            stdout=f,
            stderr=subprocess.STDOUT,
            env=env,
        )
    deadline = time.time() + 240
    while (len(iterations(log)) < 4 or not (run / CHECKPOINT).exists()) and time.time() < deadline:
        time.sleep(0.2)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    done = max(iterations(log))
    saved = load_checkpoint(run / CHECKPOINT)["iter"]
    assert saved >= done - 1, (saved, done)  # at most one interval (here: one iteration) lost
    r = subprocess.run(
        [CLI, "train-teacher", f"--run_dir={run}", f"--max_iterations={saved + 3}", "--resume", *TINY],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert f"resumed {run / CHECKPOINT} at iteration {saved + 1}" in r.stdout
    assert re.findall(r"\] it (\d+) \|", r.stdout)[0] == str(saved + 1)
    assert load_checkpoint(run / CHECKPOINT)["iter"] == saved + 2
    cfg = json.loads((run / "policy" / "config.json").read_text())
    assert cfg["type"] == "orca_rsl_rl_mlp" and cfg["iteration"] == saved + 2  # the last completed iteration
    # the curve's first row is an evaluation of every cell, command tracking included
    with (run / "learning_curve.csv").open(newline="") as f:
        first = next(csv.DictReader(f))
    assert first["iteration"] == "0" and np.isfinite(float(first["eval_omega_z_slow"]))
    assert np.isfinite(float(first["eval_rpm_neg"])) and np.isfinite(float(first["eval_rpm_65"]))
    # shipping: weights, config, curve and a card with the measured numbers and their commands
    from orca_lerobot.ship.run import ship

    shipped = ship(run, tmp_path / "policies" / "teacher", trials=1, seconds=1.0, cache_dir=tmp_path / "evals")
    card = (shipped / "README.md").read_text()
    assert (shipped / "model.safetensors").exists() and (shipped / "learning_curve.csv").exists()
    assert "| 55mm | +1.5 |" in card and "| 65mm | -1.5 |" in card and "orca-lerobot evaluate --policy" in card
    # without --resume an existing run is not overwritten
    r = subprocess.run(
        [CLI, "train-teacher", f"--run_dir={run}", "--max_iterations=1", *TINY],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
    )
    assert r.returncode != 0 and "--resume" in r.stderr


def test_evaluate_prints_the_four_metrics(random_teacher, tmp_path):
    out = tmp_path / "eval.json"
    r = subprocess.run(
        [
            CLI,
            "evaluate",
            "--policy",
            str(random_teacher),
            "--trials",
            "2",
            "--seconds",
            "1",
            "--json",
            str(out),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert re.search(r"RPM [0-9.]+ ± [0-9.]+ \| RA .* \| DFSR .* \| DC", r.stdout)
    res = json.loads(out.read_text())
    assert set(res) >= {"rpm", "ra", "dfsr", "dc", "per_trial"} and len(res["per_trial"]["rpm"]) == 2


def test_sigterm_saves_a_checkpoint_of_the_last_iteration(tmp_path):
    run, log = tmp_path / "run", tmp_path / "train.log"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    with log.open("w") as f:
        p = subprocess.Popen(
            [CLI, "train-teacher", f"--run_dir={run}", "--max_iterations=100000", *TINY, "--checkpoint_minutes=100"],
            stdout=f,
            stderr=subprocess.STDOUT,
            env=env,
        )
    deadline = time.time() + 240
    while len(iterations(log)) < 3 and time.time() < deadline:
        time.sleep(0.2)
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=120) == 0
    assert "interrupted: checkpoint saved" in log.read_text()
    saved = load_checkpoint(run / CHECKPOINT)["iter"]
    assert saved >= max(iterations(log)) - 1 and (run / "policy" / "model.safetensors").exists()


def test_residual_actions_are_around_home_and_ship_with_the_policy(tmp_path):
    """A zero actor output is the pre-grasp home pose, in training and in the shipped policy."""
    import numpy as np

    from orca_lerobot import hand
    from orca_lerobot.rollout.action_space import ActionMap
    from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
    from orca_lerobot.sim.task import TaskConfig
    from orca_lerobot.teacher.policy import export_random_actor

    home = TaskConfig().home_pose()
    amap = ActionMap.from_scale(0.6, home)
    assert np.allclose(amap.to_joint(np.zeros((1, 17))), home)
    full = amap.to_joint(np.ones((1, 17)))
    assert np.allclose(full, hand.clamp_to_rom(home + 0.6))  # scale in radians, clamped to the ROM
    paper = ActionMap.from_scale(None, home).to_joint(np.full((1, 17), 0.3))  # the paper's map: over the ROM
    assert np.allclose(hand.joint_to_action(paper), 0.3)

    out = export_random_actor(tmp_path / "actor")
    cfg = json.loads((out / "config.json").read_text())
    cfg.update(amap.to_meta())
    (out / "config.json").write_text(json.dumps(cfg))
    policy = RslRlPolicy.from_dir(out)
    with torch.no_grad():
        for p in policy.model.parameters():
            p.zero_()
    from tensordict import TensorDict

    groups = TensorDict({"teacher": torch.randn(2, 81)}, batch_size=[2])
    assert np.allclose(policy.act(groups), home)  # joint targets (rad)


def test_a_run_starts_from_a_shipped_actor_and_refuses_another_architecture(tmp_path):
    """--init_from: how a run continues where only the shipped weights are (runs/ is local state)."""
    import pytest
    from safetensors.torch import load_file

    from orca_lerobot.teacher.policy import export_random_actor
    from orca_lerobot.teacher.train import export, init_actor

    shipped = export(tiny_runner(tmp_path / "donor"), tmp_path / "shipped")
    fresh = tiny_runner(tmp_path / "fresh")
    init_actor(fresh, shipped)
    got = fresh.alg.get_policy().state_dict()
    assert all(torch.equal(got[k], v) for k, v in load_file(shipped / "model.safetensors").items())
    with pytest.raises(ValueError, match="another architecture"):
        init_actor(fresh, export_random_actor(tmp_path / "big"))  # the paper's (512, 512, 256, 128) actor


def test_critic_warmup_holds_the_initial_actor_while_the_critic_learns(tmp_path):
    """--init_from with critic_warmup_iterations: the fresh critic's first updates must not rewrite
    the shipped actor (measured: one such update took a 14.6 RPM actor to 6.6)."""
    from orca_lerobot.teacher.train import export, init_actor

    shipped = export(tiny_runner(tmp_path / "donor"), tmp_path / "shipped")

    def state(module) -> dict:
        return {k: v.detach().clone() for k, v in module.state_dict().items()}

    held, free = tiny_runner(tmp_path / "held"), tiny_runner(tmp_path / "free")
    for r in (held, free):
        init_actor(r, shipped)
    start_actor, start_critic = state(held.alg.actor), state(held.alg.critic)
    held.freeze_actor(2)
    held.learn(num_learning_iterations=2)
    free.learn(num_learning_iterations=1)
    assert all(torch.equal(v, start_actor[k]) for k, v in held.alg.actor.state_dict().items())
    assert any(not torch.equal(v, start_critic[k]) for k, v in held.alg.critic.state_dict().items())
    assert held.frozen_actor is None  # released once the warm-up's iterations are done
    assert any(not torch.equal(v, start_actor[k]) for k, v in free.alg.actor.state_dict().items())


def test_physics_critic_reads_each_envs_draw_and_the_actor_does_not(tmp_path):
    """--ppo.critic_physics: the critic sees the randomized physics (cube size first), the exported
    actor is the same network on the same observation as without it."""
    from orca_lerobot.teacher.critic_obs import PHYSICS_GROUP
    from orca_lerobot.teacher.train import export

    sized = ["--sim.cube_size_range_mm=[45,65]"]
    plain, asym = (
        tiny_runner(tmp_path / "plain", *sized),
        tiny_runner(tmp_path / "asym", *sized, "--ppo.critic_physics=true"),
    )
    obs = asym.env.get_observations()
    sim = asym.env.sim
    assert torch.equal(obs[PHYSICS_GROUP][:, 0], torch.as_tensor(sim.randomizer.cube_size_mm, dtype=torch.float32))
    assert len(set(obs[PHYSICS_GROUP][:, 0].tolist())) > 1  # a draw per env, not one constant
    extra = obs[PHYSICS_GROUP].shape[-1]
    assert asym.alg.critic.obs_dim == plain.alg.critic.obs_dim + extra
    assert asym.alg.actor.obs_dim == plain.alg.actor.obs_dim
    asym.learn(num_learning_iterations=1)
    a, p = export(asym, tmp_path / "a"), export(plain, tmp_path / "p")
    run_only = ("train_config", "env_steps", "wall_minutes")  # where and how long it trained
    meta = [{k: v for k, v in json.loads((d / "config.json").read_text()).items() if k not in run_only} for d in (a, p)]
    assert meta[0] == meta[1]


def test_joint_lock_holds_the_thumb_at_home_until_its_release(tmp_path):
    from orca_lerobot import hand
    from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
    from orca_lerobot.teacher.joint_lock import LockedActionMap

    thumb = ["thumb_abd", "thumb_mcp", "thumb_pip", "thumb_dip"]
    runner = tiny_runner(
        tmp_path / "run",
        f"--lock_joints=[{','.join(thumb)}]",
        "--lock_iterations=1",
        "--lock_release_std=0.05",
        "--eval_seconds=0.5",
    )
    lock, home = runner.env.action_map, runner.train_cfg.sim.task.home_pose()
    idx = [hand.joint_index(n) for n in thumb]
    other = [i for i in range(hand.NUM_JOINTS) if i not in idx]
    full = np.ones((runner.env.num_envs, hand.NUM_JOINTS))
    assert isinstance(lock, LockedActionMap) and lock.active
    q = lock.to_joint(full)
    np.testing.assert_allclose(q[:, idx], np.broadcast_to(home[idx], (len(q), len(idx))))
    np.testing.assert_allclose(q[:, other], np.broadcast_to(hand.ROM_HIGH[other], (len(q), len(other))))
    runner.learn(num_learning_iterations=1)  # iteration 0: evaluated under the lock, then released
    assert not lock.active
    np.testing.assert_allclose(lock.to_joint(full), np.broadcast_to(hand.ROM_HIGH, full.shape))
    # released, the actor itself holds the thumb at home at first (the hand-over), the rest as it learned
    with torch.no_grad():
        q = lock.to_joint(runner.alg.actor(runner.env.get_observations()).numpy())
    np.testing.assert_allclose(q[:, idx], np.broadcast_to(home[idx], (len(q), len(idx))), atol=1e-5)
    assert np.ptp(q[:, other], axis=0).max() > 0.0
    # and explores them from there with the release's std, the other joints with the std they had
    std = runner.alg.actor.distribution.std_param.detach().numpy()
    np.testing.assert_allclose(std[idx], 0.05)
    assert np.all(np.abs(std[other] - 0.5) < 0.1)  # init_std 0.5, one update later
    # the exported actor's map is the plain one of the run's action space
    assert RslRlPolicy(runner.alg.get_policy(), "teacher", lock.to_meta()).action_map == lock.inner


def test_an_actor_exported_under_the_lock_holds_the_joints_at_home(tmp_path):
    from orca_lerobot import hand
    from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
    from orca_lerobot.teacher.train import export

    thumb = ["thumb_abd", "thumb_mcp", "thumb_pip", "thumb_dip"]
    runner = tiny_runner(
        tmp_path / "run", f"--lock_joints=[{','.join(thumb)}]", "--eval_seconds=0.5"
    )  # held throughout
    runner.learn(num_learning_iterations=1)  # a trained actor, as a chunk's end exports it
    idx = [hand.joint_index(n) for n in thumb]
    other = [i for i in range(hand.NUM_JOINTS) if i not in idx]
    with torch.no_grad():
        runner.alg.get_policy().mlp[-1].bias.fill_(0.5)  # an actor whose thumb outputs point away from home
    obs = runner.env.get_observations()
    with torch.no_grad():
        before = runner.alg.get_policy()(obs).numpy()
    policy = RslRlPolicy.from_dir(export(runner, tmp_path / "policy"))
    q = policy.act(obs)
    home = runner.train_cfg.sim.task.home_pose()
    np.testing.assert_allclose(q[:, idx], np.broadcast_to(home[idx], (len(q), len(idx))), atol=1e-5)
    np.testing.assert_allclose(q[:, other], runner.env.action_map.to_joint(before)[:, other], atol=1e-5)
    # the training's own actor is left as it was, and the lock still holds
    with torch.no_grad():
        np.testing.assert_allclose(runner.alg.get_policy()(obs).numpy(), before)
    assert runner.env.action_map.active


def test_an_unknown_joint_to_lock_is_named():
    import draccus
    import pytest

    from orca_lerobot.teacher.config import TrainConfig

    with pytest.raises(KeyError, match="thumb_abduction"):
        draccus.parse(TrainConfig, args=["--lock_joints=[thumb_abduction]"])
    with pytest.raises(ValueError, match="lock_release_std must be finite and > 0, got -0.1"):
        TrainConfig(lock_release_std=-0.1)
    out = subprocess.run([CLI, "train-teacher", "--lock_release_std=-0.1"], capture_output=True, text=True)
    assert out.returncode != 0 and "lock_release_std must be finite and > 0, got -0.1" in out.stderr


def test_a_run_from_a_shipped_actor_goes_on_with_its_clock_and_curve(tmp_path):
    """--init_from continues the folder's iteration count, wall time, env steps and learning curve
    (the card and the time to skill read off the whole training); the critic warm-up counts from
    there, so the continuation's first iteration keeps the shipped actor, and a resume inside the
    warm-up keeps holding it though the init_from folder is gone (runs/ is not in a clone)."""
    import shutil

    from safetensors.torch import load_file

    from orca_lerobot.teacher.train import CURVE, export

    donor = tiny_runner(tmp_path / "donor")
    donor.learn(num_learning_iterations=2)
    shipped = export(donor, tmp_path / "shipped")
    shutil.copyfile(donor.run_dir / CURVE, shipped / CURVE)
    before = json.loads((shipped / "config.json").read_text())
    run = tmp_path / "run"

    def train(*args: str) -> subprocess.CompletedProcess:
        argv = [CLI, "train-teacher", f"--run_dir={run}", f"--init_from={shipped}", "--critic_warmup_iterations=2"]
        r = subprocess.run(
            [*argv, *args, *TINY],
            capture_output=True,
            text=True,
            env={**os.environ, "OMP_NUM_THREADS": "1"},
            timeout=240,
        )
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return r

    r = train("--max_iterations=3")
    assert re.findall(r"\] it (\d+) \|", r.stdout) == ["2"]
    after = json.loads((run / "policy" / "config.json").read_text())
    assert after["iteration"] == 2 and after["wall_minutes"] > before["wall_minutes"]
    assert after["env_steps"] == before["env_steps"] + 8 * 8  # one iteration of 8 envs x 8 steps
    with (run / CURVE).open(newline="") as f:
        assert [row["iteration"] for row in csv.DictReader(f)][0] == "0"  # the donor's evaluation first
    # iteration 2 is the warm-up's (counted from the shipped iterations, not from 0): the actor held
    got, start = load_file(run / "policy" / "model.safetensors"), load_file(shipped / "model.safetensors")
    assert all(torch.equal(got[k], v) for k, v in start.items())
    shutil.rmtree(shipped)
    r = train("--max_iterations=4", "--resume")
    assert "actor is held until iteration 4" in r.stdout
    got = load_file(run / "policy" / "model.safetensors")
    assert all(torch.equal(got[k], v) for k, v in start.items())  # iteration 3: still the warm-up's


def test_the_palm_friction_curriculum_follows_the_runs_iteration(tmp_path):
    """--palm_friction.*: each learning iteration moves the palm's contact along the ramp, from the
    slippery start to the model's (the cube geom's) value at its end."""
    ramp = ["--palm_friction.friction=0.2", "--palm_friction.ramp_start=0", "--palm_friction.ramp_end=2"]
    runner = tiny_runner(tmp_path / "run", *ramp)
    sim, palm = runner.env.sim, runner.palm
    cube = sim.model.geom("cube").id

    def start() -> np.ndarray:
        return 0.2 * sim.randomizer.params["hand_friction_scale"]  # each env's current draw

    assert np.allclose(palm.contact_friction(), start())
    runner.learn(num_learning_iterations=1)  # the hook after iteration 0 sets iteration 1: half way
    model = sim.randomizer.fields["geom_friction"][:, cube, 0]
    assert np.allclose(palm.contact_friction(), 0.5 * (start() + model))
    runner.set_progress(2)
    assert np.allclose(palm.contact_friction(), model)
    assert tiny_runner(tmp_path / "off").palm is None  # off by default


def test_the_update_runs_in_bf16_autocast_unless_turned_off(tmp_path, monkeypatch):
    """--ppo.use_mixed_precision reaches rsl_rl's PPO (on by default: the update's share of wall
    time is what the teacher issue bounds), and a bf16 update leaves the weights fp32 and finite."""
    monkeypatch.setattr(bf16, "native_bf16", lambda device: True)
    runner = tiny_runner(tmp_path / "amp")
    assert runner.alg.use_mixed_precision
    runner.learn(num_learning_iterations=2)
    weights = list(runner.alg.actor.parameters()) + list(runner.alg.critic.parameters())
    assert all(w.dtype == torch.float32 and torch.isfinite(w).all() for w in weights)
    assert not tiny_runner(tmp_path / "fp32", "--ppo.use_mixed_precision=false").alg.use_mixed_precision


def test_a_cpu_without_native_bf16_trains_the_teacher_in_fp32(tmp_path, monkeypatch, capsys):
    """Emulated bf16 runs a PPO update about 8x slower than fp32 (orca_lerobot/bf16.py), so the
    default must not turn it on there, and the run says so."""
    monkeypatch.setattr(bf16, "native_bf16", lambda device: False)
    assert not tiny_runner(tmp_path / "emulated").alg.use_mixed_precision
    assert "bf16 autocast off" in capsys.readouterr().out


def test_the_actor_can_learn_at_its_own_rate_beside_the_critic(tmp_path):
    """--ppo.actor_learning_rate: the actor's Adam group steps at its rate, the critic's at
    learning_rate, through an update and a resume under another config's rates."""
    import pytest

    from orca_lerobot.teacher.config import PPOConfig

    args = ("--ppo.schedule=fixed", "--ppo.learning_rate=1e-3", "--ppo.actor_learning_rate=1e-6")
    runner = tiny_runner(tmp_path / "run", *args)
    actor_before = [q.detach().clone() for q in runner.alg.actor.parameters()]
    runner.learn(num_learning_iterations=1)
    assert [g["lr"] for g in runner.alg.optimizer.param_groups] == [1e-6, 1e-3]
    actor = zip(runner.alg.actor.parameters(), actor_before, strict=True)
    actor_step = max(float((q.detach() - b).abs().max()) for q, b in actor)
    assert 0 < actor_step < 1e-4  # Adam moves each weight by about its rate per step
    runner.save()
    rates = ("--ppo.schedule=fixed", "--ppo.learning_rate=5e-4", "--ppo.actor_learning_rate=2e-6")
    resumed = tiny_runner(tmp_path / "run", *rates)
    resumed.resume()
    assert [g["lr"] for g in resumed.alg.optimizer.param_groups] == [2e-6, 5e-4]
    with pytest.raises(ValueError, match="ppo.schedule=fixed"):
        PPOConfig(actor_learning_rate=1e-6)
