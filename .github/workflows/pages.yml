# Builds the page as a static site (`adversar site`) and publishes it to GitHub Pages, on every
# push to main and by hand. GitHub Pages sends no COOP/COEP headers: the site's service worker
# isolates the page, so its training runs on threads there too (README, "Host it").
name: pages

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read
  pages: write
  id-token: write

concurrency:
  group: pages
  cancel-in-progress: true

jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - name: Rust, with the wasm32 target; nightly with its source for the threaded build
        run: |
          rustup target add wasm32-unknown-unknown
          rustup toolchain install nightly --profile minimal --component rust-src --target wasm32-unknown-unknown
      - uses: actions/setup-node@v4
        with:
          node-version: 22
      - name: The page's browser libraries (uPlot, gifenc)
        run: cd web && npm ci --no-audit --no-fund
      - name: The site
        run: cargo run --release --locked -p adversar-cli -- site --out _site
      - uses: actions/configure-pages@v5
      - uses: actions/upload-pages-artifact@v3
        with:
          path: _site
  deploy:
    needs: build
    runs-on: ubuntu-latest
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
