"""Checks between stages: stats, impossible-but-finite values, train-pt's dataset and loss, and
messages that fit on a line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from test_mcap_ingest import COMMANDS, MOTORS, SENSORS, config, make_messages, refused, write_bag

from orca_lerobot import schema
from orca_lerobot.cli import main
from orca_lerobot.data.validate import validate_dataset
from orca_lerobot.data.writer import OrcaDatasetWriter

REPO = Path(__file__).resolve().parents[1]
DATA = "data/chunk-000/file-000.parquet"


@pytest.fixture
def copy(tiny_dataset, tmp_path) -> Path:
    return Path(shutil.copytree(tiny_dataset["root"], tmp_path / "tiny"))


def problems_text(root: Path) -> str:
    return "\n".join(map(str, validate_dataset(root, load=False)))


def edit_column(root: Path, key: str, row: int, col: int, value: float) -> None:
    t = pq.read_table(root / DATA)
    c = t.column(key).combine_chunks()
    v = np.asarray(c.flatten()).reshape(len(c), -1).copy()
    v[row, col] = value
    arr = pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1)), v.shape[1])
    pq.write_table(t.set_column(t.column_names.index(key), key, arr), root / DATA)


# ---------------------------------------------------------------------------------- 6: meta/stats.json


def test_missing_stats_is_a_problem(copy):
    (copy / "meta/stats.json").unlink()
    assert "meta/stats.json: missing" in problems_text(copy)


def test_nan_shape_and_inconsistent_stats_are_problems(copy):
    stats = json.loads((copy / "meta/stats.json").read_text())
    stats["observation.joint_pos"]["std"][2] = float("nan")
    stats["observation.joint_vel"]["mean"] = stats["observation.joint_vel"]["mean"][:5]
    stats["action"]["max"] = [m + 1.0 for m in stats["action"]["max"]]
    (copy / "meta/stats.json").write_text(json.dumps(stats))
    text = problems_text(copy)
    assert "meta/stats.json, key observation.joint_pos: NaN or inf in std" in text
    assert "meta/stats.json, key observation.joint_vel: mean of shape [5]" in text
    assert "meta/stats.json, key action: not the data's statistics: max" in text


# ------------------------------------------------------------------------ 8: finite but impossible


def test_a_joint_far_outside_its_rom_is_named_by_joint_episode_and_frame(copy):
    edit_column(copy, "observation.joint_pos", 100, 7, 1e6)  # middle_mcp
    edit_column(copy, "observation.joint_vel", 100, 7, 2e7)
    text = problems_text(copy)
    assert "key observation.joint_pos, episode 1, frame 20: middle_mcp outside the joint's ROM" in text
    assert "key observation.joint_vel, episode 1, frame 20: middle_mcp faster than" in text


def test_a_one_frame_episode_is_refused_by_validation(tmp_path):
    w = OrcaDatasetWriter("local/t", tmp_path / "ds", privileged=False)
    for length in (20, 1):
        w.add_episode(
            {k: np.zeros((length, *ft["shape"]), np.float32) for k, ft in schema.features(False).items()}, "t"
        )
    w.finalize()
    assert "episode 1: 1 frame(s), fewer than min_episode_frames" in problems_text(tmp_path / "ds")


def test_ingest_refuses_an_impossible_joint_angle(tmp_path):
    messages = make_messages(seconds=1.0)
    sensors = [m for m in messages if m["topic"] == SENSORS]
    sensors[10]["msg"]["position"][4] = 1e6
    msg = refused(
        tmp_path, write_bag(tmp_path / "b.mcap", messages), "observation.joint_pos", "outside the joint's ROM"
    )
    assert "1e+06" in msg


def test_ingest_refuses_an_episode_too_short(tmp_path):
    bag = write_bag(tmp_path / "b.mcap", make_messages(seconds=1.0))
    refused(tmp_path, bag, "fewer than bounds.min_episode_frames", cfg=config(episode_seconds=0.05))


# ------------------------------------------------------------------------ 11: capped messages


def test_ten_thousand_unknown_joint_names_make_a_short_message(tmp_path):
    messages = make_messages(seconds=1.0)
    for m in messages:
        if m["topic"] == MOTORS:
            m["msg"]["name"] = m["msg"]["name"] + [f"extra_{i}" for i in range(10_000)]
            m["msg"]["position"] = m["msg"]["position"] + [0.0] * 10_000
    msg = refused(tmp_path, write_bag(tmp_path / "b.mcap", messages), "unknown joint names", "and 9,990 more")
    assert len(msg) < 2000


# ------------------------------------------------------------------------ 9 and 5: train-pt


def train_pt(root: Path, out: Path, *extra: str) -> str:
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "train-pt",
                "--policy.type=pt",
                "--dataset.repo_id=local/tiny",
                f"--dataset.root={root}",
                "--steps=3",
                "--batch_size=8",
                f"--output_dir={out}",
                "--policy.device=cpu",
                "--wandb.enable=false",
                "--policy.n_obs_steps=3",
                *extra,
            ]
        )
    msg = str(exc.value.code)
    assert "\n" not in msg
    return msg


def set_info(root: Path, change) -> None:
    info = json.loads((root / "meta/info.json").read_text())
    change(info)
    (root / "meta/info.json").write_text(json.dumps(info))


@pytest.mark.parametrize(
    "damage,expected",
    [
        (lambda r: set_info(r, lambda i: i.update(fps=30)), "fps is 30"),
        (lambda r: shutil.rmtree(r / "meta/episodes"), "meta/episodes/: no parquet file"),
        (
            lambda r: set_info(r, lambda i: i["features"]["observation.joint_pos"].update(shape=[16])),
            "key observation.joint_pos: shape [16]",
        ),
    ],
    ids=["fps-30", "no-meta-episodes", "shape"],
)
def test_train_pt_refuses_a_wrong_dataset_before_writing_anything(copy, tmp_path, damage, expected):
    damage(copy)
    out = tmp_path / "run"
    msg = train_pt(copy, out)
    assert str(copy) in msg and expected in msg
    assert not out.exists()


def test_train_pt_names_a_mistyped_root(tmp_path):
    msg = train_pt(tmp_path / "no_such_dataset", tmp_path / "run")
    assert f"--dataset.root {tmp_path / 'no_such_dataset'}: folder not found" in msg
    assert not (tmp_path / "run").exists()


def test_train_pt_stops_on_a_non_finite_loss_naming_the_step_and_term(tiny_dataset, tmp_path):
    msg = train_pt(Path(tiny_dataset["root"]), tmp_path / "run", "--policy.optimizer_lr=1e20", "--steps=4")
    assert "non-finite loss" in msg and "step " in msg and "loss_" in msg
    assert not (tmp_path / "run" / "checkpoints").exists()


# ------------------------------------------------------------------------ 10: one-line messages


def test_a_yaml_with_an_unknown_key_is_one_line_naming_file_and_key(tmp_path):
    cfg = tmp_path / "collect.yaml"
    cfg.write_text("episodes: 2\nbogus_key: 3\n")
    with pytest.raises(SystemExit) as exc:
        main(["collect", "--config", str(cfg)])
    msg = str(exc.value.code)
    assert str(cfg) in msg and "bogus_key" in msg and "\n" not in msg


def test_ingest_out_that_is_a_file_or_read_only_is_one_line(tmp_path):
    bag = write_bag(tmp_path / "b.mcap", make_messages(seconds=1.0))
    cfg = str(REPO / "configs/mcap_ingest.yaml")
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(SystemExit) as exc:
        main(["ingest-mcap", str(bag), "--out", str(f), "--overwrite", "--config", cfg])
    assert str(f) in str(exc.value.code) and "\n" not in str(exc.value.code)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if (ro / "probe").exists() or _writable(ro):
            pytest.skip("running as a user that ignores permissions (root)")
        with pytest.raises(SystemExit) as exc:
            main(["ingest-mcap", str(bag), "--out", str(ro / "ds"), "--config", cfg])
        assert str(ro) in str(exc.value.code) and "\n" not in str(exc.value.code)
    finally:
        ro.chmod(0o700)


def _writable(folder: Path) -> bool:
    try:
        (folder / "probe").write_text("")
    except PermissionError:
        return False
    (folder / "probe").unlink()
    return True


def test_mcap_ingest_error_is_unchanged_by_the_cli(tmp_path):
    """Ingest's own errors stay one line with the bag named (a regression guard for the handler)."""
    messages = [m for m in make_messages(seconds=1.0) if m["topic"] != COMMANDS]
    bag = write_bag(tmp_path / "b.mcap", messages)
    with pytest.raises(SystemExit) as exc:
        main(
            ["ingest-mcap", str(bag), "--out", str(tmp_path / "ds"), "--config", str(REPO / "configs/mcap_ingest.yaml")]
        )
    assert "b.mcap" in str(exc.value.code) and "\n" not in str(exc.value.code)
