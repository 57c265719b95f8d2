"""Simulated domains on robosuite (MuJoCo), headless.

``nsil.envs.make(name, **cfg)`` builds one; numpy, robosuite and mujoco are imported only
then (the CLI lists the names without them).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nsil.envs.base import Config, Env, Skill

__all__ = ["ENVIRONMENTS", "Config", "Env", "Skill", "make"]

ENVIRONMENTS = ("stack", "hanoi", "nut-assembly", "kitchen")


def make(name: str, **cfg: Any) -> Env:
    """Creates environment ``name`` (one of :data:`ENVIRONMENTS`) with its options, e.g.
    ``make("hanoi", disks=4, pegs=3, seed=0)``. The options are checked against
    :data:`nsil.envs.options.OPTIONS` before robosuite loads: an unknown name or a value out
    of range raises :class:`~nsil.errors.OptionError`, one of the wrong type
    :class:`~nsil.errors.OptionTypeError`."""
    from nsil.envs.options import check

    cfg = check(name, cfg)
    if name == "hanoi":
        from nsil.envs.hanoi import HanoiEnv

        return HanoiEnv(**cfg)
    if name == "stack":
        from nsil.envs.stack import StackEnv

        return StackEnv(**cfg)
    if name == "nut-assembly":
        from nsil.envs.nuts import NutAssemblyEnv

        return NutAssemblyEnv(**cfg)
    if name == "kitchen":
        from nsil.envs.kitchen import KitchenEnv

        return KitchenEnv(**cfg)
    raise AssertionError(f"{name!r} has options but no class")  # check() knows every name


def __getattr__(name: str) -> Any:
    if name in ("Config", "Env", "Skill"):
        from nsil.envs import base

        return getattr(base, name)
    raise AttributeError(name)
