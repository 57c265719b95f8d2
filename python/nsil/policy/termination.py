"""The learned termination condition of an action step, from the step boundaries in the
demonstrations, on the part of the step's filtered observation that says where the step is
going.

That part is the step's goal dimensions, judged in groups (one object's offset along every
axis the step's view keeps is one group: a distance in metres): the groups the step changes
(by more than ``travel`` of the largest change) and ends at one place in every
demonstration (their spread at the end under ``spread`` of their change): the offset to
the cube a reach goes to, the fingers a grasp closes. A moving step's groups are only its
objects' offsets along the axes it drives or closes (:func:`nsil.skills.steps.goal_groups`):
the hand's few degrees of tilt also end alike in five demonstrations.

A moving step ends inside the ball around its demonstrated ends (centred on their mean, as
wide as the farthest of them, at least ``reach``) once it stops closing in on their mean
(comes closer by less than ``closing`` per control step, ``patience`` times in a row): at
the place the demonstrations ended, as close as its own policy gets. Moving steps get no
classifier: demonstrated moves across end near their target rather than on it, still
moving (the descent corrects the rest), so a learned "done" region is wide and can end a
learned move still heading for its target farther off than the descent corrects.

A still step whose demonstrations all last about as long (a grasp, a release) ends after
that length; another (a wait on a cook timer, whose end no motion marks) by a small
classifier: the last ``tail`` observations of each demonstration are "done", and random
points around them, farther than their spread from every end, "not done" (an MLP
extrapolates its "done" region linearly). Its inputs are centred on the mean end and scaled
by their group's change, so "done" is round in metres. It ends when the classifier says
done ``patience`` times in a row. Every step also ends at ``limit`` control steps (the
longest demonstrated step times ``slack``), a moving step that is still closing in at
``stretch`` times that: an evaluation's moves may be longer than any of the few
demonstrated ones (displaced pegs, a move from the last peg to the first)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from numpy.typing import NDArray

from nsil._atomic import write_with
from nsil.errors import CheckpointError
from nsil.options import Option, settings
from nsil.policy import checkpoint
from nsil.policy.config import SEED_MAX


@settings(
    "termination",
    tail=dict(low=1, help='last observations of a step labelled "done"'),
    hidden=dict(low=1, high=4096, help="width of the classifier's hidden layers"),
    iterations=dict(low=1, help="training iterations"),
    batch=dict(low=1, help="samples per iteration"),
    lr=dict(above=0.0, help="learning rate"),
    patience=dict(low=1, help='"done" calls in a row that end a step'),
    slack=dict(above=0.0, help="step limit, as a multiple of the longest demonstrated step"),
    travel=dict(low=0.0, high=1.0, help="least change of a goal dimension (fraction)"),
    spread=dict(low=0.0, help="most spread of a goal dimension's ends (fraction)"),
    negatives=dict(low=0, help='random "not done" points per observation'),
    radius=dict(above=0.0, help='least radius of the "done" region'),
    timed_spread=dict(low=0.0, help="most spread of a timed still step's lengths"),
    reach=dict(above=0.0, help="least radius (m) of a moving step's done ball"),
    closing=dict(low=0.0, help="least approach (m per control step) that is still closing in"),
    stretch=dict(low=1.0, help="most steps of a moving step still closing in, times its limit"),
    seed=dict(low=0, high=SEED_MAX, help="seed of the weights and samples"),
)
@dataclass
class TerminationConfig:
    """Training and run-time settings of a termination classifier, each declared in
    ``options`` and checked when a config is made. The defaults were set on development
    trainings of Hanoi and stack (development seeds only); what each mechanism fixed, and
    the runs behind ``reach``, ``closing``, ``stretch`` and the timed still steps, are in
    docs/experiment-notes.md (``nsil.policy.termination``)."""

    options: ClassVar[dict[str, Option]]
    tail: int = 2
    hidden: int = 64
    iterations: int = 1500
    batch: int = 128
    lr: float = 1e-3
    patience: int = 2
    slack: float = 1.5
    travel: float = 0.2
    """A goal dimension changes by at least this fraction of the largest change."""
    spread: float = 0.25
    """... and its ends spread (std across demonstrations) under this fraction of its change."""
    negatives: int = 4
    """Random "not done" points per demonstrated observation."""
    radius: float = 0.03
    """Least radius of the "done" region, in units of each group's change."""
    timed_spread: float = 0.2
    """A still step whose demonstrated lengths spread (std) under this fraction of their
    mean ends after their median length instead (see :meth:`Termination.fit`)."""
    reach: float = 0.01
    """Least radius, in metres, of the ball around a moving step's demonstrated ends inside
    which it may end (see :meth:`Termination.fit`)."""
    closing: float = 0.001
    """A moving step inside its ball that gets closer to its demonstrated end by less than
    this (metres per control step) has stopped closing in, and ends."""
    stretch: float = 3.0
    """A moving step still closing in at its step limit goes on, up to this many times the
    limit (an evaluation's moves across may be longer than any demonstrated one)."""
    seed: int = 0


