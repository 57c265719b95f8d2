"""nsil: neuro-symbolic imitation learning.

From a few robot skill demonstrations nsil builds a graph of high-level states, learns a
symbolic planning domain (PDDL) from it and neural controllers for its operators, and solves
long-horizon tasks by planning and acting.

This top-level module stays light: it loads the Rust core, the graph API and the planner. Heavy
dependencies (torch, robosuite, clingo) are imported by the submodules that use them, and the
domain learner when first named (``nsil.learn_domain``).
"""

from typing import TYPE_CHECKING, Any

from nsil import errors
from nsil._core import __version__
from nsil.bisimulation import Minimised, bisimilar, is_minimal, minimise
from nsil.graph import Edge, Graph
from nsil.isomorphism import isomorphic, isomorphism
from nsil.planning import Action, Plan, plan, state_graph, validate

if TYPE_CHECKING:
    from nsil.asp import LearnedDomain, fit_instance, learn_domain

_LAZY = {"LearnedDomain", "fit_instance", "learn_domain"}
"""Names from :mod:`nsil.asp`, loaded on first use: the learner's modules take a third of a
second to import, which every ``nsil plan`` would otherwise pay."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from nsil import asp

        return getattr(asp, name)
    raise AttributeError(f"module 'nsil' has no attribute {name!r}")

__all__ = [
    "Action",
    "Edge",
    "Graph",
    "LearnedDomain",
    "Minimised",
    "Plan",
    "__version__",
    "bisimilar",
    "errors",
    "fit_instance",
    "is_minimal",
    "isomorphic",
    "isomorphism",
    "learn_domain",
    "minimise",
    "plan",
    "state_graph",
    "validate",
]
