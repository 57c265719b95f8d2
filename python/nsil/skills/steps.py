"""Training data for one operator's action steps, from recorded demonstrations.

Each demonstration of a label is filtered by the oracle for its own grounding (the entities
it manipulated, bound to the learned schema's parameters) and cut at the action steps found
by :func:`nsil.skills.segment`; every step then gets ``(observations, free actions)``
episodes for its policy and the observation stretches for its termination classifier, both
seen through the step's own view (gamma's objects narrowed to the step's focus, see
:mod:`nsil.skills.focus`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from nsil.actions import PANDA, ActionLayout
from nsil.asp.model import Schema
from nsil.envs.base import HALF
from nsil.skills import attitude as hold
from nsil.skills.attitude import Attitude
from nsil.skills.focus import carried, focus
from nsil.skills.oracle import (
    AXES,
    POSE,
    View,
    observed_frames,
    pose_numbers,
    scene_objects,
)
from nsil.skills.segment import Segmentation, Step, segment


class KeptView(Protocol):
    """What a trained step fixed about its view (a :class:`~nsil.skills.library.TrainedStep`):
    fine-tuning reads new demonstrations through it instead of inferring it again."""

    free: list[int]
    held: dict[int, float]
    focus: list[int]
    anchor: int | None
    turns: bool
    axes: tuple[int, ...]
    faces: bool
    local: bool


@dataclass
class StepData:
    """What one action step's policy and termination classifier learn from."""

    index: int
    free: list[int]
    held: dict[int, float]
    focus: list[int]
    """Positions in gamma's order of the objects the step's view keeps."""
    episodes: list[tuple[NDArray[Any], NDArray[Any]]]
    """(filtered observations (T, Do), free actions (T, Df)) per demonstration."""
    goal_groups: list[list[int]]
    """Observation dimensions the step's termination may watch, in the groups it judges as
    one (see :func:`goal_groups`)."""
    leads: list[int]
    """Per episode, how many leading time steps belong to the step before (``overlap`` in
    :func:`step_data`): the policy learns from them, the termination does not."""

    anchor: int | None = None
    """Position in gamma's order of the object the step carries (offsets are measured from
    it, see :func:`nsil.skills.focus.carried`), or None."""
    turns: bool = True
    """Whether the step's view has the objects' orientations (see :func:`turns`)."""
    axes: tuple[int, ...] = AXES
    """The world axes of the offsets in the step's view (see :func:`offset_axes`)."""
    attitude: Attitude | None = None
    """How the step holds the hand's orientation when it does not turn it
    (:mod:`nsil.skills.attitude`), or None (the held constants)."""
    faces: bool = False
    """Whether a carrying step measures heights between faces (see
    :attr:`nsil.skills.oracle.View.faces`): when its demonstrations recorded the boxes' sizes."""
    local: bool = False
    """Whether the view's offsets are in the hand's frame (:attr:`View.local`): for an
    action layout with no dimension along a world axis (:func:`tool_frame`)."""

    @property
    def pose(self) -> int:
        """Numbers per object in the step's view (the offset first)."""
        return pose_numbers(self.turns, len(self.axes))

    def stretches(self) -> list[NDArray[Any]]:
        """The step's own observations per episode (without the borrowed lead)."""
        return [o[lead:] for (o, _), lead in zip(self.episodes, self.leads, strict=True)]


def tool_frame(layout: ActionLayout) -> bool:
    """Whether steps acting in ``layout`` see offsets in the hand's own frame, with every
    axis and the objects' orientations: when none of its dimensions moves the tool along a
    world axis (a vehicle drives along its heading and steers), what a step must close is
    only meaningful ahead of and beside the tool, and the world's axes and the turned
    copies of :mod:`nsil.skills.augment` say nothing of it."""
    return not layout.translation