BOX = 1.5
"""The "not done" points drawn anywhere lie in the data's extent times this (plus the
ends' radius): around the data, a little beyond it, where a step that goes astray can be."""
SHELL = (2.0, 4.0)
"""The shell of "not done" points just outside the demonstrated ends, from and to these
multiples of their radius (plus 0.1 in the classifier's units at the far side). Set by hand
with the shell itself: without it the "done" region spread to several centimetres from any
demonstrated end (docs/experiment-notes.md); points within the inner radius of an end are
never "not done"."""
DONE = 0.5
"""A classifier call says "done" above this probability (its training balances the two
classes, so the even point)."""


def _ends(steps: Sequence[NDArray[Any]]) -> tuple[NDArray[Any], NDArray[Any]]:
    """Each demonstration's first and last observation."""
    first = np.stack([np.asarray(s[0], dtype=float) for s in steps])
    last = np.stack([np.asarray(s[-1], dtype=float) for s in steps])
    return first, last


def _select(
    first: NDArray[Any],
    last: NDArray[Any],
    travel: float,
    spread: float,
    groups: Sequence[Sequence[int]] | None,
) -> tuple[list[int], NDArray[Any]]:
    """The goal dimensions and the scale of each: the groups that change by at least
    ``travel`` of the largest group's change and end spread under ``spread`` of their own,
    a group's change and spread being lengths (the mean distance between a step's first and
    last observation along the group's dimensions, the root of the ends' summed
    variances), and its scale its change, shared by its dimensions."""
    pool = [list(g) for g in groups] if groups is not None else []
    pool = [g for g in pool if g] or [[d] for d in range(last.shape[1])]
    change = np.array([np.linalg.norm(last[:, g] - first[:, g], axis=1).mean() for g in pool])
    ends = np.array([np.sqrt(last[:, g].var(axis=0).sum()) for g in pool])
    top = float(change.max())
    keep = [
        k
        for k in range(len(pool))
        if top > 0 and change[k] >= travel * top and ends[k] <= spread * change[k]
    ] or list(range(len(pool)))
    dims = [d for k in keep for d in pool[k]]
    scale = np.array([change[k] if change[k] > 1e-9 else 1.0 for k in keep for _ in pool[k]])
    return dims, scale


def goal_dims(
    steps: Sequence[NDArray[Any]],
    travel: float = TerminationConfig.travel,
    spread: float = TerminationConfig.spread,
    groups: Sequence[Sequence[int]] | None = None,
) -> list[int]:
    """The dimensions a step drives to one value, from ``groups`` of dimensions judged as
    one (default: every dimension alone): see the module's doc. All of them when no group
    qualifies (a step that changes nothing consistently)."""
    first, last = _ends(steps)
    return _select(first, last, travel, spread, groups)[0]


