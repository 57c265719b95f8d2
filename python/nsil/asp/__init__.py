"""Learning the planning domain from state graphs with clingo (the paper's step 3).

``learn_domain`` finds the simplest STRIPS domain (predicates, action schemas) and one
instance per graph whose induced state graph is isomorphic to the graph; every answer is
verified by grounding its PDDL with the Rust planner. Importing this package does not import
clingo; solving does.
"""

from nsil.asp.learner import fit_instance, induced_graph, induces, learn_domain
from nsil.asp.model import Instance, LearnedDomain, LearnStats, Predicate, Schema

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
