"""Learning a STRIPS domain from labelled state graphs with clingo (the paper's step 3).

:func:`learn_domain` walks the signatures in cost order (:mod:`nsil.asp.signature`); for each
it grounds ``domain.lp`` with the graphs' facts and solves, minimising statics and then
preconditions. The first signature with a model is the simplest. With its schemas fixed, a
second solve picks the valuations with the fewest true atoms: among equally simple models the
first one found sets atoms that no transition touches at random (Hanoi: one peg "related" to
another and not to the third), which no observation of a scene could predict. The model is
read back into a :class:`~nsil.asp.model.LearnedDomain` and verified: its PDDL, grounded by
``nsil_plan``, must induce a graph isomorphic to each input graph. :func:`fit_instance`
finds an instance of an already learned domain for another graph, which is how a domain
learned on a small graph is checked on larger ones.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Sequence
from importlib import resources
from typing import Any

from nsil.asp.instance import GraphData, Problem, check_reachable, root_of
from nsil.asp.limits import MAX_PREDICATES, MAX_THREADS
from nsil.asp.model import Instance, LearnedDomain, LearnStats, Predicate, Schema, action_name
from nsil.asp.sample import Sample, ladder
from nsil.asp.signature import (
    Signature,
    action_arity_bound,
    atoms_needed,
    enumerate_signatures,
)
from nsil.asp.solve import Outcome, solve
from nsil.errors import DomainNotFound, GraphError, InputError, InputTypeError, InternalError
from nsil.graph import Graph, expect

Progress = Callable[[dict[str, Any]], None]
"""Receives events: ``{"event": "signature", "signature": str, "index": int}``,
``{"event": "model", "cost": list[int], "models": int}``, ``{"event": "result", ...}``."""


def _encoding() -> str:
    return resources.files("nsil.asp").joinpath("domain.lp").read_text(encoding="utf-8")


PIN_RULES = """
:- pre(L,P,T,S), not given_pre(L,P,T,S). :- given_pre(L,P,T,S), not pre(L,P,T,S).
:- add(L,P,T), not given_add(L,P,T). :- given_add(L,P,T), not add(L,P,T).
:- del(L,P,T), not given_del(L,P,T). :- given_del(L,P,T), not del(L,P,T).
:- neq(L,I,J), not given_neq(L,I,J). :- given_neq(L,I,J), not neq(L,I,J).
:- static(P), not given_static(P). :- given_static(P), not static(P).
"""
"""Constraints that hold a model's schemas to the ``given_*`` facts beside them."""

FEWEST_ATOMS = "#minimize { 1@0,N,P,T : val(N,P,T) ; 1@0,G,P,T : sval(G,P,T) }."
"""The objective, below every other, that makes valuations canonical (schemas pinned)."""



def _check_int(name: str, value: object, low: int, high: int | None) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputTypeError(f"{name} must be an integer, not {type(value).__name__}")
    if value < low or (high is not None and value > high):
        span = f"from {low} to {high}" if high is not None else f"at least {low}"
        raise InputError(f"{name} must be {span}, not {value}")


def _check_limits(timeout: object, threads: object) -> None:
    """A time limit in seconds (not NaN, not negative) and a clingo thread count."""
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)):
        raise InputTypeError(f"timeout must be a number of seconds, not {type(timeout).__name__}")
    if not timeout >= 0:  # NaN fails this too
        raise InputError(f"timeout must be a non-negative number of seconds, not {timeout}")
    _check_int("threads", threads, 1, MAX_THREADS)


def _check_callbacks(hints: object, progress: object, name: object) -> None:
    """The edge attribute holding hints (a name or None), the progress callback, the
    domain's name."""
    if hints is not None and not isinstance(hints, str):
        raise InputTypeError(f"hints must be an edge attribute's name, not {type(hints).__name__}")
    if progress is not None and not callable(progress):
        raise InputTypeError(f"progress must be callable, not {type(progress).__name__}")
    if not isinstance(name, str) or not name:
        raise InputTypeError(f"name must be a non-empty string, not {name!r}")


