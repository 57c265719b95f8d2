#!/usr/bin/env bash
# Installs what the tests need and runs the whole test suite: lints, Rust tests, Python tests.
# This is the README's test command; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."

# The extension with its test-hooks feature (`_core._panic_for_test`, for the panic guard's
# tests); a released wheel is built without it.
MATURIN_PEP517_ARGS="--features test-hooks" python -m pip install --quiet ".[test]"
python -c "from nsil import _core; assert hasattr(_core, '_panic_for_test'), 'no test hooks'"
bash scripts/setup_rendering.sh  # snapshots: MuJoCo renders offscreen through EGL (Mesa)
bash scripts/setup_browser.sh    # the page's browser test: Debian's chromium and its driver
if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then
    export NSIL_REQUIRE_BROWSER=1  # installed: the browser test must run, not skip
fi

echo "== cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "== ruff"
ruff check python tests benches scripts
echo "== mypy (public Python API)"
mypy --strict python/nsil
echo "== cargo test"
cargo test --quiet
echo "== pytest"
# Run from the repository root against the installed wheel; the 15 slowest tests are listed
# (the default suite must stay under 15 minutes on 2 cores). The simulation tests are
# single-threaded, so two workers (pytest-xdist; NSIL_TEST_WORKERS to change) take about
# half the time; a file's tests stay on one worker, which builds its module fixtures once.
# Exit status 5 means pytest collected no tests, which here can only be a broken test
# setup: fail on it like any other.
status=0
python -m pytest -q --durations=15 -n "${NSIL_TEST_WORKERS:-2}" --dist loadfile || status=$?
if [ "$status" -eq 5 ]; then
    echo "pytest collected no tests: failing" >&2
fi
exit "$status"
