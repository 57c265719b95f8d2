"""Symbol grounding: every learned predicate's truth, read from a scene.

The training data comes with the explored graph: each node has the learned valuation (the
ASP model's atoms, made canonical by the learner's fewest-atoms pass) and scenes observed in
that state. A :class:`~nsil.grounding.classifier.Classifier` per predicate and *pattern*
(which arguments are the same object: ``p(x, x)`` is in effect another predicate than
``p(x, y)``) learns whether the atom holds of a tuple. Each first tries to explain its data
from the tuple alone (its members and the pairs among them) and takes in the rest of the
scene only if that is significantly better on held-back scenes: the simpler classifier is
the one that carries over to scenes with more objects, since whatever it ignores cannot
mislead it there. A
grounded state is then a set of atoms over whatever objects the scene has, more than in
training included, which is what lets the planner work on tasks larger than anything
explored.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from nsil.asp.model import LearnedDomain, Predicate
from nsil.errors import CheckpointError, InputError
from nsil.grounding.features import all_tuples, concat, rows, tuple_features
from nsil.grounding.scene import Layout, Scene

if TYPE_CHECKING:
    from nsil.envs.base import Env
    from nsil.graph import Graph
    from nsil.grounding.classifier import Classifier, ClassifierConfig
    from nsil.outputs import Outputs

FORMAT = "nsil-grounding"
VERSION = 3

Observed = tuple[str, Scene]
"""A scene and the graph node (state) it was observed in."""


def fingerprint(learned: LearnedDomain) -> str:
    """A short digest of ``learned``'s PDDL domain: what a grounding was trained for."""
    import hashlib

    return hashlib.sha256(learned.domain_pddl.encode()).hexdigest()[:16]


def atom(predicate: str, names: Iterable[str]) -> str:
    """An atom as the learned domain writes it: ``(p1 disk1 peg2)``."""
    return "(" + " ".join([predicate, *names]) + ")"


def truth(learned: LearnedDomain, instance: int, node: str) -> frozenset[str]:
    """The atoms true in ``node`` of instance ``instance``: its valuation and the statics."""
    inst = learned.instances[instance]
    if node not in inst.valuations:
        raise InputError(f"node {node!r} is not a state of the domain's instance {instance}")
    return frozenset(inst.valuations[node]) | frozenset(inst.statics)


@dataclass
class PredicateScore:
    """How well one predicate was grounded: tuples right, and the wrong atoms most seen."""

    name: str
    right: int = 0
    total: int = 0
    false_true: dict[str, int] = field(default_factory=dict)
    """Atoms grounded true that were false, with how often."""
    false_false: dict[str, int] = field(default_factory=dict)
    """Atoms grounded false that were true."""

    @property
    def accuracy(self) -> float:
        return self.right / self.total if self.total else float("nan")


@dataclass
class Report:
    """Grounding accuracy on a set of scenes with known valuations."""

    predicates: list[PredicateScore]
    scenes: int = 0
    exact: int = 0
    """Scenes whose whole state was grounded right (what planning needs)."""

    def summary(self) -> str:
        parts = [f"{p.name} {p.right}/{p.total} ({p.accuracy:.1%})" for p in self.predicates]
        return f"{self.exact}/{self.scenes} states exact; " + ", ".join(parts)

    def to_json(self) -> dict[str, Any]:
        return asdict(self) | {"accuracy": {p.name: p.accuracy for p in self.predicates}}


