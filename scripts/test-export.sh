#!/usr/bin/env bash
# The export checks: the CLI converts several meshes with several options, the Khronos
# glTF-Validator must report 0 errors and 0 warnings on every file, and three.js's GLTFLoader
# in headless Chromium (WebGL2) must draw exported GLBs, with the plain fallback texture and
# with the MESHCOLOR_filtered_atlas plugin (web/three/), like our own renderer (lavapipe) at
# three distances; a baked UV-textured mesh must look like its original. Every view is also
# measured against two f64 ground truths computed on the CPU (`meshcolor-studio ground-truth`,
# 8x8 rays per pixel): the mesh colors linear filter (the surface) and the atlas-bilinear
# field (what the atlas shows when magnified).
# Writes everything to target/test-output/export/; with --report FILE also the table of
# figures (scripts/bench-export.sh writes docs/bench/export-three.md that way).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
report=""
if [ "${1:-}" = "--report" ]; then report="$2"; fi
ensure_lavapipe
ensure_apt_packages chromium
(cd tests/browser && npm ci --no-audit --no-fund --silent)
cargo build -p meshcolor-studio --locked
bin="$CARGO_TARGET_DIR/debug/meshcolor-studio"
out=target/test-output/export
rm -rf "$out" && mkdir -p "$out"

step "input files written as other tools write them"
node tests/browser/make-test-meshes.mjs "$out/in" assets/meshes/bunny.obj "$(bash scripts/fetch-dragon.sh res4)"

step "export cases"
"$bin" convert builtin:bunny -o "$out/bunny.glb"
"$bin" convert builtin:bunny -o "$out/bunny-unlit.glb" --unlit
"$bin" convert builtin:bunny -o "$out/bunny-plain-fallback.glb" --unlit --no-exact-filtering
"$bin" convert builtin:bunny -o "$out/bunny-project.glb" --format project
"$bin" convert builtin:torus -o "$out/torus.gltf" --all-levels
"$bin" convert builtin:torus -o "$out/torus-unlit.glb" --unlit
"$bin" convert builtin:torus -o "$out/torus-level2.glb" --level 2
"$bin" convert builtin:torus -o "$out/torus-runtime.glb" --layout runtime
"$bin" convert builtin:torus -o "$out/torus-vertex-colors.glb" --format vertex-colors
"$bin" convert builtin:torus -o "$out/torus-plain.glb" --format plain
"$bin" convert builtin:bunny -o "$out/bunny-density.glb" --texel-density 40 --export-density 20
"$bin" convert "$out/in/random-bunny.ply" -o "$out/random-unlit.glb" --unlit
"$bin" convert "$out/in/textured.obj" -o "$out/textured-unlit.glb" --unlit
# A layered document with every material channel painted: glTF PBR (metallic-roughness,
# emissive, and a normal texture baked from height with a TANGENT per face corner).
"$bin" convert builtin:material -o "$out/material.glb"
"$bin" convert builtin:material -o "$out/material.gltf"
# The 202k-face dragon scan (PLY) with a random material per vertex (--paint-material random:
# base color, roughness, metal or not, emission and height, linear over each face), vertex
# values only (R = 1), small faces at 20 samples per unit: the highest-contrast PBR export.
dragon="$(bash scripts/fetch-dragon.sh res2)"
dragon_material=(--resolution 1 --paint-material random)
"$bin" convert "$dragon" "${dragon_material[@]}" -o "$out/dragon-material.glb" --export-density 20
# Re-import an export (welds the split vertices, bakes the texture) and export it again.
"$bin" convert "$out/bunny.glb" -o "$out/bunny-rebaked.glb"

step "glTF-Validator on every exported file"
GLTF_VALIDATOR_REPORT="$out/gltf-validator.json" node tests/browser/gltf-validate.mjs \
  "$out"/bunny.glb "$out"/bunny-unlit.glb "$out"/bunny-plain-fallback.glb "$out"/bunny-project.glb \
  "$out"/torus.gltf "$out"/torus-unlit.glb "$out"/torus-level2.glb "$out"/torus-runtime.glb \
  "$out"/torus-vertex-colors.glb "$out"/torus-plain.glb "$out"/bunny-density.glb \
  "$out"/random-unlit.glb "$out"/textured-unlit.glb "$out"/bunny-rebaked.glb \
  "$out"/material.glb "$out"/material.gltf "$out"/dragon-material.glb

