"""What the learner returns: the lifted domain, one instance per graph, and how it was found.

Predicates are named ``p1``, ``p2``, ... and parameters ``?x1``, ``?x2``, ... as in the paper:
the learner finds structure, not meaning. Actions are named after their labels (lower case,
so the PDDL is valid for any planner).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nsil import _json_shape as shape
from nsil._json_shape import Shape
from nsil.errors import LearnedDomainError
from nsil.outputs import Outputs, staging


@dataclass(frozen=True)
class Predicate:
    """A learned predicate: name, arity and whether it is static (one valuation for all
    states of an instance)."""

    name: str
    arity: int
    static: bool


@dataclass(frozen=True)
class Schema:
    """A learned action schema. Conditions and effects are ``(predicate, arguments)`` pairs;
    an argument is a parameter number (from 1) or, in preconditions, a constant's name;
    ``distinct`` lists parameter pairs that must be bound to different objects."""

    label: str
    name: str
    arity: int
    pre: tuple[tuple[str, tuple[int | str, ...]], ...]
    pre_not: tuple[tuple[str, tuple[int | str, ...]], ...]
    add: tuple[tuple[str, tuple[int, ...]], ...]
    delete: tuple[tuple[str, tuple[int, ...]], ...]
    distinct: tuple[tuple[int, int], ...]

    def to_pddl(self) -> str:
        """The ``(:action ...)`` block."""

        def atom(p: str, args: tuple[int | str, ...]) -> str:
            return "(" + " ".join([p, *(a if isinstance(a, str) else f"?x{a}" for a in args)]) + ")"

        conds = [atom(p, a) for p, a in self.pre]
        conds += [f"(not {atom(p, a)})" for p, a in self.pre_not]
        conds += [f"(not (= ?x{i} ?x{j}))" for i, j in self.distinct]
        effs = [atom(p, a) for p, a in self.add] + [f"(not {atom(p, a)})" for p, a in self.delete]
        params = " ".join(f"?x{i}" for i in range(1, self.arity + 1))
        return (
            f"  (:action {self.name}\n"
            f"    :parameters ({params})\n"
            f"    :precondition (and {' '.join(conds)})\n"
            f"    :effect (and {' '.join(effs)}))"
        )


@dataclass
class Instance:
    """One graph's instance: its objects, static atoms, each node's true fluent atoms
    (``"(p1 a b)"`` strings) and each edge's grounding (objects bound to the parameters)."""

    objects: list[str]
    statics: list[str]
    valuations: dict[str, list[str]]
    groundings: list[tuple[str, ...]]
    root: str


@dataclass
class LearnStats:
    """How the domain was found."""

    signatures_tried: int = 0
    signatures_refuted: int = 0
    models: int = 0
    seconds: float = 0.0
    proven_optimal: bool = False
    """Every cheaper signature was refuted and the solver proved this model's cost optimal."""
    fewest_atoms: bool = False
    """The valuations have the fewest true atoms the schemas allow (proven): an atom no
    transition needs true is false rather than arbitrary, so a state's valuation follows
    from what the scene shows (what a grounding classifier learns)."""
    log: list[dict[str, Any]] = field(default_factory=list)
    """One entry per signature tried: its description, outcome and seconds."""
    merged: list[list[list[str]]] = field(default_factory=list)
    """Per graph, groups of nodes taken as one state (only with ``max_merged``)."""
    missing: list[list[dict[str, Any]]] = field(default_factory=list)
    """Per graph, transitions the domain predicts but the graph lacks (only with
    ``max_missing``): ``{"source", "label", "args", "target"}``, ``target`` ``None`` for a
    state the graph does not have."""


