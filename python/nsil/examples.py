"""Example graphs: Towers of Hanoi state graphs and simulated demonstration sessions.

These are small, exact graphs for demos, tests and benchmarks. Node ids of :func:`hanoi_graph`
spell the peg of each disk, smallest disk first (``"aab"``: disks 1 and 2 on peg a, disk 3 on
peg b).
"""

from __future__ import annotations

import itertools
import random
import string

from nsil.graph import Graph

__all__ = ["hanoi_graph", "hanoi_moves", "hanoi_sessions", "move_entities"]


def hanoi_moves(disks: int, pegs: int) -> list[tuple[str, str]]:
    """Every legal Towers of Hanoi move as (state, successor) pairs."""
    if not 1 <= pegs <= 26 or disks < 1:
        raise ValueError("need at least one disk and 1 to 26 pegs")
    names = string.ascii_lowercase[:pegs]
    moves = []
    for state in itertools.product(names, repeat=disks):
        # The top disk of a peg is the smallest disk on it.
        top = {p: next((d for d in range(disks) if state[d] == p), None) for p in names}
        for src, d in top.items():
            if d is None:
                continue
            for dst in names:
                above = top[dst]
                if dst != src and (above is None or above > d):
                    nxt = (*state[:d], dst, *state[d + 1 :])
                    moves.append(("".join(state), "".join(nxt)))
    return moves


def move_entities(state: str, successor: str) -> list[str]:
    """What a Hanoi move manipulated, as the demonstrator records it: the disk, what it sat
    on, and what it was put on (``disk1`` is the smallest; pegs are ``peg1``, ``peg2``, ...)."""
    d = next(i for i, (a, b) in enumerate(zip(state, successor, strict=True)) if a != b)

    def support(peg: str, above: int) -> str:
        under = next((e for e in range(above, len(state)) if state[e] == peg), None)
        return f"disk{under + 1}" if under is not None else f"peg{ord(peg) - ord('a') + 1}"

    return [f"disk{d + 1}", support(state[d], d + 1), support(successor[d], 0)]


def hanoi_graph(disks: int = 3, pegs: int = 3) -> Graph:
    """The state graph of Towers of Hanoi: ``pegs ** disks`` nodes, one ``MOVE`` edge per
    legal move (27 nodes and 78 edges for 3 disks on 3 pegs)."""
    g = Graph(attrs={"name": f"hanoi-{disks}x{pegs}"})
    for state in itertools.product(string.ascii_lowercase[:pegs], repeat=disks):
        g.add_node("".join(state))
    for s, t in hanoi_moves(disks, pegs):
        g.add_edge(s, t, "MOVE")
    return g


def hanoi_sessions(
    disks: int = 3, pegs: int = 3, sessions: int = 2, crossing: float = 0.15, seed: int = 0
) -> Graph:
    """Hanoi explored in several demonstration sessions whose snapshots were matched within
    each session but never across sessions: every state appears once per session.

    Each move is recorded in one session; a fraction ``crossing`` of them ends in another
    session's copy of the successor (the end picture was matched there). The start state (all
    disks on the first peg) and the goal (all on the last) carry ``role`` attributes, as a
    person marks them when posing the task. Minimising with ``initial="role"`` recovers the
    Hanoi state graph. Each edge records the ``entities`` its move manipulated
    (:func:`move_entities`), which the domain learner uses as hints.
    """
    rng = random.Random(seed)
    start, goal = "a" * disks, string.ascii_lowercase[pegs - 1] * disks
    g = Graph(attrs={"name": f"hanoi-{disks}x{pegs}-{sessions}-sessions"})
    states = ["".join(s) for s in itertools.product(string.ascii_lowercase[:pegs], repeat=disks)]
    for k in range(sessions):
        for s in states:
            attrs: dict[str, str] = {"snapshot": f"session{k}/{s}.png"}
            if s in (start, goal):
                attrs["role"] = "start" if s == start else "goal"
            g.add_node(f"{k}:{s}", **attrs)
    for k in range(sessions):
        for s, t in hanoi_moves(disks, pegs):
            end = rng.randrange(sessions) if rng.random() < crossing else k
            g.add_edge(
                f"{k}:{s}", f"{end}:{t}", "MOVE", session=k, entities=move_entities(s, t)
            )
    return g
