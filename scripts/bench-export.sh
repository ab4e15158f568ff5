#!/usr/bin/env bash
# The export checks (scripts/test-export.sh) with their figures written to
# docs/bench/export-three.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/test-export.sh --report docs/bench/export-three.md
