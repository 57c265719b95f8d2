"""The learner's hard limits, apart so that the CLI can name them without loading it."""

MAX_PREDICATES = 16
"""The most predicates a signature may have: beyond it the signatures alone do not fit in
memory, and no reference domain needs more than four."""

MAX_THREADS = 64
"""clingo's limit on solving threads."""
