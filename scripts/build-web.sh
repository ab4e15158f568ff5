#!/usr/bin/env bash
# Builds the browser version into web/pkg: the wasm32 target and wasm-bindgen-cli (the exact
# version of the wasm-bindgen crate) are installed when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_rust_targets
version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p' | head -n1)
if ! command -v wasm-bindgen >/dev/null || [ "$(wasm-bindgen --version | awk '{print $2}')" != "$version" ]; then
  step "installing wasm-bindgen-cli $version (about 3 minutes)"
  cargo install wasm-bindgen-cli --version "$version"
fi
profile="${MESHCOLORS_WEB_PROFILE:-release}"
step "building the app for wasm32 ($profile)"
cargo build -p meshcolor-studio --lib --locked --target wasm32-unknown-unknown --profile "$profile"
dir=$profile; [ "$profile" = dev ] && dir=debug
rm -rf web/pkg
wasm-bindgen --target web --no-typescript --out-dir web/pkg "$CARGO_TARGET_DIR/wasm32-unknown-unknown/$dir/meshcolor_studio.wasm"
step "web build: $(du -h web/pkg/meshcolor_studio_bg.wasm | cut -f1) of wasm in web/pkg"
