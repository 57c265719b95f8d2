"""Features of object tuples in a scene, with no absolute place in them: displaced pegs, a
tower built elsewhere or more objects than in training look alike.

Per object: its kind, its box's proportions, how upright it stands, its attributes (not how
high it is: a fourth disk puts the top of a tower higher than any training scene). Per
ordered pair (a, b): the gap from a's bottom face down to b's top face (saturating at
:data:`NEAR`: a taller tower puts its top farther above the rest than any training scene),
how far apart their centres and their footprints are in x and y (not the offset itself,
whose values a taller tower changes), along each axis whether b's box is larger, smaller or
the same (more than a millimetre apart), b's kind.

A tuple is described by its members' features, the pairs among its members and, for each
member, its pairs with every other object of the scene, without the size comparisons (the
classifier pools those: "something stands on it").

What is left out is what does not carry over to bigger scenes. Sizes enter only as
comparisons and proportions, never in metres: a Hanoi of 5 disks has disks of sizes no
3-disk scene shows. Context has no sizes: with 3 disks the largest disk is never below a
larger one, so a classifier that sees "nothing larger around" with every largest disk can
take it as part of what the predicate means, and misread a disk that is not the largest
in a bigger scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.grounding.scene import KINDS, Scene
from nsil.rotations import upright

PAIR_WIDTH = 1 + 1 + 2 + 3 + len(KINDS)
"""Width of one ordered pair's features."""

SIZES = slice(4, 7)
"""The pair features that compare sizes (left out of the context)."""

CONTEXT_WIDTH = PAIR_WIDTH - 3
"""Width of one pair's features as context."""


SAME_SIZE = 0.001
"""Boxes whose extents differ by less than this (m) along an axis are the same size there."""

NEAR = 0.05
"""Vertical gaps and footprint distances saturate at this (m): within it they tell touching
from not; beyond it only which way. A taller tower than any training scene's puts a disk
on top of it farther above a disk elsewhere than training ever showed, and a classifier
reading metres there extrapolates (issue 18: with disk1 alone on a peg and four disks
stacked on another, "disk2 is smaller than disk1" was read true, from resets too). Likewise
across: five pegs put a disk on an end peg 0.7 m from the others where three pegs reach
about 0.35 m, and "disk3 is clear" was read false there; the overlap of two footprints is
deeper for larger disks than any 3-disk scene's."""


def _kinds(scene: Scene) -> NDArray[Any]:
    """Each object's kind, one-hot over :data:`KINDS`."""
    out = np.zeros((len(scene.names), len(KINDS)))
    for i, k in enumerate(scene.kinds):
        out[i, KINDS.index(k)] = 1.0
    return out


def objects(scene: Scene, attr_names: tuple[str, ...]) -> NDArray[Any]:
    """Per object: kind one-hot, proportions (height and depth over width), how upright
    (the z axis's z component), attribute values and which it has (in ``attr_names`` order,
    the training scenes' attributes; others are ignored)."""
    n = len(scene.names)
    kinds = _kinds(scene)
    standing = upright(scene.quat)
    values, has = np.zeros((n, len(attr_names))), np.zeros((n, len(attr_names)))
    for j, name in enumerate(attr_names):
        if name in scene.attr_names:
            col = scene.attr_names.index(name)
            values[:, j], has[:, j] = scene.attrs[:, col], scene.has[:, col]
    width = np.maximum(scene.half[:, :1], 1e-6)
    shape = np.concatenate([scene.half[:, 1:2], scene.half[:, 2:3]], axis=1) / width
    return np.concatenate([kinds, shape, standing[:, None], values, has], axis=1)


