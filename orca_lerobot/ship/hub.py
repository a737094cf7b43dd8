"""``orca-lerobot push-policy``: a shipped policy folder to the Hugging Face Hub, card included.

The weights that do not ship in git (the ablations, the other training seeds) live on the Hub;
``load_policy`` (rollout.load) takes their repo id back. The same preflight as ``push-dataset``
fails at once, with the same message, when the Hub is out of reach; nothing local changes.
"""

from __future__ import annotations

from pathlib import Path

from orca_lerobot.data.hub import hub_preflight
from orca_lerobot.rollout.load import check_finite_weights, read_policy_config


def push_policy(folder: str | Path, repo_id: str, private: bool = False, timeout_s: float = 3.0) -> str:
    """Upload ``folder`` (config, weights, processors, card) as the model repo ``repo_id``; its URL."""
    folder = Path(folder)
    read_policy_config(folder)  # a policy folder, named if not
    if "/" not in repo_id:
        raise ValueError(f"repo id {repo_id!r}: expected user/name or org/name")
    endpoint = hub_preflight(timeout_s)
    check_finite_weights(folder)  # a broken policy is not published
    from huggingface_hub import HfApi

    api = HfApi(endpoint=endpoint)
    api.create_repo(repo_id, repo_type="model", private=private, exist_ok=True)
    api.upload_folder(folder_path=str(folder), repo_id=repo_id, repo_type="model")
    return f"{endpoint}/{repo_id}"