class Termination:
    def __init__(self, obs_dim: int, config: TerminationConfig | None = None) -> None:
        self.cfg = config or TerminationConfig()
        self.obs_dim = obs_dim
        self.dims: list[int] = []
        self.center = np.zeros(0)
        self.scale = np.ones(0)
        self.limit = 0
        self.duration: int | None = None
        """Control steps after which a timed still step ends (None: not timed)."""
        self.ball: float | None = None
        """Radius (m) of a moving step's done ball around its mean end (None: the
        classifier decides)."""
        self.accuracy = 0.0
        self.net: torch.nn.Module = torch.nn.Identity()

    def _build(self, width: int) -> None:
        torch.manual_seed(self.cfg.seed)
        h = self.cfg.hidden
        self.net = torch.nn.Sequential(
            torch.nn.Linear(width, h),
            torch.nn.Mish(),
            torch.nn.Linear(h, h),
            torch.nn.Mish(),
            torch.nn.Linear(h, 1),
        )

    def _inputs(self, x: NDArray[Any]) -> NDArray[Any]:
        out: NDArray[Any] = ((np.asarray(x)[..., self.dims] - self.center) / self.scale).astype(
            np.float32
        )
        return out

    def fit(
        self,
        steps: Sequence[NDArray[Any]],
        groups: Sequence[Sequence[int]] | None = None,
        still: bool = False,
    ) -> Termination:
        """``steps``: the observations ``(T_i, Do)`` of each demonstrated execution of this
        action step, from its first observation to its last; ``groups``: the dimensions
        that may be goal dimensions, in groups judged as one distance (default: each
        dimension alone; see :func:`nsil.skills.steps.goal_groups`).

        ``still``: the step moves nothing (a grasp, a release, a wait). When its
        demonstrations all last about as long (``timed_spread``), it is a hold of that
        length and ends after their median length: what it waits for leaves no common mark
        on one observation (Hanoi's fingers close to a different width on each disk, so a
        grasp's classifier has only weak cues such as the disk's small movement in the
        hand, and fires too early or never). A wait whose length varies (a cook timer)
        keeps its classifier; the classifier of a still step is trained either way. A moving step
        gets its done ball instead (:attr:`ball`, no classifier); its :attr:`accuracy` is
        how often being inside the ball agrees with the "done" labels."""
        c = self.cfg
        if not steps or any(len(s) == 0 for s in steps):
            raise ValueError("termination needs at least one non-empty demonstrated step")
        runs = [np.asarray(s, dtype=np.float64) for s in steps]
        lengths = np.array([len(r) for r in runs], dtype=float)
        even = lengths.std() <= c.timed_spread * lengths.mean()
        self.duration = int(np.median(lengths)) if still and even else None
        first, last = _ends(runs)
        self.dims, self.scale = _select(first, last, c.travel, c.spread, groups)
        self.center = last[:, self.dims].mean(axis=0)
        self.limit = int(np.ceil(max(len(r) for r in runs) * c.slack))
        if not still:
            self.ball = max(c.reach, float(self.distance(last).max()))
            inside = np.concatenate([self.distance(r) <= self.ball for r in runs])
            self.accuracy = float((inside == self._labels(runs)).mean())
            return self
        self.ball = None
        x = self._inputs(np.concatenate(runs))
        y = self._labels(runs).astype(np.float32)
        # Random points away from every demonstrated end, not done: half anywhere around
        # the data, half in a shell just outside the ends (without those the "done"
        # region spreads far beyond the demonstrated ends).
        rng = np.random.default_rng(c.seed)
        ends = x[y > 0]
        radius = max(c.radius, float(np.linalg.norm(ends, axis=1).max()))
        box = np.abs(x).max(axis=0) * BOX + radius
        n = c.negatives * len(x)
        anywhere = rng.uniform(-box, box, size=(n - n // 2, x.shape[1]))
        heading = rng.normal(size=(n // 2, x.shape[1]))
        heading /= np.linalg.norm(heading, axis=1, keepdims=True) + 1e-12
        out = rng.uniform(SHELL[0] * radius, SHELL[1] * radius + 0.1, size=(n // 2, 1))
        shell = ends[rng.integers(len(ends), size=n // 2)] + heading * out
        far = np.concatenate([anywhere, shell]).astype(np.float32)
        gap = np.linalg.norm(far[:, None, :] - ends[None], axis=2).min(axis=1)
        far = far[gap > SHELL[0] * radius]
        self._build(x.shape[1])
        xt = torch.from_numpy(np.concatenate([x, far]))
        yt = torch.from_numpy(np.concatenate([y, np.zeros(len(far), dtype=np.float32)]))
        done = float(yt.sum())
        weight = torch.tensor((len(yt) - done) / max(1.0, done))  # balance the classes
        opt = torch.optim.Adam(self.net.parameters(), lr=c.lr)
        gen = torch.Generator().manual_seed(c.seed)
        for _ in range(c.iterations):
            idx = torch.randint(0, len(xt), (min(c.batch, len(xt)),), generator=gen)
            logits = self.net(xt[idx])[:, 0]
            loss = torch.nn.functional.binary_cross_entropy_with_logits(
                logits, yt[idx], pos_weight=weight
            )
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
        with torch.no_grad():  # on the demonstrated observations only
            guess = (self.net(torch.from_numpy(x))[:, 0] > 0).float()
            self.accuracy = float((guess == torch.from_numpy(y)).float().mean())
        return self

    def describe(self) -> str:
        """How the step ends, in words (printed by ``nsil train``)."""
        if self.duration is not None:
            return f"ends after {self.duration} control steps"
        if self.ball is not None:
            return f"ends within {100 * self.ball:.1f} cm of its mean end once it stops closing in"
        return f"ends by a classifier ({100 * self.accuracy:.0f} % on the demonstrations)"

    def _labels(self, runs: Sequence[NDArray[Any]]) -> NDArray[Any]:
        """Per demonstrated observation: one of a step's last ``tail`` ("done")."""
        return np.concatenate([np.arange(len(r)) >= len(r) - self.cfg.tail for r in runs])

    def distance(self, obs: NDArray[Any]) -> NDArray[Any]:
        """How far (m) the goal dimensions of ``obs`` (one or a stack) are from the mean
        demonstrated end."""
        out: NDArray[Any] = np.linalg.norm(np.asarray(obs)[..., self.dims] - self.center, axis=-1)
        return out

    @torch.no_grad()
    def done_probability(self, obs: NDArray[Any]) -> float:
        """The classifier's probability that the step is done at ``obs``; for a moving
        step (which has a done ball instead) 1 inside its ball and 0 outside."""
        if not self.dims:
            raise RuntimeError("the termination classifier has not been trained or loaded")
        if self.ball is not None:
            return float(self.distance(np.asarray(obs, dtype=np.float64)) <= self.ball)
        x = torch.from_numpy(self._inputs(np.asarray(obs, dtype=np.float64))[None])
        return float(torch.sigmoid(self.net(x))[0, 0])

    def save(self, folder: str | os.PathLike[str]) -> Path:
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        path = out / "termination.pt"
        state = {
            "config": asdict(self.cfg),
            "obs_dim": self.obs_dim,
            "dims": self.dims,
            "center": self.center.tolist(),
            "scale": self.scale.tolist(),
            "net": self.net.state_dict(),
            "limit": self.limit,
            "duration": self.duration,
            "ball": self.ball,
            "accuracy": self.accuracy,
        }
        write_with(path, lambda f: torch.save(state, f))
        return path

    @staticmethod
    def load(folder: str | os.PathLike[str]) -> Termination:
        path = Path(folder) / "termination.pt"
        needs = ("config", "obs_dim", "dims", "center", "scale", "net", "limit", "accuracy")
        state = checkpoint.read(path, needs)
        cfg = checkpoint.config(TerminationConfig, state["config"], path)
        t = Termination(checkpoint.size(state, "obs_dim", path), cfg)
        dims, center, scale = state["dims"], state["center"], state["scale"]
        if (
            not isinstance(dims, list)
            or not dims
            or not all(type(d) is int and 0 <= d < t.obs_dim for d in dims)
        ):
            raise CheckpointError(
                f"its dims must be a non-empty list of dimensions below {t.obs_dim}",
                path=str(path),
            )
        if not all(isinstance(v, list) and len(v) == len(dims) for v in (center, scale)):
            raise CheckpointError(
                f"its center and scale must be lists of {len(dims)} numbers", path=str(path)
            )

        def fill() -> None:
            t.dims = list(dims)
            t.center = np.asarray(center, dtype=np.float64)
            t.scale = np.asarray(scale, dtype=np.float64)
            t.limit, t.accuracy = int(state["limit"]), float(state["accuracy"])
            duration = state.get("duration")  # absent in older checkpoints: not timed
            t.duration = int(duration) if duration is not None else None
            ball = state.get("ball")  # absent in older checkpoints: the classifier
            t.ball = float(ball) if ball is not None else None
            if t.ball is None:
                t._build(len(t.dims))
                t.net.load_state_dict(state["net"])

        checkpoint.loading(path, fill)
        return t


class Stopper:
    """Run-time use: feed each observation; ``True`` when the step should end."""

    def __init__(self, term: Termination) -> None:
        self.term, self.count, self.steps = term, 0, 0
        self.last: float | None = None
        """A moving step's distance from its mean end at the observation before."""
        self.closing = False
        """Whether a moving step came closer to its mean end at the last observation."""

    def __call__(self, obs: NDArray[Any]) -> bool:
        self.steps += 1
        t = self.term
        if t.duration is not None:  # the first call sees the step's start
            return self.steps > t.duration or self.limited
        if t.ball is not None:
            d = float(t.distance(np.asarray(obs, dtype=np.float64)))
            self.closing = self.last is None or d < self.last - t.cfg.closing
            self.last = d
            settled = d <= t.ball and not self.closing
            self.count = self.count + 1 if settled else 0
        else:
            self.count = self.count + 1 if t.done_probability(obs) > DONE else 0
        return self.count >= t.cfg.patience or self.limited

    @property
    def limited(self) -> bool:
        """Whether the step limit (rather than the termination) ends the step: a moving
        step still closing in goes on to ``stretch`` times its limit."""
        t = self.term
        if self.closing:
            return self.steps >= t.cfg.stretch * t.limit
        return self.steps >= t.limit
