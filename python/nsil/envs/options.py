"""The declared options of every environment (:data:`OPTIONS`), and their check.

One table per environment says each option's type, default, allowed values and meaning
(:class:`nsil.options.Option`). It imports nothing heavy, so :func:`nsil.envs.make` and
the CLI's ``--set KEY=VALUE`` check options before robosuite and MuJoCo load (seconds),
and each environment's ``__init__`` checks its arguments against the same table (its
defaults are checked against it by the tests).
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any

from nsil.envs.arms import ROBOT
from nsil.errors import OptionError
from nsil.options import Option, check_all, key_values

__all__ = ["COMMON", "OPTIONS", "check", "from_pairs", "robot_of"]


def _options(*options: Option) -> dict[str, Option]:
    return {o.name: o for o in options}


COMMON = _options(
    Option(
        "seed",
        int,
        None,
        "seed of the resets' randomness (null: a fresh one)",
        low=0,
        nullable=True,
    ),
    Option("control_freq", int, 20, "control steps per simulated second (Hz)", low=1, high=500),
)
"""Options every environment has (:class:`nsil.envs.base.Env`). 500 Hz is one physics step
(2 ms) per control step; above it a step would not advance the simulation."""

ARM = _options(ROBOT)
"""The robosuite scenes' arm (:mod:`nsil.envs.arms`); the warehouse has a forklift."""

_JITTER = Option(
    "jitter", float, 0.1, "how far (m) each storage zone moves at every reset", low=0.0, high=0.3
)

OPTIONS: dict[str, dict[str, Option]] = {
    "stack": _options(Option("cubes", int, 3, "cubes on the table", low=2, high=5))
    | ARM
    | COMMON,
    "hanoi": _options(
        Option("disks", int, 3, "disks (cubes of distinct sizes)", low=1, high=7),
        Option("pegs", int, 3, "pegs (platforms)", low=2, high=5),
        Option(
            "peg_jitter",
            float,
            0.05,
            "how far (m) each peg moves at every reset",
            low=0.0,
            high=0.1,
        ),
    )
    | ARM
    | COMMON,
    "nut-assembly": _options(
        Option("nuts", int, 2, "nuts with a handle", low=1, high=3),
        Option("pegs", int, 2, "tall pegs", low=2, high=3),
    )
    | ARM
    | COMMON,
    "kitchen": _options(
        Option(
            "cook_seconds",
            float,
            8.0,
            "seconds the bread must stay in the pot on the lit stove (longer than any "
            "other skill keeps it there)",
            low=6.0,
        ),
    )
    | ARM
    | COMMON,
    "forklift": _options(_JITTER) | COMMON,
    "pallet-storage": _options(
        Option("pallets", int, 2, "pallets (each zone has a bay for every one)", low=1, high=3),
        Option("locations", int, 2, "storage zones (locations)", low=2, high=5),
        _JITTER,
    )
    | COMMON,
}
"""Each environment's options, by the names of :data:`nsil.envs.ENVIRONMENTS`."""


def check(env: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` checked as options of environment ``env``."""
    if env not in OPTIONS:
        close = difflib.get_close_matches(env, OPTIONS, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise OptionError(f"unknown environment {env!r}{hint} (choose from {', '.join(OPTIONS)})")
    return check_all(env, OPTIONS[env], values)


def with_defaults(env: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with the declared defaults of ``env`` filling what they leave out, the
    seed aside (it varies per run): the scene they build, in full."""
    defaults = {k: o.default for k, o in OPTIONS.get(env, {}).items()}
    return {k: v for k, v in (defaults | dict(values)).items() if k != "seed"}


def robot_of(env: str, values: Mapping[str, Any]) -> str | None:
    """The arm a scene of ``env`` with options ``values`` has (its default where they
    name none); None for an environment with no arm (the warehouse)."""
    if ROBOT.name not in OPTIONS.get(env, {}):
        return None
    robot = values.get(ROBOT.name, ROBOT.default)
    return robot if isinstance(robot, str) else None


def scene_options(env: str, values: Mapping[str, Any] | None, seeds: str) -> dict[str, Any]:
    """``values`` checked as options of ``env`` for a run whose ``seeds`` argument sets
    the layouts' seeds (so a ``seed`` among them is refused)."""
    from nsil.errors import InputError

    given = dict(values or {})
    if "seed" in given:
        raise InputError(f"env_options: the {seeds} sets the layouts' seeds, not 'seed'")
    return check(env, given)


def from_pairs(env: str, pairs: list[str] | None, flag: str = "--set") -> dict[str, Any]:
    """Environment ``env``'s options from repeated ``KEY=VALUE`` text (``--set disks=4``),
    each read as its declared type and checked (:func:`nsil.options.key_values`); ``seed``
    has its own flag."""
    return key_values(pairs, flag, options=OPTIONS[env], owner=env, flags={"seed": "--seed"})