def _graphs(graphs: object) -> list[Graph]:
    """One graph or a sequence of them, as a non-empty list."""
    if isinstance(graphs, Graph):
        return [graphs]
    if isinstance(graphs, (str, bytes)) or not isinstance(graphs, Sequence):
        raise InputTypeError(
            f"graphs must be an nsil.Graph or a list of them, not {type(graphs).__name__}"
        )
    if not graphs:
        raise GraphError("no graphs given")
    return [expect(g, f"graphs[{i}]") for i, g in enumerate(graphs)]


def _entity_lists(entities: object, graphs: int) -> list[list[str]] | None:
    """``entities`` as one list of names per graph: one list of names for all graphs, or
    one list per graph. A bare string is refused (it would be taken letter by letter)."""
    if entities is None:
        return None
    outer = _sequence(entities, "entities")
    if outer and all(isinstance(e, str) for e in outer):
        return [_names(outer, "entities")] * graphs
    lists = [_names(_sequence(e, f"entities[{i}]"), f"entities[{i}]") for i, e in enumerate(outer)]
    if len(lists) != graphs:
        raise InputError(f"{len(lists)} entity lists for {graphs} graphs")
    return lists


def _sequence(value: object, what: str) -> list[object]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        shown = f"{type(value).__name__}" + (f" {value!r}" if isinstance(value, str) else "")
        raise InputTypeError(f"{what} must be a list of entity names, not {shown}")
    return list(value)


def _names(values: list[object], what: str) -> list[str]:
    out = []
    for x in values:
        if not isinstance(x, str) or not x:
            raise InputTypeError(f"{what} must hold non-empty names (strings), not {x!r}")
        out.append(x)
    if len(set(out)) != len(out):
        raise InputError(f"{what} names an entity twice")
    return out


def _solve(
    program: str, threads: int, seconds: float, progress: Progress | None, *, first: bool = False
) -> Outcome:
    def on_model(cost: list[int], models: int) -> None:
        if progress:
            progress({"event": "model", "cost": cost, "models": models})

    return solve(program, threads, seconds, on_model, first=first)


def _decide(
    encoding: str,
    extra: str,
    problem: Problem,
    sig: Signature,
    parts: Sequence[Sample],
    threads: int,
    deadline: float,
    progress: Progress | None,
) -> tuple[Outcome, int]:
    """Whether signature ``sig`` admits a model of the whole problem, and its best one.

    Each part (smallest first) may refute it at the cost of one model; only a signature
    every part admits is solved, and optimised, on the whole (optimising on a part first,
    whose optimum bounds the whole's, was slower on the kitchens: docs/architecture.md).
    Also returns how many nodes the part that refuted had (0: the whole decided)."""
    for part in parts:
        left = deadline - time.monotonic()
        program = encoding + "\n" + problem.facts(sig, part) + extra
        tried = _solve(program, threads, left, None, first=True)
        if tried.status in ("unsat", "timeout"):
            return tried, len(part.nodes)
    program = encoding + "\n" + problem.facts(sig) + extra
    return _solve(program, threads, deadline - time.monotonic(), progress), 0


