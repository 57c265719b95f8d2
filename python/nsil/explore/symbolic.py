"""The graph an environment's own model of its moves gives, without simulating any: breadth
first from its initial configuration over :meth:`Env.skills` and :meth:`Env.expected`.

Exploration in the simulator finds the same graph when every demonstration succeeds; this
one is for evaluation (the true states of instances too big to explore, whose valuations
``fit_instance`` gives) and for tests. Nodes and edges carry what exploration gives them:
``init``, ``detected`` and the edges' ``entities``.
"""

from __future__ import annotations

from nsil.envs.base import Config, Env
from nsil.errors import NoResult
from nsil.graph import Graph


def model_graph(env: Env, max_nodes: int = 100_000) -> tuple[Graph, dict[Config, str]]:
    """The environment's state graph and each configuration's node."""
    first = env.initial_config()
    names = {first: "s0"}
    g = Graph(attrs={"env": env.name})
    g.add_node("s0", init=True, detected=[list(a) for a in first.sorted()])
    frontier = [first]
    while frontier:
        config = frontier.pop(0)
        for skill in env.skills(config):
            after = env.expected(config, skill)
            if after not in names:
                if len(names) >= max_nodes:
                    raise NoResult(f"more than {max_nodes} states")
                names[after] = f"s{len(names)}"
                g.add_node(names[after], init=False, detected=[list(a) for a in after.sorted()])
                frontier.append(after)
            g.add_edge(names[config], names[after], skill.label, entities=list(skill.entities))
    return g, names
