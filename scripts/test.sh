#!/usr/bin/env bash
# Lint, format check, the import-layers contract and the test suite (slow checks included, in their reduced form;
# TENNIS2D_FULL=1 runs them in full), spread over every core by pytest-xdist. Extra arguments go
# to pytest after `-n auto`, so `-n 0` runs it in one process.
source "$(dirname "$0")/_venv.sh"
ruff check src tests scripts benchmarks lab
ruff format --check src tests scripts benchmarks lab
lint-imports  # the layers contracts, and the benchmark never importing the lab (pyproject.toml)
status=0
python -m pytest -n auto "$@" || status=$?
if [ "$status" -eq 5 ]; then
    echo "error: pytest collected no tests" >&2
fi
exit "$status"
