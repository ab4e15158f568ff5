#!/usr/bin/env bash
# wasm / native: the core benchmark's units (bench/wasm) built for wasm32 and run in Node,
# and natively, both release; writes docs/bench/wasm.md and wasm.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_rust_targets
ensure_wasm_bindgen
cargo build --release --locked -p meshcolors-bench-wasm --target wasm32-unknown-unknown
out=target/bench-wasm && rm -rf "$out" && mkdir -p "$out"
wasm-bindgen --target nodejs --no-typescript --out-dir "$out" "$CARGO_TARGET_DIR/wasm32-unknown-unknown/release/meshcolors_bench_wasm.wasm"
node bench/wasm/run.mjs "$out" > "$out/wasm.csv"
cargo run --release --locked -p meshcolors-bench --bin wasm_native > "$out/native.csv"
node_version=$(node --version)
{
  echo "# wasm32 against native"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; wasm in Node $node_version (V8), native release build, single-threaded; medians of 15 runs. Command: \`bash scripts/bench-wasm.sh\`."
  echo
  echo "| unit (bunny) | native | wasm | wasm / native |"
  echo "|---|---|---|---|"
  paste -d, <(tail -n +2 "$out/native.csv") <(tail -n +2 "$out/wasm.csv") | awk -F, '{ printf "| %s | %.2f ms | %.2f ms | %.2f |\n", $1, $2*1e3, $4*1e3, $4/$2 }'
} > docs/bench/wasm.md
paste -d, "$out/native.csv" <(cut -d, -f2 "$out/wasm.csv") > docs/bench/wasm.csv
cat docs/bench/wasm.md
