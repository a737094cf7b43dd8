"""Policies on the Hub: push-policy and loading by repo id fail at once offline, naming the fix."""

import time

import pytest

from orca_lerobot import cli
from orca_lerobot.data.hub import HubUnavailableError
from orca_lerobot.rollout.load import PolicyLoadError, load_policy, resolve_policy_dir
from orca_lerobot.teacher.policy import export_random_actor


@pytest.fixture
def offline(monkeypatch):
    from huggingface_hub import constants

    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)


def test_push_policy_offline_fails_at_once_and_changes_nothing(tmp_path, offline):
    folder = export_random_actor(tmp_path / "p")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as exc:
        cli.main(["push-policy", str(folder), "--repo-id", "user/p"])
    assert time.perf_counter() - t0 < 2.0
    assert "offline" in str(exc.value) and "auth login" in str(exc.value)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_a_repo_id_is_fetched_only_through_the_preflight(tmp_path, offline, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(HubUnavailableError, match="offline"):
        load_policy("someone/pt_joint_w3")
    # a local-looking path that is missing is named as a folder, never sent to the Hub
    (tmp_path / "policies").mkdir()
    assert resolve_policy_dir("policies/pt_jiont") == tmp_path.joinpath("policies/pt_jiont").relative_to(tmp_path)
    with pytest.raises(PolicyLoadError, match="config.json not found"):
        load_policy("policies/pt_jiont")
