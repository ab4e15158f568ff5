#!/usr/bin/env bash
# Fuzzes every importer and the project reader for a bounded time (not part of CI): a stable
# mutation fuzzer (bench/src/bin/fuzz_io.rs) that needs nothing beyond the project's toolchain.
# The coverage-guided libFuzzer targets are scripts/cargo-fuzz.sh. Inputs that panic are saved
# to io/tests/fuzz-regressions/, which the test suite replays.
# Usage: bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (targets: ply obj gltf project snapshot)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
cargo run --release --locked -p meshcolors-bench --bin fuzz_io -- "${1:-60}" "${@:2}"
