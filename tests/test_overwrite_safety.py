"""Nothing lost: --overwrite replaces only our datasets, never an input; a .partial is never
deleted behind the user's back; two writers at one root do not destroy each other."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from orca_lerobot import schema
from orca_lerobot.data.writer import DatasetExistsError, OrcaDatasetWriter, partial_path


def frames(privileged: bool = False, length: int = 6) -> dict[str, np.ndarray]:
    return {k: np.zeros((length, *ft["shape"]), np.float32) for k, ft in schema.features(privileged).items()}


def write(root: Path, episodes: int = 1, **kw) -> Path:
    w = OrcaDatasetWriter("local/t", root, privileged=False, **kw)
    for _ in range(episodes):
        w.add_episode(frames(), "rotate")
    return w.finalize()


def user_folder(path: Path) -> Path:
    path.mkdir(parents=True)
    (path / "thesis.tex").write_text("years of work")
    (path / "meta").mkdir()
    (path / "meta" / "info.json").write_text("{}")  # looks like a dataset, but not one of ours
    return path


def test_overwrite_replaces_our_dataset(tmp_path):
    root = write(tmp_path / "ds", episodes=2)
    write(root, episodes=1, overwrite=True)
    assert json.loads((root / "meta/info.json").read_text())["total_episodes"] == 1
    assert not partial_path(root).exists() and not root.with_name("ds.replaced").exists()


def test_overwrite_refuses_a_folder_that_is_not_our_dataset(tmp_path):
    folder = user_folder(tmp_path / "mine")
    with pytest.raises(DatasetExistsError, match=str(folder)):
        write(folder, overwrite=True)
    assert (folder / "thesis.tex").read_text() == "years of work"
    assert not partial_path(folder).exists()


def test_overwrite_refuses_a_file(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    with pytest.raises(DatasetExistsError, match="a file"):
        write(f, overwrite=True)
    assert f.read_text() == "keep"


def test_ingest_mcap_into_its_own_bag_folder_is_refused(tmp_path, capsys):
    from test_mcap_ingest import make_messages, write_bag

    from orca_lerobot.cli import main

    bags = tmp_path / "bags"
    bags.mkdir()
    a = write_bag(bags / "a.mcap", make_messages(seconds=1.0))
    b = write_bag(bags / "b.mcap", make_messages(seconds=1.0))
    before = {p: p.read_bytes() for p in (a, b)}
    cfg = str(Path(__file__).resolve().parents[1] / "configs/mcap_ingest.yaml")
    for out in (bags, bags / "inside"):
        with pytest.raises(SystemExit) as exc:
            main(["ingest-mcap", str(bags), "--out", str(out), "--overwrite", "--config", cfg])
        assert "overlap" in str(exc.value.code) and "\n" not in str(exc.value.code)
    assert {p: p.read_bytes() for p in (a, b)} == before


def test_ingest_mcap_overwrite_of_a_user_folder_is_refused(tmp_path):
    from test_mcap_ingest import make_messages, write_bag

    from orca_lerobot.cli import main

    bag = write_bag(tmp_path / "a.mcap", make_messages(seconds=1.0))
    folder = user_folder(tmp_path / "mine")
    cfg = str(Path(__file__).resolve().parents[1] / "configs/mcap_ingest.yaml")
    with pytest.raises(SystemExit) as exc:
        main(["ingest-mcap", str(bag), "--out", str(folder), "--overwrite", "--config", cfg])
    assert str(folder) in str(exc.value.code)
    assert (folder / "thesis.tex").exists()


def test_collect_overwrite_of_a_user_folder_is_refused(tmp_path, random_teacher):
    from orca_lerobot.rollout.collect import CollectConfig, collect

    folder = user_folder(tmp_path / "mine")
    with pytest.raises(DatasetExistsError, match=str(folder)):
        collect(CollectConfig(actor=str(random_teacher), root=str(folder), overwrite=True, episodes=1))
    assert (folder / "thesis.tex").exists()


def test_aggregate_into_a_folder_inside_a_source_is_refused(tiny_dataset, tmp_path):
    from orca_lerobot.data.aggregate import aggregate

    src = Path(tiny_dataset["root"])
    with pytest.raises(DatasetExistsError, match="overlap"):
        aggregate([src], src / "merged", "local/m")
    assert not (src / "merged").exists()


def test_an_interrupted_partial_is_never_deleted_and_names_the_recovery(tmp_path):
    root = tmp_path / "ds"
    w = OrcaDatasetWriter("local/t", root, privileged=False, journal=True)
    w.add_episode(frames(), "rotate")
    w.lock.release()  # the writer's process is gone (SIGKILL): the kernel drops its lock
    with pytest.raises(DatasetExistsError) as exc:
        OrcaDatasetWriter("local/t", root, privileged=False, overwrite=True)
    msg = str(exc.value)
    assert "1 complete episode" in msg and f"orca-lerobot recover-partial {root}" in msg
    assert partial_path(root).is_dir()


def test_a_second_writer_at_the_same_root_is_refused_and_the_first_finishes(tmp_path, random_teacher):
    from orca_lerobot.data.destination import DatasetBusyError
    from orca_lerobot.rollout.collect import CollectConfig, collect

    root = tmp_path / "ds"
    first = OrcaDatasetWriter("local/t", root, privileged=False, journal=True)
    first.add_episode(frames(), "rotate")
    with pytest.raises(DatasetBusyError, match="another process"):
        OrcaDatasetWriter("local/t", root, privileged=False, overwrite=True)
    with pytest.raises(DatasetBusyError):
        collect(CollectConfig(actor=str(random_teacher), root=str(root), overwrite=True, episodes=1))
    first.add_episode(frames(), "rotate")
    first.finalize()
    assert json.loads((root / "meta/info.json").read_text())["total_episodes"] == 2
