#!/usr/bin/env bash
# Builds the browser app and serves it on 127.0.0.1. The app arrives with issue 7 (the
# egui painting app); until then this says so and exits without error.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "Meshcolor Studio's browser app is not built yet: the core library (core/) is what exists so far."
echo "Run the test suite with: bash scripts/test.sh"
