"""Simulated domains on robosuite (MuJoCo), and a warehouse on MuJoCo alone, headless.

``nsil.envs.make(name, **cfg)`` builds one; numpy, robosuite and mujoco are imported only
then (the CLI lists the names without them).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nsil.actions import ActionLayout
    from nsil.envs.base import Config, Env, Skill

__all__ = ["ENVIRONMENTS", "Config", "Env", "Skill", "action_layout", "make"]

_CLASSES = {
    "stack": ("nsil.envs.stack", "StackEnv"),
    "hanoi": ("nsil.envs.hanoi", "HanoiEnv"),
    "nut-assembly": ("nsil.envs.nuts", "NutAssemblyEnv"),
    "kitchen": ("nsil.envs.kitchen", "KitchenEnv"),
    "forklift": ("nsil.envs.forklift", "ForkliftEnv"),
    "pallet-storage": ("nsil.envs.forklift", "PalletStorageEnv"),
}
"""Each environment's class, by module (imported when asked for: robosuite only loads when
a scene is built)."""

ENVIRONMENTS = tuple(_CLASSES)
"""The environments' names."""


def action_layout(name: str) -> ActionLayout:
    """What the numbers of environment ``name``'s actions do, known without loading
    robosuite (datasets and skills check their actions against it): the robosuite scenes
    have the Panda arm (:data:`nsil.actions.PANDA`), the warehouse a forklift
    (:data:`nsil.actions.FORKLIFT`). ``KeyError`` for another name."""
    from nsil.actions import FORKLIFT, PANDA

    if name not in _CLASSES:
        raise KeyError(name)
    return FORKLIFT if _CLASSES[name][0] == "nsil.envs.forklift" else PANDA


def make(name: str, **cfg: Any) -> Env:
    """Creates environment ``name`` (one of :data:`ENVIRONMENTS`) with its options, e.g.
    ``make("hanoi", disks=4, pegs=3, seed=0)``. The options are checked against
    :data:`nsil.envs.options.OPTIONS` before robosuite loads: an unknown name or a value out
    of range raises :class:`~nsil.errors.OptionError`, one of the wrong type
    :class:`~nsil.errors.OptionTypeError`."""
    import importlib

    from nsil.envs.options import check

    cfg = check(name, cfg)
    module, cls = _CLASSES[name]
    env: Env = getattr(importlib.import_module(module), cls)(**cfg)
    return env


def __getattr__(name: str) -> Any:
    if name in ("Config", "Env", "Skill"):
        from nsil.envs import base

        return getattr(base, name)
    raise AttributeError(name)