def _graph_data(
    graphs: Sequence[Graph],
    entities: Sequence[Sequence[str]] | None,
    hints: str | None,
    constants: Sequence[str] | None = None,
) -> list[GraphData]:
    """Objects, roots and hints of each graph. When every graph's edges carry hints, the
    objects are identities, and ``constants`` (default: the entities common to all graphs)
    come first, in one order, so that a constant has one number everywhere."""
    out = []
    for gi, g in enumerate(graphs):
        if g.num_nodes == 0:
            raise GraphError(f"graph {gi} has no nodes")
        root = root_of(g)
        check_reachable(g, root)
        hinted: list[list[str]] = []
        if hints is not None:
            for k, e in enumerate(g.edges):
                h = g.edge_attrs(k).get(hints)
                if h is not None and not (
                    isinstance(h, list) and all(isinstance(x, str) and x for x in h)
                ):
                    raise GraphError(
                        f"graph {gi}, edge {k} ({e.source} -{e.label}-> {e.target}): its "
                        f"{hints!r} hint must be a list of entity names, not {h!r}"
                    )
                hinted.append(h or [])
        if entities is not None:
            objects = [str(x) for x in entities[gi]]
        else:
            objects = sorted({x for h in hinted for x in h})
        if not objects:
            raise GraphError(
                f"graph {gi}: no entities given and no edge carries {hints!r} hints, so the "
                "objects are unknown; pass entities=[...]"
            )
        index = {o: i for i, o in enumerate(objects, start=1)}
        numbered = []
        for k, h in enumerate(hinted):
            unknown = [x for x in h if x not in index]
            if unknown:
                raise GraphError(
                    f"graph {gi}, edge {k}: hinted entity {unknown[0]!r} is not an object"
                )
            numbered.append([index[x] for x in h])
        out.append(GraphData(g, objects, root, hints=numbered if any(numbered) else []))
    if all(d.hints for d in out):
        if constants is None:
            common = set(out[0].objects).intersection(*(d.objects for d in out[1:]))
            constants = [o for o in out[0].objects if o in common]
        for gi, d in enumerate(out):
            missing = [c for c in constants if c not in d.objects]
            if missing:
                raise GraphError(
                    f"graph {gi} has no object {missing[0]!r}, a constant of the domain"
                )
            chosen = set(constants)
            order = list(constants) + [o for o in d.objects if o not in chosen]
            old = {o: i for i, o in enumerate(d.objects, start=1)}
            renumber = {old[o]: i for i, o in enumerate(order, start=1)}
            d.hints = [[renumber[x] for x in h] for h in d.hints]
            d.objects = order
            d.constants = len(constants)
    elif constants:
        raise GraphError("constants need named objects: every edge must carry entity hints")
    return out


def _busiest(graphs: Sequence[Graph]) -> dict[str, int]:
    """For each label, the most edges with it leaving one node (in any graph)."""
    most: dict[str, int] = {}
    for g in graphs:
        for (_, label), c in Counter((e.source, e.label) for e in g.edges).items():
            most[label] = max(most.get(label, 0), c)
    return most


