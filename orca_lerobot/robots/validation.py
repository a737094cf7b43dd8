"""What a robot accepts as a joint target: a real number, and nothing that merely converts to one.

``float("0.5")`` and ``float(True)`` succeed, so a string from a config or a boolean from a GUI
would become a target (``True`` a 1.0 rad command); other types raise a ``TypeError`` that names
no joint.  Every refusal here is the documented ``ValueError`` naming the joint, before anything
is sent.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np

from orca_lerobot.messages import capped


def is_real_number(value: object) -> bool:
    """int, float and numpy/torch scalars of an integer or floating dtype; never bool or str."""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, numbers.Real):
        return True
    dtype = getattr(value, "dtype", None)
    shape = tuple(getattr(value, "shape", (None,)))
    if dtype is None or shape not in ((), (1,)):
        return False
    kind = getattr(dtype, "kind", None)
    if kind is None:  # torch: dtype has no .kind
        return bool(getattr(dtype, "is_floating_point", False)) or str(dtype) in TORCH_INTS
    return kind in "iuf"


TORCH_INTS = {f"torch.{t}" for t in ("int8", "int16", "int32", "int64", "uint8")}


def check_joint_targets(action: object) -> None:
    """Raise ``ValueError`` naming every joint whose target is not a real number; nothing is sent."""
    if not isinstance(action, Mapping):
        raise ValueError(f"an action is a dict of joint targets ('<joint>.pos': radians), got {type(action).__name__}")
    bad = [(k, v) for k, v in action.items() if not is_real_number(v)]
    if bad:
        what = [f"{k} ({type(v).__name__} {v!r:.40})" for k, v in bad]
        raise ValueError(f"joint targets must be real numbers, not for {capped(what)}; nothing was sent")
