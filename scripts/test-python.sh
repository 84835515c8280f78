#!/usr/bin/env bash
# Builds the Python binding (python/) into a wheel, installs it into a git-ignored virtual environment
# as a user would, and runs its tests against it: PettingZoo's own API, seed and render tests, the
# native trajectory hash, the paper's rewards, pickling, SuperSuit's vector path, learner loops. The
# first run installs maturin, pettingzoo, gymnasium, numpy, pytest, cloudpickle and supersuit from
# PyPI into the venv; `scripts/test-python.sh --install` does only that and stops. Arguments go to
# pytest, which runs from a temporary folder (so give test paths as absolute paths).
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
if ! "$venv/bin/python" -c "import maturin, pettingzoo, gymnasium, numpy, pytest, cloudpickle, supersuit" 2>/dev/null; then
  "$venv/bin/python" -m pip install --quiet maturin pettingzoo gymnasium numpy pytest cloudpickle supersuit
fi
[ "${1:-}" = "--install" ] && exit 0

# Builds the wheel in the dev profile, not with --release. The dev profile is the workspace build's
# (test.sh's first build): its dependencies, candle's kernels optimised among them, are reused as
# they are (python/Cargo.toml's unified block makes them resolve the same), so this compiles at most
# the extension, the core under it and PyO3: a minute or less. `maturin build --release` compiles
# the whole tree a second time, in the release profile: 8 min 7 s of wall time on this project's
# 2-core machine with the dev build already there (measured once, with another build sharing the
# cores). The wheel is the package a user installs, the same files; only the optimisation differs.
wheels="$CARGO_TARGET_DIR/python-wheel"
rm -rf "$wheels"
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin build --profile dev --quiet --out "$wheels")
# In place of whatever was installed before (an editable install included); the dependencies are
# the venv's already.
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps "$wheels"/adversar-*.whl

# From an empty folder outside the checkout, so `import adversar` finds the installed wheel and
# never the source folder python/adversar (test_install.py checks which one it got).
run_dir="$(mktemp -d)"
# test_evaluate.py compares `adversar.evaluate` with the CLI's `eval --json`: the workspace build's.
if [ -z "${ADVERSAR_BIN:-}" ] && [ -x "$CARGO_TARGET_DIR/debug/adversar" ]; then
  export ADVERSAR_BIN="$CARGO_TARGET_DIR/debug/adversar"
fi
trap 'rm -rf "$run_dir"' EXIT
repo="$PWD"
(cd "$run_dir" && "$venv/bin/python" -m pytest -q -p no:cacheprovider --rootdir "$repo/python" "$repo/python/tests" "$@")
