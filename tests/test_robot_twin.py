"""The simulated twin, the teleoperators, and lerobot's own ``lerobot-record`` end to end on them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot import hand as H
from orca_lerobot.robots import features
from orca_lerobot.robots.orca_twin import OrcaTwin, OrcaTwinConfig
from orca_lerobot.teleoperators.orca_replay import OrcaReplay, OrcaReplayConfig
from orca_lerobot.teleoperators.orca_sweep import OrcaSweep, OrcaSweepConfig

EPISODE_S = 2
RECORD_TIMEOUT_S = 120


@pytest.fixture
def twin(tmp_path):
    robot = OrcaTwin(OrcaTwinConfig(id="twin", calibration_dir=tmp_path, seed=3))
    robot.connect()
    yield robot
    if robot.is_connected:
        robot.disconnect()


def test_lerobot_builds_the_plugins_from_their_configs(tmp_path):
    from lerobot.robots import RobotConfig
    from lerobot.robots.utils import make_robot_from_config
    from lerobot.teleoperators import TeleoperatorConfig
    from lerobot.teleoperators.utils import make_teleoperator_from_config

    import lerobot_robot_orca  # noqa: F401  the plugin module lerobot imports

    assert {"orca_hand", "orca_twin"} <= set(RobotConfig.get_known_choices())
    assert {"orca_sweep", "orca_replay"} <= set(TeleoperatorConfig.get_known_choices())
    assert type(make_robot_from_config(OrcaTwinConfig(calibration_dir=tmp_path))) is OrcaTwin
    assert type(make_teleoperator_from_config(OrcaSweepConfig(calibration_dir=tmp_path))) is OrcaSweep


def test_twin_has_the_hands_features(twin, tmp_path):
    from orca_lerobot.robots.orca_hand import OrcaHand, OrcaHandConfig

    real = OrcaHand(OrcaHandConfig(mock=True, calibration_dir=tmp_path))  # not connected: features need no hand
    assert twin.observation_features == real.observation_features == features.observation_features()
    assert twin.action_features == real.action_features == features.action_features()
    obs = twin.get_observation()
    assert list(obs) == features.state_names()
    assert (
        obs[features.state_key("goal", "omega_x")] == 0.0
        and 0.5 <= abs(obs[features.state_key("goal", "omega_z")]) <= 1.5
    )


def test_twin_steps_once_per_action_with_the_hands_command_path(twin):
    home = twin.shaper.applied[0].copy()
    target = home.copy()
    target[H.joint_index("index_mcp")] = H.ROM_HIGH[H.joint_index("index_mcp")]
    target[H.WRIST_INDEX] = 0.3
    for step in range(1, 6):
        before = twin.shaper.applied[0].copy()
        sent = features.action_to_vector(twin.send_action(features.vector_to_action(target)))
        assert twin.batch.episode_step[0] == step
        assert np.all(np.abs(sent - before) <= twin.config.max_step_rad + 1e-12)
        assert sent[H.WRIST_INDEX] == 0.0
        # the task applied exactly the command the robot reports (its EMA undone, then redone)
        np.testing.assert_allclose(twin.batch.applied[0], sent, atol=1e-12)
    obs = twin.get_observation()
    np.testing.assert_allclose(
        [obs[features.state_key("prev_command", n)] for n in H.JOINT_NAMES],
        twin.batch.observations()["observation.prev_command"][0],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        [obs[features.state_key("prev_action", n)] for n in H.JOINT_NAMES], H.clamp_to_rom(target)
    )
    assert np.isfinite(list(obs.values())).all()
    bad = features.vector_to_action(target)
    bad["ring_abd.pos"] = float("nan")
    with pytest.raises(ValueError, match="ring_abd"):
        twin.send_action(bad)


def test_twin_and_hand_shape_a_target_sequence_identically(twin):
    from orca_lerobot.command import CommandShaper
    from orca_lerobot.robots.orca_hand import OrcaHandConfig

    real = OrcaHandConfig()  # the real hand's defaults
    hand_shaper = CommandShaper(real.ema_alpha, real.max_step_rad, real.hold_wrist_zero)
    hand_shaper.reset(twin.batch.applied[0])
    rng = np.random.default_rng(0)
    for _ in range(10):
        target = H.action_to_joint(rng.uniform(-1, 1, H.NUM_JOINTS))
        sent = features.action_to_vector(twin.send_action(features.vector_to_action(target)))
        np.testing.assert_allclose(sent, hand_shaper(target), atol=1e-12)


@pytest.mark.parametrize("group", ["abd", "mcp", "pip", "dip", "all"])
@pytest.mark.parametrize("pattern", ["sine", "ramp", "hold"])
def test_sweep_moves_only_its_group_inside_the_rom(tmp_path, group, pattern):
    teleop = OrcaSweep(
        OrcaSweepConfig(group=group, pattern=pattern, amplitude=1.0, period_s=1.0, calibration_dir=tmp_path)
    )
    teleop.connect()
    q = np.stack([features.action_to_vector(teleop.get_action()) for _ in range(40)])
    assert np.all(q >= H.ROM_LOW - 1e-12) and np.all(q <= H.ROM_HIGH + 1e-12)
    moving = q.max(0) - q.min(0) > 1e-6
    expected = np.zeros(H.NUM_JOINTS, dtype=bool)
    expected[[i for i, j in enumerate(H.JOINTS) if j.group != "wrist" and group in (j.group, "all")]] = True
    np.testing.assert_array_equal(moving, expected)
    assert np.all(q[:, H.WRIST_INDEX] == 0.0)
    np.testing.assert_allclose(q[0], teleop.center)  # every pattern starts at the home pose
    np.testing.assert_allclose(q[20], q[0], atol=1e-9)  # and is periodic (20 ticks = 1 s)


# ---------------------------------------------------------------------- lerobot-record end to end


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """One 2 s episode recorded by lerobot's own lerobot-record, unchanged, on the twin with the sweep."""
    tmp = tmp_path_factory.mktemp("record")
    root = tmp / "dataset"
    exe = Path(sys.executable).with_name("lerobot-record")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "lerobot.scripts.lerobot_record"]
    cmd += [
        "--robot.type=orca_twin",
        "--robot.id=twin",
        f"--robot.calibration_dir={tmp / 'calibration'}",
        "--teleop.type=orca_sweep",
        "--teleop.group=mcp",
        f"--teleop.calibration_dir={tmp / 'calibration'}",
        "--dataset.repo_id=local/test",
        f"--dataset.root={root}",
        "--dataset.fps=20",
        f"--dataset.episode_time_s={EPISODE_S}",
        "--dataset.num_episodes=1",
        "--dataset.single_task=rotate the cube",
        "--dataset.push_to_hub=false",
        "--dataset.video=false",
        "--dataset.no_stamp=true",
        "--display_data=false",
        "--play_sounds=false",
    ]
    env = {**os.environ, "HF_LEROBOT_HOME": str(tmp / "home"), "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=RECORD_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return root


def test_lerobot_record_writes_a_dataset_of_the_robots_layout(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/test", root=recorded)
    assert ds.num_episodes == 1 and ds.fps == 20 and ds.meta.robot_type == "orca_twin"
    assert ds.features["observation.state"]["names"] == features.state_names()
    assert ds.features["action"]["names"] == features.action_names()
    assert 0.8 * EPISODE_S * 20 <= ds.num_frames <= EPISODE_S * 20 + 1
    state = np.stack([ds[i]["observation.state"].numpy() for i in range(ds.num_frames)])
    action = np.stack([ds[i]["action"].numpy() for i in range(ds.num_frames)])
    split = features.to_schema({"observation.state": state, "action": action})
    assert split["observation.joint_pos"].shape == (ds.num_frames, 17) and split["observation.goal"].shape[1] == 6
    assert np.isfinite(state).all() and np.all(action >= H.ROM_LOW - 1e-6) and np.all(action <= H.ROM_HIGH + 1e-6)
    # the recorded action is the sweep's (teleop) target; the mcp joints sweep, the rest hold
    assert np.ptp(action[:, H.group_indices("mcp")], axis=0).min() > 0.05
    assert np.ptp(action[:, H.group_indices("pip")], axis=0).max() < 1e-6
    # prev_action at frame t+1 is the target sent at frame t
    np.testing.assert_allclose(split["observation.prev_action"][1:], action[:-1], atol=1e-6)


def test_replay_plays_back_the_recorded_episode_then_holds(recorded, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/test", root=recorded)
    expected = np.stack([ds[i]["action"].numpy() for i in range(ds.num_frames)])
    teleop = OrcaReplay(OrcaReplayConfig(repo_id="local/test", root=recorded, episode=0, calibration_dir=tmp_path))
    teleop.connect()
    got = np.stack([features.action_to_vector(teleop.get_action()) for _ in range(ds.num_frames + 3)])
    np.testing.assert_allclose(got[: ds.num_frames], expected, atol=1e-6)
    np.testing.assert_allclose(got[ds.num_frames :], np.repeat(expected[-1:], 3, axis=0), atol=1e-6)
    assert teleop.finished


def test_replay_of_a_missing_dataset_or_episode_is_a_clear_error(recorded, tmp_path):
    missing = tmp_path / "no_such_dataset"
    with pytest.raises(FileNotFoundError, match="no LeRobot dataset at .*no_such_dataset"):
        OrcaReplay(OrcaReplayConfig(repo_id="local/none", root=missing, calibration_dir=tmp_path)).connect()
    with pytest.raises(ValueError, match="episode 7 is not in"):
        OrcaReplay(OrcaReplayConfig(repo_id="local/test", root=recorded, episode=7, calibration_dir=tmp_path)).connect()


def test_replay_reads_the_schema_writers_bare_joint_names(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    names = list(reversed(H.JOINT_NAMES))  # bare names, another column order
    ds = LeRobotDataset.create(
        "local/schema",
        fps=20,
        root=tmp_path / "schema",
        features={"action": {"dtype": "float32", "shape": (17,), "names": names}},
        use_videos=False,
    )
    rows = np.linspace(H.ROM_LOW, H.ROM_HIGH, 5).astype(np.float32)
    for row in rows:
        ds.add_frame({"action": row[::-1].copy(), "task": "replay"})
    ds.save_episode()
    ds.finalize()
    teleop = OrcaReplay(OrcaReplayConfig(repo_id="local/schema", root=tmp_path / "schema", calibration_dir=tmp_path))
    teleop.connect()
    got = np.stack([features.action_to_vector(teleop.get_action()) for _ in range(5)])
    np.testing.assert_allclose(got, rows, atol=1e-6)


@pytest.mark.flaky(reruns=2, reruns_delay=1)  # a 20 Hz real-time loop: a loaded machine drops frames
def test_lerobot_rollout_runs_pt_on_the_twin_and_the_recording_converts_to_the_schema(tiny_pt, lerobot_cli, tmp_path):
    """The deployment path: a pt policy driving the twin through lerobot-rollout, recorded, then
    split into the shared schema (LeRobot packs robot floats into one observation.state)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from orca_lerobot import schema as S
    from orca_lerobot.data.convert import to_schema

    rec = tmp_path / "rollout_twin"
    r = lerobot_cli(
        "lerobot-rollout",
        "--robot.type=orca_twin",
        f"--policy.path={tiny_pt}",
        "--strategy.type=episodic",
        "--strategy.reset_to_initial_position=false",
        "--dataset.repo_id=local/rollout_twin",
        f"--dataset.root={rec}",
        "--dataset.num_episodes=1",
        "--dataset.episode_time_s=3",
        "--dataset.reset_time_s=0",
        "--dataset.push_to_hub=false",
        "--dataset.video=false",
        "--dataset.fps=20",
        "--fps=20",
        "--play_sounds=false",
        "--return_to_initial_position=false",
    )
    assert r.returncode == 0, r.stderr[-3000:]
    out = to_schema(rec, tmp_path / "schema", "local/rollout_twin")
    ds = LeRobotDataset("local/rollout_twin", root=out)
    assert set(S.REAL_FEATURES) <= set(ds.features) and not any(S.is_privileged(k) for k in ds.features)
    assert ds.meta.robot_type == S.ROBOT_TYPE and len(ds) >= 20, len(ds)  # of 60 at 20 Hz: a loaded machine lags
    item = ds[len(ds) - 1]
    assert np.isfinite(item["observation.joint_pos"].numpy()).all()
    assert abs(float(item["observation.goal"][2])) > 0  # the commanded speed made it through
