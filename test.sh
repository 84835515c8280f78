#!/usr/bin/env bash
# Sets up and runs every test of the workspace on a fresh machine (README's second command), and
# prints each step's wall time at the end, also when a step fails.
#
# Time goes into compiling, so every step builds on one build of each kind: one native dev-profile
# build of the whole workspace (linted by clippy as it compiles, tested, and the CLI that the
# browser and Slurm tests drive), one wasm32 build in the page's bundle profile (the wasm tests and
# the bundle), and the Python extension on the native build's dependencies. The system packages
# install in the background while the workspace compiles; the Slurm tests, which spend much of
# their time waiting on Slurm, run on one thread beside the wasm, browser and Python steps.
set -euo pipefail
cd "$(dirname "$0")"

step_names=()
step_secs=()
step_name=""
step_start=0
end_step() {
  if [ -n "$step_name" ]; then
    step_names+=("$step_name")
    step_secs+=($((SECONDS - step_start)))
  fi
  step_name=""
}
step() {
  end_step
  step_name="$1"
  step_start=$SECONDS
  printf '\n==> %s\n' "$1"
}

# Background jobs: each in a session of its own (so that it can be stopped whole), its output in a
# log with its start and end times beside it; the folder goes when the script ends.
logs="$(mktemp -d /tmp/adversar-test.XXXXXX)"
bg_logs=()
in_background() {
  local log="$1"
  shift
  (
    date +%s >"$log.start"
    status=0
    setsid bash -c 'echo $$ >"$0.session"; exec "$@"' "$log" "$@" >"$log" 2>&1 || status=$?
    date +%s >"$log.end"
    exit "$status"
  ) &
  bg_logs+=("$log")
  last_pid=$!
}
# Waits for the background job NAME (pid PID, log LOG), prints its log and its time; fails if it failed.
wait_for() {
  local name="$1" pid="$2" log="$3"
  local status=0
  wait "$pid" || status=$?
  printf '\n==> %s (ran in the background)\n' "$name"
  cat "$log"
  step_names+=("$name (background)")
  step_secs+=($(($(cat "$log.end") - $(cat "$log.start"))))
  if [ "$status" -ne 0 ]; then
    echo "$name failed (exit $status)" >&2
    exit "$status"
  fi
}
finish() {
  local status=$?
  trap - EXIT INT TERM
  for log in "${bg_logs[@]}"; do
    [ -f "$log.session" ] && [ ! -f "$log.end" ] && kill -TERM -- "-$(cat "$log.session")" 2>/dev/null || true
  done
  rm -rf "$logs"
  end_step
  printf '\nstep times (wall clock; background steps overlap the ones beside them):\n'
  for i in "${!step_names[@]}"; do
    printf '  %3dm%02ds  %s\n' $((step_secs[i] / 60)) $((step_secs[i] % 60)) "${step_names[i]}"
  done
  printf '  %3dm%02ds  total\n' $((SECONDS / 60)) $((SECONDS % 60))
  exit "$status"
}
trap finish EXIT
trap 'exit 130' INT TERM

step "toolchain: wasm32 target, rustfmt, clippy, nightly with rust-src (the threaded page build)"
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
rustup component add rustfmt clippy >/dev/null 2>&1 || true
# The page's threaded wasm build needs a nightly toolchain with the standard library's source
# (cli/src/serve/build.rs); without it the build is skipped with a line and the page trains on one
# thread, which the browser tests then check instead.
# A nightly already installed is kept as it is (not updated), with what it lacks added.
if rustup run nightly rustc --version >/dev/null 2>&1; then
  rustup component add --toolchain nightly rust-src && rustup target add --toolchain nightly wasm32-unknown-unknown
else
  rustup toolchain install nightly --profile minimal --component rust-src --target wasm32-unknown-unknown
fi >/dev/null 2>&1 || echo "no nightly toolchain with rust-src: the threaded wasm build is skipped"

# What the later steps need from the system (Node, Chromium, Slurm and munge, the Python venv, the
# npm packages), installed while the workspace compiles: downloads, not compute.
in_background "$logs/install" bash -c \
  'scripts/test-wasm.sh --install && scripts/test-browser.sh --install && scripts/test-slurm.sh --install && scripts/test-python.sh --install'