class Grounding:
    """One classifier per learned predicate; :meth:`atoms` grounds a scene."""

    def __init__(
        self,
        predicates: list[Predicate],
        attr_names: tuple[str, ...],
        classifiers: dict[str, Classifier],
        config: ClassifierConfig,
        domain: str = "",
    ) -> None:
        """``domain``: the fingerprint of the learned domain it was trained for
        (:func:`fingerprint`; empty: not known)."""
        self.predicates, self.attr_names = predicates, attr_names
        self.classifiers, self.config, self.domain = classifiers, config, domain

    @staticmethod
    def fit(
        learned: LearnedDomain,
        observed: Sequence[Observed],
        *,
        instance: int = 0,
        config: ClassifierConfig | None = None,
        seed: int = 0,
        progress: Callable[[str], None] | None = None,
    ) -> Grounding:
        """Trains on scenes observed in known states of ``learned``'s instance ``instance``
        (whose objects must be entities of the scenes)."""
        from nsil.grounding.classifier import Classifier, ClassifierConfig

        cfg = config or ClassifierConfig()
        if not observed:
            raise InputError("no observed scenes to learn the grounding from")
        objects = learned.instances[instance].objects
        attr_names = tuple(sorted({a for _, s in observed for a in s.attr_names}))
        classifiers = {}
        held_back = [i % 4 == 3 for i in range(len(observed))] if len(observed) >= 4 else None
        for k, p in enumerate(learned.predicates):
            for pat in patterns(p.arity):
                feats, labels, back = [], [], []
                for i, (node, scene) in enumerate(observed):
                    true = truth(learned, instance, node)
                    idx, names = _tuples(scene, objects, p.arity, pat)
                    if not names:
                        continue
                    feats.append(tuple_features(scene, idx, attr_names))
                    labels.append(np.array([atom(p.name, n) in true for n in names], dtype=float))
                    back.append(np.full(len(names), held_back[i] if held_back else False))
                if not feats:
                    continue  # too few objects for this pattern
                x, y, out = concat(feats), np.concatenate(labels), np.concatenate(back)
                key = _key(p.name, pat)
                simple = None
                if p.arity and out.any():
                    alone = _misses(x, y, out, p.arity, cfg, seed + k, False)
                    if not alone.any() or not _better(
                        alone, _misses(x, y, out, p.arity, cfg, seed + k, True)
                    ):
                        simple = Classifier.fit(x, y, p.arity, cfg, seed + k, False)
                model = simple or Classifier.fit(x, y, p.arity, cfg, seed + k, True)
                classifiers[key] = model
                if progress:
                    how = "the tuple alone" if simple else "the scene"
                    progress(f"grounding {key}: {len(y)} tuples, {int(y.sum())} true, from {how}")
        return Grounding(
            list(learned.predicates), attr_names, classifiers, cfg, fingerprint(learned)
        )

    def check(self, learned: LearnedDomain) -> None:
        """Raises :class:`~nsil.errors.InputError` unless this grounding was trained for
        ``learned`` (its predicates, and its PDDL if the grounding recorded it)."""
        mine = {(p.name, p.arity) for p in self.predicates}
        theirs = {(p.name, p.arity) for p in learned.predicates}
        if mine != theirs:

            def show(ps: set[tuple[str, int]]) -> str:
                return ", ".join(f"{n}/{a}" for n, a in sorted(ps))

            raise InputError(
                f"the grounding reads the predicates {show(mine)}, the domain has "
                f"{show(theirs)}: it was trained for another domain"
            )
        if self.domain and self.domain != fingerprint(learned):
            raise InputError(
                "the grounding was trained for another learned domain (its PDDL differs); "
                "fit one for this domain (`nsil ground`)"
            )

    def atoms(self, scene: Scene, objects: Sequence[str] | None = None) -> frozenset[str]:
        """The atoms that hold in ``scene``, over ``objects`` (default: all its entities)."""
        names = list(objects) if objects is not None else list(scene.names)
        out: set[str] = set()
        for p in self.predicates:
            for pat in patterns(p.arity):
                idx, tuples = _tuples(scene, names, p.arity, pat)
                model = self.classifiers.get(_key(p.name, pat))
                if not tuples:
                    continue
                if model is None:
                    raise InputError(
                        f"the grounding never saw {_key(p.name, pat)} (too few objects in "
                        "training): it cannot ground it"
                    )
                logits = model.logits(tuple_features(scene, idx, self.attr_names))
                out.update(atom(p.name, t) for t, z in zip(tuples, logits, strict=True) if z > 0)
        return frozenset(out)

    def report(
        self, labelled: Sequence[tuple[frozenset[str], Scene]], objects: Sequence[str]
    ) -> Report:
        """Accuracy on scenes whose true atoms (over ``objects``) are known."""
        scores = {p.name: PredicateScore(p.name) for p in self.predicates}
        rep = Report(list(scores.values()))
        for true, scene in labelled:
            got = self.atoms(scene, objects)
            rep.scenes += 1
            rep.exact += got == true
            for p in self.predicates:
                s = scores[p.name]
                for t in _tuples(scene, objects, p.arity)[1]:
                    a = atom(p.name, t)
                    s.total += 1
                    if (a in got) == (a in true):
                        s.right += 1
                    elif a in got:
                        s.false_true[a] = s.false_true.get(a, 0) + 1
                    else:
                        s.false_false[a] = s.false_false.get(a, 0) + 1
        return rep

    # --- files --------------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "predicates": [asdict(p) for p in self.predicates],
            "attr_names": list(self.attr_names),
            "config": asdict(self.config),
            "classifiers": {n: c.state() for n, c in self.classifiers.items()},
            "domain": self.domain,
        }

    def save(self, path: str | os.PathLike[str], *, outputs: Outputs | None = None) -> None:
        """Writes the grounding to ``path`` (a torch checkpoint), atomically; with
        ``outputs`` staged there for the caller to commit."""
        import torch

        from nsil.outputs import staging

        state = self.state()
        with staging(outputs) as files:
            files.put_with(Path(path), lambda f: torch.save(state, f))

    @staticmethod
    def load(path: str | os.PathLike[str]) -> Grounding:
        """A grounding saved by :meth:`save`; a missing, damaged or foreign file raises
        :class:`nsil.errors.CheckpointError` naming it."""
        from nsil.grounding.classifier import Classifier, ClassifierConfig
        from nsil.policy import checkpoint

        state = checkpoint.read(path, ("format", "version", "predicates", "classifiers"))
        where = str(path)
        if state["format"] != FORMAT or state["version"] != VERSION:
            raise CheckpointError(
                f"not a grounding of this nsil ({state['format']!r} version {state['version']!r})",
                path=where,
            )
        try:
            cfg = checkpoint.config(ClassifierConfig, state.get("config", {}), path)
            preds = [Predicate(str(p["name"]), int(p["arity"]), bool(p["static"]))
                     for p in state["predicates"]]
            classifiers = {
                str(key): Classifier.from_state(c, cfg.hidden)
                for key, c in state["classifiers"].items()
            }
            attr_names = tuple(str(a) for a in state.get("attr_names", []))
            domain = str(state.get("domain", ""))
        except (KeyError, TypeError, ValueError, RuntimeError) as e:
            reason = f"a damaged grounding ({type(e).__name__}: {e})"
            raise CheckpointError(reason, path=where) from None
        return Grounding(preds, attr_names, classifiers, cfg, domain)


