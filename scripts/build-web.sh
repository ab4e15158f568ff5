#!/usr/bin/env bash
# Builds the browser version into web/pkg: the wasm32 target and wasm-bindgen-cli (the exact
# version of the wasm-bindgen crate) are installed when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_rust_targets
ensure_wasm_bindgen
profile="${MESHCOLORS_WEB_PROFILE:-release}"
step "building the app for wasm32 ($profile)"
cargo build -p meshcolor-studio --lib --locked --target wasm32-unknown-unknown --profile "$profile"
dir=$profile; [ "$profile" = dev ] && dir=debug
rm -rf web/pkg
wasm-bindgen --target web --no-typescript --out-dir web/pkg "$CARGO_TARGET_DIR/wasm32-unknown-unknown/$dir/meshcolor_studio.wasm"
step "web build: $(du -h web/pkg/meshcolor_studio_bg.wasm | cut -f1) of wasm in web/pkg"
