#!/usr/bin/env bash
# Which trilinear branch pays on lavapipe: the shader's second lookup only where the blend
# factor is not 0 (`f > 0.0`, the shipped one), against the earlier branch on magnification
# (`lod > 0.0`), which also does it where the level is clamped at the coarsest. Two partial
# render-benchmark runs of each, alternating, on the bunny and the dragon (RGBA16F, 40
# frames, paired ratios to the plain texture); the shader is restored afterwards. Writes
# docs/bench/trilinear-branch.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
dragon=$(bash scripts/fetch-dragon.sh)
shader=shaders/mesh_atlas.wgsl
saved=$(mktemp)
cp "$shader" "$saved"
trap 'cp "$saved" "$shader"; touch "$shader"' EXIT
grep -q '        if f > 0.0 {' "$shader" || { echo "the shipped trilinear branch is not where this script expects it" >&2; exit 1; }
run() {
  touch "$shader"
  cargo build --release --locked -p meshcolors-bench --bin render_bench >&2
  # The 1:1 view of the uniform bunny and the dragon (the render benchmark's tables: one per
  # mesh and view, the third column the ratio to the plain texture).
  MESHCOLOR_RENDER_BENCH_ONLY="trilinear rgba16float,plain UV texture trilinear rgba16float" MESHCOLOR_RENDER_BENCH_FRAMES=40 \
    MESHCOLOR_RENDER_BENCH_VIEWS=1:1 MESHCOLOR_RENDER_BENCH_PIXELS=100 \
    "$CARGO_TARGET_DIR/release/render_bench" "$dragon" 2>/dev/null |
    awk -F'|' '/^### /{ sec = $0 } /atlas trilinear/ && (sec ~ /^### Stanford bunny \(/ || sec ~ /^### Stanford dragon/) { gsub(/ /, "", $4); if ($4 ~ /^[0-9.]+$/) printf "%s ", $4 }'
}
rows=()
for round in 1 2; do
  for variant in blend magnified; do
    cp "$saved" "$shader"
    if [ "$variant" = magnified ]; then
      sed -i '0,/        if f > 0.0 {/s//        if lod > 0.0 {/' "$shader"
    fi
    read -r bunny dragon_ratio <<< "$(run)"
    rows+=("| $round | $variant | $bunny | $dragon_ratio |")
  done
done
{
  echo "# The trilinear branch on lavapipe"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; lavapipe (Vulkan). Command: \`bash scripts/bench-trilinear-branch.sh\`."
  echo
  echo "Trilinear atlas ÷ plain UV texture, RGBA16F, 1024 × 1024, the render benchmark's 1:1 view, 40 frames, median of per-round ratios. *blend*: the second lookup only where the blend factor is not 0 (shipped); *magnified*: only where the pixel is not magnified (before: it also looked up twice where the level is clamped at the coarsest)."
  echo
  echo "| run | second lookup | bunny | dragon |"
  echo "|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
} > docs/bench/trilinear-branch.md
cat docs/bench/trilinear-branch.md
