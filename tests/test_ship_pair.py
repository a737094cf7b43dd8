"""Shipping the teacher pair: two train-teacher runs, one per sign, into one evaluated folder."""

import json

import pytest

from orca_lerobot.protocol import TARGET_CELLS, TRACKING_CELLS, EvalProtocol
from orca_lerobot.rollout.load import load_policy
from orca_lerobot.rollout.pair_policy import DirectionPairPolicy
from orca_lerobot.ship.pair import ship_pair
from orca_lerobot.teacher.policy import export_random_actor


def _run(root, name: str, direction: int, seed: int, sim=None, task=None, command=None, **train):
    """A run folder whose export has a train config of its sign, with ``sim``/``task``/``command``
    fields and the top-level ``train`` ones on top."""
    run = root / name
    export_random_actor(run / "policy", seed=seed)
    cfg = json.loads((run / "policy" / "config.json").read_text())
    cmd = {"random_sign": False, "direction": direction, **(command or {})}
    cfg["train_config"] = {"sim": {**(sim or {}), "task": {**(task or {}), "command": cmd}}, **train}
    (run / "policy" / "config.json").write_text(json.dumps(cfg))
    (run / "learning_curve.csv").write_text(
        "iteration,wall_minutes,env_steps,eval_rpm,eval_rpm_neg,eval_rpm_45,eval_rpm_65,eval_dc,eval_dc_neg\n"
        "0,0.1,100,0.1,0.0,0.0,0.0,0,0\n50,2.0,5000,3.0,1.0,2.0,1.0,0.1,0.2\n"
    )
    return run


def test_two_runs_become_one_evaluated_pair(tmp_path):
    aids = {
        "lock_joints": ["thumb_abd", "thumb_mcp"],
        "lock_iterations": 826,
        "lock_release_std": 0.1,
        "finger_sweep": {"weight": 10.0, "fade_start": 600, "fade_end": 900},
    }
    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2, **aids)
    out = ship_pair([neg, pos], tmp_path / "teacher", EvalProtocol(trials=1, seconds=0.5), tmp_path / "evals")
    assert isinstance(load_policy(out), DirectionPairPolicy)
    cells = json.loads((out / "eval.json").read_text())
    assert len(cells) == len(TARGET_CELLS) + len(TRACKING_CELLS)
    assert cells["55mm_-z_1.5"]["cell"]["direction"] == "-z"
    card = (out / "README.md").read_text()
    assert "| 65mm | -1.5 |" in card and "| 55mm | +0.5 |" in card
    # the card says what the -z run's training did beyond the task, and nothing for the +z one
    assert "The -z specialist's training only: thumb_abd, thumb_mcp held at home until iteration 826" in card
    assert "faded out over iterations 600-900" in card and "The +z specialist's training only" not in card
    assert (out / "learning_curve.png").stat().st_size > 1000


def test_two_runs_of_one_sign_are_refused(tmp_path):
    a, b = _run(tmp_path, "a", 1, 1), _run(tmp_path, "b", 1, 2)
    with pytest.raises(ValueError, match="one \\+z and one -z"):
        ship_pair([a, b], tmp_path / "teacher", EvalProtocol(trials=1, seconds=0.5), tmp_path / "evals")
    assert not (tmp_path / "teacher").exists()


def test_a_large_cube_run_joins_the_pair_for_its_sign(tmp_path):
    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2)
    big = _run(tmp_path, "big", 1, 3, sim={"cube_size_range_mm": [58, 68]})
    p = EvalProtocol(trials=1, seconds=0.5)
    out = ship_pair([pos, neg], tmp_path / "teacher", p, tmp_path / "evals", sized=[(big, 60)])
    policy = load_policy(out)
    assert policy.min_cube_mm == {"pos": 0.0, "neg": 0.0, "pos_60mm": 60.0}
    assert json.loads((out / "config.json").read_text())["runs"]["pos_60mm"] == str(big)
    card = (out / "README.md").read_text()
    assert "Cubes from 60 mm with a +z command go to another actor, `pos_60mm`" in card
    assert "trained on 58-68 mm cubes" in card and "--run_dir=" + str(big) in card
    with pytest.raises(ValueError, match="large_from_mm"):
        ship_pair([pos, neg], tmp_path / "t2", p, tmp_path / "evals", sized=[(big, 0)])
    with pytest.raises(ValueError, match="two pos_60mm"):
        ship_pair([pos, neg], tmp_path / "t3", p, tmp_path / "evals", sized=[(big, 60), (pos, 60)])


