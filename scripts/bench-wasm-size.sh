#!/usr/bin/env bash
# The browser build's size and start time with and without binaryen's wasm-opt -O2: builds
# web/pkg both ways (and leaves the default build, without, in web/pkg), loads each 5 times in headless Chromium (WebGL2, tests/browser/load-time.mjs)
# and writes docs/bench/wasm-size.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_apt_packages chromium
(cd tests/browser && npm ci --no-audit --no-fund --silent)
work=target/wasm-size
rm -rf "$work" && mkdir -p "$work"
MESHCOLORS_WASM_OPT=0 bash scripts/build-web.sh
cp -r web/pkg "$work/plain"
start=$(date +%s)
MESHCOLORS_WASM_OPT=1 bash scripts/build-web.sh
opt_s=$(( $(date +%s) - start ))
cp -r web/pkg "$work/opt"
MESHCOLORS_WASM_OPT=0 bash scripts/build-web.sh
step "load times"
plain=$(node tests/browser/load-time.mjs "$work/plain" --runs 5)
opt=$(node tests/browser/load-time.mjs "$work/opt" --runs 5)
gz() { gzip -9 -c "$1" | wc -c; }
node -e '
const [plain, opt, gzPlain, gzOpt, optS, machine] = process.argv.slice(1);
const p = JSON.parse(plain), o = JSON.parse(opt);
const mib = (b) => (b / 1048576).toFixed(2);
const row = (name, r, gz) => `| ${name} | ${mib(r.wasm_bytes)} MiB | ${mib(gz)} MiB | ${r.first_frame_ms_median} ms | ${r.first_frame_ms_min}–${r.first_frame_ms_max} ms |`;
console.log(`# The browser build: size and start

Machine: ${machine}. Command: \`bash scripts/bench-wasm-size.sh\`. The release wasm after wasm-bindgen, as \`scripts/build-web.sh\`
writes it, without and with binaryen 132 (npm) \`wasm-opt -O2\` (\`MESHCOLORS_WASM_OPT=1 bash scripts/build-web.sh\`; it took ${optS} s
here, build included; off by default, since here it delays the first frame more than it saves). *gzip -9*: what a server that compresses sends. *First frame*: headless Chromium (WebGL2 on SwiftShader), a fresh
profile, page served from 127.0.0.1, navigation to the first drawn frame of the default scene, ${p.runs} loads each.

| build | wasm | gzip -9 | first frame (median) | first frame (min–max) |
|---|---|---|---|---|
${row("without wasm-opt", p, Number(gzPlain))}
${row("wasm-opt -O2", o, Number(gzOpt))}
`);' "$plain" "$opt" "$(gz "$work/plain/meshcolor_studio_bg.wasm")" "$(gz "$work/opt/meshcolor_studio_bg.wasm")" "$opt_s" "$(uname -srm)" > docs/bench/wasm-size.md
cat docs/bench/wasm-size.md
