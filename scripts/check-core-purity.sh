#!/usr/bin/env bash
# Fails when the core crate (meshcolors) depends, natively or on wasm32, on a UI or GPU
# crate: wgpu, egui, eframe or winit (or any of their sub-crates). The core stays pure.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
denied='^(wgpu|egui|eframe|winit)([-_].*)?$'
# The pattern itself must catch the crates it is for (so this check can fail).
for probe in wgpu wgpu-core egui egui-wgpu egui_extras eframe winit; do
  grep -qE "$denied" <<<"$probe" || { echo "purity pattern misses $probe" >&2; exit 1; }
done
status=0
for target in "" "wasm32-unknown-unknown"; do
  args=(tree -p meshcolors --locked -e normal,build,dev --prefix none --format '{p}')
  [ -n "$target" ] && args+=(--target "$target")
  deps=$(cargo "${args[@]}" | awk '{print $1}' | sort -u)
  bad=$(grep -E "$denied" <<<"$deps" || true)
  if [ -n "$bad" ]; then
    echo "core purity violated (${target:-native}): meshcolors depends on: $bad" >&2
    status=1
  else
    echo "core purity ok (${target:-native}): $(wc -l <<<"$deps") crates, none of wgpu/egui/eframe/winit"
  fi
done
exit $status