install_pid=$last_pid

step "format"
cargo fmt --all -- --check

# Clippy lints while the workspace compiles, instead of in a check build of its own that compiles
# every dependency a second time: `cargo clippy` is this same driver set as cargo's
# RUSTC_WORKSPACE_WRAPPER (which wraps workspace members only) with its arguments in CLIPPY_ARGS.
# Every step below exports the same two variables, so they all share one build.
step "lint gate: clippy's driver denies a warning through the wrapper"
export RUSTC_WORKSPACE_WRAPPER
RUSTC_WORKSPACE_WRAPPER="$(rustup which clippy-driver 2>/dev/null || command -v clippy-driver)"
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
scripts/lint-gate.sh

step "lint and build (native: every target of every workspace member, clippy -D warnings)"
cargo build --workspace --all-targets --locked

step "one build for both commands: run.sh's cargo build, after this one, compiles nothing"
if compiled="$(cargo build --locked -p adversar-cli -p adversar-wasm 2>&1 | grep -E '^ *Compiling ')"; then
  echo "run.sh's build compiles again after test.sh's (tests/tests/tidy.rs names the features that differ):" >&2
  echo "$compiled" >&2
  exit 1
fi

step "wait for the system packages (installing in the background since the start)"
wait_for "install: Node, Chromium, Slurm, munge, the Python venv, npm packages" "$install_pid" "$logs/install"

step "native tests"
# The authors' reference maps have no licence, so they are not in this repository: the tests that
# read them live in `reference_maps` modules and are skipped, with one line, when the folder is absent.
# A set ADVERSAR_REFERENCE_MAPS that points nowhere is an error, not a skip (CI sets it).
maps_dir="${ADVERSAR_REFERENCE_MAPS:-../shared/reference/maps}"
skip=()
if [ ! -d "$maps_dir" ]; then
  if [ -n "${ADVERSAR_REFERENCE_MAPS:-}" ]; then
    echo "ADVERSAR_REFERENCE_MAPS=$ADVERSAR_REFERENCE_MAPS is not a folder" >&2
    exit 1
  fi
  count="$(cargo test --workspace --locked -q -- --list 2>/dev/null | grep -c '^reference_maps::.*: test$' || true)"
  echo "skipping $count tests that need the authors' reference maps: none at $maps_dir" \
    "(get envs/magw/maps from the authors' AdverSAR repository and set ADVERSAR_REFERENCE_MAPS to it)"
  skip=(-- --skip reference_maps::)
fi
cargo test --workspace --locked "${skip[@]}"

# The Slurm tests spend much of their time waiting on Slurm (submissions, polling, a requeue), so
# they run beside the wasm, browser and Python steps, on one thread per run: candle's worker pool
# spins while its threads wait for each other, and two such pools on two cores slowed both many
# times over (the native tests' pipeline test, 30 s alone, had spun 9 minutes of CPU beside them and
# was still running). Results do not depend on the thread count (cli/tests/threads.rs), so the
# local runs they compare against give the same tables; under Slurm each task has one CPU anyway.
in_background "$logs/slurm" env RAYON_NUM_THREADS=1 scripts/test-slurm.sh
slurm_pid=$last_pid

step "wasm tests in headless Node (the facade, linted for wasm32; trajectory hash equals native)"
scripts/test-wasm.sh

step "browser tests in headless Chromium (the page, clicked)"
scripts/test-browser.sh

# After the browser step: maturin's own PyO3 configuration rebuilds PyO3 and the extension, which a
# later workspace build would then rebuild back.
step "Python binding, as the installed wheel: PettingZoo's API, seed and render tests, pickling, SuperSuit's vectors, the trajectory hash, learner loops"
scripts/test-python.sh

step "wait for the Slurm tests: reproduce --slurm on a one-node cluster (local results, a cancelled task, a time-limit warning)"
wait_for "Slurm tests" "$slurm_pid" "$logs/slurm"
end_step

echo
echo "all checks passed"
