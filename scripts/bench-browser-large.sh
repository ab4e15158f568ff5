#!/usr/bin/env bash
# Painting large scans in the browser build (headless Chromium): the Stanford dragon's
# 202 520-face scan on WebGPU and WebGL2 (a dozen strokes) and its 871 414-face scan on
# WebGPU (six strokes), with memory, stroke and snapshot figures. Writes
# docs/bench/browser-large.md and docs/bench/browser-dragon.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_apt_packages chromium
bash scripts/build-web.sh
(cd tests/browser && npm ci --no-audit --no-fund --silent)
node tests/browser/large.mjs "$(bash scripts/fetch-dragon.sh res2)" webgpu webgl2 --report docs/bench/browser-large.md
node tests/browser/large.mjs "$(bash scripts/fetch-dragon.sh)" webgpu --strokes 6 --report docs/bench/browser-dragon.md
