"""What the learner returns: the lifted domain, one instance per graph, and how it was found.

Predicates are named ``p1``, ``p2``, ... and parameters ``?x1``, ``?x2``, ... as in the paper:
the learner finds structure, not meaning. Actions are named after their labels (lower case,
so the PDDL is valid for any planner).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nsil._atomic import write_text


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
        goal = goal_true + [f"(not {a})" for a in ever if a not in true]
        reqs = "(:requirements :negative-preconditions)" if len(goal) > len(goal_true) else ""
        constants = set(self.constants)
        return (
            f"(define (problem {self.name}-{graph}) (:domain {self.name})\n"
            f"  {reqs}\n"
            f"  (:objects {' '.join(o for o in inst.objects if o not in constants)})\n"
            f"  (:init {' '.join(init)})\n"
            f"  (:goal (and {' '.join(goal)})))\n"
        )

    def to_json(self) -> dict[str, Any]:
        """Everything as plain data (the sidecar written next to the PDDL)."""
        return {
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
    def from_json(d: dict[str, Any]) -> LearnedDomain:
        """The inverse of :meth:`to_json`."""

        def atoms(xs: list[Any]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
            return tuple((str(p), tuple(a)) for p, a in xs)

        actions = [
            Schema(
                a["label"],
                a["name"],
                int(a["arity"]),
                atoms(a["pre"]),
                atoms(a["pre_not"]),
                atoms(a["add"]),
                atoms(a["delete"]),
                tuple((int(i), int(j)) for i, j in a["distinct"]),
            )
            for a in d["actions"]
        ]
        instances = [
            Instance(
                list(i["objects"]),
                list(i["statics"]),
                {k: list(v) for k, v in i["valuations"].items()},
                [tuple(g) for g in i["groundings"]],
                i["root"],
            )
            for i in d["instances"]
        ]
        known = set(LearnStats.__dataclass_fields__)
        stats = LearnStats(**{k: v for k, v in d.get("stats", {}).items() if k in known})
        preds = [Predicate(p["name"], int(p["arity"]), bool(p["static"])) for p in d["predicates"]]
        return LearnedDomain(d["name"], preds, actions, instances, stats)

    @staticmethod
    def load(directory: str | os.PathLike[str]) -> LearnedDomain:
        """Reads what :meth:`save` wrote (``learned.json``)."""
        path = Path(directory) / "learned.json"
        return LearnedDomain.from_json(json.loads(path.read_text(encoding="utf-8")))

    def save(self, directory: str | os.PathLike[str]) -> list[Path]:
        """Writes ``domain.pddl``, ``problem-<i>.pddl`` (each graph from its initial node)
        and ``learned.json``, each atomically; returns the paths."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "domain.pddl"]
        write_text(paths[0], self.domain_pddl)
        for i in range(len(self.instances)):
            p = out / f"problem-{i}.pddl"
            write_text(p, self.problem_pddl(i))
            paths.append(p)
        side = out / "learned.json"
        write_text(side, json.dumps(self.to_json(), indent=1) + "\n")
        paths.append(side)
        return paths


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