def learn_domain(
    graphs: Graph | Sequence[Graph],
    entities: Sequence[str] | Sequence[Sequence[str]] | None = None,
    *,
    max_predicates: int = 4,
    max_predicate_arity: int = 2,
    max_action_arity: int = 3,
    timeout: float = 600.0,
    threads: int = 1,
    hints: str | None = "entities",
    constants: bool = True,
    max_merged: int = 0,
    max_missing: int = 0,
    max_objects: int = 8,
    name: str = "learned",
    progress: Progress | None = None,
    sample: bool = True,
) -> LearnedDomain:
    """Learns the simplest STRIPS domain whose instances induce ``graphs`` (one instance
    each), up to isomorphism.

    ``entities`` are the objects: one list for all graphs or one list per graph (default:
    the entities named by the edges' ``hints`` attribute; with neither, object counts are
    tried upward from a lower bound derived from the graphs, up to ``max_objects``, with
    objects named ``o1``, ``o2``, ...). An edge attribute ``hints``
    (default ``"entities"``) lists the entities a transition manipulated, in parameter
    order; the learner binds the first parameters to them. With hints on every edge the
    objects are identities, and with ``constants`` a schema's preconditions may name
    objects common to all graphs (the kitchen's WAIT needs the pot on the stove). Bounds:
    predicates (count and arity) and action parameters. ``timeout`` is in seconds for the
    whole search. ``threads``
    above 1 run clingo's parallel solving, which can be faster on hard graphs but picks among
    equally cheap models by timing, so results are reproducible only with one thread.
    ``max_merged`` tolerates noisy matching: up to that many node pairs may turn out to be one
    state seen twice; they are reported in ``stats.merged`` and verified against the graph
    with them merged. ``max_missing`` tolerates transitions that were never recorded: up to
    that many applicable bindings may lack their edge; they are reported in
    ``stats.missing``, and verification then checks that the induced graph is the input
    graph plus exactly those transitions. With ``sample`` (default), each signature is
    first tried on a part of the graphs around their initial nodes (:mod:`nsil.asp.sample`),
    which refutes most signatures at a fraction of the grounding; the result is the same.

    Raises :class:`nsil.errors.DomainNotFound` when no signature within the bounds has a
    model (``proven`` tells whether all were refuted or time ran out) and
    :class:`nsil.errors.GraphError` for unusable graphs.
    """
    start = time.monotonic()
    _check_int("max_predicate_arity", max_predicate_arity, 0, 3)
    _check_int("max_action_arity", max_action_arity, 0, 3)
    _check_int("max_predicates", max_predicates, 1, MAX_PREDICATES)
    _check_int("max_merged", max_merged, 0, None)
    _check_int("max_missing", max_missing, 0, None)
    _check_int("max_objects", max_objects, 1, None)
    _check_limits(timeout, threads)
    _check_callbacks(hints, progress, name)
    gs = _graphs(graphs)
    if not any(g.num_edges for g in gs):
        raise GraphError("the graphs have no edges: there are no actions to learn")
    per_graph = _entity_lists(entities, len(gs))
    hinted = hints is not None and any(
        isinstance(g.edge_attrs(k).get(hints), list) for g in gs for k in range(g.num_edges)
    )
    anonymous = per_graph is None and not hinted
    settings = dict(
        max_predicates=max_predicates,
        max_predicate_arity=max_predicate_arity,
        max_action_arity=max_action_arity,
        threads=threads,
        hints=hints,
        constants=constants,
        max_merged=max_merged,
        max_missing=max_missing,
        name=name,
        progress=progress,
        sample=sample,
    )
    if not anonymous:
        return _learn(gs, per_graph, start, timeout, **settings)  # type: ignore[arg-type]
    # No entities: try object counts upward from a lower bound (enough bindings for the
    # busiest label at one node; enough ground atoms to tell the nodes apart).
    most = max(_busiest(gs).values(), default=1)
    count = 1
    while count**max_action_arity < most or max_predicates * count**max_predicate_arity < max(
        atoms_needed(g.num_nodes) for g in gs
    ):
        count += 1
    while count <= max_objects:
        names = [f"o{i}" for i in range(1, count + 1)]
        if progress:
            progress({"event": "objects", "objects": count})
        try:
            return _learn(gs, [names] * len(gs), start, timeout, **settings)  # type: ignore[arg-type]
        except DomainNotFound as e:
            if not e.proven:
                raise
        count += 1
    raise DomainNotFound(
        f"no domain with at most {max_objects} objects within the bounds"
        + _noise_advice(max_merged, max_missing),
        bounds={
            "max_objects": max_objects,
            "max_predicates": max_predicates,
            "max_predicate_arity": max_predicate_arity,
            "max_action_arity": max_action_arity,
        },
        proven=True,
    )


