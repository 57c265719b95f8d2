"""Hand-written reference PDDL for the paper's domains and two classical ones.

Each function returns ``(domain, problem)`` PDDL text for one instance. The domains say what
the learner should rediscover (up to renaming) and what the simulated environments' state
graphs should look like: ``nsil.state_graph(*reference.hanoi(3, 3))`` is the 27-state graph
that exploring the Hanoi environment must reproduce. Action names are the skill labels
(``MOVE``, ``TURNON``, ...); object names are the environments' entity names.

Choices the paper leaves open, made so that each graph has no self-loops (an explorer never
records a skill that changes nothing): moves need distinct source and target, and the
kitchen's WAIT needs bread that is not cooked yet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from nsil.graph import Graph

__all__ = [
    "anonymous_graph",
    "blocksworld",
    "forklift",
    "gripper",
    "hanoi",
    "kitchen",
    "nut_assembly",
    "nut_stacks",
    "stack",
]

_HANOI = """\
(define (domain hanoi)
  (:requirements :strips :negative-preconditions)
  (:predicates (clear ?x) (on ?x ?y) (smaller ?x ?y) (disk ?x))
  ; Move disk ?d from ?from (a disk or a peg) onto ?to.
  (:action MOVE
    :parameters (?d ?from ?to)
    :precondition (and (disk ?d) (clear ?d) (on ?d ?from) (clear ?to) (smaller ?d ?to))
    :effect (and (on ?d ?to) (clear ?from) (not (on ?d ?from)) (not (clear ?to)))))
"""


def hanoi(disks: int = 3, pegs: int = 3) -> tuple[str, str]:
    """Towers of Hanoi: ``disk1`` (smallest) .. ``diskN`` stacked on ``peg1``; goal: the
    tower on the last peg."""
    if disks < 1 or pegs < 2:
        raise ValueError(f"need at least 1 disk and 2 pegs, not {disks} x {pegs}")
    ds = [f"disk{i}" for i in range(1, disks + 1)]
    ps = [f"peg{i}" for i in range(1, pegs + 1)]
    init = [f"(disk {d})" for d in ds]
    for i, d in enumerate(ds):
        init += [f"(smaller {d} {x})" for x in ds[i + 1 :] + ps]
    below = [*ds[1:], ps[0]]
    init += [f"(on {d} {b})" for d, b in zip(ds, below, strict=True)]
    init += ["(clear disk1)"] + [f"(clear {p})" for p in ps[1:]]
    goal_below = [*ds[1:], ps[-1]]
    goal = [f"(on {d} {b})" for d, b in zip(ds, goal_below, strict=True)]
    return _HANOI, _problem("hanoi", f"hanoi-{disks}x{pegs}", ds + ps, init, goal)


_STACK = """\
(define (domain stack)
  (:requirements :strips :negative-preconditions)
  (:predicates (clear ?x) (on ?x ?y) (cube ?x))
  ; Stack the clear cube ?c, standing on ?from (a cube or the table), on the clear cube ?to.
  (:action MOVE
    :parameters (?c ?from ?to)
    :precondition (and (cube ?c) (cube ?to) (clear ?c) (on ?c ?from) (clear ?to)
                       (not (= ?c ?to)))
    :effect (and (on ?c ?to) (clear ?from) (not (on ?c ?from)) (not (clear ?to)))))
