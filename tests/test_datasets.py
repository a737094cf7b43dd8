"""Datasets: validation, card, Hub push (offline), DAgger aggregation, recipes, the writer's stats."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from orca_lerobot import cli, schema
from orca_lerobot.data.episode_info import read_episode_info
from orca_lerobot.data.validate import validate_dataset
from orca_lerobot.data.writer import OrcaDatasetWriter, partial_path

REPO = Path(__file__).resolve().parents[1]
DATA = "data/chunk-000/file-000.parquet"


def checksums(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in root.rglob("*") if p.is_file()
    }


@pytest.fixture
def copy(tiny_dataset, tmp_path) -> Path:
    """A copy of the tiny dataset to corrupt."""
    return Path(shutil.copytree(tiny_dataset["root"], tmp_path / "tiny"))


def messages(problems) -> str:
    return "\n".join(map(str, problems))


# ------------------------------------------------------------------------------------------ validate


def test_good_dataset_passes_and_is_untouched(tiny_dataset, capsys):
    root = Path(tiny_dataset["root"])
    before = checksums(root)
    assert validate_dataset(root, expect="sim") == []
    cli.main(["validate-dataset", str(root), "--repo-id", "local/tiny", "--expect", "sim"])
    assert "OK" in capsys.readouterr().out
    assert checksums(root) == before


def _rewrite_data(root: Path, edit) -> None:
    path = root / DATA
    table = pq.read_table(path)
    pq.write_table(edit(table), path)


def _set_vector(table: pa.Table, key: str, row: int, col: int, value: float) -> pa.Table:
    c = table.column(key).combine_chunks()
    d = c.type.list_size
    flat = np.asarray(c.flatten()).copy()
    flat[row * d + col] = value
    new = pa.FixedSizeListArray.from_arrays(pa.array(flat, pa.float32()), d)
    return table.set_column(table.column_names.index(key), key, new)


def _row_of(table: pa.Table, episode: int, frame: int) -> int:
    ep, fi = table.column("episode_index").to_numpy(), table.column("frame_index").to_numpy()
    return int(np.flatnonzero((ep == episode) & (fi == frame))[0])


def test_nan_is_found_by_key_episode_and_frame(copy):
    def edit(t):
        return _set_vector(t, "observation.joint_pos", _row_of(t, 3, 17), 5, np.nan)

    _rewrite_data(copy, edit)
    problems = validate_dataset(copy, load=False)
    assert len(problems) == 1, messages(problems)
    p = problems[0]
    assert (p.where, p.key, p.episode, p.frame) == (DATA, "observation.joint_pos", 3, 17)
    assert "NaN" in str(p) and DATA in str(p)


def test_missing_key_fails_in_schema_and_in_lerobot(copy):
    key = "observation.motor_vel"
    info = json.loads((copy / "meta/info.json").read_text())
    del info["features"][key]
    (copy / "meta/info.json").write_text(json.dumps(info, indent=4))
    problems = validate_dataset(copy)
    text = messages(problems)
    assert any(p.key == key and "schema key missing" in p.message for p in problems), text
    assert any(p.key == key and p.where == DATA and "not in meta/info.json" in p.message for p in problems), text
    assert any(p.where == "LeRobotDataset" and "does not load" in p.message for p in problems), text


def test_missing_privileged_key_fails_for_sim_only(copy):
    key = schema.PRIVILEGED_PREFIX + "joint_vel"
    info = json.loads((copy / "meta/info.json").read_text())
    del info["features"][key]
    (copy / "meta/info.json").write_text(json.dumps(info, indent=4))
    _rewrite_data(copy, lambda t: t.drop_columns([key]))
    for expect in ("sim", None):  # None: the other privileged keys say simulation
        problems = validate_dataset(copy, expect=expect, load=False)
        assert [(p.key, "schema key missing" in p.message) for p in problems] == [(key, True)], messages(problems)
    text = messages(validate_dataset(copy, expect="real", load=False))
    assert "privileged key in a real dataset" in text and "object_pos" not in text


def test_wrong_fps_fails(copy):
    info = json.loads((copy / "meta/info.json").read_text())
    info["fps"] = 30
    (copy / "meta/info.json").write_text(json.dumps(info, indent=4))
    problems = validate_dataset(copy, load=False)
    assert any(p.where == "meta/info.json" and "fps is 30" in p.message for p in problems), messages(problems)


def test_broken_timestamps_fail(copy):
    def edit(t):
        ts = t.column("timestamp").to_numpy().copy()
        r = _row_of(t, 5, 40)
        ts[r], ts[r + 1] = ts[r + 1], ts[r]  # two frames swapped
        return t.set_column(t.column_names.index("timestamp"), "timestamp", pa.array(ts, pa.float32()))

    _rewrite_data(copy, edit)
    problems = validate_dataset(copy, load=False)
    text = messages(problems)
    assert any(p.episode == 5 and p.frame == 41 and "do not increase" in p.message for p in problems), text
    assert any(p.episode == 5 and p.frame == 40 and "frame_index / fps" in p.message for p in problems), text
    assert {p.episode for p in problems} == {5}, text


def test_episode_boundaries_and_sidecar_are_checked(copy):
    path = next((copy / "meta/episodes").rglob("*.parquet"))
    table = pq.read_table(path)
    to = table.column("dataset_to_index").to_numpy().copy()
    to[2] += 1
    pq.write_table(
        table.set_column(table.column_names.index("dataset_to_index"), "dataset_to_index", pa.array(to)), path
    )
    sidecar = copy / schema.EPISODE_INFO
    sidecar.write_text("\n".join(sidecar.read_text().splitlines()[:-1]) + "\n")
    problems = validate_dataset(copy, load=False)
    text = messages(problems)
    assert any(p.episode == 2 and "[from, to)" in p.message for p in problems), text
    assert any(p.where == schema.EPISODE_INFO and "23 rows for 24 episodes" in p.message for p in problems), text


def test_cli_exit_code_one_on_problems(copy, capsys):
    info = json.loads((copy / "meta/info.json").read_text())
    info["fps"] = 25
    (copy / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(SystemExit) as exit_:
        cli.main(["validate-dataset", str(copy), "--no-load"])
    assert exit_.value.code not in (0, None)
    assert "fps is 25" in capsys.readouterr().out


# ---------------------------------------------------------------------------------------------- card


def test_collect_writes_the_card(tiny_dataset):
    root = Path(tiny_dataset["root"])
    card = (root / "README.md").read_text()
    assert card.startswith("---") and "LeRobot" in card and "robotics" in card  # LeRobot's template
    for key in schema.features(True):
        assert f"| `{key}` |" in card
    assert "| **episodes** | 24 |" in card and "| **frames** | 1920 |" in card
    assert "simulation (24)" in card and "55 (24)" in card and "cube_friction" in card
    assert "[0.3, 1.0]" in card  # a configured randomization range
    assert "episode_seconds: 4.0" in card  # the config that made it
    provenance = json.loads((root / "meta/orca_provenance.json").read_text())
    assert provenance["tool"] == "orca-lerobot collect"


def test_ingest_mcap_cli_writes_the_card_with_its_command(tmp_path):
    import test_mcap_ingest as T

    bag = T.write_bag(tmp_path / "run1.mcap", T.make_messages(seconds=1.0, pose=True))
    cfg = tmp_path / "ingest.yaml"
    c = T.config(pose=True)
    import draccus

    with cfg.open("w") as f:
        draccus.dump(c, f)
    out = tmp_path / "real"
    cli.main(["ingest-mcap", str(bag), "--out", str(out), "--config", str(cfg)])
    card = (out / "README.md").read_text()
    assert "mcap (1)" in card and "`run1.mcap`" in card and "orca-lerobot ingest-mcap" in card
    assert "| `observation.privileged.object_pos` |" in card and "privileged.joint_pos" not in card
    assert validate_dataset(out, expect="real", load=False) == []


# ----------------------------------------------------------------------------------------------- hub


def test_push_refuses_offline_at_once_and_leaves_the_dataset(tiny_dataset, monkeypatch):
    from huggingface_hub import constants

    from orca_lerobot.data.hub import HubUnavailableError, push_dataset

    root = Path(tiny_dataset["root"])
    before = checksums(root)
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)
    t0 = time.perf_counter()
    with pytest.raises(HubUnavailableError, match="offline"):
        push_dataset(root, "user/tiny")
    assert time.perf_counter() - t0 < 2.0
    assert checksums(root) == before


def test_push_to_an_unreachable_endpoint_fails_fast(tiny_dataset, monkeypatch, capsys):
    from huggingface_hub import constants

    root = Path(tiny_dataset["root"])
    before = checksums(root)
    endpoint = "http://127.0.0.1:9"  # discard port on loopback: nothing listens
    monkeypatch.setenv("HF_HUB_OFFLINE", "0")
    monkeypatch.setenv("HF_ENDPOINT", endpoint)
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", False)
    monkeypatch.setattr(constants, "ENDPOINT", endpoint)
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as exit_:
        cli.main(["push-dataset", str(root), "--repo-id", "user/tiny", "--private"])
    assert time.perf_counter() - t0 < 5.0
    message = str(exit_.value)
    assert endpoint in message and "auth login" in message
    assert checksums(root) == before


# ------------------------------------------------------------------------------------------ aggregate


@pytest.fixture(scope="session")
def dagger_round(tmp_path_factory, random_teacher):
    """A small DAgger-style round: a second random policy acts, the teacher labels, beta = 0.5."""
    import torch

    from orca_lerobot.rollout.collect import CollectConfig, collect
    from orca_lerobot.rollout.rsl_rl_policy import actor_model_cfg, build_actor, export_policy
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.sim.task import TaskConfig
    from orca_lerobot.teacher.config import PPOConfig

    torch.manual_seed(1)
    p = PPOConfig()
    model_cfg = actor_model_cfg(p.actor_hidden_dims, p.activation, p.init_std)
    model = build_actor({"teacher": 81}, "teacher", model_cfg)
    student = export_policy(model, "teacher", {"teacher": 81}, model_cfg, tmp_path_factory.mktemp("student"), {})
    root = tmp_path_factory.mktemp("round") / "round1"
    task = dataclasses.replace(TaskConfig(), episode_seconds=2.0)
    cfg = CollectConfig(
        actor=str(student),
        labeler=str(random_teacher),
        beta=0.5,
        episodes=6,
        root=str(root),
        repo_id="local/round1",
        sim=SimConfig(num_envs=6, nthread=1, seed=500, task=task),
        progress=False,
        min_episode_steps=5,
    )
    return collect(cfg)


def test_aggregate_two_rounds(tiny_dataset, dagger_round, tmp_path, capsys):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    a, b = Path(tiny_dataset["root"]), Path(dagger_round["root"])
    out = tmp_path / "agg"
    cli.main(["aggregate-datasets", str(a), str(b), "--out", str(out), "--repo-id", "local/agg"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["episodes"] == tiny_dataset["episodes"] + dagger_round["episodes"]
    assert result["frames"] == tiny_dataset["frames"] + dagger_round["frames"]
    assert not partial_path(out).exists()

    rows = read_episode_info(out)
    src_a, src_b = read_episode_info(a), read_episode_info(b)
    assert [r["episode_index"] for r in rows] == list(range(len(src_a) + len(src_b)))
    assert [r["source_dataset"] for r in rows] == [str(a.resolve())] * len(src_a) + [str(b.resolve())] * len(src_b)
    for row, src in zip(rows, src_a + src_b, strict=True):
        assert row["source_episode_index"] == src["episode_index"]
        assert {
            k: v for k, v in row.items() if k not in ("episode_index", "source_dataset", "source_episode_index")
        } == {k: v for k, v in src.items() if k != "episode_index"}
    assert {r["beta"] for r in rows} == {0.0, 0.5}

    ds = LeRobotDataset("local/agg", root=out)
    assert ds.num_episodes == len(rows) and ds.num_frames == result["frames"]
    first_b = ds.meta.episodes[len(src_a)]
    assert first_b["length"] == src_b[0]["length"]
    assert validate_dataset(out, expect="sim") == []
    card = (out / "README.md").read_text()
    assert "aggregated from" in card and str(b.resolve()) in card and "beta 0.5" in card


def _real_dataset(root: Path) -> Path:
    """Two synthetic episodes without privileged keys."""
    w = OrcaDatasetWriter("local/real", root, privileged=())
    rng = np.random.default_rng(0)
    for _ in range(2):
        frames = {k: rng.normal(size=(8, *ft["shape"])).astype(np.float32) for k, ft in w.features.items()}
        w.add_episode(frames, schema.task_string(1.5), {"source": "synthetic"})
    return w.finalize()


def test_aggregate_refuses_different_schemas_and_leaves_nothing(tiny_dataset, tmp_path):
    from orca_lerobot.data.aggregate import AggregateError, aggregate

    real = _real_dataset(tmp_path / "real")
    out = tmp_path / "agg"
    with pytest.raises(AggregateError, match="LeRobot refused"):
        aggregate([tiny_dataset["root"], real], out, "local/agg")
    assert not out.exists() and not partial_path(out).exists()
    with pytest.raises(AggregateError, match="twice"):
        aggregate([real, real], out, "local/agg")


# ------------------------------------------------------------------------------------------- recipes


@pytest.mark.parametrize("recipe", sorted((REPO / "datasets/recipes").glob("*.yaml")), ids=lambda p: p.name)
def test_recipes_parse_as_collect_configs(recipe):
    import draccus
    import yaml

    from orca_lerobot.rollout.collect import CollectConfig

    cfg = draccus.parse(config_class=CollectConfig, config_path=str(recipe), args=[])
    fields = {f.name for f in dataclasses.fields(CollectConfig)}
    assert set(yaml.safe_load(recipe.read_text())) <= fields
    assert cfg.episodes > 0 and 0.0 <= cfg.beta <= 1.0


def test_there_are_recipes():
    assert {p.name for p in (REPO / "datasets/recipes").glob("*.yaml")} >= {"teacher_55mm.yaml", "dagger_round.yaml"}
    assert not (REPO / "datasets/__init__.py").exists()


# -------------------------------------------------------------------------------------- writer stats


def test_episode_stats_equal_lerobot_bit_for_bit(tiny_dataset):
    from lerobot.datasets.compute_stats import compute_episode_stats

    from orca_lerobot.data.writer import episode_stats

    table = pq.read_table(Path(tiny_dataset["root"]) / DATA)
    rng = np.random.default_rng(0)
    n = 80
    buffer = {}
    for key in table.column_names:
        c = table.column(key).combine_chunks()
        buffer[key] = np.asarray(c.flatten()).reshape(len(c), -1)[:n] if pa.types.is_fixed_size_list(c.type) else None
        if buffer[key] is None:
            buffer[key] = c.to_numpy()[:n]
    buffer["constant"] = np.full((n, 3), 5.0, np.float32)
    buffer["zeros"] = np.zeros((n, 2), np.float32)
    buffer["huge"] = (rng.normal(size=(n, 3)) * 1e6).astype(np.float32)
    buffer["steps"] = rng.integers(0, 3, size=(n, 4)).astype(np.float32)
    features = {k: {"dtype": "float32"} for k in buffer}
    for rows in (n, 3, 2, 1):
        part = {k: v[:rows].copy() for k, v in buffer.items()}
        want = compute_episode_stats({k: v.copy() for k, v in part.items()}, features)
        got = episode_stats(part, features)
        assert list(got) == list(want)
        for key in want:
            for stat in want[key]:
                w, g = want[key][stat], got[key][stat]
                assert w.dtype == g.dtype and w.shape == g.shape and np.array_equal(w, g), (rows, key, stat)


def test_state_writer_writes_what_lerobot_writes(tmp_path, monkeypatch):
    """Our state-only save_episode against LeRobot's own (same episodes): every file the same."""
    from lerobot.datasets.dataset_writer import DatasetWriter

    from orca_lerobot.data.writer import StateDatasetWriter

    rng = np.random.default_rng(3)
    features = schema.features(schema.OBJECT_POSE_KEYS)
    episodes = [
        ({k: rng.normal(size=(n, *ft["shape"])).astype(np.float32) for k, ft in features.items()}, task)
        for n, task in ((30, schema.task_string(1.0)), (1, schema.task_string(-0.5)), (12, schema.task_string(1.0)))
    ]

    def write(root: Path) -> Path:
        w = OrcaDatasetWriter("local/w", root, privileged=schema.OBJECT_POSE_KEYS)
        for frames, task in episodes:
            w.add_episode(frames, task)
        return w.finalize()

    ours = write(tmp_path / "ours")
    monkeypatch.setattr(StateDatasetWriter, "save_episode", DatasetWriter.save_episode)
    theirs = write(tmp_path / "theirs")
    for name in ("meta/info.json", "meta/stats.json"):
        assert json.loads((ours / name).read_text()) == json.loads((theirs / name).read_text()), name
    for name in (DATA, "meta/episodes/chunk-000/file-000.parquet", "meta/tasks.parquet"):
        assert pq.read_table(ours / name).equals(pq.read_table(theirs / name)), name