def _learn(
    gs: list[Graph],
    per_graph: Sequence[Sequence[str]] | None,
    start: float,
    timeout: float,
    *,
    max_predicates: int,
    max_predicate_arity: int,
    max_action_arity: int,
    threads: int,
    hints: str | None,
    constants: bool,
    max_merged: int,
    max_missing: int,
    name: str,
    progress: Progress | None,
    sample: bool,
) -> LearnedDomain:
    """The signature search for known objects (see :func:`learn_domain`)."""
    data = _graph_data(gs, per_graph, hints)
    labels = sorted({e.label for g in gs for e in g.edges})
    problem = Problem(data, labels)
    parts = ladder(problem) if sample else []

    # Per graph: at least the hinted entities, and enough bindings over its objects for
    # its busiest node.
    index = {label: i for i, label in enumerate(labels)}
    lower = [0] * len(labels)
    for d in data:
        for k, e in enumerate(d.graph.edges):
            hinted = len(d.hints[k]) if d.hints else 0
            lower[index[e.label]] = max(lower[index[e.label]], hinted)
        for label, most in _busiest([d.graph]).items():
            bound = action_arity_bound(most, len(d.objects), 0)
            lower[index[label]] = max(lower[index[label]], bound)
    objects = min(len(d.objects) for d in data)
    bounds = {
        "max_predicates": max_predicates,
        "max_predicate_arity": max_predicate_arity,
        "max_action_arity": max_action_arity,
    }
    if any(b > max_action_arity for b in lower):
        raise DomainNotFound(
            f"some label needs more than {max_action_arity} parameters (hints or out-degree)",
            bounds=bounds,
            proven=True,
        )
    stats = LearnStats()
    encoding = _encoding()
    all_refuted = True
    sigs = enumerate_signatures(
        lower,
        max_action_arity=max_action_arity,
        max_predicates=max_predicates,
        max_predicate_arity=max_predicate_arity,
        min_ground_atoms=max(atoms_needed(d.graph.num_nodes) for d in data),
        objects=objects,
        constants=constants and data[0].constants > 0,
    )
    deadline = start + timeout
    for sig in sigs:
        left = timeout - (time.monotonic() - start)
        if left <= 0:
            all_refuted = False
            break
        stats.signatures_tried += 1
        desc = sig.describe(labels)
        if progress:
            progress({"event": "signature", "signature": desc, "index": stats.signatures_tried})
        t0 = time.monotonic()
        extra = f"\nmax_merged({max_merged})." if max_merged > 0 else ""
        extra += f"\nmax_missing({max_missing})." if max_missing > 0 else ""
        out, part = _decide(encoding, extra, problem, sig, parts, threads, deadline, progress)
        entry: dict[str, Any] = {"signature": desc, "outcome": out.status}
        if part:
            entry["part"] = part
        stats.log.append(entry | {"seconds": round(time.monotonic() - t0, 3)})
        if out.status == "unsat":
            stats.signatures_refuted += 1
            continue
        if out.status == "timeout":
            all_refuted = False
            break
        stats.models += out.models
        assert out.symbols is not None
        learned = _read_model(out.symbols, sig, problem, name, stats)
        stats.proven_optimal = all_refuted and out.status == "optimal"
        # Canonical valuations, in the time left; without a proof the first model stays.
        left = timeout - (time.monotonic() - start)
        program = encoding + "\n" + problem.facts(sig) + extra
        pinned = _pinned(learned, labels, data[0].objects)
        canon = _solve(f"{program}\n{pinned}\n{FEWEST_ATOMS}", threads, left, None)
        if canon.status == "optimal" and canon.symbols is not None:
            learned = _read_model(canon.symbols, sig, problem, name, stats)
            stats.fewest_atoms = True
        stats.seconds = time.monotonic() - start
        for gi, g in enumerate(gs):
            if learned.stats.merged and learned.stats.merged[gi]:
                g = _merge(g, learned.stats.merged[gi], learned.instances[gi].groundings)
            if max_missing > 0:
                learned.stats.missing.append(_predicted_extra(learned, gi, g))
                if len(learned.stats.missing[-1]) != _missing_count(out.symbols, problem, gi):
                    raise InternalError(
                        f"the learned model's predicted transitions differ from graph {gi} "
                        "by more than the missing edges it reported; please report this"
                    )
                continue
            if not induces(learned, gi, g):
                raise InternalError(
                    f"the learned model does not induce graph {gi}; please report this "
                    f"(signature {desc})"
                )
        if progress:
            progress({"event": "result", "signature": desc, "seconds": stats.seconds})
        return learned
    raise DomainNotFound(
        f"no domain within the bounds {bounds} after {stats.signatures_tried} signatures"
        + ("" if all_refuted else " (the time limit stopped the search)")
        + _noise_advice(max_merged, max_missing),
        bounds=bounds,
        proven=all_refuted,
    )


def _noise_advice(max_merged: int, max_missing: int) -> str:
    """What to try when a graph from matched snapshots fits no domain: the usual causes are
    one state recorded as two nodes and a transition that was never recorded."""
    tips = []
    if max_merged == 0:
        tips.append("max_merged=1 (--max-merged 1: a state recorded as two nodes)")
    if max_missing == 0:
        tips.append("max_missing=1 (--max-missing 1: a transition never recorded)")
    if not tips:
        return ""
    return (
        "; if the graph may be noisy, retry with " + " or ".join(tips)
        + ", which names the nodes or transitions at fault"
    )


