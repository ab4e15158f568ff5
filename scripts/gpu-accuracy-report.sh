#!/usr/bin/env bash
# Runs the GPU accuracy tests on lavapipe in both sampler modes (default, and
# GALLIVM_PERF=no_aos_sampling for exact weights) and writes docs/bench/gpu-accuracy.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
out=docs/bench/gpu-accuracy.md
tmp=$(mktemp -d)
{
  echo "# GPU accuracy on lavapipe"
  echo
  echo "Made by \`bash scripts/gpu-accuracy-report.sh\` on $(date -u +%Y-%m-%d). Every atlas filter mode"
  echo "and format, rendered by the GPU, against the core's CPU sampler redoing the same lookups"
  echo "(\`tests/tests/filtering.rs\`); errors are the largest channel difference in linear [0, 1]."
  for mode in default no_aos_sampling; do
    if [ "$mode" = default ]; then unset GALLIVM_PERF; else export GALLIVM_PERF=$mode; fi
    MESHCOLORS_TEST_OUTPUT="$tmp/$mode" cargo test -q -p meshcolors-tests --locked --test precision --test filtering --test seams --test comparison_paths -- --nocapture 2> "$tmp/$mode.log" >/dev/null
    echo
    echo "## Sampler mode: $mode"
    echo
    echo "Adapter: $(grep -m1 'GPU tests on' "$tmp/$mode.log" | sed 's/GPU tests on: //')"
    echo
    echo "Sub-texel precision measured with a two-texel ramp (\`measure_subtexel_precision\`):"
    echo
    grep 'sub-texel precision' "$tmp/$mode.log" | sed 's/^/- /'
    echo
    cat "$tmp/$mode/filtering.md"
    echo
    echo "Seams and comparison paths:"
    echo
    grep -E '^(distance|strip|bunny|near|far|plain|partial)' "$tmp/$mode.log" | sed 's/^/- /'
  done
} > "$out"
echo "wrote $out"
