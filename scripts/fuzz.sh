#!/usr/bin/env bash
# Fuzzes every importer and the project reader for a bounded time (not part of CI): a stable
# mutation fuzzer (bench/src/bin/fuzz_io.rs) that needs nothing beyond the project's toolchain.
# The coverage-guided libFuzzer targets are scripts/cargo-fuzz.sh. Inputs that panic are saved
# to io/tests/fuzz-regressions/, which the test suite replays.
# Usage: bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (targets: ply obj gltf project snapshot)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
# The table goes to stdout and, with its machine and command, to docs/bench/fuzz.md.
cargo build --release --locked -p meshcolors-bench --bin fuzz_io
table=$(mktemp)
status=0
"$CARGO_TARGET_DIR/release/fuzz_io" "${1:-60}" "${@:2}" | tee "$table" || status=$?
{
  echo "# Mutation fuzzing of the importers"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%F). Command: \`bash scripts/fuzz.sh $*\` (bench/src/bin/fuzz_io.rs: seeds mutated byte-wise and structurally, each input through its importer; a panic is a crash)."
  echo
  cat "$table"
} > docs/bench/fuzz.md
rm -f "$table"
exit "$status"
