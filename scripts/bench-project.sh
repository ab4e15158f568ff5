#!/usr/bin/env bash
# Project file size and save time: `meshcolor-studio convert ... --format project` (release
# build) on the bunny at R = 4, 16, 64 and on the 202 520-face dragon scan (vertex colors,
# R = 1), timed by the CLI's own "done: ... in S s" line; writes docs/bench/project.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
cargo build --release -p meshcolor-studio --locked
bin="$CARGO_TARGET_DIR/release/meshcolor-studio"
work=target/bench-project
rm -rf "$work" && mkdir -p "$work"
dragon=$(bash scripts/fetch-dragon.sh res2)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
{
  echo "# Project files: size and save time"
  echo
  echo "Machine: $cpu, $(nproc) cores; release build. Command: \`bash scripts/bench-project.sh\` (\`meshcolor-studio convert IN --format project -o OUT\`; the write time is the CLI's own, from the opened document to the file written: mip chain, atlas layout and texture, PNG, GLB, atomic save)."
  echo "The project's base-color texture (what other viewers show) is one level of the runtime atlas; the document itself is the MESHCOLOR_document extension (every sample, bit for bit)."
  echo
  echo "| input | faces | samples | raw samples (8 B each) | project file | ratio | write time |"
  echo "|---|---|---|---|---|---|---|"
  row() { # label, slug, input, extra convert arguments...
    local label=$1 slug=$2 input=$3; shift 3
    local log out info samples bytes seconds
    log=$("$bin" convert "$input" -o "$work/$slug.meshcolor.glb" --format project "$@" 2>&1)
    out=$(echo "$log" | sed -n 's/^wrote \(.*\) (\([0-9]*\) bytes)$/\1/p' | tail -n1)
    bytes=$(stat -c %s "$out")
    info=$("$bin" info "$out" 2>&1)
    faces=$(echo "$info" | sed -n 's/.*faces: *\([0-9]*\).*/\1/p' | head -n1)
    samples=$(echo "$info" | sed -n 's/^samples: *\([0-9]*\).*/\1/p' | head -n1)
    seconds=$(echo "$log" | sed -n 's/^done: .* in \([0-9.]*\) s$/\1/p' | tail -n1)
    echo "| $label | $faces | $samples | $(( samples * 8 )) B | $bytes B | $(awk -v a="$bytes" -v b="$samples" 'BEGIN { printf "%.2f", a / (8 * b) }') | $seconds s |"
  }
  row "bunny, R = 4" bunny4 builtin:bunny --resolution 4
  row "bunny, R = 16" bunny16 builtin:bunny --resolution 16
  row "bunny, R = 64" bunny64 builtin:bunny --resolution 64
  row "dragon scan (vertex colors)" dragon "$dragon"
} > docs/bench/project.md.part
mv docs/bench/project.md.part docs/bench/project.md
cat docs/bench/project.md