def turns(free: Sequence[int], layout: ActionLayout = PANDA) -> bool:
    """Whether a step's view keeps the objects' orientations: only when its policy turns the
    hand (outputs one of ``layout``'s rotation dimensions). A step that holds the hand's
    rotation cannot act on an orientation, and from five demonstrations it learns false cues
    from one (a slight tilt of the hand that no demonstration had changes what it does). The
    turned copies (:mod:`nsil.skills.augment`) also leave orientations unturned, which only
    a view without them makes exact."""
    return any(d in layout.rotation for d in free)


def offset_axes(
    stretches: Sequence[NDArray[Any]],
    objects: Sequence[int],
    anchor: int | None,
    driving: Sequence[int],
    free: Sequence[int],
    pose: int = POSE,
    closes: float = 0.5,
    layout: ActionLayout = PANDA,
) -> tuple[int, ...]:
    """The world axes of the offsets a step's view keeps: those it drives, and those of its
    other free translation dimensions (``layout``'s) along which it closes an offset: the
    demonstrations' offsets there, to some of the step's ``objects``, end spread less than
    ``closes`` times their spread at the start (a descent's small corrections under the
    cube). An offset the step leaves as it found it only says where the step started, and
    from five demonstrations a policy reads it as a cue: a start outside the demonstrated
    range of such an offset (a move across starting lower than any demonstrated one) can
    stall the step, though its commands along that axis only hold the hand. A step that
    moves the hand along no axis (a grasp, a release) keeps all three: it may end on any of
    them.

    ``stretches``: the step's observations per demonstration in the full view (``pose``
    numbers per object of gamma, offsets from the hand); ``objects``: the step's focus;
    ``anchor``: the carried object, whose position is the origin instead."""
    moved = {a for a in map(layout.axis, driving) if a is not None}
    keep = set(moved)
    for a in sorted({a for a in map(layout.axis, free) if a is not None} - moved):
        for j in objects:

            def offset(s: NDArray[Any], t: int, j: int = j, a: int = a) -> float:
                base = s[t, pose * anchor + a] if anchor is not None else 0.0
                return float(s[t, pose * j + a] - base)

            start = np.std([offset(s, 0) for s in stretches])
            end = np.std([offset(s, -1) for s in stretches])
            if end < closes * start:
                keep.add(a)
    return tuple(sorted(keep)) or AXES


def goal_groups(
    driving: Sequence[int],
    objects: int,
    width: int,
    pose: int = POSE,
    axes: Sequence[int] = AXES,
    layout: ActionLayout = PANDA,
) -> list[list[int]]:
    """The dimensions of a step's view (``pose`` numbers per object, first its offset along
    the world ``axes``, then any orientation) that can say where the step is going, in
    groups that the termination judges as one: each object's offset along every axis the
    view keeps (those the step drives and those it closes, see :func:`offset_axes`), its
    orientation when the step drives rotation (``layout``'s) and the view has it, then every other
    number (extras, fingers) alone. One group is one distance in metres: judged axis by
    axis, each scaled by its own travel, a move that travels farther along one axis gets a
    "done" region stretched along it and can end short of its target, and a descent that
    watches only the height can end with the target still off to the side. A still step
    (a grasp, a wait) may end on anything, each number alone."""
    if not driving:
        return [[d] for d in range(width)]
    steers = tool_frame(layout)  # a vehicle turns with every drive
    spin = (steers or any(d in layout.rotation for d in driving)) and pose > len(axes)
    out: list[list[int]] = []
    for j in range(objects):
        out.append(list(range(pose * j, pose * j + len(axes))))
        if spin:
            out.append(list(range(pose * j + len(axes), pose * (j + 1))))
    return out + [[d] for d in range(pose * objects, width)]


def full_action(
    held: Mapping[int, float], free: Sequence[int], values: NDArray[Any], dims: int
) -> NDArray[Any]:
    """The whole action of one control step: the held dimensions at their values, the
    policy's output ``values`` in the ``free`` ones."""
    action = np.zeros(dims)
    for d, v in held.items():
        action[d] = v
    action[list(free)] = values
    return action


