"""Building the transition graph (the paper's Build_Graph).

:func:`explore` starts from the environment's initial configuration and, breadth first,
runs every scripted skill the demonstrator can perform from each reached state; the end
snapshot of each demonstration is matched against the known states (a new state becomes a
new node). :func:`graph_from_dataset` does the same for recorded demonstrations, matching
their start and end snapshots. Either way the graph's edges carry the skill label, the
entities the demonstration manipulated (the learner's hints) and, with a dataset, the
episode; nodes carry which one is initial and, for evaluation only, the detector's reading.

:func:`finish` then minimises with the matched states as the initial partition: it merges
repeated transitions but never states the matcher told apart (with one label every Hanoi
state is bisimilar to every other, so an unpartitioned minimisation would collapse the graph).
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.datasets import Dataset
from nsil.demos import Noise, demonstrate
from nsil.envs.base import Config, Env
from nsil.errors import NoResult
from nsil.explore.matchers import Matcher, Snapshot
from nsil.graph import Graph
from nsil.outputs import Outputs, check_folder, staging

Progress = Callable[[dict[str, Any]], None]


@dataclass
class Exploration:
    """The explored graph with what it cost."""

    graph: Graph
    snapshots: list[Snapshot]
    demos: int = 0
    failures: list[str] = field(default_factory=list)
    """Skills that failed every try (``"s3: MOVE(disk1, peg1, peg2)"``)."""
    seconds: float = 0.0
    steps: int = 0
    states: list[NDArray[Any]] = field(default_factory=list)
    """The simulator state each node was first reached in (``Env.restore`` goes back)."""


def _add_node(g: Graph, snaps: list[Snapshot], snap: Snapshot, init: bool = False) -> str:
    node = f"s{len(snaps)}"
    snaps.append(snap)
    detected = [list(a) for a in snap.config.sorted()] if snap.config else []
    g.add_node(node, init=init, detected=detected)
    return node


def explore(
    env: Env,
    matcher: Matcher,
    *,
    noise: Noise | None = None,
    seed: int = 0,
    retries: int = 3,
    max_nodes: int = 10_000,
    dataset: Dataset | None = None,
    progress: Progress | None = None,
) -> Exploration:
    """Explores ``env`` breadth first from :meth:`Env.initial_config`. Each demonstration
    starts from the saved simulator state of the node it leaves, so the scene is exactly
    as the demonstration that first reached it left it. A demonstration that misses its
    intended configuration is repeated with another seed, up to ``retries`` times."""
    noise = noise if noise is not None else Noise()
    t0 = time.monotonic()
    env.rng = np.random.default_rng(seed)
    env.reset(env.initial_config())
    g = Graph(attrs={"env": env.name, "matcher": type(matcher).__name__})
    snaps: list[Snapshot] = []
    states = [env.state()]
    _add_node(g, snaps, Snapshot(env.snapshot(), env.detect()), init=True)
    out = Exploration(g, snaps, states=states)
    frontier = [0]
    run = 0
    while frontier:
        i = frontier.pop(0)
        config = snaps[i].config
        assert config is not None
        for skill in env.skills(config):
            demo = None
            for _ in range(retries):
                run += 1
                demo = demonstrate(
                    env, skill, seed=seed * 1_000_003 + run, noise=noise, state=states[i]
                )
                out.demos += 1
                out.steps += demo.steps
                if demo.success:
                    break
            assert demo is not None
            if not demo.success:
                out.failures.append(f"s{i}: {skill}")
                continue
            episode = dataset.append(demo) if dataset is not None else None
            snap = Snapshot(demo.end_png, demo.end)
            j = matcher.find(snap, snaps)
            if j is None:
                if len(snaps) >= max_nodes:
                    raise NoResult(f"more than {max_nodes} states: stopping the exploration")
                node = _add_node(g, snaps, snap)
                states.append(demo.end_state)
                frontier.append(len(snaps) - 1)
            else:
                node = f"s{j}"
            attrs: dict[str, Any] = {"entities": list(skill.entities)}
            if episode is not None:
                attrs["episode"] = episode
            g.add_edge(f"s{i}", node, skill.label, **attrs)
            if progress:
                progress(
                    {
                        "event": "edge",
                        "nodes": g.num_nodes,
                        "edges": g.num_edges,
                        "frontier": len(frontier),
                        "demos": out.demos,
                    }
                )
    out.seconds = time.monotonic() - t0
    return out


def graph_from_dataset(
    dataset: Dataset, matcher: Matcher, *, successful_only: bool = True
) -> Exploration:
    """The graph of recorded demonstrations: start and end snapshots matched into states,
    one edge per episode (the first episode's start is the initial node)."""
    g = Graph(attrs={"env": dataset.env, "matcher": type(matcher).__name__})
    snaps: list[Snapshot] = []
    out = Exploration(g, snaps)
    for ep in dataset:
        if successful_only and not ep["success"]:
            continue
        ends = []
        for which in ("start", "end"):
            snap = Snapshot(ep[f"{which}_png"], Config.of(ep[which]))
            j = matcher.find(snap, snaps)
            ends.append(f"s{j}" if j is not None else _add_node(g, snaps, snap, init=not snaps))
        g.add_edge(ends[0], ends[1], ep["label"], entities=list(ep["entities"]), episode=ep["name"])
        out.demos += 1
        out.steps += int(ep["steps"])
    return out


def save_snapshots(
    ex: Exploration,
    folder: str | os.PathLike[str],
    relative_to: Path,
    *,
    outputs: Outputs | None = None,
) -> None:
    """Writes each node's snapshot as ``folder/<node>.png`` and records its path, relative
    to ``relative_to`` (the graph file's folder), as the node's ``snapshot`` attribute: the
    pictures a person or the executor's matcher compares against.

    ``folder`` must be new, empty or an earlier snapshot folder (:func:`check_snapshots`);
    pictures of nodes an earlier, bigger graph had are deleted. With ``outputs`` the
    pictures are staged there for the caller to commit; otherwise they are written at once,
    all or none."""
    out = check_snapshots(folder)
    with staging(outputs) as files:
        for i, snap in enumerate(ex.snapshots):
            node = f"s{i}"
            path = out / f"{node}.png"
            files.put(path, snap.png)
            attrs = ex.graph.node_attrs(node)  # set_node_attrs replaces: keep init, detected
            ex.graph.set_node_attrs(node, **attrs, snapshot=os.path.relpath(path, relative_to))
        files.remove_stale(out, _SNAPSHOT.pattern)


_SNAPSHOT = re.compile(r"s\d+\.png")


def check_snapshots(folder: str | os.PathLike[str]) -> Path:
    """``folder`` as a place for node pictures: absent, empty, or holding only pictures
    named as :func:`save_snapshots` names them. Raises :class:`nsil.errors.OutputError`
    otherwise, before anything is written."""
    return check_folder(
        folder,
        lambda p: all(_SNAPSHOT.fullmatch(f.name) for f in p.iterdir()),
        "snapshot folder (s0.png, s1.png, ...)",
    )


def finish(graph: Graph) -> Graph:
    """Minimises with every matched state its own class: repeated transitions (the same
    skill between the same two states) become one edge."""
    from nsil.bisimulation import minimise

    return minimise(graph, initial={n: n for n in graph.nodes}).graph


__all__ = [
    "Exploration",
    "check_snapshots",
    "explore",
    "finish",
    "graph_from_dataset",
    "save_snapshots",
]
