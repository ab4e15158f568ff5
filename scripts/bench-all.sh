#!/usr/bin/env bash
# Regenerates every benchmark table of README.md and docs/: each benchmark's committed script
# writes its files into docs/bench/ (Markdown, CSV, plots), then
# `readme_figures` rewrites the README's generated blocks from them (the test suite checks
# that those blocks match the files). One benchmark at a time: they time themselves.
# Usage: bash scripts/bench-all.sh [NAME...]   (default: every one below but `mutants`,
# which takes hours; names: atlas paint memory layers material material-export core snapshot
# render adaptive lowering
# export-seams wasm criterion project export wasm-size trilinear-branch gpu-accuracy
# browser-large stress fuzz cargo-fuzz mutants)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
all=(atlas paint memory layers material material-export core snapshot render adaptive lowering export-seams wasm criterion project export
  wasm-size trilinear-branch gpu-accuracy browser-large stress fuzz cargo-fuzz)
names=("$@")
[ ${#names[@]} -gt 0 ] || names=("${all[@]}")
bin() { cargo run --release --locked -p meshcolors-bench --bin "$@"; }
for name in "${names[@]}"; do
  echo "== bench-all: $name ($(date +%T))" >&2
  case "$name" in
    atlas) cargo run --release --locked -p meshcolors --example atlas_report -- docs/bench/atlas.md ;;
    paint) out=$(bin paint_bench -- "$(bash scripts/fetch-dragon.sh)") && printf "%s\n" "$out" > docs/bench/paint.md ;;
    layers) bin layer_bench -- "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    material) bin material_bench -- "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    material-export) bin material_export_bench -- "$(bash scripts/fetch-dragon.sh res2)" > /dev/null ;;
    memory) bin memory_bench -- "$(bash scripts/fetch-dragon.sh res2)" "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    core) bin core_bench -- "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    snapshot) bin snapshot_bench -- "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    render) bin render_bench -- "$(bash scripts/fetch-dragon.sh)" > /dev/null ;;
    adaptive) bin adaptive_bench > /dev/null ;;
    lowering) bin lowering_bench > /dev/null ;;
    export-seams) bin export_seams -- "$(bash scripts/fetch-dragon.sh res2)" > /dev/null ;;
    wasm) bash scripts/bench-wasm.sh ;;
    criterion) bash scripts/bench-criterion.sh ;;
    project) bash scripts/bench-project.sh ;;
    export) bash scripts/bench-export.sh ;;
    wasm-size) bash scripts/bench-wasm-size.sh ;;
    trilinear-branch) bash scripts/bench-trilinear-branch.sh ;;
    gpu-accuracy) bash scripts/gpu-accuracy-report.sh ;;
    browser-large) bash scripts/bench-browser-large.sh ;;
    stress) bash scripts/bench-stress.sh ;;
    fuzz) bash scripts/fuzz.sh 45 ;;
    cargo-fuzz) bash scripts/cargo-fuzz.sh 45 ;;
    mutants) bash scripts/mutants.sh all ;;
    *) echo "bench-all: unknown benchmark $name (known: ${all[*]} mutants)" >&2; exit 2 ;;
  esac
done
cargo run --release --locked -p meshcolors-bench --bin readme_figures
echo "bench-all: done; README.md's generated blocks rewritten from docs/bench/" >&2