def filtered(view: View, obs: Mapping[str, NDArray[Any]], steps: int) -> NDArray[Any]:
    """The oracle's observation at each of the first ``steps`` time steps."""
    return np.stack([view({k: np.asarray(v)[t] for k, v in obs.items()}) for t in range(steps)])


def _lead(seg: Segmentation, demo: int, k: int, lo: int, overlap: int) -> int:
    """How many time steps before ``lo`` step ``k``'s policy also learns from in
    demonstration ``demo``: the tail of the moving step before it, at the same levels."""
    step = seg.steps[k]
    if not step.pattern.moving or overlap <= 0:
        return 0
    labels = seg.labels(demo)
    n = 0
    while n < overlap and lo - n - 1 >= 0:
        before = seg.steps[int(labels[lo - n - 1])].pattern
        if not before.moving or before.levels != step.pattern.levels:
            break
        n += 1
    return n


def _acting_axes(
    step: Step,
    own: Sequence[NDArray[Any]],
    chosen: Sequence[int],
    anchor: int | None,
    actions: Sequence[NDArray[Any]],
    cuts: Sequence[tuple[int, int]],
    used: Sequence[int],
    layout: ActionLayout,
) -> tuple[list[int], dict[int, float], tuple[int, ...]]:
    """A moving step's free dimensions, held values and view axes: it sees the offsets
    along the axes it drives or closes (:func:`offset_axes`, judged on all three) and acts
    along exactly those; x and y go together (a move across turns as one, see
    :mod:`nsil.skills.augment`). A translation dimension it does not see is held at the
    demonstrations' median command: a policy that outputs it cannot tell what to send. Left
    to the segmentation's spread threshold, whether x and y are free would depend on how
    much the demonstrations happened to vary: a step could output them blind and drift, or
    hold them where it must correct an error. Still steps keep the segmentation's choice."""
    if not step.pattern.moving or tool_frame(layout):
        return list(step.free), dict(step.held), AXES
    moves = layout.translation
    seen = set(offset_axes(own, chosen, anchor, step.pattern.driving, moves, layout=layout))
    if seen & {0, 1}:
        seen |= {0, 1}
    acting = {moves[a] for a in seen if a < len(moves)}
    free = sorted(acting | {d for d in step.free if d not in moves})
    commands = np.concatenate([actions[i][cuts[i][0] : cuts[i][1]] for i in used])
    held = {d: v for d, v in step.held.items() if d not in free}
    for d in moves:
        if d not in free and d not in held:
            held[d] = float(np.median(commands[:, d]))
    return free, dict(sorted(held.items())), tuple(sorted(seen))


