"""The stages end to end under faults: an interrupted collect (SIGINT twice, SIGTERM, SIGKILL)
leaves a valid dataset of complete episodes or a .partial that `orca-lerobot recover-partial`
recovers; a corrupted dataset cannot become a shipped policy."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from orca_lerobot.data.destination import JOURNAL, journal_episodes
from orca_lerobot.data.episode_info import read_episode_info
from orca_lerobot.data.validate import validate_dataset
from orca_lerobot.data.writer import partial_path

CLI = str(Path(sys.executable).parent / "orca-lerobot")
DATA = "data/chunk-000/file-000.parquet"


def start_collect(actor: Path, root: Path, log: Path) -> subprocess.Popen:
    """A collect that would run for minutes: 0.5 s episodes, thousands of them."""
    args = [
        CLI,
        "collect",
        f"--actor={actor}",
        f"--root={root}",
        "--repo_id=local/faults",
        "--episodes=100000",
        "--sim.num_envs=4",
        "--sim.nthread=1",
        "--sim.task.episode_seconds=0.5",
        "--min_episode_steps=5",
        "--progress=false",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
    with log.open("w") as f:
        return subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, env=env)


def wait_for_episodes(p: subprocess.Popen, root: Path, n: int, log: Path) -> None:
    deadline = time.time() + 120
    while len(journal_episodes(partial_path(root))) < n:
        assert p.poll() is None, log.read_text()[-3000:]
        assert time.time() < deadline, "collect wrote no episodes in 120 s"
        time.sleep(0.05)


def assert_valid_dataset(root: Path, at_least: int) -> int:
    problems = validate_dataset(root, repo_id="local/faults")
    assert not problems, "\n".join(map(str, problems))
    episodes = read_episode_info(root)
    assert len(episodes) >= at_least and not partial_path(root).exists()
    return len(episodes)


def test_a_second_ctrl_c_20_ms_after_the_first_keeps_the_complete_episodes(random_teacher, tmp_path):
    root, log = tmp_path / "ds", tmp_path / "collect.log"
    p = start_collect(random_teacher, root, log)
    wait_for_episodes(p, root, 2, log)
    p.send_signal(signal.SIGINT)
    time.sleep(0.02)  # a user pressing twice
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=120)
    out = log.read_text()
    assert rc != 0 and "interrupted by SIGINT" in out, out[-3000:]
    assert "KeyboardInterrupt" not in out and "Error" not in out.splitlines()[-1], out[-3000:]
    assert_valid_dataset(root, at_least=2)


def test_sigterm_then_signals_throughout_the_finalize_keep_the_complete_episodes(random_teacher, tmp_path):
    """SIGTERM (timeout, docker stop, Slurm) keeps what SIGINT keeps, and signals arriving every
    10 ms while the dataset is finalized do not interrupt the write."""
    root, log = tmp_path / "ds", tmp_path / "collect.log"
    p = start_collect(random_teacher, root, log)
    wait_for_episodes(p, root, 2, log)
    p.send_signal(signal.SIGTERM)
    deadline = time.time() + 120
    while p.poll() is None and time.time() < deadline:
        if "stopping after this step" in log.read_text():
            p.send_signal(signal.SIGINT)
        time.sleep(0.01)
    rc = p.wait(timeout=10)
    out = log.read_text()
    assert rc != 0 and "interrupted by SIGTERM" in out and "SIGINT again" in out, out[-3000:]
    assert "KeyboardInterrupt" not in out and "Error" not in out.splitlines()[-1], out[-3000:]
    assert_valid_dataset(root, at_least=2)


def test_sigkilled_collect_leaves_a_partial_that_recover_partial_turns_into_the_dataset(random_teacher, tmp_path):
    root, log = tmp_path / "ds", tmp_path / "collect.log"
    p = start_collect(random_teacher, root, log)
    wait_for_episodes(p, root, 3, log)
    p.kill()
    p.wait(timeout=60)
    partial = partial_path(root)
    journaled = len(journal_episodes(partial))
    assert not root.exists() and journaled >= 3
    # the next collect at that root refuses, naming what the partial holds and the command
    from orca_lerobot.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["collect", f"--actor={random_teacher}", f"--root={root}", "--episodes=1"])
    assert f"orca-lerobot recover-partial {root}" in str(exc.value.code)
    assert (partial / JOURNAL).is_dir()
    main(["recover-partial", str(root)])
    assert assert_valid_dataset(root, at_least=journaled) == journaled
    card = (root / "README.md").read_text()
    assert "orca-lerobot collect" in card


def test_recover_partial_refuses_what_it_cannot_recover(tmp_path):
    from orca_lerobot.cli import main

    with pytest.raises(SystemExit, match="nothing to recover"):
        main(["recover-partial", str(tmp_path / "nothing")])
    foreign = partial_path(tmp_path / "ds")
    foreign.mkdir()
    (foreign / "mine.txt").write_text("keep")
    with pytest.raises(SystemExit, match="left as it is"):
        main(["recover-partial", str(tmp_path / "ds")])
    assert (foreign / "mine.txt").read_text() == "keep"


# ------------------------------------------------------------------------ corrupted data, no policy


def nan_in_joint_pos(root: Path) -> None:
    t = pq.read_table(root / DATA)
    col = t.column("observation.joint_pos").combine_chunks()
    values = np.asarray(col.flatten()).reshape(len(col), -1).copy()
    values[30, 4] = np.nan
    arr = pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])
    pq.write_table(
        t.set_column(t.column_names.index("observation.joint_pos"), "observation.joint_pos", arr), root / DATA
    )


def nan_in_stats(root: Path) -> None:
    stats = json.loads((root / "meta/stats.json").read_text())
    stats["observation.joint_pos"]["std"][3] = float("nan")
    (root / "meta/stats.json").write_text(json.dumps(stats))


@pytest.mark.parametrize("corrupt", [nan_in_joint_pos, nan_in_stats], ids=["nan-data", "nan-stats"])
def test_a_corrupted_dataset_cannot_produce_a_shipped_policy(tiny_dataset, tmp_path, corrupt):
    from orca_lerobot.cli import main

    root = Path(shutil.copytree(tiny_dataset["root"], tmp_path / "bad"))
    corrupt(root)
    out = tmp_path / "run"
    args = [
        "train-pt",
        "--policy.type=pt",
        "--dataset.repo_id=local/bad",
        f"--dataset.root={root}",
        "--steps=2",
        "--batch_size=8",
        f"--output_dir={out}",
        "--policy.device=cpu",
        "--wandb.enable=false",
        "--policy.n_obs_steps=3",
    ]
    with pytest.raises(SystemExit) as exc:
        main(args)
    msg = str(exc.value.code)
    assert str(root) in msg and "NaN" in msg and "\n" not in msg
    assert not out.exists()  # nothing that blocks the rerun
    with pytest.raises(SystemExit):
        main(["ship-policy", "--run", str(out), "--out", str(tmp_path / "policies" / "bad"), "--trials", "1"])
    assert not (tmp_path / "policies").exists()


def test_ship_policy_refuses_non_finite_weights(tiny_pt, tmp_path):
    from safetensors.numpy import load_file, save_file

    from orca_lerobot.cli import main

    run = tmp_path / "run"
    model = run / "checkpoints" / "last" / "pretrained_model"
    shutil.copytree(tiny_pt, model)
    weights = load_file(model / "model.safetensors")
    name = sorted(k for k, v in weights.items() if v.dtype.kind == "f")[0]
    weights[name][...] = np.nan
    save_file(weights, model / "model.safetensors")
    with pytest.raises(SystemExit) as exc:
        main(["ship-policy", "--run", str(run), "--out", str(tmp_path / "shipped"), "--trials", "1", "--seconds", "1"])
    msg = str(exc.value.code)
    assert "non-finite" in msg and name in msg and "model.safetensors" in msg
    assert not (tmp_path / "shipped").exists()


def test_a_collect_that_fails_after_complete_episodes_keeps_them_recoverable(
    random_teacher, tmp_path, monkeypatch, capsys
):
    """A failure mid-collect (here: the disk refuses the third episode) keeps the journaled
    complete episodes and says how to recover them, instead of deleting the .partial."""
    from orca_lerobot.cli import main
    from orca_lerobot.data.writer import OrcaDatasetWriter
    from orca_lerobot.rollout.collect import collect_short

    original, calls = OrcaDatasetWriter.add_episode, []

    def failing(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(OrcaDatasetWriter, "add_episode", failing)
    root = tmp_path / "ds"
    with pytest.raises(OSError, match="No space left"):
        collect_short(random_teacher, root, "local/faults", episodes=6, episode_seconds=0.5, num_envs=2)
    assert f"orca-lerobot recover-partial {root}" in capsys.readouterr().err
    assert len(journal_episodes(partial_path(root))) == 2 and not root.exists()
    monkeypatch.setattr(OrcaDatasetWriter, "add_episode", original)
    main(["recover-partial", str(root)])
    assert assert_valid_dataset(root, at_least=2) == 2