def _term_args(t: Any) -> tuple[int, ...]:
    return tuple(a.number for a in t.arguments)


def _schema_args(t: Any, objects: list[str]) -> tuple[int | str, ...]:
    """Parameter numbers, and constants ``k(O)`` as object names."""
    import clingo

    return tuple(
        a.number if a.type == clingo.SymbolType.Number else objects[a.arguments[0].number - 1]
        for a in t.arguments
    )


def _read_model(
    symbols: list[Any], sig: Signature, problem: Problem, name: str, stats: LearnStats
) -> LearnedDomain:
    preds = [Predicate(f"p{i}", a, False) for i, a in enumerate(sig.predicate_arities, start=1)]
    by = {s.name: [] for s in symbols}  # type: dict[str, list[Any]]
    for s in symbols:
        by[s.name].append(s)
    for s in by.get("static", []):
        p = s.arguments[0].number
        preds[p - 1] = Predicate(f"p{p}", preds[p - 1].arity, True)
    parts: dict[int, dict[str, list[Any]]] = {
        lab: {"pre": [], "pre_not": [], "add": [], "delete": [], "distinct": []}
        for lab in range(len(problem.labels))
    }
    for s in by.get("pre", []):
        lab, p, t, sign = s.arguments
        key = "pre" if sign.number == 1 else "pre_not"
        parts[lab.number][key].append((f"p{p.number}", _schema_args(t, problem.data[0].objects)))
    for kind, key in (("add", "add"), ("del", "delete")):
        for s in by.get(kind, []):
            lab, p, t = s.arguments
            parts[lab.number][key].append((f"p{p.number}", _term_args(t)))
    for s in by.get("neq", []):
        lab, i, j = s.arguments
        parts[lab.number]["distinct"].append((i.number, j.number))
    taken: set[str] = set()
    actions = []
    for lab, label in enumerate(problem.labels):
        d = parts[lab]
        actions.append(
            Schema(
                label=label,
                name=action_name(label, taken),
                arity=sig.action_arities[lab],
                pre=tuple(sorted(d["pre"], key=str)),
                pre_not=tuple(sorted(d["pre_not"], key=str)),
                add=tuple(sorted(d["add"])),
                delete=tuple(sorted(d["delete"])),
                distinct=tuple(sorted(d["distinct"])),
            )
        )
    instances = []
    for gi, gd in enumerate(problem.data):

        def atom(p: int, t: Any, objs: list[str] = gd.objects) -> str:
            return "(" + " ".join([f"p{p}", *(objs[i - 1] for i in _term_args(t))]) + ")"

        statics = sorted(
            atom(s.arguments[1].number, s.arguments[2])
            for s in by.get("sval", [])
            if s.arguments[0].number == gi + 1
        )
        vals: dict[str, list[str]] = {n: [] for n in gd.graph.nodes}
        for s in by.get("val", []):
            g, node = problem.node_of[s.arguments[0].number]
            if g == gi:
                vals[node].append(atom(s.arguments[1].number, s.arguments[2]))
        groundings: list[tuple[str, ...]] = [()] * gd.graph.num_edges
        for s in by.get("egb", []):
            g, k = problem.edge_of[s.arguments[0].number]
            if g == gi:
                groundings[k] = tuple(gd.objects[i - 1] for i in _term_args(s.arguments[1]))
        instances.append(
            Instance(
                objects=list(gd.objects),
                statics=statics,
                valuations={n: sorted(v) for n, v in vals.items()},
                groundings=groundings,
                root=gd.root,
            )
        )
    # Merged pairs -> groups of nodes, per graph (union-find on (graph, node)).
    parent: dict[tuple[int, str], tuple[int, str]] = {}

    def find(x: tuple[int, str]) -> tuple[int, str]:
        while parent.get(x, x) != x:
            x = parent[x]
        return x

    for s in by.get("merged", []):
        a, b = (problem.node_of[s.arguments[i].number] for i in (0, 1))
        parent[find(b)] = find(a)
    groups: list[dict[str, list[str]]] = [{} for _ in problem.data]
    for member in parent:
        (gi, node), first = member, find(member)[1]
        groups[gi].setdefault(first, [first])
        if node != first:
            groups[gi][first].append(node)
    if any(groups):
        stats.merged = [sorted(sorted(m) for m in g.values()) for g in groups]
    return LearnedDomain(name, preds, actions, instances, stats)


