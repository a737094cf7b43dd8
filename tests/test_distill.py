"""orca-lerobot distill: DAgger rounds as LeRobot datasets, a student per round, a resumable state.

Tiny settings: a random-init direction pair as the teacher, the real round recipes with 2 episodes
x 2 s, a 5-step train-pt of a tiny network per round."""

import dataclasses
import hashlib
import json
import shutil
from pathlib import Path

import draccus
import pytest
import yaml

from orca_lerobot.data.destination import DatasetBusyError, DatasetExistsError, partial_path
from orca_lerobot.student import distill as D

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "distill" / "pt_joint.yaml"
TRAIN_STEPS = 5
TINY_TRAIN = [
    f"--steps={TRAIN_STEPS}",
    "--batch_size=8",
    "--log_freq=1",
    f"--save_freq={TRAIN_STEPS}",
    "--policy.use_amp=false",
    "--policy.n_obs_steps=3",
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_encoder_layers=1",
    "--policy.device=cpu",
    "--wandb.enable=false",
]


@pytest.fixture(scope="module")
def pair_teacher(tmp_path_factory):
    """Two random-init specialists (+z, -z) behind one loader: the labeler picks by command sign."""
    from orca_lerobot.rollout.pair_policy import export_pair
    from orca_lerobot.teacher.policy import export_random_actor

    tmp = tmp_path_factory.mktemp("pair")
    pos, neg = export_random_actor(tmp / "pos", seed=0), export_random_actor(tmp / "neg", seed=1)
    return export_pair(pos, neg, tmp / "teacher", {"note": "random pair (test)"})


def tiny_config(out: Path, teacher: Path) -> D.DistillConfig:
    cfg = draccus.parse(config_class=D.DistillConfig, config_path=str(CONFIG), args=[])
    return dataclasses.replace(
        cfg,
        teacher=str(teacher),
        recipes=[str(REPO / r) for r in cfg.recipes[:2]],
        student=str(REPO / cfg.student),
        budget=str(REPO / cfg.budget),
        train_args=TINY_TRAIN,
        out_dir=str(out),
        episodes=2,
        episode_seconds=2.0,
        num_envs=2,
        nthread=1,
        progress=False,
    )


def digest(folder: Path) -> dict[str, str]:
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


def sidecar(root: Path) -> list[dict]:
    return [json.loads(line) for line in (root / "meta" / "orca_episodes.jsonl").read_text().splitlines()]


def test_the_config_and_recipes_are_the_teachers_training_distribution():
    cfg = draccus.parse(config_class=D.DistillConfig, config_path=str(CONFIG), args=[])
    assert [Path(r).name for r in cfg.recipes] == [f"distill_round{k}.yaml" for k in range(3)]
    teacher_task = yaml.safe_load((REPO / "configs" / "teacher.yaml").read_text())["sim"]["task"]
    betas = []
    for k in range(len(cfg.recipes)):
        c = D.round_collect_config(dataclasses.replace(cfg, recipes=[str(REPO / r) for r in cfg.recipes]), k)
        sim, task = c.sim, c.sim.task
        assert sim.cube_size_range_mm == (45, 65) and sim.randomization.enabled
        assert task.command.random_sign and task.command.speed_range == (0.5, 1.5)
        assert task.command.resample_prob == teacher_task["command"]["resample_prob"]
        assert (task.max_step_rad, task.latency_steps) == (teacher_task["max_step_rad"], teacher_task["latency_steps"])
        assert task.push.prob == teacher_task["push"]["prob"]
        assert c.actor == (cfg.teacher if k == 0 else str(D.student_policy(cfg, k - 1)))
        assert c.labeler == (None if k == 0 else cfg.teacher) and c.root == str(D.round_root(cfg, k))
        betas.append(c.beta)
    assert betas[0] == 0.0 and all(1.0 > b > c for b, c in zip(betas[1:], betas[2:], strict=False)) and betas[1] > 0


