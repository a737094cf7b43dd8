"""``orca-lerobot push-dataset``: a local dataset to the Hugging Face Hub with LeRobot's ``push_to_hub``.

Before anything is sent, a preflight fails at once with :class:`HubUnavailableError` when the Hub is
out of reach: offline mode (``HF_HUB_OFFLINE``), an endpoint that does not answer a HEAD within a
few seconds (instead of ``huggingface_hub``'s retries), or no token.  The dataset is then validated
(``orca-lerobot validate-dataset``) and pushed with our card (``card.card_kwargs``), which
``push_to_hub`` would otherwise replace by LeRobot's bare one.  Nothing in the local folder is changed.
"""

from __future__ import annotations

import os
import urllib.error
import urllib.request
from pathlib import Path

LOGIN = "run `hf auth login` (formerly `huggingface-cli login`) on a machine with network and push from there"


class HubUnavailableError(RuntimeError):
    pass


def _truthy(value: str | None) -> bool:
    return (value or "").strip().lower() in {"1", "on", "yes", "true"}


def hub_endpoint() -> str:
    from huggingface_hub import constants

    return constants.ENDPOINT.rstrip("/")


def hub_preflight(timeout_s: float = 3.0) -> str:
    """The endpoint, once it is known to answer and a token is there; else HubUnavailableError."""
    from huggingface_hub import constants, get_token

    endpoint = hub_endpoint()
    if constants.HF_HUB_OFFLINE or _truthy(os.environ.get("HF_HUB_OFFLINE")):
        raise HubUnavailableError(f"offline mode (HF_HUB_OFFLINE is set): nothing is sent to {endpoint}; {LOGIN}")
    try:
        urllib.request.urlopen(urllib.request.Request(endpoint, method="HEAD"), timeout=timeout_s).close()
    except urllib.error.HTTPError:
        pass  # any HTTP answer: the endpoint is there
    except (urllib.error.URLError, OSError, ValueError) as exc:
        reason = getattr(exc, "reason", exc)
        raise HubUnavailableError(f"the Hugging Face Hub at {endpoint} does not answer ({reason}); {LOGIN}") from exc
    if not get_token():
        raise HubUnavailableError(f"no Hugging Face token for {endpoint}; {LOGIN}")
    return endpoint


def push_dataset(
    root: str | Path, repo_id: str, private: bool = False, license: str | None = None, timeout_s: float = 3.0
) -> str:
    """Push ``root`` to ``repo_id`` (a dataset repo); returns its URL."""
    from orca_lerobot.data.card import LICENSE, card_kwargs
    from orca_lerobot.data.validate import ValidationError, local_only, validate_dataset

    root = Path(root)
    if not (root / "meta/info.json").is_file():
        raise FileNotFoundError(f"{root}: not a LeRobot dataset (meta/info.json not found)")
    if "/" not in repo_id:
        raise ValueError(f"repo id {repo_id!r}: expected user/name or org/name")
    endpoint = hub_preflight(timeout_s)
    problems = validate_dataset(root, repo_id)
    if problems:
        raise ValidationError(problems)
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    with local_only():
        dataset = LeRobotDataset(repo_id, root=root)
    kwargs = card_kwargs(root)
    dataset.push_to_hub(private=private, license=license or LICENSE, tags=kwargs.pop("tags"), **kwargs)
    return f"{endpoint}/datasets/{repo_id}"
