"""The Rust/Python boundary: panics become InternalError; imports stay light."""

from __future__ import annotations

import subprocess
import sys

import pytest

from nsil import _core
from nsil.errors import InternalError, NsilError

needs_hooks = pytest.mark.skipif(
    not hasattr(_core, "_panic_for_test"),
    reason="the extension was built without its test-hooks feature (scripts/test.sh builds "
    "with it, and checks that it did)",
)


@needs_hooks
def test_rust_panic_becomes_internal_error() -> None:
    with pytest.raises(InternalError, match="deliberate panic") as info:
        _core._panic_for_test()
    assert isinstance(info.value, NsilError)


def test_import_nsil_does_not_load_heavy_dependencies() -> None:
    code = (
        "import sys, nsil, nsil.cli, nsil.examples\n"
        "heavy = [m for m in ('torch', 'robosuite', 'mujoco', 'clingo', 'zarr', 'numpy',"
        " 'fastapi', 'uvicorn', 'ray') if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_version_is_exposed() -> None:
    import nsil

    assert nsil.__version__ == _core.__version__
    assert nsil.__version__.count(".") == 2
