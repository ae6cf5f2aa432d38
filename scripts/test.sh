#!/usr/bin/env bash
# Lint, format check and the test suite (slow checks included, in their reduced form;
# TENNIS2D_FULL=1 runs them in full). Extra arguments go to pytest.
source "$(dirname "$0")/_venv.sh"
ruff check src tests benchmarks
ruff format --check src tests benchmarks
status=0
python -m pytest "$@" || status=$?
if [ "$status" -eq 5 ]; then
    echo "error: pytest collected no tests" >&2
fi
exit "$status"
