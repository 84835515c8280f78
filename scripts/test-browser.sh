#!/usr/bin/env bash
# Clicks the served page in real headless Chromium (Debian's package) driven by playwright-core.
# Idempotent: takes the browser from $CHROMIUM or PATH (installs Debian's chromium when there is
# none) and the npm dependencies when missing, builds the CLI, and runs
# tests/browser with node's test runner: the page as `adversar serve` serves it, then the static
# site `adversar site` writes, served by Python's http.server (both build the wasm bundle if stale),
# then the page as `./run.sh` serves it, `--serve-while-building`, with its relaxed build taken away.
# The CLI comes from the workspace's one native build (`cargo build --workspace --all-targets`, as
# test.sh runs it): `cargo build -p adversar-cli` alone resolves other features and recompiles candle.
# Screenshots go to $SCREENSHOT_DIR (default out/browser-screenshots); the test prints the folder.
# `scripts/test-browser.sh --install` installs what is missing and stops (test.sh runs it early,
# while the workspace compiles).
set -euo pipefail
cd "$(dirname "$0")/.."

# The browser: $CHROMIUM if set, else the first chromium on PATH, else Debian's package.
if [ -z "${CHROMIUM:-}" ]; then
  CHROMIUM="$(command -v chromium || command -v chromium-browser || true)"
fi
if [ -z "$CHROMIUM" ]; then
  echo "==> installing chromium (Debian)"
  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
  CHROMIUM="$(command -v chromium)"
fi
[ -x "$CHROMIUM" ] || { echo "CHROMIUM=$CHROMIUM is not an executable browser" >&2; exit 1; }
export CHROMIUM
echo "==> browser: $CHROMIUM"
if ! command -v npm >/dev/null; then
  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs npm
fi
if [ ! -d web/node_modules/uplot ] || [ ! -d web/node_modules/gifenc ]; then
  echo "==> npm ci in web/ (uPlot, the page's plotting library, and gifenc, its GIF encoder)"
  (cd web && npm ci --no-audit --no-fund)
fi
if [ ! -d tests/browser/node_modules/playwright-core ] || [ ! -d tests/browser/node_modules/yaml ]; then
  echo "==> npm ci (playwright-core, no browser download; yaml, to read the publishing workflow)"
  (cd tests/browser && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
fi
[ "${1:-}" = "--install" ] && exit 0

target_dir="$(realpath -m "${CARGO_TARGET_DIR:-target}")"
echo "==> the CLI, from the workspace's build"
cargo build --workspace --all-targets --locked
export ADVERSAR_BIN="$target_dir/debug/adversar"
export ADVERSAR_ROOT="$PWD"
export SCREENSHOT_DIR="$(realpath -m "${SCREENSHOT_DIR:-out/browser-screenshots}")"

echo "==> browser tests"
cd tests/browser
node --test --test-reporter=spec render-path.test.mjs
node --test --test-reporter=spec --test-timeout=1500000 page.test.mjs
# The static site (adversar site) from Python's http.server under a subpath, with no headers.
node --test --test-reporter=spec --test-timeout=900000 site.test.mjs
# The page as ./run.sh serves it, before its relaxed-SIMD build is back (this rebuilds that build).
node --test --test-reporter=spec --test-timeout=1500000 building.test.mjs