def _misses(
    x: Any, y: NDArray[Any], out: NDArray[Any], arity: int, cfg: Any, seed: int, context: bool
) -> NDArray[Any]:
    """Which held-back tuples a classifier trained on the rest gets wrong (``context``:
    with the scene)."""
    from nsil.grounding.classifier import Classifier

    trial = Classifier.fit(rows(x, ~out), y[~out], arity, cfg, seed, context)
    wrong: NDArray[Any] = (trial.logits(rows(x, out)) > 0) != (y[out] > 0.5)
    return wrong


def _better(alone: NDArray[Any], scene: NDArray[Any], level: float = 0.05) -> bool:
    """Whether the scene's classifier is significantly better on the held-back tuples than
    the tuple-alone one (exact one-sided McNemar test on the tuples they disagree on).
    The simpler classifier carries over better to bigger scenes, so it is given up only
    for a real gain: one ambiguous held-back scene must not decide."""
    fixed = int((alone & ~scene).sum())
    broken = int((~alone & scene).sum())
    n = fixed + broken
    if fixed <= broken:
        return False
    tail = sum(math.comb(n, j) for j in range(fixed, n + 1)) / 2**n
    return bool(tail < level)


def patterns(arity: int) -> list[tuple[int, ...]]:
    """Which arguments of an ``arity``-tuple are the same object, as each argument's
    group numbered in order of first appearance: ``(0, 1)`` two objects, ``(0, 0)`` one."""
    out: list[tuple[int, ...]] = [()]
    for _ in range(arity):
        out = [(*p, g) for p in out for g in range(max(p, default=-1) + 2)]
    return out