def test_two_rounds_then_kills_in_round_1_resume_at_round_1(pair_teacher, tmp_path, monkeypatch, capsys):
    import orca_lerobot.student.train as train_mod
    from orca_lerobot.data.destination import JOURNAL, journal_episodes
    from orca_lerobot.data.writer import OrcaDatasetWriter

    cfg = tiny_config(tmp_path / "distill", pair_teacher)

    # 1. killed while collecting round 1, after its first episode: its .partial stays, journaled (collect
    #    keeps complete episodes after a failure as after a SIGKILL), unheld
    real_add = OrcaDatasetWriter.add_episode

    def add_then_die(self, frames, task, info=None):
        if self.root == D.round_root(cfg, 1) and self.num_episodes == 1:
            raise KeyboardInterrupt("killed")
        real_add(self, frames, task, info)

    monkeypatch.setattr(OrcaDatasetWriter, "add_episode", add_then_die)
    with pytest.raises(KeyboardInterrupt):
        D.distill(cfg)
    monkeypatch.undo()
    state = json.loads((Path(cfg.out_dir) / D.STATE).read_text())
    assert [D.done(state, 0, p) for p in ("collect", "train")] == [True, True]
    assert D.phase(state, 1, "collect")["status"] == "started"
    half = partial_path(D.round_root(cfg, 1))
    assert len(journal_episodes(half)) == 1 and (half / JOURNAL / "writer.json").is_file()
    round0 = {p: digest(p) for p in (D.round_root(cfg, 0), D.student_dir(cfg, 0))}

    # 2. the same command: round 1 starts over (its half is removed, being this loop's), and is killed
    #    again, now at the 3rd step of its training (a kill, a crash)
    real_check = train_mod.check_loss
    calls = {"n": 0}

    def killed_in_training(step, loss, logs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt("killed")
        real_check(step, loss, logs)

    monkeypatch.setattr(train_mod, "check_loss", killed_in_training)
    with pytest.raises(KeyboardInterrupt):
        D.distill(cfg)
    monkeypatch.undo()
    assert not half.exists()
    assert len(sidecar(D.round_root(cfg, 1))) == 2  # the whole round, collected again
    state = json.loads((Path(cfg.out_dir) / D.STATE).read_text())
    assert [D.done(state, 0, p) for p in ("collect", "train")] == [True, True]
    assert [D.done(state, 1, p) for p in ("collect", "aggregate", "train")] == [True, True, False]
    assert D.phase(state, 1, "train")["status"] == "started"
    assert len((D.student_dir(cfg, 1) / "loss_curve.csv").read_text().splitlines()) == 1 + 2  # 2 steps
    before = {**round0, D.round_root(cfg, 1): digest(D.round_root(cfg, 1))}
    for folder, files in round0.items():
        assert digest(folder) == files, folder  # round 0 was not redone
    capsys.readouterr()

    # 3. the same command again: on from round 1's training

    result = D.distill(cfg)  # the same command again
    out = capsys.readouterr().out
    assert "resuming" in out and "at round 1, phase train" in out and "wall time" in out
    for folder, files in before.items():  # nothing finished is redone
        assert digest(folder) == files, folder
    curve = (D.student_dir(cfg, 1) / "loss_curve.csv").read_text().splitlines()
    assert len(curve) == 1 + TRAIN_STEPS  # trained again, from the start
    assert (D.student_policy(cfg, 1) / "model.safetensors").is_file()
    assert result["dataset"] == str(D.aggregate_root(cfg, 1)) and result["student"] == str(D.student_policy(cfg, 1))

    # the aggregate: both rounds, the teacher labelling the student's round
    rows = sidecar(D.aggregate_root(cfg, 1))
    assert [r["source_dataset"] for r in rows] == [str(D.round_root(cfg, 0).resolve())] * 2 + [
        str(D.round_root(cfg, 1).resolve())
    ] * 2
    assert {(r["actor"], r["labeler"], r["beta"]) for r in rows[:2]} == {(cfg.teacher, cfg.teacher, 0.0)}
    assert {(r["actor"], r["labeler"], r["beta"]) for r in rows[2:]} == {
        (str(D.student_policy(cfg, 0)), cfg.teacher, 0.5)
    }
    for r in rows:
        assert 0.5 <= abs(r["command_speed"]) <= 1.5 and 45 <= r["randomization"]["cube_size_mm"] <= 65
    train_cfg = json.loads((D.student_policy(cfg, 1) / "train_config.json").read_text())
    assert (
        train_cfg["dataset"]["root"] == str(D.aggregate_root(cfg, 1)) and train_cfg["policy"]["pretrained_path"] is None
    )

    # finished: a third run does nothing; another configuration is refused before any work
    D.distill(cfg)
    assert "every round" in capsys.readouterr().out and digest(D.student_dir(cfg, 1))
    D.distill(dataclasses.replace(cfg, nthread=2))  # another thread count: the same data, nothing to redo
    assert "every round" in capsys.readouterr().out
    with pytest.raises(D.DistillError, match="written by another configuration .config.episodes"):
        D.distill(dataclasses.replace(cfg, episodes=3))
    state = json.loads((Path(cfg.out_dir) / D.STATE).read_text())
    assert len(state["runs"]) == 5 and [r["first_round"] for r in state["runs"]] == [0, 1, 1, None, None]

    # more training seeds added to the finished loop: every round's student again at seed 1, on the
    # same data, nothing else redone; they never act (the next round's actor stays seed 0's)
    finished = {p: digest(p) for p in (D.round_root(cfg, 1), D.aggregate_root(cfg, 1), D.student_dir(cfg, 1))}
    with pytest.raises(D.DistillError, match="extra_seeds"):
        D.distill(dataclasses.replace(cfg, extra_seeds=[cfg.seed]))
    D.distill(dataclasses.replace(cfg, extra_seeds=[1]))
    for folder, files in finished.items():
        assert digest(folder) == files, folder
    for k in (0, 1):
        seeded = json.loads((D.student_policy(cfg, k, 1) / "train_config.json").read_text())
        assert seeded["seed"] == 1 and seeded["dataset"]["root"] == str(D.train_dataset(cfg, k)[1])
    assert D.student_dir(cfg, 1, 1).name == "round1_s1" and D.student_dir(cfg, 1, cfg.seed) == D.student_dir(cfg, 1)


# ---------------------------------------------------------------------------------------------- leftovers
def _partial(root: Path, command: str):
    """A collect's half-written round as a SIGKILL leaves it: the real writer's .partial and journal, unheld."""
    from orca_lerobot.data.writer import OrcaDatasetWriter

    w = OrcaDatasetWriter("local/x", root, privileged=True, journal=True, journal_info={"command": command})
    return w


def test_a_half_written_round_is_removed_only_if_this_loop_wrote_it(tmp_path):
    cfg = D.DistillConfig(out_dir=str(tmp_path / "distill"))
    root, command = D.round_root(cfg, 1), D.collect_command(cfg, 1)
    partial = partial_path(root)

    w = _partial(root, command)
    with pytest.raises(DatasetBusyError, match="another process"):  # alive: never touched
        D.clear_dataset_leftover(root, started=True, command=command)
    w.lock.release()  # the writer is gone (SIGKILL)
    with pytest.raises(DatasetExistsError, match="recover-partial"):  # the state does not say the loop began it
        D.clear_dataset_leftover(root, started=False, command=command)
    assert partial.is_dir()
    with pytest.raises(DatasetExistsError, match="recover-partial"):  # someone else's command
        D.clear_dataset_leftover(root, started=True, command=D.collect_command(cfg, 2))
    assert partial.is_dir()
    assert D.clear_dataset_leftover(root, started=True, command=command) is False  # ours: removed
    assert not partial.exists()


def test_a_complete_but_unmarked_round_is_replaced_only_if_ours(tmp_path, tiny_dataset):
    cfg = D.DistillConfig(out_dir=str(tmp_path / "distill"))
    root = D.round_root(cfg, 0)
    root.parent.mkdir(parents=True)
    shutil.copytree(tiny_dataset["root"], root)  # collect finished, the kill came before validation
    assert D.clear_dataset_leftover(root, started=True, command=D.collect_command(cfg, 0)) is True
    with pytest.raises(DatasetExistsError, match="does not say it started"):
        D.clear_dataset_leftover(root, started=False, command=D.collect_command(cfg, 0))
    (root / "meta" / "orca_episodes.jsonl").unlink()  # not written by our writers
    with pytest.raises(DatasetExistsError, match="left as it is"):
        D.clear_dataset_leftover(root, started=True, command=D.collect_command(cfg, 0))
    assert (root / "meta" / "info.json").is_file()
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    with pytest.raises(D.DistillError, match="not a train-pt folder"):
        D.clear_student_leftover(other, started=True)
    assert (other / "notes.txt").is_file()


def test_cli_names_a_missing_config(capsys):
    from orca_lerobot.cli import main

    with pytest.raises(SystemExit, match="config file not found: nope.yaml"):
        main(["distill", "--config", "nope.yaml"])
