#!/usr/bin/env bash
# The whole test suite. Installs what the tests need when it is missing, so it runs on a
# fresh machine; safe to run twice. This is the command README.md names and .ci/run calls.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
start=$(date +%s)

ensure_rust_targets
ensure_lavapipe

# The long painting test paints a real scan the suite never paints otherwise (202 520 faces).
MESHCOLOR_LARGE_PLY=$(bash scripts/fetch-dragon.sh res2)
export MESHCOLOR_LARGE_PLY

step "unit, property and integration tests (native)"
cargo test --workspace --locked

step "GPU tests again with lavapipe's exact-weight sampler (GALLIVM_PERF=no_aos_sampling)"
GALLIVM_PERF=no_aos_sampling cargo test -p meshcolors-tests --locked --test precision --test filtering

step "dependency boundaries (core, io, render, app: scripts/check-dependencies.sh)"
bash scripts/check-dependencies.sh

step "the WGSL mutations of scripts/mutants.sh still apply to the shaders"
bash scripts/mutants.sh check

step "the core builds for wasm32-unknown-unknown on its own"
cargo build -p meshcolors --locked --release --target wasm32-unknown-unknown

step "browser end-to-end test: the web build in headless Chromium, WebGPU and WebGL2"
bash scripts/test-browser.sh

step "export: glTF-Validator on exported files, three.js GLTFLoader against our render"
bash scripts/test-export.sh

step "all tests passed in $(( $(date +%s) - start )) s"
