"""Which of the oracle's objects one action step attends to, found from its demonstrations.

gamma keeps every object whose symbolic state an operator changes, but a single action step
is about fewer: MOVE's reach is about the object to pick, its carry about where it goes. An
object no step-level demonstration needs is noise to a policy learned from five of them: its
pose differs from one demonstration to the next while the actions do not depend on it, so
the policy learns to tell demonstrations apart by it instead of what to do. A step's focus
is the objects it moves the hand relative to (the offset changes by more than ``travel``)
and brings to the same offset in every demonstration (spread below ``spread``): the targets
it goes to. Only the offset's components along the axes the step drives count (the oracle's
offsets lie along the action's translation axes): a move across ends over the disk it
will pick at whatever height it crossed at, which differs with where the hand started. Of
those objects, the ones it ends at along all three axes are kept if there are any: a
descent ends at the height of every cube on the table, but over only one of them; and of
these, the nearest (within ``spread`` of the nearest's mean distance at the end): Hanoi's
descent also ends alike over the disk under the one it grasps, but that offset depends on
the two disks' sizes, so a descent that watched it would stop at the wrong height for a
disk pair its demonstrations rarely showed. The workspace frames are candidates too: a lift
ends at the one height every move carries at, so at one offset above the table, while its
offset from what it lifted off differs with the tower's height; of the objects a step ends
alike at, those it ends markedly less alike at than at the most alike one are dropped. A
step with no such object (a grasp, a wait) keeps all of gamma's objects.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.skills.oracle import POSE


def focus(
    steps: Sequence[NDArray[Any]],
    objects: int,
    travel: float = 0.02,
    spread: float = 0.02,
    axes: Sequence[int] = (0, 1, 2),
    frames: int = 0,
    tighter: float = 0.005,
) -> list[int]:
    """Positions (in gamma's order) of the objects the step goes to. ``steps``: the
    oracle's observations ``(T_i, width)`` of each demonstrated execution of the step,
    whose first ``POSE * objects`` columns are the objects' poses (offset first);
    ``axes``: the offset components (0-2: x, y, z) the step drives; the last ``frames``
    of the objects are workspace frames (:data:`nsil.envs.base.FRAMES`), kept only when
    the step goes to one (a grasp keeps gamma's objects, not the table); ``tighter``: an
    object the step ends this much less alike at (spread) than at the most alike one is
    not what it goes to."""
    if not steps:
        raise ValueError("focus needs at least one demonstrated step")
    first = np.stack([np.asarray(s[0], dtype=float) for s in steps])
    last = np.stack([np.asarray(s[-1], dtype=float) for s in steps])

    def spread_at_end(j: int, along: Sequence[int]) -> float:
        return float(last[:, [POSE * j + a for a in along]].std(axis=0).max())

    chosen = []
    for j in range(objects):
        cols = [POSE * j + a for a in axes]
        moved = float(np.linalg.norm(last[:, cols] - first[:, cols], axis=1).mean())
        if moved > travel and spread_at_end(j, axes) < spread:
            chosen.append(j)
    # Of those, the ones it ends at about as alike as at the most alike: a lift on Hanoi
    # 3x3 ends 0.5 mm apart (standard deviation) above the table but 18 mm apart above the
    # disk or peg it left, an offset that taller towers change by far more.
    if chosen:
        ends = {j: spread_at_end(j, axes) for j in chosen}
        best = min(ends.values())
        chosen = [j for j in chosen if ends[j] <= best + tighter]
    # Of those, the ones it ends at along all three axes, if any: a descent ends at the
    # height of every cube on the table, but over one of them.
    exact = [j for j in chosen if spread_at_end(j, (0, 1, 2)) < spread]
    # And of those, the nearest: a descent ends at the disk it grasps, not at the one under
    # it, whose offset at the end depends on which disk sits on it (their sizes).
    if exact:
        near = {
            j: float(np.linalg.norm(last[:, POSE * j : POSE * j + 3], axis=1).mean()) for j in exact
        }
        closest = min(near.values())
        exact = [j for j in exact if near[j] <= closest + spread]
    return exact or chosen or list(range(objects - frames))


def carried(
    steps: Sequence[NDArray[Any]],
    objects: int,
    travel: float = 0.02,
    still: float = 0.005,
) -> int | None:
    """The object a step carries, if any: its offset from the hand stays within ``still``
    (standard deviation over the step, every demonstration) while the hand moves it by
    more than ``travel`` (it moves relative to the rest). Measuring the step's offsets from
    it rather than from the hand makes "put the cube on the target" what the policy sees:
    a cube grasped a centimetre off-centre is still carried onto the target's centre (the
    scripted demonstrator aims the carried object the same way)."""
    for j in range(objects):
        cols = slice(POSE * j, POSE * j + 3)
        if all(float(np.asarray(s)[:, cols].std(axis=0).max()) < still for s in steps):
            others = [
                float(
                    np.linalg.norm(
                        np.asarray(s)[-1, POSE * k : POSE * k + 3]
                        - np.asarray(s)[0, POSE * k : POSE * k + 3]
                    )
                )
                for s in steps
                for k in range(objects)
                if k != j
            ]
            if others and np.mean(others) > travel:
                return j
    return None
