"""Rotated copies of demonstrations: five demonstrations, many directions.

A policy trained on five reaches learns five curves through offset space; from a new layout
the cube lies in a direction no demonstration went, and a diffusion policy does not
extrapolate to it (the hand ends centimetres from the cube). But
reaching is the same in every direction: the observation's offsets and the translation
actions are along the world axes (see :mod:`nsil.skills.oracle`), so turning a
demonstration about the vertical axis, offsets and horizontal actions together, gives
another demonstration of the same skill. Orientations are left as they are: the turned
scene has each object turned back about its own vertical axis, which a top-down grasp does
not notice (the assumption this makes; a step that holds the hand's rotation sees no
orientations at all, see :func:`nsil.skills.steps.turns`, so for it the copy is exact).
Horizontal actions turned past an axis's limit are clipped to it, as the controller would.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.actions import PANDA, ActionLayout
from nsil.skills.oracle import POSE

Episode = tuple[NDArray[Any], NDArray[Any]]


def rotated(
    episodes: Sequence[Episode],
    objects: int,
    free: Sequence[int],
    copies: int,
    seed: int = 0,
    pose: int = POSE,
    layout: ActionLayout = PANDA,
) -> list[Episode]:
    """``episodes`` and ``copies`` turned copies of each (random angles), for a step whose
    view has ``objects`` poses first (``pose`` numbers each, the offset first) and whose
    policy outputs the action dimensions ``free`` (of ``layout``). Steps that do not move the
    hand horizontally (its x and y dimensions not both free) are returned unchanged."""
    xy = layout.translation[:2]
    if copies <= 0 or len(xy) < 2 or not all(d in free for d in xy):
        return list(episodes)
    ax, ay = list(free).index(xy[0]), list(free).index(xy[1])
    rng = np.random.default_rng(seed)
    out = list(episodes)
    for obs, act in episodes:
        for angle in rng.uniform(0.0, 2 * np.pi, copies):
            c, s = np.cos(angle), np.sin(angle)
            o, a = np.array(obs, copy=True), np.array(act, copy=True)
            for j in range(objects):
                x, y = obs[:, pose * j], obs[:, pose * j + 1]
                o[:, pose * j], o[:, pose * j + 1] = c * x - s * y, s * x + c * y
            x, y = act[:, ax], act[:, ay]
            a[:, ax] = np.clip(c * x - s * y, -1.0, 1.0)
            a[:, ay] = np.clip(s * x + c * y, -1.0, 1.0)
            out.append((o.astype(obs.dtype), a.astype(act.dtype)))
    return out
