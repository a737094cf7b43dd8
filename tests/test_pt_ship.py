"""Shipping a train-pt run into policies/<name> (ship-policy) and the script that trains and ships every student."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from orca_lerobot.eval.stats import fmt_ci
from orca_lerobot.eval.tables import pt_train_flags
from orca_lerobot.protocol import target_protocols

NAME = "pt_motor_w3"  # a variant with a non-default window, so the card's title says which
TINY = [  # a tiny network (make_report's QUICK_PT_FLAGS): plumbing, not learning
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_encoder_layers=1",
    "--policy.lstm_layers=1",
]


@pytest.fixture(scope="module")
def shipped(tiny_dataset, tmp_path_factory):
    from orca_lerobot.ship.run import ship
    from orca_lerobot.student.train import main as train_pt

    tmp = tmp_path_factory.mktemp("ship")
    run = tmp / "train" / NAME
    train_pt(
        [
            *pt_train_flags(NAME),
            *TINY,
            "--dataset.repo_id=local/tiny",
            f"--dataset.root={tiny_dataset['root']}",
            "--steps=6",
            "--batch_size=8",
            "--policy.optimizer_lr=1e-3",
            f"--output_dir={run}",
            "--policy.device=cpu",
            "--wandb.enable=false",
            "--log_freq=1",
            "--save_freq=6",
            "--seed=0",
        ]
    )
    return run, ship(run, tmp / "policies" / NAME, trials=1, seconds=1.0, cache_dir=tmp / "evals")


def test_shipped_folder_acts_as_the_run(shipped):
    from orca_lerobot.data.fingerprint import dataset_fingerprint
    from orca_lerobot.policies.pt.configuration_pt import student_inputs
    from orca_lerobot.policies.pt.modeling_pt import PTPolicy
    from orca_lerobot.rollout.lerobot_policy import LeRobotBatchPolicy

    run, out = shipped
    for f in ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json"):
        assert (out / f).is_file(), f
    assert (out / "train_config.json").is_file() and (out / "loss_curve.csv").is_file()
    trained_on = json.loads((out / "dataset.json").read_text())  # recorded by train-pt when it trained
    assert trained_on["repo_id"] == "local/tiny"
    assert trained_on["fingerprint"] == dataset_fingerprint(trained_on["root"])
    assert (out / "loss_curve.png").stat().st_size > 0
    model = run / "checkpoints" / "last" / "pretrained_model"
    # the policy alone
    a, b = PTPolicy.from_pretrained(out).eval(), PTPolicy.from_pretrained(model).eval()
    assert a.config.sensor_source == "motor" and a.config.n_obs_steps == 3
    torch.manual_seed(0)
    frame = {k: torch.randn(2, f.shape[0]) for k, f in student_inputs("motor").items()}
    assert torch.equal(a.select_action(frame), b.select_action(frame))
    # with LeRobot's processors, as orca-lerobot evaluate and lerobot-eval load it
    rng = np.random.default_rng(0)
    raw = {k: rng.normal(size=(2, f.shape[0])).astype(np.float32) for k, f in student_inputs("motor").items()}
    pa, pb = LeRobotBatchPolicy.from_pretrained(out), LeRobotBatchPolicy.from_pretrained(model)
    for _ in range(2):
        assert np.array_equal(pa.act(None, raw), pb.act(None, raw))


def test_card_holds_the_measured_numbers_and_the_train_command(shipped, tiny_dataset):
    import draccus
    from lerobot.configs.train import TrainPipelineConfig

    from orca_lerobot.ship.pt import train_command

    run, out = shipped
    card = (out / "README.md").read_text()
    results = json.loads((out / "eval.json").read_text())
    assert set(results) == set(target_protocols())  # the issues' target and tracking cells
    for key, r in results.items():
        cube, d, speed = key.split("_")
        assert f"| {cube} | {d[0]}{float(speed):.1f} | {fmt_ci(r['ci95']['rpm'], 2)} |" in card
    assert f"orca-lerobot evaluate --policy {out} --cube C --speed S --direction D --trials 1 --seconds 1" in card
    assert f"lerobot-eval --policy.path={out} --env.type=orca_cube --env.cube_size_mm=55 --env.speed=1.5" in card
    assert card.count("Summary (RPM, drops a trial): 45mm +z 1.5 ") == 1
    assert card.startswith("# PT-Motor (T = 3): ") and f"`{NAME}`" in card
    assert "Trained 6 steps, batch 8" in card and "![loss curve](loss_curve.png)" in card
    assert f"`local/tiny` at `{tiny_dataset['root']}`: {tiny_dataset['episodes']} episodes" in card
    last = (run / "loss_curve.csv").read_text().splitlines()[-1].split(",")
    assert f"loss {float(last[2]):.4f}" in card  # the final loss, from the curve
    command = train_command(json.loads((out / "train_config.json").read_text()))
    assert command in card and command.startswith("orca-lerobot train-pt --policy.type=pt")
    for flag in [*pt_train_flags(NAME), *TINY, "--steps=6", "--batch_size=8", "--policy.optimizer_lr=0.001"]:
        assert flag in command.split(), flag
    # the command parses back into the run's config
    import orca_lerobot.policies.pt.configuration_pt  # noqa: F401  registers --policy.type=pt

    args = command.split()[2:]
    cfg = draccus.parse(TrainPipelineConfig, args=args)
    saved = json.loads((out / "config.json").read_text())
    for k in ("sensor_source", "n_obs_steps", "encoder", "reconstruction", "dim_model", "optimizer_lr"):
        assert getattr(cfg.policy, k) == saved[k], k
    assert (cfg.steps, cfg.batch_size, cfg.dataset.root) == (6, 8, str(tiny_dataset["root"]))


def _script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "train_students.py"
    spec = importlib.util.spec_from_file_location("train_students", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_train_students_names_a_missing_dataset_and_builds_each_variants_command(tmp_path):
    mod = _script()
    missing = tmp_path / "no_such_dataset"
    with pytest.raises(SystemExit, match=str(missing)):
        mod.main(["--names", "pt_joint", "--dataset-root", str(missing), "--train-root", str(tmp_path / "t")])
    args, extra = mod.parse(["--names", "pt_joint", "pt_motor_lstm", "--steps", "7", "--policy.use_amp=true"])
    assert args.names == ["pt_joint", "pt_motor_lstm"] and args.budget_values["batch_size"] == 256  # the budget's
    cmd = mod.train_args("pt_motor_lstm", 0, args, extra)
    assert cmd[0] == f"--config_path={mod._rel(mod.CONFIG_DIR / 'pt_motor_lstm.yaml')}" and "--steps=7" in cmd
    assert "--policy.use_amp=true" in cmd  # the variant itself is its file's (tests/test_pt_variants.py)
    assert f"--output_dir={Path('outputs/train/pt_motor_lstm_s0')}" in cmd
    assert mod.parse([])[0].names == mod.PT_NAMES and len(mod.PT_NAMES) == 11
