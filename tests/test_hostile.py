"""Hostile inputs (issue 16): a fast subset of the cases of ``scripts/hostile_inputs.py``
(planning, graphs, learning tiny graphs, the Python API; no robosuite or torch), one test
per case, each run in a subprocess in a fresh folder with sentinel files and checked the
same way as by the script: no traceback or panic text, the right exit status or exception
class, no data loss, no partial output. The few time-limit and Ctrl-C cases here check
generous bounds (10 s over the limit); the script measures the 1 s the issue asks for."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hostile.case import Case
from hostile.cases import all_cases
from hostile.fixtures import build_light, names
from hostile.runner import Settings, run_case

TESTED = (
    # planning
    "plan-control", "plan-domain-missing", "plan-domain-non-utf8", "plan-problem-non-utf8",
    "plan-bad-domain-empty", "plan-bad-domain-cut-short", "plan-bad-domain-nul-byte",
    "plan-bad-domain-deep-nesting", "plan-bad-problem-deep-goal",
    "plan-bad-problem-variable-in-goal", "plan-variable-in-init-is-not-goal", "plan-unsolvable",
    "plan-timeout-nan", "plan-timeout-minus1", "plan-timeout-1e300", "plan-timeout-inf",
    "plan-path-paren", "plan-path-leading-paren", "plan-o-symlink", "plan-o-fifo",
    "plan-o-dev-null", "plan-o-folder", "plan-o-existing-unsolvable",
    "plan-o-existing-bad-domain", "plan-o-existing-replaced",
    # validate
    "validate-control", "validate-a-then-garbage", "validate-step-then-garbage",
    "validate-second-on-line-inapplicable", "validate-nested", "validate-one-line",
    "validate-empty-plan", "validate-plan-non-utf8", "validate-plan-path-paren",
    "validate-domain-path-paren",
    # graphs
    "graph-info-not-json", "graph-info-non-utf8", "graph-info-deep-nesting",
    "graph-info-truncated", "graph-info-edge-unknown-node", "graph-info-folder",
    "minimise-control", "minimise-initial-unknown", "minimise-dot-bad-keeps-o",
    "minimise-classes-folder-keeps-o", "minimise-bad-initial-keeps-o", "minimise-o-symlink",
    "minimise-o-dev-null", "dot-o-folder", "dot-o-fifo", "iso-control", "iso-not-isomorphic",
    "iso-timeout-nan", "iso-timeout-1e300",
    # learning tiny graphs
    "learn-control", "learn-no-edges", "learn-threads-0", "learn-threads-65",
    "learn-timeout-nan", "learn-max-merged-minus1", "learn-max-predicates-1000000000",
    "learn-entities-empty", "learn-hint-string", "learn-o-existing-file",
    "learn-o-foreign-folder", "learn-o-dot", "learn-stale-problem", "learn-fails-keeps-existing",
    "learn-verify-bad-graph",
    # time limits and Ctrl-C, with generous bounds
    "plan-nine12-timeout-1", "learn-timeout-1", "plan-ctrl-c", "api-plan-ctrl-c",
    # the Python API
    "api-plan-timeout-nan", "api-plan-timeout-1e300", "api-plan-timeout-str-1",
    "api-state-graph-max-states-2pow70", "api-plan-non-utf8", "api-plan-path-paren",
    "api-validate-garbage", "api-validate-ints", "api-validate-control",
    "api-minimise-initial-nope", "api-add-node-int", "api-add-node-object-attr",
    "api-from-edges-pairs", "api-minimise-str", "api-isomorphism-timeout-nan",
    "api-edge-attrs-huge", "api-learn-entities-string", "api-learn-threads-65",
    "api-learned-json-not-json", "api-learned-json-missing-actions",
    "api-dataset-here-foreign-folder",
)
"""The cases run here: a spread over the commands and classes that takes well under a minute
(each names a case of ``tests/hostile/cases.py``; a renamed case fails the collection)."""

_BY_NAME = {c.name: c for c in all_cases()}
CASES = [_BY_NAME[name] for name in TESTED]
assert not any(c.heavy for c in CASES)


@pytest.fixture(scope="module")
def settings(tmp_path_factory: pytest.TempPathFactory) -> Settings:
    fixtures = tmp_path_factory.mktemp("hostile-fixtures")
    build_light(fixtures)
    work = tmp_path_factory.mktemp("hostile-cases")
    return Settings(fixtures=fixtures, names=names(fixtures), startup=0.0, slack=10.0,
                    interrupt_slack=10.0, tmp=work)  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[f"{c.cls}/{c.name}" for c in CASES])
def test_hostile_input(case: Case, settings: Settings) -> None:
    result = run_case(case, settings)
    details = "\n".join(result.head(6))
    assert result.passed, f"{case.command()}\n" + "\n".join(result.reasons) + "\n" + details
