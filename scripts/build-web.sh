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
# MESHCOLORS_WASM_OPT=1: binaryen's wasm-opt -O2 (from npm: Debian's binaryen 108 breaks
# wasm-bindgen output), about 3 minutes on 2 cores. Off by default: it makes the download 19 %
# smaller (9 % gzipped) but the first frame 0.8 s later in Chromium (docs/bench/wasm-size.md).
# The feature flags are those rustc's wasm32 target enables by default.
if [ "${MESHCOLORS_WASM_OPT:-0}" != 0 ]; then
  [ -x web/tools/node_modules/.bin/wasm-opt ] || (cd web/tools && npm ci --no-audit --no-fund --silent)
  wasm=web/pkg/meshcolor_studio_bg.wasm
  before=$(stat -c %s "$wasm")
  step "wasm-opt -O2 ($before bytes)"
  web/tools/node_modules/.bin/wasm-opt -O2 --enable-bulk-memory --enable-nontrapping-float-to-int \
    --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
    "$wasm" -o "$wasm.opt"
  mv "$wasm.opt" "$wasm"
  echo "wasm-opt: $before -> $(stat -c %s "$wasm") bytes" >&2
fi
step "web build: $(du -h web/pkg/meshcolor_studio_bg.wasm | cut -f1) of wasm in web/pkg"
