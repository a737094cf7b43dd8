"""The general teacher as one policy over several PPO specialists: one per command sign, and
optionally more per sign for the larger cubes or the slower commands, each env routed by its goal.

The goal [omega*, p*] carries every key: the sign and the speed of omega*_z, and the cube's size
through p*_z (``constants.target_position``). A teacher may read them all (it is privileged);
students distil from it as from one policy.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
from tensordict import TensorDict

from orca_lerobot.constants import cube_size_from_target
from orca_lerobot.rollout.rsl_rl_policy import RslRlPolicy
from orca_lerobot.rollout.vecenv import ACTOR_GROUPS
from orca_lerobot.sim.observations import GOAL

PAIR_KIND = "orca_rsl_rl_pair"  # direction specialists behind one loader
PAIR_MEMBERS = {"pos": 1.0, "neg": -1.0}  # the members every pair has: sub-folder -> the command sign it serves


class DirectionPairPolicy:
    """PPO specialists as one policy: each env's action comes from the member of its command's sign
    (the goal's 3rd entry) with the largest ``min_cube_mm`` not above its cube (the goal's p*_z),
    and of those the smallest ``max_speed`` not below the commanded speed; ``pos`` and ``neg`` take
    every cube and speed (``min_cube_mm`` 0, ``max_speed`` inf).

    PPO on this budget learns one direction per run (configs/teacher.yaml, configs/teacher_neg.yaml),
    and a +z fine-tuned on the large cubes lost the small ones (configs/teacher_large_cubes.yaml), so
    the general task's teacher is assembled from specialists.
    """

    def __init__(
        self,
        members: dict[str, RslRlPolicy],
        meta: dict | None = None,
        signs: dict[str, float] | None = None,
        min_cube_mm: dict[str, float] | None = None,
        max_speed: dict[str, float] | None = None,
    ):
        signs = dict(PAIR_MEMBERS if signs is None else signs)
        if not set(signs.values()) <= {1.0, -1.0}:
            raise ValueError(f"members {signs}: each member's sign is 1.0 (+z) or -1.0 (-z)")
        if set(members) != set(signs) or not set(PAIR_MEMBERS) <= set(members):
            need = sorted(PAIR_MEMBERS)
            raise ValueError(f"a direction pair needs members {need}, each with a sign; got {sorted(members)}")
        actors = {m.actor for m in members.values()}
        if len(actors) != 1:
            raise ValueError(f"the pair's members read different observations: {sorted(actors)}")
        floors = {name: float((min_cube_mm or {}).get(name, 0.0)) for name in members}
        ceilings = {name: float((max_speed or {}).get(name, float("inf"))) for name in members}
        for sign in (1.0, -1.0):
            own = [(floors[n], ceilings[n]) for n in members if signs[n] == sign]
            if (0.0, float("inf")) not in own or len(set(own)) != len(own):
                raise ValueError(
                    f"min_cube_mm {floors}, max_speed {ceilings}: each sign needs one member for every cube "
                    "and speed, and no two members with the same floor and ceiling"
                )
        self.members = members
        self.signs = signs
        self.min_cube_mm = floors
        self.max_speed = ceilings
        self.actor = actors.pop()
        self.groups = ACTOR_GROUPS[self.actor]
        self.meta = meta or {}

    @classmethod
    def from_dir(cls, path: str | Path) -> DirectionPairPolicy:
        path = Path(path)
        cfg = json.loads((path / "config.json").read_text())
        if cfg.get("type") != PAIR_KIND:
            raise ValueError(f"{path / 'config.json'}: 'type' is {cfg.get('type')!r}, expected {PAIR_KIND!r}")
        signs = {name: float(s) for name, s in cfg.get("members", PAIR_MEMBERS).items()}
        members = {name: RslRlPolicy.from_dir(path / name) for name in signs}
        return cls(members, cfg, signs, cfg.get("min_cube_mm"), cfg.get("max_speed"))

    def reset(self, ids: np.ndarray | None = None) -> None:
        """MLPs keep no state between steps."""

    def route(self, goal: np.ndarray) -> np.ndarray:
        """(N,) the member name acting for each env of an (N, 6) goal."""
        goal = np.asarray(goal)
        sign = np.where(goal[:, 2] < 0, -1.0, 1.0)
        speed = np.abs(goal[:, 2])
        cube = cube_size_from_target(goal[:, 5])
        out = np.empty(len(goal), dtype=object)
        # floors ascending, then ceilings descending: a larger floor that a cube reaches overrides a
        # smaller one, and of one floor a lower ceiling that the command is under overrides a higher
        for name in sorted(self.members, key=lambda n: (self.min_cube_mm[n], -self.max_speed[n])):
            fits = (cube >= self.min_cube_mm[name] - 1e-6) & (speed <= self.max_speed[name] + 1e-6)
            out[(sign == self.signs[name]) & fits] = name
        return out

    def act(self, groups: TensorDict, raw: dict[str, np.ndarray]) -> np.ndarray:
        who = self.route(raw[GOAL])
        out = None
        for name, member in self.members.items():
            rows = who == name
            if rows.any():
                a = member.act(groups)
                out = np.zeros_like(a) if out is None else out
                out[rows] = a[rows]
        return out


def export_pair(
    pos: str | Path,
    neg: str | Path,
    out: str | Path,
    meta: dict,
    large: dict[str, tuple[str | Path, float]] | None = None,
    slow: dict[str, tuple[str | Path, float, float]] | None = None,
) -> Path:
    """``out/pos`` and ``out/neg`` copied from two shipped specialists, and the pair's config;
    ``large``: more members, name -> (shipped specialist, the smallest cube it takes, mm); ``slow``:
    more members, name -> (shipped specialist, the fastest command it takes, rad/s, the smallest cube
    it takes, mm: 0 for every cube); each of the sign its name starts with (``pos_63mm``, ``pos_slow``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sources = {"pos": Path(pos), "neg": Path(neg)}
    floors, ceilings = {}, {}
    extras = [(name, src, floor, None) for name, (src, floor) in (large or {}).items()]
    extras += [(name, src, floor, ceiling) for name, (src, ceiling, floor) in (slow or {}).items()]
    for name, src, floor, ceiling in extras:
        if name.split("_")[0] not in PAIR_MEMBERS or name in sources:
            raise ValueError(f"an extra member's name starts with pos_ or neg_ and is new: got {name!r}")
        sources[name] = Path(src)
        if float(floor) > 0:
            floors[name] = float(floor)
        if ceiling is not None:
            ceilings[name] = float(ceiling)
    for name, src in sources.items():
        RslRlPolicy.from_dir(src)  # a member must load before it is shipped
        dst = out / name
        dst.mkdir(exist_ok=True)
        for f in ("config.json", "model.safetensors"):
            shutil.copy2(src / f, dst / f)
    members = {name: PAIR_MEMBERS[name.split("_")[0]] for name in sources}
    cfg = {"type": PAIR_KIND, "members": members}
    if floors:
        cfg["min_cube_mm"] = floors
    if ceilings:
        cfg["max_speed"] = ceilings
    (out / "config.json").write_text(json.dumps({**cfg, **meta}, indent=2) + "\n")
    return out