def test_a_large_cube_run_of_the_minus_z_names_its_own_recipe(tmp_path):
    """A -z member for the larger cubes is a -z run: its card line and resume command name the -z
    config (not the +z cube-size recipe), its training aids are said, and a run serving two members
    has one resume command and one line of training aids."""
    aids = {"lock_joints": ["thumb_abd"], "lock_iterations": 826, "lock_release_std": 0.1}
    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2)
    big = _run(tmp_path, "big_neg", -1, 3, **aids)
    tracking = {"weight": 60.0, "sigma": 0.2, "tau_s": 0.5}
    slow = _run(tmp_path, "slow_neg", -1, 4, command={"speed_range": [0.45, 1.3]}, speed_tracking=tracking)
    out = ship_pair(
        [pos, neg],
        tmp_path / "teacher",
        EvalProtocol(trials=1, seconds=0.5),
        tmp_path / "evals",
        sized=[(big, 50)],
        slow=[(slow, 1.25, 0), (slow, 1.25, 50)],  # one run serving both sides of the floor
    )
    assert load_policy(out).min_cube_mm["neg_50mm"] == 50.0
    card = (out / "README.md").read_text()
    assert f"`neg_50mm` ({big}, configs/teacher_neg_fingers.yaml," in card
    assert "`neg_50mm`'s training only: thumb_abd held at home until iteration 826" in card
    resume = next(line for line in card.splitlines() if f"--run_dir={big}" in line)
    assert "configs/teacher_neg_fingers.yaml" in resume and "teacher_large_cubes" not in resume
    # a run that serves two members is resumed by one command, and its training is said once
    assert sum(f"--run_dir={slow}" in line for line in card.splitlines()) == 1
    assert "`neg_upto1.25` and `neg_50mm_upto1.25` share one run; its training only: a speed-tracking term" in card
    assert card.count("a speed-tracking term at weight 60") == 1


def test_a_slow_member_from_a_cube_size_run_names_that_recipe(tmp_path):
    """A run can serve a role other than the one it trained for (the large-cube run kept for the slow
    commands on the large cubes): its card line and its one resume command name the recipe its
    config is closest to, not its role's."""
    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2)
    big = _run(
        tmp_path,
        "big_pos",
        1,
        3,
        sim={"cube_size_range_mm": [52, 66], "seed": 5000},
        task={"curriculum": {"iterations": 0}},
        command={"speed_range": [0.5, 1.5]},
    )
    out = ship_pair(
        [pos, neg],
        tmp_path / "teacher",
        EvalProtocol(trials=1, seconds=0.5),
        tmp_path / "evals",
        sized=[(big, 63)],
        slow=[(big, 1.25, 63)],
    )
    card = (out / "README.md").read_text()
    assert f"`pos_63mm_upto1.25` ({big}, configs/teacher_large_cubes.yaml," in card
    resumes = [line for line in card.splitlines() if f"--run_dir={big}" in line]
    assert len(resumes) == 1 and "--config configs/teacher_large_cubes.yaml" in resumes[0]
    assert "--sim.seed" not in resumes[0]


def test_a_slow_command_run_joins_the_pair_for_its_sign(tmp_path):
    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2)
    tracking = {"speed_tracking": {"weight": 60.0, "sigma": 0.2, "tau_s": 0.5}}
    slow, slow_pos = (
        _run(
            tmp_path,
            name,
            sign,
            seed,
            sim={"cube_size_range_mm": sizes},
            command={"speed_range": [0.45, 1.3]},
            **tracking,
        )
        for name, sign, seed, sizes in (("slow", -1, 3, [45, 65]), ("slow_pos", 1, 4, [50, 65]))
    )
    p = EvalProtocol(trials=1, seconds=0.5)
    out = ship_pair(
        [pos, neg], tmp_path / "teacher", p, tmp_path / "evals", slow=[(slow, 1.25, 0), (slow_pos, 1.25, 50)]
    )
    policy = load_policy(out)
    assert policy.max_speed["neg_upto1.25"] == 1.25 and policy.max_speed["neg"] == float("inf")
    assert policy.min_cube_mm["pos_50mm_upto1.25"] == 50.0 and policy.min_cube_mm["neg_upto1.25"] == 0.0
    card = (out / "README.md").read_text()
    assert "Commands up to 1.25 rad/s with a -z command, on cubes below" in card
    assert "trained on 45-65 mm cubes and 0.45-1.3 rad/s commands" in card
    assert "with a +z command, on cubes from 50 mm up, below every larger-cube floor, go to `pos_50mm_upto1.25`" in card
    assert "`neg_upto1.25`'s training only: a speed-tracking term at weight 60" in card
    with pytest.raises(ValueError, match="slow_max_speed"):
        ship_pair([pos, neg], tmp_path / "t2", p, tmp_path / "evals", slow=[(slow, 0, 0)])


def test_ship_policy_flags_that_do_not_pair_are_refused_before_anything_is_written(tmp_path):
    from orca_lerobot.ship.run import ship

    pos, neg = _run(tmp_path, "pos_run", 1, 1), _run(tmp_path, "neg_run", -1, 2)
    out = tmp_path / "teacher"
    with pytest.raises(ValueError, match="slow_max_speed go in pairs"):
        ship([pos, neg], out, slow_run=[pos], slow_max_speed=[])
    with pytest.raises(ValueError, match="slow_from_mm: one per --slow_run"):
        ship([pos, neg], out, slow_run=[pos], slow_max_speed=[1.25], slow_from_mm=[50.0, 60.0])
    assert not out.exists()
