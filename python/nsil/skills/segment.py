"""Splitting an operator's demonstrations into action steps (the paper's step 6).

An action step is a stretch of a demonstration with one *activity pattern*: whether the arm
is moving (the rate dimensions of the action: deltas that are zero when still) and the level
of each level dimension (commands that sit at their extremes, such as the gripper's open or
closed). Everything is read from the actions themselves:

1. A dimension is a *level* dimension when most of its values sit near its extremes, else a
   *rate* dimension; rate dimensions whose typical size is small next to the largest one
   (orientation corrections) never count as motion.
2. Each time step gets a pattern: moving or still (the norm of the significant rate
   dimensions against a share of their typical size) and the sign of every level dimension.
   Runs of one pattern shorter than ``min_steps`` are merged into a neighbour: the one
   with the same levels if there is one (a gripper switch is an event, a flicker between
   moving and still is not), else the one before.
3. The most common sequence of patterns over the demonstrations is the operator's sequence of
   steps; a demonstration with a different sequence is aligned to it by dynamic programming
   (each run goes to one step, in order, mismatching as few time steps as possible).

Within each step, a dimension whose values barely vary is *held*: removed from the step's
policy output and set to its median by a simple controller (a reach keeps the gripper open,
a grasp keeps the arm still and the gripper closing).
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
    moving: bool
    levels: tuple[int, ...]
    """The sign (-1 or 1) of each level dimension, in dimension order."""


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
        what = "moving" if self.pattern.moving else "still"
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


def _align(runs: list[tuple[Pattern, int, int]], steps: list[Pattern]) -> list[tuple[int, int]]:
    """Each run to one step, in order, every step at least one run, fewest mismatched time
    steps (a level mismatch counting double); returns each step's time range."""
    m, k = len(runs), len(steps)
    if m < k:
        raise SegmentationError(
            f"a demonstration has {m} activity phases, fewer than the {k} steps the others share"
        )
    inf = float("inf")
    cost = np.full((m + 1, k + 1), inf)
    cost[0, 0] = 0.0
    back = np.zeros((m + 1, k + 1), dtype=int)
    for i in range(1, m + 1):
        p, a, b = runs[i - 1]
        for j in range(1, k + 1):
            q = steps[j - 1]
            # A wrong level (the gripper) is a worse fit than a wrong moving/still.
            miss = float(b - a) * (2.0 * (p.levels != q.levels) + (p.moving != q.moving))
            stay, advance = cost[i - 1, j], cost[i - 1, j - 1]
            if advance <= stay:
                cost[i, j], back[i, j] = advance + miss, 1
            else:
                cost[i, j], back[i, j] = stay + miss, 0
    owner = [0] * m
    j = k
    for i in range(m, 0, -1):
        owner[i - 1] = j - 1
        if back[i, j] == 1:
            j -= 1
    out = []
    for s in range(k):
        mine = [runs[i] for i in range(m) if owner[i] == s]
        out.append((mine[0][1], mine[-1][2]))
    return out


def segment(
    actions: Sequence[NDArray[Any]],
    *,
    min_steps: int = 4,
    still: float = 0.05,
    held_spread: float = 0.05,
) -> Segmentation:
    """Splits demonstrations (one ``(T, D)`` action array each) of one operator into steps.

    ``still``: the arm is still when the norm of its motion dimensions is below this share of
    their typical (95th percentile) norm. ``held_spread``: a dimension is held in a step when
    the spread (10th to 90th percentile) of its values there is below this share of its range
    over all data.
    """
    if not actions:
        raise SegmentationError("no demonstrations to segment")
    arrays = [np.asarray(a, dtype=float) for a in actions]
    if any(a.ndim != 2 or len(a) == 0 for a in arrays):
        raise SegmentationError("every demonstration needs a (T, D) array of actions, T > 0")
    dims = arrays[0].shape[1]
    if any(a.shape[1] != dims for a in arrays):
        raise SegmentationError("demonstrations differ in action dimension")
    allv = np.concatenate(arrays)
    peak = np.max(np.abs(allv), axis=0) + 1e-12
    saturated = np.mean(np.abs(allv) >= 0.8 * peak, axis=0)
    level = [d for d in range(dims) if saturated[d] >= 0.6]
    rate = [d for d in range(dims) if d not in level]
    scale = np.percentile(np.abs(allv), 95, axis=0) if rate else np.zeros(dims)
    motion = [d for d in rate if scale[d] >= 0.2 * max(scale[r] for r in rate)]
    norm_ref = np.percentile(np.linalg.norm(allv[:, motion], axis=1), 95) if motion else 1.0

    def patterns(a: NDArray[Any]) -> list[Pattern]:
        moving = (
            np.linalg.norm(a[:, motion], axis=1) > still * norm_ref
            if motion
            else np.zeros(len(a), dtype=bool)
        )
        signs = np.where(a[:, level] >= 0, 1, -1) if level else np.zeros((len(a), 0), int)
        return [Pattern(bool(moving[t]), tuple(int(s) for s in signs[t])) for t in range(len(a))]

    runs = [_runs(patterns(a), min_steps) for a in arrays]
    sequences = Counter(tuple(r[0] for r in rs) for rs in runs)
    common = list(max(sequences.items(), key=lambda kv: (kv[1], -len(kv[0])))[0])
    bounds = [_align(rs, common) for rs in runs]
    consistent = sum(1 for rs in runs if [r[0] for r in rs] == common) / len(runs)
    spread_ref = np.ptp(allv, axis=0) + 1e-12
    steps = []
    for k, p in enumerate(common):
        values = np.concatenate([a[b[k][0] : b[k][1]] for a, b in zip(arrays, bounds, strict=True)])
        spread = np.percentile(values, 90, axis=0) - np.percentile(values, 10, axis=0)
        held = {
            d: float(np.median(values[:, d]))
            for d in range(dims)
            if d not in level and (spread[d] < held_spread * spread_ref[d] or d not in motion)
        }
        # A level dimension is constant within a step by construction: its level there.
        for d, sign in zip(level, p.levels, strict=True):
            side = values[:, d][np.sign(values[:, d]) == sign]
            held[d] = float(np.median(side)) if len(side) else float(sign * peak[d])
        free = [d for d in range(dims) if d not in held]
        steps.append(Step(k, p, free, held, name=f"step{k + 1}"))
    return Segmentation(
        steps, bounds, level, rate, motion, consistent, info={"sequences": len(sequences)}
    )
