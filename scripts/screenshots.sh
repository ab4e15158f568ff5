#!/usr/bin/env bash
# Screenshots of the app for the README: the native window under Xvfb (lavapipe Vulkan) and
# the browser build in headless Chromium (from the end-to-end test's first frame).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
ensure_apt_packages xvfb imagemagick xauth
mkdir -p docs/screenshots
step "native window under Xvfb"
cargo build --release -p meshcolor-studio --locked
display=":$((90 + RANDOM % 9))"
Xvfb "$display" -screen 0 1280x820x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $app $xvfb 2>/dev/null || true' EXIT
sleep 1
DISPLAY="$display" WAYLAND_DISPLAY= WGPU_BACKEND=vulkan "$CARGO_TARGET_DIR/release/meshcolor-studio" >/tmp/meshcolor-native.log 2>&1 &
app=$!
sleep "${SCREENSHOT_WAIT:-12}"
DISPLAY="$display" import -window root docs/screenshots/native.png
kill $app || true
step "browser (WebGPU and WebGL2) via the end-to-end test"
bash scripts/test-browser.sh
cp target/test-output/browser-webgpu-painted.png docs/screenshots/browser-webgpu.png
cp target/test-output/browser-webgl2-first-frame.png docs/screenshots/browser-webgl2.png
echo "wrote docs/screenshots/{native,browser-webgpu,browser-webgl2}.png"