@dataclass
class LearnedDomain:
    """A learned STRIPS domain and one instance per input graph."""

    name: str
    predicates: list[Predicate]
    actions: list[Schema]
    instances: list[Instance]
    stats: LearnStats

    @property
    def constants(self) -> list[str]:
        """Objects the schemas name (declared as PDDL constants)."""
        used = {
            x
            for a in self.actions
            for _, args in a.pre + a.pre_not
            for x in args
            if isinstance(x, str)
        }
        return sorted(used)

    @property
    def domain_pddl(self) -> str:
        """The domain as PDDL (``:strips``, plus negative preconditions and equality where
        used)."""
        reqs = [":strips"]
        if any(a.pre_not for a in self.actions):
            reqs.append(":negative-preconditions")
        if any(a.distinct for a in self.actions):
            reqs.append(":equality")
        preds = " ".join(
            "(" + " ".join([p.name, *(f"?y{i}" for i in range(1, p.arity + 1))]) + ")"
            for p in self.predicates
        )
        actions = "\n".join(a.to_pddl() for a in self.actions)
        consts = f"  (:constants {' '.join(self.constants)})\n" if self.constants else ""
        return (
            f"(define (domain {self.name})\n"
            f"  (:requirements {' '.join(reqs)})\n"
            f"{consts}"
            f"  (:predicates {preds})\n"
            f"{actions})\n"
        )

    def problem_pddl(
        self, graph: int = 0, init_node: str | None = None, goal_node: str | None = None
    ) -> str:
        """A problem for instance ``graph``: starting at ``init_node`` (default: the graph's
        initial node) with the goal of reaching exactly ``goal_node``'s state (default: the
        start state, so the problem is solved at once)."""
        inst = self.instances[graph]
        init_node = inst.root if init_node is None else init_node
        goal_node = init_node if goal_node is None else goal_node
        for n in (init_node, goal_node):
            if n not in inst.valuations:
                raise KeyError(f"no node {n!r} in graph {graph}")
        init = inst.statics + inst.valuations[init_node]
        goal_true = inst.valuations[goal_node]
        ever = sorted({a for v in inst.valuations.values() for a in v})
        true = set(goal_true)
        absent = [a for a in ever if a not in true]
        return self.problem_from_atoms(
            inst.objects, init, goal_true, absent=absent, name=f"{self.name}-{graph}"
        )

    def problem_from_atoms(
        self,
        objects: Sequence[str],
        init: Sequence[str],
        goal: Sequence[str],
        *,
        absent: Sequence[str] = (),
        name: str | None = None,
    ) -> str:
        """A problem over ``objects`` (constants of the domain left out: they are declared
        there) starting with the atoms ``init`` true, whose goal is every atom of ``goal``
        true and every atom of ``absent`` false: how a task posed on a grounded scene, with
        any number of objects, reaches the planner."""
        reqs = "(:requirements :negative-preconditions)" if absent else ""
        constants = set(self.constants)
        conditions = [*goal, *(f"(not {a})" for a in absent)]
        return (
            f"(define (problem {name or self.name + '-task'}) (:domain {self.name})\n"
            f"  {reqs}\n"
            f"  (:objects {' '.join(o for o in objects if o not in constants)})\n"
            f"  (:init {' '.join(init)})\n"
            f"  (:goal (and {' '.join(conditions)})))\n"
        )

    def to_json(self) -> dict[str, Any]:
        """Everything as plain data (the sidecar written next to the PDDL)."""
        return {
            "format": LEARNED_FORMAT,
            "version": LEARNED_VERSION,
            "name": self.name,
            "predicates": [p.__dict__ for p in self.predicates],
            "actions": [
                {
                    "label": a.label,
                    "name": a.name,
                    "arity": a.arity,
                    "pre": [[p, list(x)] for p, x in a.pre],
                    "pre_not": [[p, list(x)] for p, x in a.pre_not],
                    "add": [[p, list(x)] for p, x in a.add],
                    "delete": [[p, list(x)] for p, x in a.delete],
                    "distinct": [list(x) for x in a.distinct],
                }
                for a in self.actions
            ],
            "instances": [
                {
                    "objects": i.objects,
                    "statics": i.statics,
                    "root": i.root,
                    "valuations": i.valuations,
                    "groundings": [list(g) for g in i.groundings],
                }
                for i in self.instances
            ],
            "stats": self.stats.__dict__,
        }

    @staticmethod
    def from_json(d: dict[str, Any], *, path: str | None = None) -> LearnedDomain:
        """The inverse of :meth:`to_json`. Data of the wrong shape (a missing key, a wrong
        type, an atom naming an unknown predicate or parameter, another format or version)
        raises :class:`~nsil.errors.LearnedDomainError` saying where (``path``: the file
        it came from)."""
        try:
            return _from_json(d)
        except Shape as e:
            raise LearnedDomainError(str(e), path=path) from None

    @staticmethod
    def load(directory: str | os.PathLike[str]) -> LearnedDomain:
        """Reads what :meth:`save` wrote (``learned.json`` in ``directory``; the file
        itself may be given too). A missing or damaged file raises
        :class:`~nsil.errors.LearnedDomainError` naming it."""
        given = Path(directory)
        path = given if given.is_file() else given / "learned.json"
        if not given.exists():
            raise LearnedDomainError(
                "no such folder (give one written by `nsil learn`)", path=str(given)
            )
        if not path.is_file():
            raise LearnedDomainError(
                "no learned.json here: not a folder written by `nsil learn`", path=str(given)
            )
        value = shape.load(path, LearnedDomainError)
        return LearnedDomain.from_json(value, path=str(path))

    def save(
        self, directory: str | os.PathLike[str], *, outputs: Outputs | None = None
    ) -> list[Path]:
        """Writes ``domain.pddl``, ``problem-<i>.pddl`` (each graph from its initial node)
        and ``learned.json`` into ``directory``, all or none; returns the paths.

        ``directory`` must be new, empty or a folder this method wrote before
        (:func:`check_folder`); problem files an earlier save left beyond this domain's
        instances are deleted. With ``outputs`` the files are only staged there, for the
        caller to commit with its other outputs."""
        out = check_folder(directory)
        with staging(outputs) as files:
            paths = [out / "domain.pddl"]
            files.put(paths[0], self.domain_pddl)
            for i in range(len(self.instances)):
                paths.append(out / f"problem-{i}.pddl")
                files.put(paths[-1], self.problem_pddl(i))
            paths.append(out / LEARNED_JSON)
            files.put(paths[-1], json.dumps(self.to_json(), indent=1) + "\n")
            files.remove_stale(out, r"problem-\d+\.pddl")
        return paths


