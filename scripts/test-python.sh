#!/usr/bin/env bash
# Builds the Python binding (python/) into a git-ignored virtual environment and runs its tests:
# PettingZoo's own API and seed tests, the native trajectory hash, the paper's rewards, a learner loop.
# The first run installs maturin, pettingzoo, gymnasium, numpy and pytest from PyPI into the venv.
set -euo pipefail
cd "$(dirname "$0")/.."

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="${ADVERSAR_PYTHON_VENV:-$CARGO_TARGET_DIR/python-venv}"
python="${PYTHON:-python3}"
if ! command -v "$python" >/dev/null; then
  echo "test-python: no $python on PATH (set PYTHON to a Python 3.9+ interpreter)" >&2
  exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
  echo "creating the virtual environment $venv"
  "$python" -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import maturin, pettingzoo, gymnasium, numpy, pytest" 2>/dev/null; then
  "$venv/bin/python" -m pip install --quiet maturin pettingzoo gymnasium numpy pytest
fi

# Builds the extension in release mode and installs the package into the venv (editable).
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release --quiet)
"$venv/bin/python" -m pytest -q python/tests "$@"
