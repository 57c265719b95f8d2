"""Plan and act (the paper's step 9): learned domain, learned skills, the scene.

- :class:`Executor` (:mod:`~nsil.execution.graph_executor`): tasks between states of the
  explored graph the domain was learned from, told apart by a matcher.
- :class:`GroundedExecutor` (:mod:`~nsil.execution.grounded_executor`): tasks posed from
  scenes with any number of objects, states grounded as atoms (zero-shot on larger scenes).
- :func:`solve` (:mod:`~nsil.execution.solving`): ``nsil solve``'s API over the latter.
- The loop both share, plan, act, check, replan: :mod:`~nsil.execution.replanning`; one
  operator's skill acted: :mod:`~nsil.execution.operators`.

Torch is imported only once a skill's policy runs.
"""

from nsil.execution.graph_executor import Executor
from nsil.execution.grounded_executor import GroundedExecutor
from nsil.execution.operators import OperatorRun
from nsil.execution.replanning import Episode, OnMiss, Replanner
from nsil.execution.solving import Solved, SolveResult, solve

__all__ = [
    "Episode",
    "Executor",
    "GroundedExecutor",
    "OnMiss",
    "OperatorRun",
    "Replanner",
    "SolveResult",
    "Solved",
    "solve",
]
