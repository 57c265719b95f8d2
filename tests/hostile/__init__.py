"""The hostile-input harness of issue 16: case definitions, their input files and the runner
that checks each case in a subprocess (``scripts/hostile_inputs.py`` runs them all,
``tests/test_hostile.py`` a fast subset)."""
