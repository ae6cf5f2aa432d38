# Sourced by the other scripts: create (once) and activate the project's virtual environment,
# with the benchmark (the root) and the lab (lab/) installed editable. Reinstalls when either
# pyproject.toml changes. torch (the lab's) is installed first and pinned (torch==2.13.0) so no
# other package can pull in a different build.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
TORCH_PIN="torch==2.13.0"

find_python() {
    for py in python3.11 python3 python; do
        if command -v "$py" >/dev/null 2>&1 && "$py" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
            echo "$py"
            return 0
        fi
    done
    echo "error: Python 3.11 is required (found none on PATH)" >&2
    return 1
}

if [ ! -x "$VENV/bin/python" ]; then
    echo "creating the virtual environment in $VENV" >&2
    "$(find_python)" -m venv "$VENV"
fi
STAMP="$VENV/.installed-$(cat "$ROOT/pyproject.toml" "$ROOT/lab/pyproject.toml" | sha256sum | cut -c1-16)"
if [ ! -f "$STAMP" ]; then
    echo "installing tennis2d and its dependencies into $VENV" >&2
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$TORCH_PIN"
    # The benchmark and the lab, both editable; the pin again, so no dependency resolution can
    # swap the torch build.
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
        -e "$ROOT[dev,video]" -e "$ROOT/lab[dev]" "$TORCH_PIN"
    rm -f "$VENV"/.installed-*
    touch "$STAMP"
fi
export PATH="$VENV/bin:$PATH"
cd "$ROOT"