step "three.js GLTFLoader (headless Chromium, WebGL2): fallback and plugin against our render (lavapipe)"
# compare NAME ARGS...: node tests/browser/compare-png.mjs ARGS, its summary kept as NAME.json.
compare() { local name=$1; shift; node tests/browser/compare-png.mjs "$@" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }; tail -1 "$out/$name.log" > "$out/$name.json"; }
three() { node tests/browser/three-render.mjs "$@" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }; tail -1 "$out/$name.log" > "$out/$name.json"; { grep "compare with" "$out/$name.log" || true; } | cut -c1-160; }
# Distances: a close-up, the whole object, the whole object small (orbit distance factors).
for dist in "close 0.3" "whole 1.0" "small 5.0"; do
  set -- $dist
  d=$1 zoom=$2
  for case in "bunny builtin:bunny bunny-unlit" "random $out/in/random-bunny.ply random-unlit" "textured $out/in/textured.obj textured-unlit"; do
    set -- $case
    mesh=$1 src=$2 glb=$3
    "$bin" render "$src" -o "$out/$mesh-$d-ours.png" --size 640x480 --unlit --filter trilinear \
      --camera "30,20,$zoom" --camera-json "$out/$mesh-$d-camera.json" > /dev/null 2>&1
    "$bin" render "$src" -o "$out/$mesh-$d-ours4.png" --size 2560x1920 --unlit --filter trilinear \
      --camera "30,20,$zoom" --camera-json "$out/$mesh-$d-camera4.json" > /dev/null 2>&1
    # The fallback (the viewer atlas with the viewer's own mips; measured, no bound: past the
    # protected mips it blends other blocks) and the plugin (exact filtering), at one sample
    # per pixel (plugin: mean <= 2; a plugin that always took level 0 measures 6.8 to 17 far
    # away); the plugin's bound of mean <= 1 on both renders at 4x4 samples per pixel, averaged
    # down, so that the two rasterisers' sub-pixel positions on faces smaller than a pixel do
    # not count.
    name="$mesh-$d-fallback" three --glb "$out/$glb.glb" --camera "$out/$mesh-$d-camera.json" \
      --out "$out/$mesh-$d-fallback.png" --reference "$out/$mesh-$d-ours.png" --mask both --max-mean 255 --max-bad-fraction 1
    name="$mesh-$d-plugin-1x" three --glb "$out/$glb.glb" --camera "$out/$mesh-$d-camera.json" --plugin \
      --out "$out/$mesh-$d-plugin-1x.png" --reference "$out/$mesh-$d-ours.png" --mask both --max-mean 2
    name="$mesh-$d-plugin" three --glb "$out/$glb.glb" --camera "$out/$mesh-$d-camera4.json" --plugin --downsample 4 \
      --out "$out/$mesh-$d-plugin.png" --reference "$out/$mesh-$d-ours4.png" --mask both --max-mean 1
    # The f64 ground truths of the view (CPU ray casting, 8x8 rays per pixel, the finest
    # level): every render measured against both. The plugin at 4x4 samples per pixel must
    # stay within a mean of 2 (4 for the whole object small, where a pixel averages several
    # faces' blocks and trilinear's mip blur differs from the pixel's box) of the
    # atlas-bilinear truth: measured 0.2 to 1.6 (3.4); a wrong coordinate, level or field
    # costs more.
    for filter in linear atlas-bilinear; do
      "$bin" ground-truth "$src" --camera-json "$out/$mesh-$d-camera.json" -o "$out/$mesh-$d-truth-$filter.png" \
        --rays 8 --filter "$filter" 2>&1 | grep "^wrote"
      for img in ours fallback plugin-1x; do
        compare "$mesh-$d-$img-vs-$filter" --image "$out/$mesh-$d-$img.png" --reference "$out/$mesh-$d-truth-$filter.png" \
          --camera "$out/$mesh-$d-camera.json" --mask both
      done
      compare "$mesh-$d-ours4-vs-$filter" --image "$out/$mesh-$d-ours4.png" --downsample 4 \
        --reference "$out/$mesh-$d-truth-$filter.png" --camera "$out/$mesh-$d-camera.json" --mask both
      bound=255
      if [ "$filter" = atlas-bilinear ]; then bound=2; [ "$d" = small ] && bound=4; fi
      compare "$mesh-$d-plugin-vs-$filter" --image "$out/$mesh-$d-plugin.png" --reference "$out/$mesh-$d-truth-$filter.png" \
        --camera "$out/$mesh-$d-camera.json" --mask both --max-mean "$bound"
    done
  done
  # The baked textured mesh against its original, both rendered at 4x4 supersampling (what
  # each file shows, without the aliasing of thin lines at one sample per pixel).
  name="textured-$d-original" three --glb "$out/in/textured-original.glb" --camera "$out/textured-$d-camera.json" \
    --supersample 4 --out "$out/textured-$d-original.png"
  name="textured-$d-fallback-vs-original" three --glb "$out/textured-unlit.glb" --camera "$out/textured-$d-camera.json" \
    --supersample 4 --out "$out/textured-$d-fallback-ss.png" --reference "$out/textured-$d-original.png" --mask both --max-mean 4
  name="textured-$d-plugin-vs-original" three --glb "$out/textured-unlit.glb" --camera "$out/textured-$d-camera.json" \
    --supersample 4 --plugin --out "$out/textured-$d-plugin-ss.png" --reference "$out/textured-$d-original.png" --mask both --max-mean 4
  name="textured-$d-original-1x" three --glb "$out/in/textured-original.glb" --camera "$out/textured-$d-camera.json" \
    --out "$out/textured-$d-original-1x.png" --reference "$out/textured-$d-original.png" --mask both --max-mean 255 --max-bad-fraction 1