def pairs(scene: Scene) -> NDArray[Any]:
    """``(n, n, PAIR_WIDTH)``: entry ``[a, b]`` describes b as seen from a."""
    p, h = scene.pos, scene.half
    d = p[None, :, :] - p[:, None, :]
    gap = (p[:, None, 2] - h[:, None, 2]) - (p[None, :, 2] + h[None, :, 2])
    gap = np.clip(gap, -NEAR, NEAR)
    horizontal = np.minimum(np.linalg.norm(d[:, :, :2], axis=2), NEAR)
    apart = np.clip(np.abs(d[:, :, :2]) - (h[:, None, :2] + h[None, :, :2]), -NEAR, NEAR)
    diff = h[None, :, :] - h[:, None, :]
    grow = np.sign(diff) * (np.abs(diff) > SAME_SIZE)
    kind_b = np.broadcast_to(_kinds(scene)[None, :, :], (*d.shape[:2], len(KINDS)))
    return np.concatenate([gap[..., None], horizontal[..., None], apart, grow, kind_b], axis=2)


def all_tuples(n: int, arity: int) -> NDArray[Any]:
    """Every ``arity``-tuple of object indices (repeats allowed), ``(n ** arity, arity)``."""
    return np.array(list(product(range(n), repeat=arity)), dtype=int).reshape(-1, arity)


@dataclass
class TupleFeatures:
    """Inputs of one predicate's classifier for a batch of tuples (of one or more scenes):
    ``members`` ``(T, k, object width)``, ``inner`` ``(T, k (k - 1), PAIR_WIDTH + 1)`` (the
    last column: the two members are the same object), ``context`` ``(T, k, n, 2 *
    PAIR_WIDTH)`` (each member to and from every object) with ``mask`` ``(T, k, n)`` true
    where the object is not the member itself, ``scene`` ``(T, object width)`` the scene's
    objects pooled (the input of a predicate without arguments)."""

    members: NDArray[Any]
    inner: NDArray[Any]
    context: NDArray[Any]
    mask: NDArray[Any]
    scene: NDArray[Any]


def rows(x: TupleFeatures, keep: NDArray[Any]) -> TupleFeatures:
    """The tuples of a batch where ``keep`` is true."""
    return TupleFeatures(*(getattr(x, f)[keep] for f in _FIELDS))


def tuple_features(
    scene: Scene, tuples: NDArray[Any], attr_names: tuple[str, ...]
) -> TupleFeatures:
    """The features of ``tuples`` (object indices into ``scene.names``)."""
    obj = objects(scene, attr_names)
    pr = pairs(scene)
    t, k = tuples.shape
    n = len(scene.names)
    members = obj[tuples] if k else np.zeros((t, 0, obj.shape[1]))
    inner_parts = []
    for a in range(k):
        for b in range(k):
            if a != b:
                same = (tuples[:, a] == tuples[:, b]).astype(float)[:, None]
                inner_parts.append(np.concatenate([pr[tuples[:, a], tuples[:, b]], same], axis=1))
    inner = (
        np.stack(inner_parts, axis=1) if inner_parts else np.zeros((t, 0, PAIR_WIDTH + 1))
    )
    if k:
        ctx = np.delete(pr, np.arange(PAIR_WIDTH)[SIZES], axis=2)
        out_of = ctx[tuples]  # (t, k, n, C): member to every object
        into = np.transpose(ctx, (1, 0, 2))[tuples]  # every object to member
        context = np.concatenate([out_of, into], axis=3)
        mask = tuples[:, :, None] != np.arange(n)[None, None, :]
    else:
        context = np.zeros((t, 0, n, 2 * CONTEXT_WIDTH))
        mask = np.zeros((t, 0, n), dtype=bool)
    pooled = np.broadcast_to(obj.max(axis=0), (t, obj.shape[1])).copy()
    return TupleFeatures(members, inner, context, mask, pooled)


_FIELDS = ("members", "inner", "context", "mask", "scene")


def concat(parts: list[TupleFeatures]) -> TupleFeatures:
    """Batches of the same predicate (and the same number of objects) as one."""
    return TupleFeatures(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in _FIELDS)
    )