LEARNED_JSON = "learned.json"


def check_folder(directory: str | os.PathLike[str]) -> Path:
    """``directory`` as a place to save a learned domain: absent, empty, or holding the
    ``learned.json`` of an earlier save. Raises :class:`nsil.errors.OutputError` before
    anything is written otherwise."""
    from nsil import outputs

    return outputs.check_folder(
        directory, lambda p: (p / LEARNED_JSON).is_file(), "learned-domain folder"
    )


def action_name(label: str, taken: set[str]) -> str:
    """A PDDL name for a label: lower case, other characters as ``-``, made unique."""
    base = re.sub(r"[^a-z0-9_-]+", "-", label.lower()).strip("-") or "action"
    if not base[0].isalpha():
        base = "a-" + base
    name, k = base, 2
    while name in taken:
        name, k = f"{base}-{k}", k + 1
    taken.add(name)
    return name


LEARNED_FORMAT = "nsil-learned-domain"
"""The ``format`` a ``learned.json`` may declare (files without one are read as this)."""
LEARNED_VERSION = 1


def _from_json(d: Any) -> LearnedDomain:
    """A learned domain from :meth:`LearnedDomain.to_json`'s data, every field checked;
    raises :class:`Shape` where the data does not fit."""
    top = shape.obj(d, "the file")
    if top.get("format", LEARNED_FORMAT) != LEARNED_FORMAT:
        raise Shape(f"format {top['format']!r} is not {LEARNED_FORMAT!r}")
    if top.get("version", LEARNED_VERSION) != LEARNED_VERSION:
        raise Shape(f"version {top['version']!r}; this nsil reads {LEARNED_VERSION}")
    name = shape.text(shape.field(top, "name", "the file"), "name", empty=False)
    preds = [
        _predicate(p, f"predicates[{i}]")
        for i, p in enumerate(shape.array(shape.field(top, "predicates", "the file"), "predicates"))
    ]
    arity = {p.name: p.arity for p in preds}
    if len(arity) != len(preds):
        raise Shape("predicates names one predicate twice")
    actions = [
        _schema(a, f"actions[{i}]", arity)
        for i, a in enumerate(shape.array(shape.field(top, "actions", "the file"), "actions"))
    ]
    instances = [
        _instance(x, f"instances[{i}]")
        for i, x in enumerate(shape.array(shape.field(top, "instances", "the file"), "instances"))
    ]
    saved = shape.obj(top.get("stats", {}), "stats")
    stats = LearnStats(**{k: _stat(k, v) for k, v in saved.items() if k in _STATS})
    return LearnedDomain(name, preds, actions, instances, stats)


