#!/usr/bin/env bash
# Builds the browser version of Meshcolor Studio and serves it on http://127.0.0.1:8080
# (PORT to change). Installs what the build needs when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build-web.sh
port="${PORT:-8080}"
echo "Meshcolor Studio: open http://127.0.0.1:$port/ (Ctrl+C to stop)"
exec python3 -m http.server "$port" --bind 127.0.0.1
