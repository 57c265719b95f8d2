"""Candidate domain signatures in the order of the learner's cost.

A signature fixes what the ASP program does not choose itself: each action's number of
parameters and the predicates' arities. Signatures come in lexicographic cost order (action
arities first, then the number of predicates, then their arities), so the first one that
admits a model is the simplest, and every one before it was refuted. Within a signature the
solver minimises statics, then preconditions.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Signature:
    """Action arities (one per label, in the learner's label order) and predicate arities
    (sorted)."""

    action_arities: tuple[int, ...]
    predicate_arities: tuple[int, ...]
    constants: bool = False
    """Whether preconditions may name objects (constants) besides parameters."""

    @property
    def cost(self) -> tuple[int, int, int]:
        """(total action arity, number of predicates, total predicate arity)."""
        return (sum(self.action_arities), len(self.predicate_arities), sum(self.predicate_arities))

    def describe(self, labels: Sequence[str]) -> str:
        """E.g. ``MOVE/3; predicates 2,2``."""
        acts = ", ".join(f"{lab}/{k}" for lab, k in zip(labels, self.action_arities, strict=True))
        preds = ",".join(str(a) for a in self.predicate_arities)
        return f"{acts}; predicates {preds}" + ("; constants" if self.constants else "")


def action_arity_bound(max_out_degree: int, objects: int, hinted: int) -> int:
    """The fewest parameters an action can have: at least the hinted entities, and enough
    bindings (``objects ** k``) for the most edges of its label leaving one node."""
    k = hinted
    while objects**k < max_out_degree:
        k += 1
    return k


def enumerate_signatures(
    action_lower: Sequence[int],
    *,
    max_action_arity: int,
    max_predicates: int,
    max_predicate_arity: int,
    min_ground_atoms: int = 0,
    objects: int = 1,
    constants: bool = False,
) -> Iterator[Signature]:
    """Every signature within the bounds, cheapest first. ``min_ground_atoms`` is the number
    of ground atoms needed to tell the graph's nodes apart (``log2`` of the node count);
    predicate sets with fewer ground atoms over ``objects`` objects are skipped. With
    ``constants``, the predicate sets of each action-arity vector are tried again with
    preconditions that may name constants, after all of them failed without: a constant is
    a last resort before another parameter (it ties a schema to one object, which is how a
    learned domain overfits its training graph)."""
    ranges = [range(lo, max(lo, max_action_arity) + 1) for lo in action_lower]
    vectors = sorted(itertools.product(*ranges), key=lambda v: (sum(v), v))
    pred_sets: list[tuple[int, ...]] = []
    for n in range(1, max_predicates + 1):
        pred_sets += [
            tuple(c)
            for c in itertools.combinations_with_replacement(range(max_predicate_arity + 1), n)
        ]
    pred_sets.sort(key=lambda p: (len(p), sum(p), p))
    for v in vectors:
        for with_constants in (False, True) if constants else (False,):
            for p in pred_sets:
                if sum(objects**a for a in p) < min_ground_atoms:
                    continue
                yield Signature(tuple(v), p, constants=with_constants)


def atoms_needed(nodes: int) -> int:
    """Ground atoms needed for ``nodes`` distinct valuations."""
    return math.ceil(math.log2(nodes)) if nodes > 1 else 0
