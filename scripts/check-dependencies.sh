#!/usr/bin/env bash
# The crates' dependency boundaries, checked with `cargo tree` natively and for wasm32 (part of
# the test command). Each row: a crate, the dependency kinds that count, and the crates it must
# never depend on (a name matches with its sub-crates: `wgpu` also denies `wgpu-core`):
#
#   crate              kinds               denied
#   meshcolors         normal,build,dev    wgpu egui eframe winit        (the core stays pure)
#   meshcolors-io      normal,build,dev    wgpu egui eframe winit        (files need no GPU or UI)
#   meshcolors-render  normal,build        egui eframe winit             (the renderer knows no UI)
#   meshcolor-studio   normal,build        meshcolors-bench criterion    (the app binary and the
#                                                                         wasm carry no benchmarks)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
rows=(
  "meshcolors|normal,build,dev|wgpu egui eframe winit"
  "meshcolors-io|normal,build,dev|wgpu egui eframe winit"
  "meshcolors-render|normal,build|egui eframe winit"
  "meshcolor-studio|normal,build|meshcolors-bench criterion"
)
pattern() { echo "^($(tr ' ' '|' <<<"$1"))([-_].*)?\$"; }
# The patterns must catch what they are for (so that this check can fail).
for probe in wgpu wgpu-core egui egui-wgpu egui_extras eframe winit; do
  grep -qE "$(pattern "wgpu egui eframe winit")" <<<"$probe" || { echo "pattern misses $probe" >&2; exit 1; }
done
grep -qE "$(pattern "meshcolors-bench criterion")" <<<"meshcolors-bench" || { echo "pattern misses meshcolors-bench" >&2; exit 1; }
grep -qE "$(pattern "wgpu egui eframe winit")" <<<"meshcolors-render" && { echo "pattern too wide" >&2; exit 1; }
status=0
for row in "${rows[@]}"; do
  IFS='|' read -r crate kinds denied <<<"$row"
  for target in "" "wasm32-unknown-unknown"; do
    args=(tree -p "$crate" --locked -e "$kinds" --prefix none --format '{p}')
    [ -n "$target" ] && args+=(--target "$target")
    deps=$(cargo "${args[@]}" | awk '{print $1}' | sort -u)
    bad=$(grep -E "$(pattern "$denied")" <<<"$deps" | grep -vx "$crate" || true)
    if [ -n "$bad" ]; then
      echo "dependency boundary violated (${target:-native}): $crate depends on: $(tr '\n' ' ' <<<"$bad")" >&2
      status=1
    else
      echo "dependencies ok (${target:-native}): $crate, $(wc -l <<<"$deps") crates, none of: $denied"
    fi
  done
done
exit $status
