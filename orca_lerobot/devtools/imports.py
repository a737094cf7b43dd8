"""The layering of orca_lerobot, and the check that enforces it: ``python -m orca_lerobot.devtools.imports``.

Each layer may import only from the layers below it (and from itself); imports inside functions
count too, since they are arrows all the same. The layers, top to bottom:

    cli, devtools                  entry points
    ship, report                   cards, tables, figures, statistics over many runs
    eval, teacher, student         evaluation cells and the trainers (rsl_rl runner; train-pt)
    rollout                        VecEnv adapter, batch policy adapters, load_policy, trials, collect
    data, robots, emulator,        datasets and MCAP; orca_hand / orca_twin; the emulated bus;
    teleoperators, policies, envs  the pt policy; lerobot-eval's env
    sim                            the task, model, sensors, randomization, batch, proxy
    ground floor                   hand, command, protocol, schema, constants, bf16

A module not yet assigned to a layer is reported, so a new folder is placed on purpose.
"""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

PACKAGE = "orca_lerobot"
ROOT = Path(__file__).resolve().parents[1]

LAYERS: tuple[tuple[str, ...], ...] = (
    ("hand", "command", "protocol", "schema", "constants", "messages", "bf16"),
    ("sim",),
    ("data", "robots", "emulator", "teleoperators", "policies", "envs"),
    ("rollout",),
    ("eval", "teacher", "student"),
    ("ship", "report"),
    ("cli", "devtools"),
)
LEVEL = {name: i for i, names in enumerate(LAYERS) for name in names}


def unit(module: str) -> str:
    """``orca_lerobot.sim.batch`` -> ``sim``; ``orca_lerobot.hand`` -> ``hand``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """Every orca_lerobot module ``path`` imports, at any depth of the file."""
    tree = ast.parse(path.read_text(), str(path))
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith(PACKAGE + ".")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod == PACKAGE:
                found |= {f"{PACKAGE}.{a.name}" for a in node.names}
            elif mod.startswith(PACKAGE + "."):
                found.add(mod)
    return found


def edges() -> dict[tuple[str, str], list[str]]:
    """(from unit, to unit) -> the modules that make the arrow."""
    out: dict[tuple[str, str], list[str]] = defaultdict(list)
    for path in sorted(ROOT.rglob("*.py")):
        me = module_name(path)
        for target in imports_of(path):
            a, b = unit(me), unit(target)
            if a != b:
                out[(a, b)].append(f"{me} -> {target}")
    return out


def problems() -> list[str]:
    found = []
    es = edges()
    for (a, b), where in sorted(es.items()):
        for u in (a, b):
            if u not in LEVEL:
                found.append(f"{u}: not assigned to a layer (devtools/imports.py LAYERS) [{where[0]}]")
        if a in LEVEL and b in LEVEL and LEVEL[b] > LEVEL[a]:
            found.append(f"upward: {a} (layer {LEVEL[a]}) imports {b} (layer {LEVEL[b]}): {'; '.join(where[:3])}")
        if a in LEVEL and b in LEVEL and LEVEL[a] == LEVEL[b] and (b, a) in es:
            found.append(f"circle: {a} <-> {b}: {where[0]}; {es[(b, a)][0]}")
    found += module_cycles()
    return sorted(set(found))


def module_cycles() -> list[str]:
    """Two modules that import each other (at any depth), inside one unit or across."""
    graph: dict[str, set[str]] = {}
    for path in sorted(ROOT.rglob("*.py")):
        graph[module_name(path)] = {t for t in imports_of(path) if not module_name(path).startswith(t + ".")}
    return [f"circle: {a} <-> {b}" for a in graph for b in graph[a] if a < b and a in graph.get(b, set())]


def main() -> int:
    es = edges()
    for (a, b), where in sorted(es.items()):
        print(f"{a:>14} -> {b:<14} ({len(where)} imports)")
    found = problems()
    for p in found:
        print("FAIL", p)
    print(f"{len(found)} layering problems")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
