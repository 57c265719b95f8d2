"""The oracle (the paper's gamma and alpha): what a grounded operator's policy observes.

gamma keeps the objects bound to the operator's parameters whose symbolic state it changes
(the parameters its learned schema adds or deletes atoms of); alpha expresses their poses
relative to the end effector: the offset from the hand (along the world axes, the axes the
OSC delta actions move along, so a hand that tilts a few degrees on the way does not turn
the offset it must close) and the orientation relative to the hand's, so a policy learned
on one peg or cube transfers to another. The relative
orientation is given as the first two columns of its rotation matrix, not as a quaternion:
a quaternion's sign is arbitrary, and with the hand pointing down the relative one sits at
w = 0, where any sign rule flips it between +1 and -1 from one step to the next (a jump a
policy learned from five demonstrations reads as meaning). Observations
that belong to a kept object (keys ``<object>_...`` besides its pose, e.g. the kitchen's
``bread_doneness``) are kept too, and the hand's own gripper state. Everything is derived
from the learned schema and the observation layout: no per-environment code.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.asp.model import Schema
from nsil.envs.base import FRAMES, HALF
from nsil.rotations import compose, frame_columns, inverse, rotate


def scene_objects(obs_keys: Sequence[tuple[str, int]]) -> list[str]:
    """Every object an observation has a position of, in its keys' order (not the hand)."""
    return [k[: -len("_pos")] for k, _ in obs_keys if k.endswith("_pos") and k != "eef_pos"]


def parts(obj: str, obs_keys: Sequence[tuple[str, int]]) -> list[str]:
    """The observed parts of object ``obj``: poses named ``<obj>_<part>`` (a storage zone's
    next free bay, ``location1_bay``). A view that keeps the object keeps its parts, each
    seen like an object (its offset from the hand), right after it."""
    have = {k for k, _ in obs_keys}
    return [
        k[: -len("_pos")]
        for k, _ in obs_keys
        if k.startswith(f"{obj}_") and k.endswith("_pos") and k != f"{obj}_pos"
        and f"{k[: -len('_pos')]}_quat" in have
    ]


def observed_frames(obs_keys: Sequence[tuple[str, int]]) -> list[str]:
    """The workspace frames (:data:`nsil.envs.base.FRAMES`) an observation has a pose of
    (none in recordings made before frames were observed)."""
    have = {k for k, _ in obs_keys}
    return [f for f in FRAMES if f"{f}_pos" in have and f"{f}_quat" in have]


def changed_parameters(schema: Schema) -> list[int]:
    """Parameters (from 1) that some add or delete effect of ``schema`` mentions."""
    used = {a for _, args in schema.add + schema.delete for a in args}
    return sorted(used)


def gamma(schema: Schema, binding: Sequence[str]) -> tuple[str, ...]:
    """The objects whose symbolic state the grounded operator changes, in parameter order
    (an object bound to two such parameters appears once)."""
    if len(binding) != schema.arity:
        raise ValueError(
            f"{schema.label} takes {schema.arity} objects, not {len(binding)}: {list(binding)}"
        )
    out: list[str] = []
    for p in changed_parameters(schema):
        if binding[p - 1] not in out:
            out.append(binding[p - 1])
    return tuple(out)


POSE = 9
"""Numbers per kept object: offset from the hand (3) and orientation in its frame (6)."""
OFFSET = 3
"""Numbers per kept object in a view without orientations (``View.turns`` false)."""

AXES = (0, 1, 2)
"""The offset's world axes a view keeps by default: all three."""


def pose_numbers(turns: bool, axes: int = OFFSET) -> int:
    """Numbers per kept object in a view with or without the objects' orientations, whose
    offset keeps ``axes`` of its three numbers (:data:`POSE` for a full view)."""
    return axes + (POSE - OFFSET if turns else 0)