"""


def stack(cubes: int = 3) -> tuple[str, str]:
    """Stacking (the stack environment's skill): ``cube1`` .. ``cubeN`` on the table; a
    move puts a clear cube on another clear cube. Goal: ``cube1`` on ``cube2``."""
    if cubes < 2:
        raise ValueError(f"need at least 2 cubes, not {cubes}")
    cs = [f"cube{i}" for i in range(1, cubes + 1)]
    init = [f"(cube {c})" for c in cs] + [f"(on {c} table)" for c in cs]
    init += [f"(clear {c})" for c in cs]
    return _STACK, _problem("stack", f"stack-{cubes}", [*cs, "table"], init, ["(on cube1 cube2)"])


_FORKLIFT = """\
(define (domain forklift)
  (:requirements :strips :typing)
  (:types pallet location)
  (:predicates (free-location ?l - location) (forklift-at ?l - location)
               (loaded ?p - pallet) (free-forklift) (at ?p - pallet ?l - location))
  ; Drive from ?from to the free location ?to.
  (:action MOVE
    :parameters (?to - location ?from - location)
    :precondition (and (free-location ?to) (forklift-at ?from))
    :effect (and (not (free-location ?to)) (not (forklift-at ?from))
                 (forklift-at ?to) (free-location ?from)))
  (:action UNLOAD
    :parameters (?p - pallet ?l - location)
    :precondition (and (forklift-at ?l) (loaded ?p))
    :effect (and (not (loaded ?p)) (free-forklift) (at ?p ?l)))
  (:action LOAD
    :parameters (?p - pallet ?l - location)
    :precondition (and (free-forklift) (forklift-at ?l) (at ?p ?l))
    :effect (and (not (free-forklift)) (not (at ?p ?l)) (loaded ?p))))
"""


def forklift(pallets: int = 2, locations: int = 2) -> tuple[str, str]:
    """Forklift pallet storage: pallet ``i`` starts at location ``i`` (modulo the count), the
    forklift empty at ``location1``; goal: every pallet at the last location (with one
    location: every pallet loaded, the Loading/Unloading task)."""
    if pallets < 1 or locations < 1:
        raise ValueError(f"need at least 1 pallet and 2 locations, not {pallets} x {locations}")
    ps = [f"pallet{i}" for i in range(1, pallets + 1)]
    ls = [f"location{i}" for i in range(1, locations + 1)]
    init = ["(forklift-at location1)", "(free-forklift)"]
    init += [f"(free-location {x})" for x in ls[1:]]
    init += [f"(at {p} {ls[i % locations]})" for i, p in enumerate(ps)]
    goal = [f"(at {p} {ls[-1]})" for p in ps] if locations > 1 else [f"(loaded {ps[0]})"]
    objects = [f"{p} - pallet" for p in ps] + [f"{x} - location" for x in ls]
    return _FORKLIFT, _problem("forklift", f"forklift-{pallets}x{locations}", objects, init, goal)


_NUTS = """\
(define (domain nut-assembly)
  (:requirements :strips :typing :equality)
  (:types nut peg)
  (:predicates (on ?n - nut ?p - peg))
  (:action MOVE
    :parameters (?from - peg ?n - nut ?to - peg)
    :precondition (and (on ?n ?from) (not (= ?from ?to)))
    :effect (and (not (on ?n ?from)) (on ?n ?to))))
"""


def nut_assembly(nuts: int = 2, pegs: int = 2) -> tuple[str, str]:
    """Nut assembly: every nut starts on ``peg1``; goal: nut ``i`` on peg ``i``."""
    if nuts < 1 or pegs < 2:
        raise ValueError(f"need at least 1 nut and 2 pegs, not {nuts} x {pegs}")
    ns = [f"nut{i}" for i in range(1, nuts + 1)]
    ps = [f"peg{i}" for i in range(1, pegs + 1)]
    init = [f"(on {n} peg1)" for n in ns]
    goal = [f"(on {n} {ps[i % pegs]})" for i, n in enumerate(ns)]
    objects = [f"{n} - nut" for n in ns] + [f"{p} - peg" for p in ps]
    return _NUTS, _problem("nut-assembly", f"nuts-{nuts}x{pegs}", objects, init, goal)


_NUT_STACKS = """\
(define (domain nut-stacks)
  (:requirements :strips :negative-preconditions :equality)
  (:predicates (clear ?x) (on ?x ?y) (nut ?x))
  ; Take the top nut ?n off its support ?from (a peg or a nut) and drop it over the top ?to
  ; of another peg's stack.
  (:action MOVE
    :parameters (?n ?from ?to)
    :precondition (and (nut ?n) (clear ?n) (on ?n ?from) (clear ?to) (not (= ?n ?to)))
    :effect (and (on ?n ?to) (clear ?from) (not (on ?n ?from)) (not (clear ?to)))))
"""


def nut_stacks(nuts: int = 2, pegs: int = 2) -> tuple[str, str]:
    """Nut assembly as the simulated pegs behave: nuts on one peg stack, and only the top
    one comes off (the nut-assembly environment's state graph). All nuts start on
    ``peg1``, ``nut1`` on top; goal: the stack on the last peg."""
    if nuts < 1 or pegs < 2:
        raise ValueError(f"need at least 1 nut and 2 pegs, not {nuts} x {pegs}")
    ns = [f"nut{i}" for i in range(1, nuts + 1)]
    ps = [f"peg{i}" for i in range(1, pegs + 1)]
    init = [f"(nut {n})" for n in ns]
    init += [f"(on {n} {b})" for n, b in zip(ns, [*ns[1:], ps[0]], strict=True)]
    init += ["(clear nut1)"] + [f"(clear {p})" for p in ps[1:]]
    goal = [f"(on {n} {b})" for n, b in zip(ns, [*ns[1:], ps[-1]], strict=True)]
    return _NUT_STACKS, _problem("nut-stacks", f"nuts-{nuts}x{pegs}", ns + ps, init, goal)


_KITCHEN = """\
(define (domain kitchen)
  (:requirements :strips :negative-preconditions :equality)
  (:constants pot stove)
  (:predicates (on ?x ?y) (holds ?place ?x) (stove-on) (cooked ?x))
  ; Move ?x from ?from to ?to, a place that can hold it.
  (:action MOVE
    :parameters (?from ?x ?to)
    :precondition (and (on ?x ?from) (holds ?to ?x) (not (= ?from ?to)))
    :effect (and (not (on ?x ?from)) (on ?x ?to)))
  (:action TURNON
    :parameters ()
    :precondition (not (stove-on))
    :effect (stove-on))
  (:action TURNOFF
    :parameters ()
    :precondition (stove-on)
    :effect (not (stove-on)))
  ; Food in the pot on the lit stove becomes cooked after a while.
  (:action WAIT
    :parameters (?x)
    :precondition (and (stove-on) (on pot stove) (on ?x pot) (not (cooked ?x)))
    :effect (cooked ?x)))
"""


def kitchen(bread_places: int = 0, pot_places: int = 0) -> tuple[str, str]:
    """The kitchen: bread on the table, pot on the table, stove off; goal: cooked bread in
    the serving area. The bread goes between table, pot and serving area, the pot between
    table and stove (the paper's 24 states). ``bread_places`` and ``pot_places`` add
    places (``shelf1``, ... and ``hob1``, ...) that hold only the bread or only the pot:
    bigger graphs of the same domain, ``4 (3 + bread_places) (2 + pot_places)`` states,
    for the learner's scaling (1 and 2: 64 states; 2 and 8: 200)."""
    if bread_places < 0 or pot_places < 0:
        raise ValueError(f"places are counted from 0, not {bread_places} and {pot_places}")
    shelves = [f"shelf{k}" for k in range(1, bread_places + 1)]
    hobs = [f"hob{k}" for k in range(1, pot_places + 1)]
    objects = ["bread", "serving-area", "table", *shelves, *hobs]
    init = ["(on bread table)", "(on pot table)"]
    init += [f"(holds {p} bread)" for p in ("table", "pot", "serving-area", *shelves)]
    init += [f"(holds {p} pot)" for p in ("table", "stove", *hobs)]
    goal = ["(cooked bread)", "(on bread serving-area)"]
    return _KITCHEN, _problem("kitchen", "kitchen", objects, init, goal)


def blocksworld(blocks: int = 3, seed: int = 0) -> tuple[str, str]:
    """Blocksworld with 4 operators (pick-up, put-down, stack, unstack), random towers."""
    from nsil import _core

    return _core.benchmark_task("blocksworld", blocks, seed)


def gripper(balls: int = 2) -> tuple[str, str]:
    """Gripper: a robot with two grippers carries balls between two rooms."""
    from nsil import _core

    return _core.benchmark_task("gripper", balls)


def anonymous_graph(task: tuple[str, str], *, hints: bool = True) -> Graph:
    """The state graph of ``task`` as the learner would get it from an explorer: nodes
    without their atoms (only which one is initial), edges labelled by the skill (the action
    name in upper case) and, with ``hints``, the entities the transition manipulated
    (attribute ``entities``, in parameter order)."""
    from nsil.graph import Graph
    from nsil.planning import state_graph

    g = state_graph(*task)
    out = Graph()
    for n in g.nodes:
        out.add_node(n, init=g.node_attrs(n)["init"])
    for k, e in enumerate(g.edges):
        extra = {"entities": g.edge_attrs(k)["args"]} if hints else {}
        out.add_edge(e.source, e.target, e.label.upper(), **extra)
    return out


def _problem(domain: str, name: str, objects: list[str], init: list[str], goal: list[str]) -> str:
    return (
        f"(define (problem {name}) (:domain {domain})\n"
        f"  (:objects {' '.join(objects)})\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(goal)})))\n"
    )