def _merge(graph: Graph, groups: list[list[str]], groundings: list[tuple[str, ...]]) -> Graph:
    """``graph`` with each group of nodes made one (its first), and edges that became the
    same transition (same ends, label and grounding) kept once."""
    rep = {n: group[0] for group in groups for n in group}
    out = Graph()
    for n in graph.nodes:
        if rep.get(n, n) == n:
            out.add_node(n)
    seen = set()
    for k, e in enumerate(graph.edges):
        key = (rep.get(e.source, e.source), rep.get(e.target, e.target), e.label, groundings[k])
        if key not in seen:
            seen.add(key)
            out.add_edge(key[0], key[1], e.label)
    return out


def induced_graph(learned: LearnedDomain, graph: int = 0, max_states: int = 100_000) -> Graph:
    """The graph the learned domain induces from instance ``graph``'s initial state, with
    edges labelled by the original labels."""
    from nsil.planning import state_graph

    g = state_graph(learned.domain_pddl, learned.problem_pddl(graph), max_states=max_states)
    label_of = {a.name: a.label for a in learned.actions}
    return Graph.from_edges(
        ((e.source, e.target, label_of[e.label]) for e in g.edges), nodes=g.nodes
    )


def induces(learned: LearnedDomain, graph: int, expected: Graph) -> bool:
    """Whether instance ``graph`` of ``learned`` induces a graph isomorphic to ``expected``
    (labels compared, attributes ignored)."""
    from nsil.isomorphism import isomorphic

    try:
        induced = induced_graph(learned, graph, max_states=max(10 * expected.num_nodes, 1000))
    except GraphError:
        return False  # far more states than expected
    return isomorphic(induced, expected)


def _pinned(learned: LearnedDomain, labels: list[str], objects: list[str]) -> str:
    """Constraints fixing the schemas to ``learned``'s (for :func:`fit_instance`);
    ``objects`` numbers the constants."""
    facts = []

    def tup(args: tuple[int | str, ...]) -> str:
        terms = [f"k({objects.index(a) + 1})" if isinstance(a, str) else str(a) for a in args]
        return "t" if not args else "t(" + ",".join(terms) + ")"

    for a in learned.actions:
        lab = labels.index(a.label)
        for p, x in a.pre:
            facts.append(f"given_pre({lab},{p[1:]},{tup(x)},1).")
        for p, x in a.pre_not:
            facts.append(f"given_pre({lab},{p[1:]},{tup(x)},0).")
        for p, x in a.add:
            facts.append(f"given_add({lab},{p[1:]},{tup(x)}).")
        for p, x in a.delete:
            facts.append(f"given_del({lab},{p[1:]},{tup(x)}).")
        for i, j in a.distinct:
            facts.append(f"given_neq({lab},{i},{j}).")
    for i, pred in enumerate(learned.predicates, start=1):
        if pred.static:
            facts.append(f"given_static({i}).")
    return "\n".join([*facts, PIN_RULES])