def step_data(
    schema: Schema,
    episodes: Sequence[Mapping[str, Any]],
    obs_keys: Sequence[tuple[str, int]],
    overlap: int = 0,
    layout: ActionLayout = PANDA,
    see_all: bool = False,
    kept: Sequence[KeptView] | None = None,
    **segment_options: Any,
) -> tuple[Segmentation, list[StepData]]:
    """``episodes``: dataset episodes of ``schema``'s label (``obs``, ``actions``,
    ``entities``), their actions laid out as ``layout`` says. Returns the segmentation and
    the data of every step.

    With ``overlap``, a moving step's policy also learns from the last ``overlap`` time
    steps of the moving step before it (at the same gripper levels), meant to show it how
    to close the gap a learned step before it may leave. Off by default: it did not close
    the gap better, and it made a learned descent sometimes stop far above its grasp point
    (docs/experiment-notes.md).

    ``see_all`` (H-IL's low level, alpha without gamma): every step sees every object of
    the scene (the binding's first), with no focus on its own.

    ``kept`` (a trained skill's steps, one per step the episodes segment into): every step
    is read through the view its trained step fixed (focus, carried object, driven and held
    dimensions, axes) rather than one inferred from ``episodes``. Fine-tuning needs this: a
    few demonstrations recorded on another scene must not change what a trained policy
    sees, and inferring the view from so few can (a 4x3 showing among five 3x3
    demonstrations widened a step's focus). ``faces`` still comes from the data, so that a
    caller can tell demonstrations without the boxes' sizes from the trained ones."""
    if not episodes:
        raise ValueError(f"no demonstrations of {schema.label}")
    actions = [np.asarray(ep["actions"], dtype=float) for ep in episodes]
    seg = segment(actions, **segment_options)
    if kept is not None and len(kept) != len(seg.steps):
        raise ValueError(
            f"the {schema.label} demonstrations segment into {len(seg.steps)} steps, the "
            f"trained skill has {len(kept)}"
        )
    bindings = [list(ep["entities"]) for ep in episodes]
    others = scene_objects(obs_keys) if see_all else []
    views = [View.of(schema, b, obs_keys, others=others) for b in bindings]
    frames = len(observed_frames(obs_keys))  # listed last in every view
    obs = [
        filtered(v, ep["obs"], len(a)) for v, ep, a in zip(views, episodes, actions, strict=True)
    ]
    out = []
    for k, step in enumerate(seg.steps):
        # Demonstrations that skipped the step (it had nothing to do there) teach it nothing.
        cuts = [bounds[k] for bounds in seg.bounds]
        used = [i for i, (lo, hi) in enumerate(cuts) if hi > lo]
        # The offsets lie along the world axes the step's translation dimensions drive.
        driven = [a for a in map(layout.axis, step.pattern.driving) if a is not None]
        axes = driven or list(AXES)
        own = [obs[i][cuts[i][0] : cuts[i][1]] for i in used]
        sized = all(
            f"{o}{HALF}" in ep["obs"] for ep, b in zip(episodes, bindings, strict=True) for o in b
        )
        if kept is not None:
            st = kept[k]
            chosen, anchor = list(st.focus), st.anchor
            free, held, seen = list(st.free), dict(st.held), tuple(st.axes)
            local, spin, faces = st.local, st.turns, st.faces and sized
        else:
            n = len(views[0].objects)
            chosen = list(range(n)) if see_all else focus(own, n, axes=axes, frames=frames)
            anchor = carried(own, len(views[0].objects)) if step.pattern.moving else None
            if anchor is not None and len(chosen) > 1 and anchor in chosen:
                chosen = [j for j in chosen if j != anchor]  # its offset from itself is nothing
            free, held, seen = _acting_axes(
                step, own, chosen, anchor, actions, cuts, used, layout
            )
            local = tool_frame(layout)
            spin = local or turns(free, layout)
            faces = anchor is not None and sized
        eps, leads = [], []
        for i in used:
            b, ep, a, (lo, hi) = bindings[i], episodes[i], actions[i], cuts[i]
            start = lo - _lead(seg, i, k, lo, overlap)
            view = View.of(
                schema, b, obs_keys, focus=chosen, anchor=anchor, turns=spin, axes=seen,
                faces=faces, others=others, local=local,
            )
            o = filtered(
                view, {key: np.asarray(v)[start:hi] for key, v in ep["obs"].items()}, hi - start
            )
            eps.append((o, a[start:hi][:, free]))
            leads.append(lo - start)
        width = eps[0][0].shape[1]
        pose = pose_numbers(spin, len(seen))
        groups = goal_groups(step.pattern.driving, len(chosen), width, pose, seen, layout)
        steady = None
        turn = list(layout.rotation)
        if (
            turn
            and all(d in held for d in turn)
            and all("eef_quat" in e["obs"] for e in episodes)
        ):
            spans = [(i, slice(*cuts[i])) for i in used]
            quats = [np.asarray(episodes[i]["obs"]["eef_quat"])[t] for i, t in spans]
            steady = hold.fit(quats, [actions[i][t][:, turn] for i, t in spans])
        out.append(
            StepData(
                k, free, held, chosen, eps, groups, leads, anchor, spin, seen, steady, faces,
                local,
            )
        )
    return seg, out
