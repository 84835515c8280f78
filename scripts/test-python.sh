#!/usr/bin/env bash
# Builds the Python binding (python/) into a git-ignored virtual environment and runs its tests:
# PettingZoo's own API, seed and render tests, the native trajectory hash, the paper's rewards,
# pickling, a learner loop. The first run installs maturin, pettingzoo, gymnasium, numpy, pytest and
# cloudpickle from PyPI into the venv;
# `scripts/test-python.sh --install` does only that and stops.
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
if ! "$venv/bin/python" -c "import maturin, pettingzoo, gymnasium, numpy, pytest, cloudpickle" 2>/dev/null; then
  "$venv/bin/python" -m pip install --quiet maturin pettingzoo gymnasium numpy pytest cloudpickle
fi
[ "${1:-}" = "--install" ] && exit 0

# Builds the extension in the dev profile and installs the package into the venv (editable). The
# dev profile is the workspace build's (test.sh's first build): its dependencies, candle's kernels
# optimised among them, are reused as they are (python/Cargo.toml's unified block makes them resolve
# the same), so this compiles only the extension, the core under it and PyO3.
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --profile dev --quiet)
"$venv/bin/python" -m pytest -q python/tests "$@"