done
step "three.js MeshStandardMaterial (PBR, one light at the eye) against our lit render (lavapipe)"
# builtin:material (every channel painted: metal, glossy to rough, emission, strong bumps) in
# glTF PBR with its normal texture and tangents, lit by a point light at the eye (--lit: the
# camera file's headlight) against our PBR shading without the environment, both at 4x4
# samples per pixel averaged down. Not exact: three.js uses the height-correlated Smith term
# (ours: glTF's separable one), no (1 - F) on the diffuse, a roughness floor of 0.0525 (ours
# 0.03) raised by its normals' screen derivatives, and filters the 8-bit normal texture with
# its own mips where we differentiate the height at the trilinear level. Measured mean
# 3.1 / 4.2 / 7.9 (close / whole / small); the normal texture with its green flipped measured
# 27 close up.
# lit_vs_three NAME "CLOSE WHOLE SMALL" SOURCE [IMPORT OPTIONS...]: NAME.glb drawn by three.js
# against our render of SOURCE (with its import options) at the three distances, each within
# its bound on the mean.
lit_vs_three() {
  local file=$1
  local -a bounds=($2)
  shift 2
  local -a dists=("close 0.3" "whole 1.0" "small 5.0")
  for i in 0 1 2; do
    local d=${dists[$i]% *} zoom=${dists[$i]#* }
    "$bin" render "$@" -o "$out/$file-$d-ours4.png" --size 2560x1920 --shading pbr --no-environment \
      --filter trilinear --camera "30,20,$zoom" --camera-json "$out/$file-$d-camera4.json" > /dev/null 2>&1
    name="$file-$d-lit" three --glb "$out/$file.glb" --camera "$out/$file-$d-camera4.json" --lit --downsample 4 \
      --out "$out/$file-$d-lit.png" --reference "$out/$file-$d-ours4.png" --mask both --max-mean "${bounds[$i]}" \
      --max-bad-fraction 0.15
  done
}
lit_vs_three material "5 6 11" builtin:material
# The same on the 202k-face dragon with its random material per vertex: half the vertices
# metal, roughness down to 0 (three.js's floor and its normals' derivatives widen the
# sharpest highlights), a height that changes at every vertex (faceted bumps). Measured mean
# 8.9 / 8.4 / 15.5 (close / whole / small; bad pixels 5.5 / 2.3 / 6.6 %); the export of
# another seed (random:2) against this render measured 53.7 close up and 43.2 whole.
lit_vs_three dragon-material "12 12 20" "$dragon" "${dragon_material[@]}"
if [ -n "$report" ]; then
  node tests/browser/export-report.mjs "$out" > "$report"
  echo "wrote $report"
fi
step "export checks passed"
