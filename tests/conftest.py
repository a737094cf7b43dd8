import os

# Tests share two cores with whatever else runs; keep each test single-threaded.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
# MuJoCo picks its GL backend when first imported, and some test modules import it before
# orca_lerobot (which sets this default): headless EGL for every test that renders.
os.environ.setdefault("MUJOCO_GL", "egl")

import json  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture
def pt_checkpoint():
    """Writes train-pt's last checkpoint (as lerobot-train lays it out) at ``step`` of a 1,500-step
    run at ``seed`` into a run folder; returns its pretrained_model folder. What is_finished reads."""
    from orca_lerobot.student.train import last_pretrained

    def write(run: Path, step: int = 1500, seed: int = 0) -> Path:
        folder = last_pretrained(run)
        folder.mkdir(parents=True)
        (folder / "config.json").write_text(json.dumps({"type": "pt"}))
        (folder / "train_config.json").write_text(json.dumps({"steps": 1500, "seed": seed}))
        (folder.parent / "training_state").mkdir()
        (folder.parent / "training_state" / "training_step.json").write_text(json.dumps({"step": step}))
        return folder

    return write


@pytest.fixture(scope="session")
def random_teacher(tmp_path_factory):
    """A PPO actor folder with the teacher's architecture, freshly initialized (seeded)."""
    from orca_lerobot.teacher.policy import export_random_actor

    return export_random_actor(tmp_path_factory.mktemp("teacher"))


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, random_teacher):
    """24 short simulated episodes (4 s) of the shared schema, privileged keys included."""
    from orca_lerobot.rollout.collect import collect_short

    root = tmp_path_factory.mktemp("data") / "tiny"
    return collect_short(random_teacher, root, "local/tiny", episodes=24, episode_seconds=4.0, num_envs=12, seed=11)


@pytest.fixture(scope="session")
def tiny_pt(tmp_path_factory, tiny_dataset):
    """A pt policy folder (T = 3) trained 2 steps on the tiny dataset: a stand-in for deployment tests."""
    from orca_lerobot.student.train import main as train_pt

    out = tmp_path_factory.mktemp("pt") / "run"
    train_pt(
        [
            "--policy.type=pt",
            "--dataset.repo_id=local/tiny",
            f"--dataset.root={tiny_dataset['root']}",
            "--steps=2",
            "--batch_size=8",
            f"--output_dir={out}",
            "--policy.device=cpu",
            "--wandb.enable=false",
            "--save_freq=2",
            "--policy.n_obs_steps=3",
        ]
    )
    return out / "checkpoints" / "last" / "pretrained_model"


@pytest.fixture(scope="session")
def lerobot_cli():
    """Run one of LeRobot's console scripts from this venv, offline and single-threaded."""
    import subprocess
    import sys
    from pathlib import Path

    def run(name: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
        cmd = [str(Path(sys.executable).parent / name), *args]
        env = {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)

    return run
