#!/usr/bin/env bash
# Installs everything spaceframe needs on a fresh Debian 12 machine (run as root).
# Idempotent: every step checks first, so a second run takes seconds.
# See ARCHITECTURE.md ("Toolchain") for why each step is done this way.
set -euo pipefail
cd "$(dirname "$0")/.."

WASM_PACK_VERSION=0.15.1
log() { printf '[setup] %s\n' "$*"; }

# --- 1. Debian packages: Chromium + ChromeDriver for headless tests --------------------
need_apt=()
[ -x /usr/bin/chromium ] || need_apt+=(chromium)
[ -x /usr/bin/chromedriver ] || need_apt+=(chromium-driver)
command -v gzip >/dev/null || need_apt+=(gzip)
# The meshopt crate (GLB compression) compiles C++; python3 serves the static-site test.
command -v c++ >/dev/null || need_apt+=(g++)
command -v python3 >/dev/null || need_apt+=(python3)
if [ ${#need_apt[@]} -gt 0 ]; then
  log "apt-get install ${need_apt[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

# --- 2. The wasm32 target -----------------------------------------------------------------
if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  log "rustup target add wasm32-unknown-unknown"
  if ! rustup target add wasm32-unknown-unknown; then
    log "rustup could not download the target: using Debian's rustc-web (route B)"
    mkdir -p target && bash scripts/setup-wasm-std-debian.sh
  fi
fi

# --- 2b. rustfmt and clippy (the test command checks formatting and lints) ------------
for c in rustfmt clippy; do
  if ! rustup component list --installed 2>/dev/null | grep -q "^$c"; then
    log "rustup component add $c"
    rustup component add "$c" || log "could not add $c: the test command skips its check"
  fi
done

# --- 3. wasm-pack and wasm-bindgen-cli (exactly the version in Cargo.lock) --------------
if [ "$(wasm-pack --version 2>/dev/null || true)" != "wasm-pack $WASM_PACK_VERSION" ]; then
  log "cargo install wasm-pack $WASM_PACK_VERSION"
  cargo install wasm-pack --locked --version "$WASM_PACK_VERSION"
fi
WB_VERSION=$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/version = |"/,""); print; exit}' Cargo.lock)
if [ -z "$WB_VERSION" ]; then echo "[setup] cannot read wasm-bindgen version from Cargo.lock" >&2; exit 1; fi
if [ "$(wasm-bindgen --version 2>/dev/null || true)" != "wasm-bindgen $WB_VERSION" ]; then
  log "cargo install wasm-bindgen-cli $WB_VERSION"
  # Not --locked: its lock file pins a webpki-roots release the registry lacks.
  cargo install wasm-bindgen-cli --version "$WB_VERSION" --force
fi

# --- 4. npm dev dependencies (playwright-core, gltf-validator, binaryen for wasm-opt) ---
if [ ! -f node_modules/.stamp ] || ! cmp -s package-lock.json node_modules/.stamp; then
  log "npm ci"
  npm ci --no-audit --no-fund --loglevel=error
  cp package-lock.json node_modules/.stamp
fi
log "ok"
