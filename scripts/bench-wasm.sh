#!/usr/bin/env bash
# wasm / native: the core benchmark's units (bench/wasm) built for wasm32 and run in Node and
# in headless Chromium, and natively, all release; writes docs/bench/wasm.md and wasm.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_rust_targets
ensure_wasm_bindgen
ensure_apt_packages chromium
(cd tests/browser && npm ci --no-audit --no-fund --silent)
cargo build --release --locked -p meshcolors-bench-wasm --target wasm32-unknown-unknown
out=target/bench-wasm && rm -rf "$out" && mkdir -p "$out/node" "$out/web"
wasm="$CARGO_TARGET_DIR/wasm32-unknown-unknown/release/meshcolors_bench_wasm.wasm"
wasm-bindgen --target nodejs --no-typescript --out-dir "$out/node" "$wasm"
wasm-bindgen --target web --no-typescript --out-dir "$out/web" "$wasm"
node bench/wasm/run.mjs "$out/node" > "$out/wasm.csv"
node bench/wasm/chromium.mjs "$out/web" > "$out/chromium.csv" 2> "$out/chromium.log"
chromium_version=$(grep -o 'Chromium [0-9.]*' "$out/chromium.log" || echo "Chromium")
cargo run --release --locked -p meshcolors-bench --bin wasm_native > "$out/native.csv"
node_version=$(node --version)
{
  echo "# wasm32 against native"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; the same wasm in Node $node_version (V8) and in headless $chromium_version (V8), native release build, single-threaded; medians of 15 runs each. Each unit starts by parsing the bunny's OBJ: the mip chain unit fills R = 16 mesh colors first, the atlas unit builds the mip chain first, the picks unit builds an R = 4 canvas and its BVH first, the stamps unit an R = 4 canvas with a streamed RGBA16F atlas (the app's) and paints one stroke refining up to R = 32. Chromium's performance.now() has 0.1 ms steps here (no cross-origin isolation). Command: \`bash scripts/bench-wasm.sh\`."
  echo
  echo "| unit (bunny) | native | wasm, Node | wasm, Chromium | Node / native | Chromium / native |"
  echo "|---|---|---|---|---|---|"
  paste -d, <(tail -n +2 "$out/native.csv") <(tail -n +2 "$out/wasm.csv") <(tail -n +2 "$out/chromium.csv") |
    awk -F, '{ printf "| %s | %.2f ms | %.2f ms | %.2f ms | %.2f | %.2f |\n", $1, $2*1e3, $4*1e3, $6*1e3, $4/$2, $6/$2 }'
} > docs/bench/wasm.md
paste -d, "$out/native.csv" <(cut -d, -f2 "$out/wasm.csv") <(cut -d, -f2 "$out/chromium.csv") > docs/bench/wasm.csv
cat docs/bench/wasm.md
