#!/usr/bin/env bash
# The stress tests' figures (core/tests/stress_scale.rs: a million random triangles through
# every stage, a thousand painted refine/coarsen cycles), run in a release build with their
# timings, into docs/bench/stress.md. The test suite runs the same tests (debug build) for
# correctness; this records what they print.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
log=$(mktemp)
cargo test --release --locked -p meshcolors --test stress_scale -- --nocapture --test-threads 1 2>&1 | tee "$log" >&2
{
  echo "# Stress tests"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(date -u +%F); release build, one test at a time. Command: \`bash scripts/bench-stress.sh\` (the tests of \`core/tests/stress_scale.rs\`, what they print):"
  echo
  grep -oE '(1e6 triangles|1000 painted).*' "$log" | sed 's/^/- /'
} > docs/bench/stress.md
rm -f "$log"
cat docs/bench/stress.md
