#!/usr/bin/env bash
# Coverage-guided fuzzing with cargo-fuzz (libFuzzer, AddressSanitizer) of every importer and
# the project reader, each for a bounded time (not part of CI). Uses the nightly toolchain when
# one is installed, else stable with RUSTC_BOOTSTRAP=1 (cargo-fuzz passes -Z flags). Corpora
# start from the stable fuzzer's seeds and grow in target/fuzz-corpus/; a crash input is
# copied to io/tests/fuzz-regressions/TARGET-HASH.bin, which the test suite replays.
# Usage: bash scripts/cargo-fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (ply obj gltf project snapshot)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ply obj gltf project snapshot)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --version 0.13.2
if rustup toolchain list | grep -q '^nightly'; then
  fuzz=(cargo +nightly fuzz)
else
  export RUSTC_BOOTSTRAP=1
  fuzz=(cargo fuzz)
fi
corpus=target/fuzz-corpus
cargo run --release --locked -p meshcolors-bench --bin fuzz_io -- --write-seeds "$corpus"
# cargo-fuzz builds in fuzz/target unless told otherwise; keep it with the other builds.
export CARGO_TARGET_DIR="$CARGO_TARGET_DIR/fuzz"
crashes=0
# The table goes to stdout and, with its machine and command, to docs/bench/cargo-fuzz.md.
report=$(mktemp)
exec 3>&1
exec > >(tee "$report")
finish() {
  status=$?
  exec >&3
  sleep 0.2
  {
    echo "# Coverage-guided fuzzing of the importers (cargo-fuzz, libFuzzer with AddressSanitizer)"
    echo
    echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%F). Command: \`bash scripts/cargo-fuzz.sh $seconds ${targets[*]}\`; corpora in target/fuzz-corpus/ grow between runs."
    echo
    cat "$report"
  } > docs/bench/cargo-fuzz.md
  rm -f "$report"
  exit "$status"
}
trap finish EXIT
echo "| target | corpus | executions | seconds | exec/s | crashes |"
echo "|---|---|---|---|---|---|"
for t in "${targets[@]}"; do
  log=$(mktemp)
  status=0
  "${fuzz[@]}" run --fuzz-dir fuzz "$t" "$corpus/$t" -- -max_total_time="$seconds" -print_final_stats=1 \
    -close_fd_mask=3 >"$log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  secs=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$seconds")
  found=0
  for a in fuzz/artifacts/"$t"/crash-* fuzz/artifacts/"$t"/oom-* fuzz/artifacts/"$t"/timeout-*; do
    [ -e "$a" ] || continue
    found=$((found + 1))
    name="$t-$(sha256sum "$a" | cut -c1-16).bin"
    cp "$a" "io/tests/fuzz-regressions/$name"
    echo "CRASH in $t: $(basename "$a") saved as io/tests/fuzz-regressions/$name" >&2
    rm -f "$a"
  done
  if [ "$status" -ne 0 ] && [ "$found" -eq 0 ]; then
    tail -30 "$log" >&2
    echo "cargo fuzz run $t failed (status $status)" >&2
    exit 1
  fi
  crashes=$((crashes + found))
  echo "| $t | $(ls "$corpus/$t" | wc -l) | $runs | $secs | $(( runs / (secs > 0 ? secs : 1) )) | $found |"
  rm -f "$log"
done
[ "$crashes" -eq 0 ]
