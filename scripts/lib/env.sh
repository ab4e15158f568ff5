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

# Runs a command as root (directly, or through sudo when available).
as_root() {
  if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "need root to run: $*" >&2; return 1; fi
}

# Debian packages, installed when missing; idempotent.
ensure_apt_packages() {
  local missing=()
  for p in "$@"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
  if [ ${#missing[@]} -gt 0 ]; then
    step "installing ${missing[*]}"
    as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# Mesa's lavapipe (software Vulkan) for the GPU tests, selected as the only Vulkan driver.
ensure_lavapipe() {
  ensure_apt_packages mesa-vulkan-drivers libvulkan1
  local icd
  icd=$(ls /usr/share/vulkan/icd.d/lvp_icd.*.json 2>/dev/null | head -n 1)
  [ -n "$icd" ] || { echo "lavapipe's ICD file is missing after installing mesa-vulkan-drivers" >&2; return 1; }
  export VK_ICD_FILENAMES="${VK_ICD_FILENAMES:-$icd}"
  export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/meshcolor-xdg-$(id -u)}"
  mkdir -p "$XDG_RUNTIME_DIR" && chmod 0700 "$XDG_RUNTIME_DIR"
}

# wasm-bindgen-cli of exactly the wasm-bindgen crate's version (Cargo.lock); idempotent.
ensure_wasm_bindgen() {
  local version
  version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p' | head -n1)
  if ! command -v wasm-bindgen >/dev/null || [ "$(wasm-bindgen --version | awk '{print $2}')" != "$version" ]; then
    step "installing wasm-bindgen-cli $version (about 3 minutes)"
    cargo install wasm-bindgen-cli --version "$version"
  fi
}
