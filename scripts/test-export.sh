#!/usr/bin/env bash
# The export checks: the CLI converts several meshes with several options, the Khronos
# glTF-Validator must report 0 errors on every file, and three.js's GLTFLoader in headless
# Chromium must draw exported GLBs like our own renderer (lavapipe) does.
# Writes everything to target/test-output/export/.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
ensure_apt_packages chromium
(cd tests/browser && npm ci --no-audit --no-fund --silent)
cargo build -p meshcolor-studio --locked
bin="$CARGO_TARGET_DIR/debug/meshcolor-studio"
out=target/test-output/export
rm -rf "$out" && mkdir -p "$out"

step "export cases"
"$bin" convert builtin:bunny -o "$out/bunny.glb"
"$bin" convert builtin:bunny -o "$out/bunny-unlit.glb" --unlit
"$bin" convert builtin:bunny -o "$out/bunny-project.glb" --format project
"$bin" convert builtin:torus -o "$out/torus.gltf" --all-levels
"$bin" convert builtin:torus -o "$out/torus-unlit.glb" --unlit
"$bin" convert builtin:torus -o "$out/torus-level2.glb" --level 2
"$bin" convert builtin:torus -o "$out/torus-vertex-colors.glb" --format vertex-colors
"$bin" convert builtin:torus -o "$out/torus-plain.glb" --format plain
"$bin" convert builtin:bunny -o "$out/bunny-density.glb" --texel-density 40 --padding 4
# Re-import an export (welds the split vertices, bakes the texture) and export it again.
"$bin" convert "$out/bunny.glb" -o "$out/bunny-rebaked.glb"

step "glTF-Validator on every exported file"
GLTF_VALIDATOR_REPORT="$out/gltf-validator.json" node tests/browser/gltf-validate.mjs \
  "$out"/bunny.glb "$out"/bunny-unlit.glb "$out"/bunny-project.glb "$out"/torus.gltf \
  "$out"/torus-unlit.glb "$out"/torus-level2.glb "$out"/torus-vertex-colors.glb \
  "$out"/torus-plain.glb "$out"/bunny-density.glb "$out"/bunny-rebaked.glb

step "three.js GLTFLoader (headless Chromium, WebGL2) against our render (lavapipe)"
for case in "bunny 30,20,0.8" "torus -20,35,0.9"; do
  set -- $case
  "$bin" render "builtin:$1" -o "$out/$1-ours.png" --size 640x480 --unlit --filter trilinear \
    --camera "$2" --camera-json "$out/$1-camera.json"
  node tests/browser/three-render.mjs --glb "$out/$1-unlit.glb" --camera "$out/$1-camera.json" \
    --out "$out/$1-three.png" --reference "$out/$1-ours.png" | tee "$out/$1-three.json"
done
step "export checks passed"