def fit_instance(
    learned: LearnedDomain,
    graph: Graph,
    entities: Sequence[str] | None = None,
    *,
    timeout: float = 600.0,
    threads: int = 1,
    hints: str | None = "entities",
) -> LearnedDomain:
    """An instance of ``learned``'s domain (schemas unchanged) whose induced graph is
    isomorphic to ``graph``: the check that a domain learned on a small graph generalises to
    a larger one. Returns a :class:`LearnedDomain` with that single instance (verified), its
    valuations with the fewest true atoms when that was proven within ``timeout``
    (``stats.fewest_atoms``); raises :class:`nsil.errors.DomainNotFound` if there is none
    (``proven``) or the time ran out first."""
    start = time.monotonic()
    _check_limits(timeout, threads)
    if not isinstance(learned, LearnedDomain):
        raise InputTypeError(f"learned must be a LearnedDomain, not {type(learned).__name__}")
    graph = _graphs(graph)[0]
    labels = [a.label for a in learned.actions]
    unknown = sorted({e.label for e in graph.edges} - set(labels))
    if unknown:
        raise GraphError(f"label {unknown[0]!r} has no learned action")
    data = _graph_data(
        [graph],
        _entity_lists(entities, 1),
        hints,
        constants=learned.constants if learned.constants else None,
    )
    problem = Problem(data, labels)
    sig = Signature(
        tuple(a.arity for a in learned.actions),
        tuple(p.arity for p in learned.predicates),
        constants=bool(learned.constants),
    )
    program = (
        _encoding() + "\n" + problem.facts(sig) + "\n" + _pinned(learned, labels, data[0].objects)
    )
    out = _solve(f"{program}\n{FEWEST_ATOMS}", threads, timeout, None)
    stats = LearnStats(signatures_tried=1, seconds=time.monotonic() - start)
    stats.log.append({"signature": sig.describe(labels), "outcome": out.status})
    if out.symbols is None:
        raise DomainNotFound(
            "the learned domain has no instance inducing this graph"
            if out.status == "unsat"
            else f"no instance found within {timeout} s",
            bounds={},
            proven=out.status == "unsat",
        )
    stats.fewest_atoms = out.status == "optimal"
    fitted = _read_model(out.symbols, sig, problem, learned.name, stats)
    fitted.predicates = list(learned.predicates)
    fitted.actions = list(learned.actions)
    stats.models = out.models
    if not induces(fitted, 0, graph):
        raise InternalError("the fitted instance does not induce the graph; please report this")
    return fitted


def _missing_count(symbols: list[Any], problem: Problem, graph: int) -> int:
    return sum(
        1
        for s in symbols
        if s.name == "missing" and problem.node_of[s.arguments[0].number][0] == graph
    )


def _predicted_extra(learned: LearnedDomain, graph: int, g: Graph) -> list[dict[str, Any]]:
    """The transitions of the induced graph that ``g`` lacks, from ``g``'s states; raises
    :class:`InternalError` if some edge of ``g`` is not a transition of the domain."""
    from nsil.planning import state_graph

    inst = learned.instances[graph]
    induced = state_graph(
        learned.domain_pddl, learned.problem_pddl(graph), max_states=max(100 * g.num_nodes, 10_000)
    )
    state = {frozenset(induced.node_attrs(n)["atoms"]): n for n in induced.nodes}
    state_of: dict[str, str] = {}
    for n in g.nodes:
        s = state.get(frozenset(inst.valuations[n]))
        if s is None:
            raise InternalError(f"node {n!r} of graph {graph} is not induced; please report this")
        state_of[n] = s
    node_of_state = {s: n for n, s in state_of.items()}
    label_of = {a.name: a.label for a in learned.actions}
    predicted: Counter[tuple[str, str, tuple[str, ...], str]] = Counter()
    for k, e in enumerate(induced.edges):
        if e.source in node_of_state:
            predicted[
                (e.source, label_of[e.label], tuple(induced.edge_attrs(k)["args"]), e.target)
            ] += 1
    for k, e in enumerate(g.edges):
        key = (state_of[e.source], e.label, inst.groundings[k], state_of[e.target])
        if predicted[key] == 0:
            raise InternalError(f"edge {k} of graph {graph} is not a transition of the domain")
        predicted[key] -= 1
    return [
        {
            "source": node_of_state[s],
            "label": lab,
            "args": list(args),
            "target": node_of_state.get(t),
        }
        for (s, lab, args, t), c in sorted(predicted.items())
        for _ in range(c)
    ]
