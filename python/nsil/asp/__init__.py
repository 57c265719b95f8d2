"""Learning the planning domain from state graphs with clingo (the paper's step 3).

``learn_domain`` finds the simplest STRIPS domain (predicates, action schemas) and one
instance per graph whose induced state graph is isomorphic to the graph; every answer is
verified by grounding its PDDL with the Rust planner. Importing this package does not import
clingo; solving does.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nsil.asp.learner import fit_instance, induced_graph, induces, learn_domain
    from nsil.asp.model import Instance, LearnedDomain, LearnStats, Predicate, Schema

_FROM = {
    "fit_instance": "learner",
    "induced_graph": "learner",
    "induces": "learner",
    "learn_domain": "learner",
    "Instance": "model",
    "LearnStats": "model",
    "LearnedDomain": "model",
    "Predicate": "model",
    "Schema": "model",
}
"""Each name's module, imported on first use (the learner's take a third of a second)."""


def __getattr__(name: str) -> Any:
    if name in _FROM:
        import importlib

        return getattr(importlib.import_module(f"nsil.asp.{_FROM[name]}"), name)
    raise AttributeError(f"module 'nsil.asp' has no attribute {name!r}")

__all__ = [
    "Instance",
    "LearnStats",
    "LearnedDomain",
    "Predicate",
    "Schema",
    "fit_instance",
    "induced_graph",
    "induces",
    "learn_domain",
]
