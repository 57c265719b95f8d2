"""Simulated domains on robosuite (MuJoCo), headless.

``nsil.envs.make(name, **cfg)`` builds one; robosuite and mujoco are imported only then.
"""

from __future__ import annotations

from typing import Any

from nsil.envs.base import Config, Env, Skill

__all__ = ["Config", "Env", "Skill", "ENVIRONMENTS", "make"]

ENVIRONMENTS = ("stack", "hanoi")


def make(name: str, **cfg: Any) -> Env:
    """Creates environment ``name`` (one of :data:`ENVIRONMENTS`) with its options, e.g.
    ``make("hanoi", disks=4, pegs=3, seed=0)``."""
    if name == "hanoi":
        from nsil.envs.hanoi import HanoiEnv

        return HanoiEnv(**cfg)
    if name == "stack":
        from nsil.envs.stack import StackEnv

        return StackEnv(**cfg)
    raise ValueError(f"unknown environment {name!r}; choose from {', '.join(ENVIRONMENTS)}")
