"""Configurations an environment names, so a task can be posed as ``--goal tower:peg4``.

They come from the environment's options alone (no simulator), so a command checks a
task's names before robosuite loads. The evaluation's tower task and ``nsil solve`` read
them here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from nsil.envs.base import Config
from nsil.envs.options import with_defaults
from nsil.errors import InputError

__all__ = ["TOWER_TASKS", "entities", "named_configs", "parse_config", "tower_task"]

TOWER_TASKS = {"hanoi": "tower:peg1", "stack": "table"}
"""Where each environment's tower task starts; it ends in the last named configuration
(Hanoi: every disk from the first peg to the last; Stack: every cube from the table into
one stack, cube1 on top)."""


def _stack(items: Sequence[str], base: str) -> Config:
    below = [*items[1:], base]
    return Config.of(("on", a, b) for a, b in zip(items, below, strict=True))


def entities(env: str, options: Mapping[str, Any] | None = None) -> list[str] | None:
    """The objects of environment ``env`` with ``options``, where they follow from the
    options alone (Hanoi, Stack, the forklift's; else None)."""
    full = with_defaults(env, options or {})
    if env in ("pallet-storage", "forklift"):
        pallets, locations = (full["pallets"], full["locations"]) if env != "forklift" else (1, 1)
        return [f"pallet{i}" for i in range(1, pallets + 1)] + [
            f"location{k}" for k in range(1, locations + 1)
        ]
    if env == "hanoi":
        disks = [f"disk{i}" for i in range(1, full["disks"] + 1)]
        return disks + [f"peg{k}" for k in range(1, full["pegs"] + 1)]
    if env == "stack":
        return [f"cube{i}" for i in range(1, full["cubes"] + 1)] + ["table"]
    return None


def named_configs(env: str, options: Mapping[str, Any] | None = None) -> dict[str, Config]:
    """The configurations environment ``env`` with ``options`` names, in order (Hanoi:
    ``tower:pegK``, all disks on peg K; Stack: ``table`` and ``tower``; pallet storage:
    ``stored:locationK``, every pallet stored at K and the forklift, empty, parked there)."""
    full = with_defaults(env, options or {})
    objects = entities(env, full) or []
    if env == "pallet-storage":
        pallets, places = objects[: full["pallets"]], objects[full["pallets"] :]
        return {
            f"stored:{k}": Config.of([
                *(("at", p, k) for p in pallets), ("forklift-at", k), ("free-forklift",),
                *(("free-location", x) for x in places if x != k),
            ])
            for k in places
        }
    if env == "hanoi":
        disks, pegs = objects[: full["disks"]], objects[full["disks"] :]
        return {f"tower:{p}": _stack(disks, p) for p in pegs}
    if env == "stack":
        cubes = objects[:-1]
        return {
            "table": Config.of(("on", c, "table") for c in cubes),
            "tower": _stack(cubes, "table"),
        }
    return {}


def tower_task(env: str, options: Mapping[str, Any] | None = None) -> tuple[Config, Config]:
    """The tower task's start and goal configurations (:data:`TOWER_TASKS`)."""
    if env not in TOWER_TASKS:
        raise InputError(f"tower tasks exist for hanoi and stack, not {env}; use tasks='random'")
    named = named_configs(env, options)
    return named[TOWER_TASKS[env]], list(named.values())[-1]


def parse_config(text: str, entities: Sequence[str]) -> Config:
    """A configuration written as atoms, e.g. ``"on disk1 disk2, on disk2 peg3"`` (or in
    parentheses, as :class:`Config` prints; an atom may have no objects, ``free-forklift``);
    every argument must be one of ``entities``."""
    parts = text.replace("(", ",").replace(")", ",").split(",")
    atoms = [tuple(p.split()) for p in parts if p.strip()]
    if not atoms:
        raise InputError(f"no atoms in the configuration {text!r}")
    known = set(entities)
    for a in atoms:
        if not a[0].replace("-", "").replace("_", "").isalnum():
            raise InputError(f"{' '.join(a)!r} is not an atom: a predicate and its objects")
        unknown = [x for x in a[1:] if x not in known]
        if unknown:
            raise InputError(
                f"the configuration names {unknown[0]!r}, which is not an object here "
                f"({', '.join(entities)})"
            )
    return Config.of(atoms)
