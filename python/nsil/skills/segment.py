"""Splitting an operator's demonstrations into action steps (the paper's step 6).

An action step is a stretch of a demonstration with one *activity pattern*: which action
dimensions drive the motion (the rate dimensions of the action: deltas that are zero when
still) and the level of each level dimension (commands that sit at their extremes, such as
the gripper's open or closed). Everything is read from the actions themselves:

1. A dimension is a *level* dimension when most of its values sit near its extremes, else a
   *rate* dimension; rate dimensions whose typical size is small next to the largest one
   (orientation corrections) never count as motion. Motion dimensions whose sizes rise and
   fall together (correlation of their magnitudes above ``together``) form one *group*: a
   move across the table drives x and y at once, a descent drives z alone. The default
   threshold sits below the x-y correlations of a move across and well above those of
   either with z (values: docs/experiment-notes.md); too high a threshold splits a move
   across that runs mostly along one axis in two.
2. Each time step gets a pattern: still (the norm of the motion dimensions under a share of
   its typical size), else the groups that drive it (those within a factor ``dominance`` of
   the largest group's norm); and the sign of every level dimension. A reach is thereby
   two steps, across at a safe height and then down,
   each a simple policy with its own end to detect: one policy for the whole reach would
   have to learn where crossing turns into descending, which five demonstrations do not
   teach reliably.
   Runs of one pattern shorter than ``min_steps`` are merged into a neighbour: the one
   with the same levels if there is one (a gripper switch is an event, a flicker between
   patterns of motion is not), else the one before.
3. The most common sequence of patterns over the demonstrations is the operator's sequence of
   steps; a demonstration with a different sequence is aligned to it by dynamic programming
   (each run goes to one step, in order, mismatching as few time steps as possible; a step
   may be missing from a demonstration, such as the move across when the hand starts right
   above the cube). A step that fewer than half of the demonstrations show is dropped and
   the demonstrations aligned again: it would be learned from a few of them only.

Within each step, a dimension whose values barely vary (for a motion dimension: all of its
group's) is *held*: removed from the step's policy output and set to its median by a simple
controller (a reach keeps the gripper open, a grasp keeps the arm still and the gripper
closing).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.errors import NsilError


class SegmentationError(NsilError):
    """Demonstrations that cannot be split consistently (none given, or empty ones)."""


@dataclass(frozen=True)
class Pattern:
    driving: tuple[int, ...]
    """The motion dimensions that drive this step (their groups'), empty when still."""
    levels: tuple[int, ...]
    """The sign (-1 or 1) of each level dimension, in dimension order."""

    @property
    def moving(self) -> bool:
        return bool(self.driving)


@dataclass
class Step:
    """One action step of an operator."""

    index: int
    pattern: Pattern
    free: list[int]
    """Action dimensions the step's policy outputs."""
    held: dict[int, float]
    """Dimensions held constant, with their values."""
    name: str = ""

    def describe(self, level_dims: Sequence[int]) -> str:
        levels = ", ".join(
            f"a{d}{'+' if s > 0 else '-'}"
            for d, s in zip(level_dims, self.pattern.levels, strict=True)
        )
        what = (
            "moving " + "".join(f"a{d}" for d in self.pattern.driving)
            if self.pattern.moving
            else "still"
        )
        return f"{self.name}: {what}, {levels}; policy outputs {self.free or 'nothing'}"


@dataclass
class Segmentation:
    """The steps of one operator and where each demonstration's steps begin and end."""

    steps: list[Step]
    bounds: list[list[tuple[int, int]]]
    """Per demonstration, per step, the half-open range of time steps."""
    level_dims: list[int]
    rate_dims: list[int]
    motion_dims: list[int]
    groups: list[list[int]]
    """Motion dimensions that move together (see the module's doc)."""
    consistent: float
    """The share of demonstrations whose own sequence was the common one."""
    info: dict[str, Any] = field(default_factory=dict)

    def labels(self, demo: int) -> NDArray[Any]:
        """The step index of every time step of demonstration ``demo``."""
        end = self.bounds[demo][-1][1]
        out = np.zeros(end, dtype=int)
        for k, (a, b) in enumerate(self.bounds[demo]):
            out[a:b] = k
        return out


def _runs(patterns: list[Pattern], min_steps: int) -> list[tuple[Pattern, int, int]]:
    runs: list[tuple[Pattern, int, int]] = []
    for t, p in enumerate(patterns):
        if runs and runs[-1][0] == p:
            runs[-1] = (p, runs[-1][1], t + 1)
        else:
            runs.append((p, t, t + 1))
    # Merge each short run into a neighbour, then join neighbours that became equal.
    changed = True
    while changed and len(runs) > 1:
        changed = False
        for i, (p, a, b) in enumerate(runs):
            if b - a < min_steps:
                # Into the neighbour with the same levels (a gripper switch is an event,
                # a flicker of moving/still is not), else into the one before.
                nxt = runs[i + 1][0] if i + 1 < len(runs) else None
                prev = runs[i - 1][0] if i > 0 else None
                forward = (
                    nxt is not None
                    and nxt.levels == p.levels
                    and (prev is None or prev.levels != p.levels)
                )
                if i == 0 or forward:
                    q, _, b2 = runs[i + 1]
                    runs[i : i + 2] = [(q, a, b2)]
                else:
                    q, a0, _ = runs[i - 1]
                    runs[i - 1 : i + 1] = [(q, a0, b)]
                changed = True
                break
        merged: list[tuple[Pattern, int, int]] = []
        for r in runs:
            if merged and merged[-1][0] == r[0]:
                merged[-1] = (r[0], merged[-1][1], r[2])
            else:
                merged.append(r)
        runs = merged
    return runs


def _align(
    runs: list[tuple[Pattern, int, int]], steps: list[Pattern], skip: float
) -> list[tuple[int, int]]:
    """Each run to one step, in order, fewest mismatched time steps (a level mismatch
    counting double); a step may get no run, at a cost of ``skip`` time steps (a reach that
    starts right above its cube has nothing to cross). Returns each step's time range
    (empty, ``(t, t)``, for a skipped step)."""
    m, k = len(runs), len(steps)
    inf = float("inf")
    # cost[i, j]: the first i runs placed, the last of them in step j (0: none placed yet).
    cost = np.full((m + 1, k + 1), inf)
    cost[0, 0] = 0.0
    back = np.zeros((m + 1, k + 1), dtype=int)
    for i in range(1, m + 1):
        p, a, b = runs[i - 1]
        for j in range(1, k + 1):
            q = steps[j - 1]
            # A wrong level (the gripper) is a worse fit than a wrong motion.
            miss = float(b - a) * (2.0 * (p.levels != q.levels) + (p.driving != q.driving))
            for prev in range(j + 1):
                if prev == 0 and i > 1:
                    continue
                c = cost[i - 1, prev] + miss + skip * max(0, j - prev - 1)
                if c < cost[i, j]:
                    cost[i, j], back[i, j] = c, prev
    total = [cost[m, j] + skip * (k - j) for j in range(k + 1)]
    j = int(np.argmin(total))
    owner = [0] * m
    for i in range(m, 0, -1):
        owner[i - 1] = j - 1
        j = int(back[i, j])
    out = []
    t = runs[0][1]
    for s in range(k):
        mine = [runs[i] for i in range(m) if owner[i] == s]
        if mine:
            out.append((mine[0][1], mine[-1][2]))
            t = mine[-1][2]
        else:
            out.append((t, t))
    return out


def _shown_by_most(
    runs: list[list[tuple[Pattern, int, int]]],
    common: list[Pattern],
    bounds: list[list[tuple[int, int]]],
    skip: float,
) -> tuple[list[Pattern], list[list[tuple[int, int]]], int]:
    """``common`` without the steps that fewer than half of the demonstrations show (empty
    in their alignment), re-aligned; also how many were dropped. When the demonstrations'
    own sequences all differ, the most common one can be the sequence of two that share a
    flicker (noise read as a short diagonal motion between a move across and a descent),
    and its step would be learned from those two alone (a held-out Hanoi training, 2 of 5
    demonstrations)."""
    shown = [sum(1 for b in bounds if b[k][1] > b[k][0]) for k in range(len(common))]
    keep = [k for k, n in enumerate(shown) if 2 * n >= len(runs)] or [int(np.argmax(shown))]
    if len(keep) == len(common):
        return common, bounds, 0
    pruned: list[Pattern] = []
    for k in keep:
        if not pruned or pruned[-1] != common[k]:
            pruned.append(common[k])
    return pruned, [_align(rs, pruned, skip) for rs in runs], len(common) - len(pruned)


def _groups(values: NDArray[Any], motion: list[int], together: float) -> list[list[int]]:
    """Motion dimensions joined when their magnitudes correlate above ``together`` over the
    moving time steps (connected components)."""
    if len(motion) < 2:
        return [list(motion)]
    mags = np.abs(values[:, motion])
    mags = mags[np.linalg.norm(mags, axis=1) > 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.nan_to_num(np.corrcoef(mags.T)) if len(mags) > 2 else np.zeros((1, 1))
    owner = list(range(len(motion)))

    def root(i: int) -> int:
        while owner[i] != i:
            i = owner[i]
        return i

    for i in range(len(motion)):
        for j in range(i + 1, len(motion)):
            if corr.shape[0] > j and corr[i, j] > together:
                owner[root(j)] = root(i)
    out: dict[int, list[int]] = {}
    for i, d in enumerate(motion):
        out.setdefault(root(i), []).append(d)
    return list(out.values())


def segment(
    actions: Sequence[NDArray[Any]],
    *,
    min_steps: int = 4,
    still: float = 0.05,
    held_spread: float = 0.05,
    together: float = 0.2,
    dominance: float = 2.0,
    at_extreme: float = 0.8,
    level_share: float = 0.6,
    motion_share: float = 0.2,
    decide: int | None = None,
) -> Segmentation:
    """Splits demonstrations (one ``(T, D)`` action array each) of one operator into steps.

    ``still``: the arm is still when the norm of its motion dimensions is below this share of
    their typical (95th percentile) norm. ``held_spread``: a dimension is held in a step when
    the spread (10th to 90th percentile) of its values there is below this share of its range
    over all data. ``together`` and ``dominance``: see the module's doc.

    ``at_extreme``, ``level_share``: a dimension is a level dimension when at least
    ``level_share`` of its values lie within ``at_extreme`` of its largest magnitude. In the
    Hanoi MOVE demonstrations of two held-out trainings the gripper had 99 % of its values
    there, z (whose rises and descents run at the capped command) 46-48 %, x and y at most
    19 % and the rotation dimensions under 1 % (docs/experiment-notes.md).
    ``motion_share``: a rate dimension moves the arm when its typical size is at least this
    share of the largest one's; in the same demonstrations x had 0.33-0.65 of y's and z's,
    the rotation dimensions (the orientation hold's corrections) 0.01-0.10.

    ``decide``: only the first ``decide`` demonstrations decide the segmentation (which
    dimensions are levels, rates and motion, the steps and their held values); the others
    are only cut at those steps. Fine-tuning needs it: the demonstrations a skill was
    trained on give back its steps exactly, and a few new ones recorded elsewhere cannot
    change them (two showings on Hanoi 7x5 among five 3x3 demonstrations put a step that 3
    of the 5 show below half, and dropped it).
    """
    if not actions:
        raise SegmentationError("no demonstrations to segment")
    arrays = [np.asarray(a, dtype=float) for a in actions]
    if any(a.ndim != 2 or len(a) == 0 for a in arrays):
        raise SegmentationError("every demonstration needs a (T, D) array of actions, T > 0")
    dims = arrays[0].shape[1]
    if any(a.shape[1] != dims for a in arrays):
        raise SegmentationError("demonstrations differ in action dimension")
    if decide is not None and not 1 <= decide <= len(arrays):
        raise SegmentationError(f"decide must be from 1 to {len(arrays)}, not {decide}")
    deciding = arrays[:decide] if decide is not None else arrays
    allv = np.concatenate(deciding)
    peak = np.max(np.abs(allv), axis=0) + 1e-12
    saturated = np.mean(np.abs(allv) >= at_extreme * peak, axis=0)
    level = [d for d in range(dims) if saturated[d] >= level_share]
    rate = [d for d in range(dims) if d not in level]
    scale = np.percentile(np.abs(allv), 95, axis=0) if rate else np.zeros(dims)
    motion = [d for d in rate if scale[d] >= motion_share * max(scale[r] for r in rate)]
    norm_ref = np.percentile(np.linalg.norm(allv[:, motion], axis=1), 95) if motion else 1.0
    groups = _groups(allv, motion, together) if motion else []

    def patterns(a: NDArray[Any]) -> list[Pattern]:
        size = (
            np.stack([np.linalg.norm(a[:, g], axis=1) for g in groups], axis=1) if groups else None
        )
        signs = np.where(a[:, level] >= 0, 1, -1) if level else np.zeros((len(a), 0), int)
        out = []
        for t in range(len(a)):
            driving: tuple[int, ...] = ()
            if size is not None and np.linalg.norm(a[t, motion]) > still * norm_ref:
                top = size[t].max()
                driving = tuple(
                    sorted(
                        d
                        for g, n in zip(groups, size[t], strict=True)
                        if n * dominance >= top
                        for d in g
                    )
                )
            out.append(Pattern(driving, tuple(int(s) for s in signs[t])))
        return out

    runs = [_runs(patterns(a), min_steps) for a in arrays]
    own = runs[: len(deciding)]
    sequences = Counter(tuple(r[0] for r in rs) for rs in own)
    common = list(max(sequences.items(), key=lambda kv: (kv[1], -len(kv[0])))[0])
    bounds = [_align(rs, common, float(min_steps)) for rs in own]
    common, bounds, dropped = _shown_by_most(own, common, bounds, float(min_steps))
    bounds += [_align(rs, common, float(min_steps)) for rs in runs[len(deciding) :]]
    consistent = sum(1 for rs in runs if [r[0] for r in rs] == common) / len(runs)
    spread_ref = np.ptp(allv, axis=0) + 1e-12
    steps = []
    for k, p in enumerate(common):
        values = np.concatenate(
            [a[b[k][0] : b[k][1]] for a, b in zip(deciding, bounds, strict=False)]
        )
        spread = np.percentile(values, 90, axis=0) - np.percentile(values, 10, axis=0)
        quiet = spread < held_spread * spread_ref
        # A group is held or free as a whole: its dimensions are one motion (x and y of a
        # move across), and a policy for half of it could not be turned (skills.augment).
        held = {
            d: float(np.median(values[:, d]))
            for d in range(dims)
            if d not in level
            and (d not in motion or all(quiet[e] for g in groups if d in g for e in g))
        }
        # A level dimension is constant within a step by construction: its level there.
        for d, sign in zip(level, p.levels, strict=True):
            side = values[:, d][np.sign(values[:, d]) == sign]
            held[d] = float(np.median(side)) if len(side) else float(sign * peak[d])
        free = [d for d in range(dims) if d not in held]
        steps.append(Step(k, p, free, held, name=f"step{k + 1}"))
    return Segmentation(
        steps, bounds, level, rate, motion, groups, consistent,
        info={"sequences": len(sequences), "dropped": dropped},
    )