def pattern_of(row: Sequence[int]) -> tuple[int, ...]:
    first: dict[int, int] = {}
    return tuple(first.setdefault(v, len(first)) for v in row)


def _key(predicate: str, pattern: tuple[int, ...]) -> str:
    return f"{predicate}({','.join('xyzw'[g] for g in pattern)})"


def _tuples(
    scene: Scene, objects: Sequence[str], arity: int, pattern: tuple[int, ...] | None = None
) -> tuple[NDArray[Any], list[tuple[str, ...]]]:
    """Every ``arity``-tuple of ``objects`` (of ``pattern`` only, if given), as indices
    into ``scene.names`` and as names."""
    missing = [o for o in objects if o not in scene.names]
    if missing:
        raise InputError(f"the scene has no entity {missing[0]!r}")
    index = np.array([scene.index(o) for o in objects], dtype=int)
    local = all_tuples(len(objects), arity)
    if pattern is not None and arity:
        local = local[[pattern_of(r) == pattern for r in local]]
    names = [tuple(objects[i] for i in row) for row in local]
    return index[local] if arity else local, names


def arranged_scenes(
    env: Env, graph: Graph, per_node: int, *, seed: int = 0
) -> Iterator[Observed]:
    """Scenes of every node of an explored graph, ``per_node`` each: the environment reset
    into the configuration the node was explored in (its ``detected`` attribute, the
    matcher's identity of the state), with the environment's own layout randomisation
    (Hanoi: pegs displaced by ``peg_jitter``). For graphs saved without scenes."""
    from nsil.envs.base import Config
    from nsil.grounding.scene import layout_of

    env.rng = np.random.default_rng(seed)
    layout = layout_of(env)
    for node in graph.nodes:
        detected = graph.node_attrs(node).get("detected")
        if not detected:
            raise InputError(f"node {node!r} has no detected configuration to arrange")
        config = Config.of(tuple(a) for a in detected)
        for _ in range(per_node):
            yield node, layout.scene(env.reset(config))


def recorded_scenes(
    layout: Layout, graph: Graph, episodes: Iterable[Mapping[str, Any]]
) -> Iterator[Observed]:
    """Scenes that demonstrations left: each recorded episode's first and last observation,
    as the node of ``graph`` whose detected configuration the episode recorded there
    (episodes that ended in no explored state give their start only). Resets place every
    object exactly; a move leaves its box a few millimetres off and turned, which a
    grounding trained on resets alone has never seen (issue 18: after learned moves of
    the smallest disk, larger disks were read as smaller than it)."""
    from nsil.envs.base import Config

    nodes: dict[Config, str] = {}
    for node in graph.nodes:
        detected = graph.node_attrs(node).get("detected")
        if detected:
            nodes.setdefault(Config.of(tuple(a) for a in detected), node)
    for ep in episodes:
        obs = ep["obs"]
        for where, t in (("start", 0), ("end", -1)):
            found = nodes.get(Config.of(tuple(a) for a in ep.get(where) or ()))
            if found is None:
                continue
            yield found, layout.scene({k: np.asarray(v)[t] for k, v in obs.items()})
