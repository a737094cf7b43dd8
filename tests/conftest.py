import os

# Tests share two cores with whatever else runs; keep each test single-threaded.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def random_teacher(tmp_path_factory):
    """A PPO actor folder with the teacher's architecture, freshly initialized (seeded)."""
    from orca_lerobot.teacher.policy import export_random_actor

    return export_random_actor(tmp_path_factory.mktemp("teacher"))


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, random_teacher):
    """24 short simulated episodes (4 s) of the shared schema, privileged keys included."""
    from orca_lerobot.data.collect import collect_short

    root = tmp_path_factory.mktemp("data") / "tiny"
    return collect_short(random_teacher, root, "local/tiny", episodes=24, episode_seconds=4.0, num_envs=12, seed=11)
