"""configs/pt/<name>.yaml is the single definition of every PT variant: train-pt parses each, the
report's names come from them, and scripts/train_students.py builds its commands from them."""

import importlib.util
import shlex
from pathlib import Path

import draccus
import pytest

from orca_lerobot.student import variants

# Tables I-III of the paper: PT-Joint and PT-Motor, windows 1/3/6/10 of both, MLP/LSTM/no-recon on motor T=10
PAPER_VARIANTS = {
    **{f"pt_joint{s}": ("joint", w, "transformer", True) for w, s in ((10, ""), (1, "_w1"), (3, "_w3"), (6, "_w6"))},
    **{f"pt_motor{s}": ("motor", w, "transformer", True) for w, s in ((10, ""), (1, "_w1"), (3, "_w3"), (6, "_w6"))},
    "pt_motor_mlp": ("motor", 10, "mlp", True),
    "pt_motor_lstm": ("motor", 10, "lstm", True),
    "pt_motor_norecon": ("motor", 10, "transformer", False),
}


def _script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "train_students.py"
    spec = importlib.util.spec_from_file_location("train_students", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _train_pt_config(args: list[str]):
    from lerobot.configs.train import TrainPipelineConfig

    import orca_lerobot.policies.pt  # noqa: F401  registers --policy.type=pt

    config_path = next(a.split("=", 1)[1] for a in args if a.startswith("--config_path="))
    rest = [a for a in args if not a.startswith("--config_path=")]
    return draccus.parse(config_class=TrainPipelineConfig, config_path=config_path, args=rest)


def test_the_variant_files_are_the_papers_variants():
    files = variants.variant_files()
    assert set(files) == set(PAPER_VARIANTS)
    for name, path in files.items():
        v = variants.read_variant(path)
        assert tuple(v[k] for k in variants.VARIANT_KEYS) == PAPER_VARIANTS[name], name


def test_report_names_come_from_the_files():
    from orca_lerobot.eval.tables import POLICY_SPECS, pt_train_flags

    pts = {n: s for n, s in POLICY_SPECS.items() if s["kind"] == "pt"}
    assert set(pts) == set(PAPER_VARIANTS)
    for name, spec in pts.items():
        assert set(spec) == {"kind", "config", "title"}  # nothing of the variant is repeated here
        assert Path(spec["config"]) == variants.CONFIG_DIR / f"{name}.yaml"
        cfg = _train_pt_config([f"--config_path={variants.CONFIG_DIR / 'pt_joint.yaml'}", *pt_train_flags(name)])
        assert tuple(getattr(cfg.policy, k) for k in variants.VARIANT_KEYS) == PAPER_VARIANTS[name]
    assert pts["pt_motor_lstm"]["title"] == "PT-Motor (LSTM encoder)" and pts["pt_joint"]["title"] == "PT-Joint"
    assert variants.variant_name({"sensor_source": "motor", "n_obs_steps": 3, "encoder": "transformer",
                                  "reconstruction": True}) == "pt_motor_w3"  # fmt: skip


def test_train_students_builds_every_command_from_the_variant_files(capsys, tmp_path):
    mod = _script()
    args, extra = mod.parse(["--seeds", "0", "1", "2", "--train-root", "outputs/train", "--policy.dim_model=64"])
    budget = variants.read_budget(variants.CPU_BUDGET)
    for name, seed in [
        *((n, 0) for n in PAPER_VARIANTS),
        ("pt_motor_norecon", 1),
        ("pt_joint_w3", 2),
    ]:  # every variant at seed 0, two at the other seeds (a parse is ~1 s)
        cmd = mod.train_args(name, seed, args, extra)
        assert cmd[0].endswith(f"configs/pt/{name}.yaml")
        cfg = _train_pt_config(cmd)  # parses exactly as train-pt (lerobot-train's parser) reads it
        assert tuple(getattr(cfg.policy, k) for k in variants.VARIANT_KEYS) == PAPER_VARIANTS[name]
        assert (cfg.steps, cfg.batch_size, cfg.policy.use_amp) == (budget["steps"], budget["batch_size"], True)
        assert cfg.policy.optimizer_lr == budget["policy.optimizer_lr"] and cfg.seed == seed
        assert cfg.output_dir == Path(f"outputs/train/{name}_s{seed}") and cfg.policy.dim_model == 64
    # the dry run: 33 train-pt commands, seed 0 of pt_joint and pt_motor shipped, nothing trained
    # (into an empty train root and policy folders: this checkout's own runs and policies are not the test's)
    roots = ["--train-root", str(tmp_path), "--policies", str(tmp_path / "policies"), "--students", str(tmp_path / "s")]
    args, extra = mod.parse(["--seeds", "0", "1", "2", *roots, "--policy.dim_model=64"])
    todo = mod.plan(args, extra)
    assert len(todo) == 33
    capsys.readouterr()
    assert mod.dry_run(todo, args, extra) == 0
    printed = capsys.readouterr().out.splitlines()
    commands = [shlex.split(line) for line in printed if not line.startswith("#")]
    assert len(commands) == sum(a == "train" for a in todo.values())
    assert all(c[2:4] == ["orca_lerobot.cli", "train-pt"] for c in commands)
    shipped = [line for line in printed if line.startswith("#") and "-> " in line]
    assert sorted(line.split(":")[0] for line in shipped) == sorted(f"# {n}_s0" for n in PAPER_VARIANTS)
    to_policies = [line.split(":")[0] for line in shipped if f"-> {tmp_path / 'policies'}/" in line]
    assert sorted(to_policies) == ["# pt_joint_s0", "# pt_motor_s0"]  # the ablations: outputs/students/


def test_train_students_dry_run_touches_nothing(tmp_path):
    mod = _script()
    root = tmp_path / "train"
    assert mod.main(["--names", "pt_motor_mlp", "--seeds", "1", "--train-root", str(root), "--dry-run"]) == 0
    assert not root.exists()


def test_train_students_refuses_a_folder_it_did_not_write(tmp_path):
    mod = _script()
    run = tmp_path / "train" / "pt_motor_mlp_s1"
    run.mkdir(parents=True)
    (run / "notes.txt").write_text("mine")
    argv = ["--names", "pt_motor_mlp", "--seeds", "1", "--train-root", str(tmp_path / "train"), "--dry-run"]
    with pytest.raises(SystemExit, match="pt_motor_mlp_s1 .another run's folder, or other settings"):
        mod.main(argv)
    with pytest.raises(SystemExit, match="pt_motor_mlp_s1 .not a train-pt output"):
        mod.main([*argv, "--overwrite"])
    assert (run / "notes.txt").read_text() == "mine"


def test_a_killed_run_of_this_script_starts_again_and_a_finished_one_is_reused(tmp_path, pt_checkpoint):
    """What makes a killed ``make distill`` resumable: its own unfinished run is trained again, its
    finished one reused, a run of other settings refused; --exclude leaves a name out."""
    mod = _script()
    base = ["--names", "pt_motor_mlp", "pt_motor_lstm", "--seeds", "1", "--train-root", str(tmp_path / "train")]
    args, extra = mod.parse(base)
    for name, step in (("pt_motor_mlp", 500), ("pt_motor_lstm", 1500)):  # killed at step 500; finished
        run = tmp_path / "train" / f"{name}_s1"
        pt_checkpoint(run, step=step, seed=1)
        mod.log_path(run).write_text(shlex.join(mod.train_command(name, 1, args, extra)) + "\n")
    assert mod.plan(args, extra) == {("pt_motor_mlp", 1): "train", ("pt_motor_lstm", 1): "reuse"}
    args, extra = mod.parse([*base, "--exclude", "pt_motor_lstm"])
    assert mod.plan(args, extra) == {("pt_motor_mlp", 1): "train"}
    args, extra = mod.parse([*base, "--steps", "3000"])  # the logs' runs were asked for 1,500 steps
    with pytest.raises(SystemExit, match="pt_motor_mlp_s1 .another run's folder, or other settings"):
        mod.plan(args, extra)


def test_a_broken_variant_or_budget_file_is_named(tmp_path):
    bad = tmp_path / "pt_x.yaml"
    bad.write_text("policy:\n  type: pt\n  sensor_source: joint\n  n_obs_steps: 3\n  encoder: mlp\n")
    with pytest.raises(variants.VariantConfigError, match=f"{bad}: policy.reconstruction is not set"):
        variants.read_variant(bad)
    budget = tmp_path / "b.yaml"
    budget.write_text("steps: 5\nbatch_size: 8\npolicy:\n  n_obs_steps: 3\n")
    with pytest.raises(variants.VariantConfigError, match=f"{budget}: policy.n_obs_steps belongs in a variant file"):
        variants.read_budget(budget)


def _dataset(root, body: bytes):
    (root / "data").mkdir(parents=True, exist_ok=True)
    (root / "meta").mkdir(exist_ok=True)
    (root / "data" / "file-000.parquet").write_bytes(body)
    (root / "meta" / "info.json").write_text("{}")
    return root


def test_a_policy_shipped_from_another_dataset_is_not_silently_kept(tmp_path):
    import json

    from orca_lerobot.data.fingerprint import dataset_fingerprint, write_training_data

    mod = _script()
    shipped = tmp_path / "policies" / "pt_joint"
    shipped.mkdir(parents=True)
    (shipped / "model.safetensors").write_bytes(b"")
    (shipped / "train_config.json").write_text(json.dumps({"dataset": {"root": str(tmp_path / "bc")}}))
    base = ["--names", "pt_joint", "--policies", str(tmp_path / "policies"), "--train-root", str(tmp_path / "t")]
    # no dataset here (a fresh clone): only the roots can be compared
    args, extra = mod.parse([*base, "--dataset-root", str(tmp_path / "bc")])
    assert mod.plan(args, extra) == {("pt_joint", 0): "skip"}
    args, extra = mod.parse([*base, "--dataset-root", str(tmp_path / "agg")])
    with pytest.raises(SystemExit, match=f"pt_joint .trained on {tmp_path / 'bc'}, not {tmp_path / 'agg'}"):
        mod.plan(args, extra)
    bc, agg = _dataset(tmp_path / "bc", b"A"), _dataset(tmp_path / "agg", b"B")
    args, extra = mod.parse([*base, "--dataset-root", str(bc)])
    with pytest.raises(SystemExit, match="pt_joint .trained before train-pt recorded"):  # weights of unknown data
        mod.plan(args, extra)
    write_training_data(shipped, "local/bc", bc, dataset_fingerprint(bc))
    assert mod.plan(args, extra) == {("pt_joint", 0): "skip"}
    args, extra = mod.parse([*base, "--dataset-root", str(agg)])
    with pytest.raises(SystemExit, match=f"pt_joint .trained on {bc} at fingerprint [0-9a-f]+, not {agg}"):
        mod.plan(args, extra)
    _dataset(bc, b"A, collected again")  # the same root, other frames: not the data the weights saw
    args, extra = mod.parse([*base, "--dataset-root", str(bc)])
    with pytest.raises(SystemExit, match="pt_joint .trained on .* at fingerprint"):
        mod.plan(args, extra)
    args, extra = mod.parse([*base, "--dataset-root", str(agg), "--overwrite"])
    assert mod.plan(args, extra) == {("pt_joint", 0): "train"}


def test_ablations_ship_to_the_students_folder_and_table_i_students_to_policies(tmp_path):
    mod = _script()
    args, _ = mod.parse(["--policies", str(tmp_path / "p"), "--students", str(tmp_path / "s")])
    assert mod.destination("pt_joint", args) == tmp_path / "p" / "pt_joint"
    assert mod.destination("pt_motor_lstm", args) == tmp_path / "s" / "pt_motor_lstm"
    assert mod.parse([])[0].students == "outputs/students"
    assert mod.ships("pt_motor_w3", 0, args) and not mod.ships("pt_joint", 1, args)
