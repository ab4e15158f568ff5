#!/usr/bin/env bash
# What to run before you stop: formatting, clippy (native and wasm32, warnings are errors),
# then everything CI runs (scripts/test.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_rust_targets
step "cargo fmt --check"
cargo fmt --all -- --check
step "clippy, native"
cargo clippy --workspace --all-targets --locked -- -D warnings
step "clippy, wasm32 (core, renderer, app)"
cargo clippy -p meshcolors -p meshcolors-render -p meshcolor-studio --locked --target wasm32-unknown-unknown -- -D warnings
bash scripts/test.sh
