# Shared settings of the project's scripts. Source it; it does not run anything heavy.
# Build output lives outside the clone so that repeated CI runs and fresh clones share it.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/meshcolor-studio/target}"
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"
mkdir -p "$CARGO_TARGET_DIR"

# Prints a timestamped step header on stderr.
step() { printf '\n==> [%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

# The pinned toolchain (rust-toolchain.toml) with the wasm32 target; idempotent.
ensure_rust_targets() {
  if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
    step "installing the wasm32-unknown-unknown target"
    rustup target add wasm32-unknown-unknown
  fi
}
