"""Where the benches find their peers: one lookup each, shared by every bench that runs one."""

from __future__ import annotations

import importlib.util
from pathlib import Path


def fast_downward_driver() -> Path | None:
    """Fast Downward's driver script (``fast-downward.py``) as PyPI's ``up-fast-downward``
    installs it, or None when that package is not installed (``pip install ".[bench]"``)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"
    return path if path.exists() else None