def _predicate(p: Any, where: str) -> Predicate:
    return Predicate(
        shape.text(shape.field(p, "name", where), f"{where}.name", empty=False),
        shape.integer(shape.field(p, "arity", where), f"{where}.arity", 0),
        shape.flag(shape.field(p, "static", where), f"{where}.static"),
    )


def _schema(a: Any, where: str, predicates: dict[str, int]) -> Schema:
    arity = shape.integer(shape.field(a, "arity", where), f"{where}.arity", 0)

    def atoms(key: str, constants: bool) -> tuple[tuple[str, tuple[Any, ...]], ...]:
        out = []
        for i, atom in enumerate(shape.array(shape.field(a, key, where), f"{where}.{key}")):
            at = f"{where}.{key}[{i}]"
            pair = shape.array(atom, at)
            if len(pair) != 2:
                raise Shape(f"{at} must be [predicate, [arguments]]")
            pred = shape.text(pair[0], f"{at}[0]")
            if pred not in predicates:
                raise Shape(f"{at} names the undeclared predicate {pred!r}")
            args = shape.array(pair[1], f"{at}[1]")
            if len(args) != predicates[pred]:
                raise Shape(f"{at}: {pred} takes {predicates[pred]} arguments, not {len(args)}")
            for x in args:
                if not (constants and isinstance(x, str)):
                    shape.integer(x, f"{at}[1] (a parameter number)", 1, max(1, arity))
                    if arity == 0:
                        raise Shape(f"{at} names a parameter of an action without parameters")
            out.append((pred, tuple(args)))
        return tuple(out)

    distinct = []
    for i, pair in enumerate(shape.array(shape.field(a, "distinct", where), f"{where}.distinct")):
        ij = shape.integers(pair, f"{where}.distinct[{i}]", 1)
        if len(ij) != 2 or max(ij) > arity:
            raise Shape(f"{where}.distinct[{i}] must be two parameter numbers from 1 to {arity}")
        distinct.append((ij[0], ij[1]))
    return Schema(
        shape.text(shape.field(a, "label", where), f"{where}.label", empty=False),
        shape.text(shape.field(a, "name", where), f"{where}.name", empty=False),
        arity,
        atoms("pre", True),
        atoms("pre_not", True),
        atoms("add", False),
        atoms("delete", False),
        tuple(distinct),
    )


def _instance(x: Any, where: str) -> Instance:
    valuations_saved = shape.obj(shape.field(x, "valuations", where), f"{where}.valuations")
    valuations = {
        k: shape.texts(v, f"{where}.valuations[{k!r}]") for k, v in valuations_saved.items()
    }
    root = shape.text(shape.field(x, "root", where), f"{where}.root")
    if root not in valuations:
        raise Shape(f"{where}.root {root!r} is not a node of its valuations")
    groundings = shape.array(shape.field(x, "groundings", where), f"{where}.groundings")
    return Instance(
        shape.texts(shape.field(x, "objects", where), f"{where}.objects"),
        shape.texts(shape.field(x, "statics", where), f"{where}.statics"),
        valuations,
        [tuple(shape.texts(g, f"{where}.groundings[{i}]")) for i, g in enumerate(groundings)],
        root,
    )


_STATS = set(LearnStats.__dataclass_fields__)


def _stat(key: str, value: Any) -> Any:
    """A saved statistic, of the type :class:`LearnStats` has for it."""
    where = f"stats.{key}"
    if key == "seconds":
        return shape.number(value, where)
    if key in ("proven_optimal", "fewest_atoms"):
        return shape.flag(value, where)
    if key in ("log", "merged", "missing"):
        return shape.array(value, where)
    if key in ("signatures_tried", "signatures_refuted", "models"):
        return shape.integer(value, where, 0)
    return value
