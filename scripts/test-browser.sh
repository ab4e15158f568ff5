#!/usr/bin/env bash
# The browser end-to-end test: builds the web version, installs Chromium and the npm
# packages when missing, and drives the page with WebGPU and with WebGL2.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_apt_packages chromium
bash scripts/build-web.sh
(cd tests/browser && npm ci --no-audit --no-fund --silent)
node tests/browser/e2e.mjs "$@"
# A real-size scan painted with the mouse (202 520 faces; the figures go to target/test-output).
node tests/browser/large.mjs "${MESHCOLOR_LARGE_PLY:-$(bash scripts/fetch-dragon.sh res2)}" "$@"