@dataclass(frozen=True)
class View:
    """alpha for one grounded operator: which objects, and the vector layout."""

    objects: tuple[str, ...]
    extras: tuple[str, ...]
    """Other observation keys kept (an object's own state, e.g. ``bread_doneness``)."""
    anchor: str | None = None
    """An object the hand holds: offsets are measured from it instead of from the hand."""
    turns: bool = True
    """Whether the objects' orientations are in the view. An action step that holds the
    hand's rotation cannot act on them, and from five demonstrations they only teach it
    false cues (see :func:`nsil.skills.steps.turns`)."""
    axes: tuple[int, ...] = AXES
    """The world axes (0-2: x, y, z) of each offset the view keeps, in order. A step that
    moves the hand along some axes only sees its offsets along those (see
    :func:`nsil.skills.steps.offset_axes`)."""
    faces: bool = False
    """With an ``anchor``: heights are measured from the carried box's bottom face to each
    object's top face (the observation's box sizes, :data:`nsil.envs.base.HALF`), not
    between their centres. A carried box is lifted off a top and put down on one, so its
    lift and its descent then end at one offset whatever the boxes' sizes: between centres
    the end depends on both sizes, so skills learned on one set of box sizes stop short,
    or press on, with boxes of other sizes (a bigger scene's)."""
    frames: tuple[bool, ...] = ()
    """Per object, whether it is a workspace frame (:func:`observed_frames`; empty: none
    is). A frame's offset runs from the carried box's centre even with :attr:`faces`: the
    hand carries at one height above the table, whatever the size of the box it holds."""
    local: bool = False
    """Offsets in the hand's own frame (turned by the inverse of ``eef_quat``), not along
    the world's axes: for a tool no action moves along a world axis (the forklift's forks
    go where its heading takes them), whose skills act the same whichever way it faces."""

    @staticmethod
    def of(
        schema: Schema,
        binding: Sequence[str],
        obs_keys: Sequence[tuple[str, int]],
        focus: Sequence[int] | None = None,
        anchor: int | None = None,
        turns: bool = True,
        axes: Sequence[int] = AXES,
        faces: bool = False,
        others: Sequence[str] = (),
        local: bool = False,
    ) -> View:
        """gamma's objects for ``binding``, then those of ``others`` gamma left out (a view
        with no symbolic filtering, H-IL's, passes every object of the scene), then the
        observed workspace frames (:func:`observed_frames`: a step may focus on one besides
        objects), only those
        at positions ``focus`` of that order when given (an action step's own objects, see
        :mod:`nsil.skills.focus`);
        ``anchor``: the position in gamma's order of an object the step carries, whose
        position replaces the hand's as the origin of the offsets (see
        :func:`nsil.skills.focus.carried`); ``faces``: see :attr:`faces` (ignored
        without an anchor). Each object is followed by its observed :func:`parts`."""
        every = gamma(schema, binding)
        every += tuple(o for o in others if o not in every)
        every = tuple(dict.fromkeys(x for o in every for x in (o, *parts(o, obs_keys))))
        framed = (False,) * len(every)
        # Always listed, also where an operator's object is the same (Stack's table): every
        # binding's view then lists as many objects, in one order of roles.
        frames = tuple(observed_frames(obs_keys))
        every, framed = every + frames, framed + (True,) * len(frames)
        chosen = list(focus) if focus is not None else list(range(len(every)))
        objects = tuple(every[i] for i in chosen)
        poses = {f"{o}_pos" for o in objects} | {f"{o}_quat" for o in objects}
        extras = tuple(
            k
            for k, _ in obs_keys
            if k not in poses
            and not k.endswith(HALF)
            and any(k.startswith(f"{o}_") for o in objects)
        )
        if not axes or sorted(set(axes)) != list(axes) or not set(axes) <= set(AXES):
            raise ValueError(f"offset axes must be increasing, from 0-2: {list(axes)}")
        carried = every[anchor] if anchor is not None else None
        return View(
            objects, extras, carried, turns, tuple(axes), faces and carried is not None,
            tuple(framed[i] for i in chosen) if any(framed) else (), local,
        )

    @property
    def pose(self) -> int:
        """Numbers per kept object (:func:`pose_numbers`)."""
        return pose_numbers(self.turns, len(self.axes))

    @property
    def width(self) -> int:
        return self.pose * len(self.objects) + len(self.extras) + 2

    def __call__(self, obs: Mapping[str, NDArray[Any]]) -> NDArray[Any]:
        """The filtered, hand-relative observation: per object its offset from the hand
        (along the world ``axes``; from the carried object with an ``anchor``) and its
        orientation in the hand's frame (6: two rotation-matrix columns; left out unless
        ``turns``); the kept extras; the two finger joints. With :attr:`faces`, an
        observation without the boxes' sizes raises ``KeyError``."""
        origin = f"{self.anchor}_pos" if self.anchor is not None else "eef_pos"
        eef_p = np.asarray(obs[origin], dtype=float)
        # The hand's frame, only for a view that needs it (each control step).
        need = self.turns or self.local
        inv = inverse(np.asarray(obs["eef_quat"], dtype=float)) if need else None
        parts: list[NDArray[Any]] = []
        # The carried box's bottom lies its half height below its centre.
        below = float(np.asarray(obs[f"{self.anchor}{HALF}"])[2]) if self.faces else 0.0
        for k, o in enumerate(self.objects):
            rel = np.asarray(obs[f"{o}_pos"], dtype=float) - eef_p
            frame = bool(self.frames) and self.frames[k]
            if self.faces and o != self.anchor and not frame:  # its top over the box's bottom
                rel[2] += below + float(np.asarray(obs[f"{o}{HALF}"])[2])
            if self.local and inv is not None:
                rel = rotate(inv, rel)
            rel_p = rel[list(self.axes)]
            if self.turns and inv is not None:
                rel_q = compose(inv, np.asarray(obs[f"{o}_quat"], dtype=float))
                parts += [rel_p, frame_columns(rel_q)]
            else:
                parts.append(rel_p)
        parts += [np.asarray(obs[k], dtype=float).reshape(-1) for k in self.extras]
        parts.append(np.asarray(obs["gripper_qpos"], dtype=float))
        out: NDArray[Any] = np.concatenate(parts).astype(np.float32)
        return out
