#!/usr/bin/env bash
# Route B for the wasm32 target, used by setup.sh only when `rustup target add` cannot
# download: Debian's rustc-web 1.96 with a wasm32 std built from rust-web-src.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends rustc-web cargo-web rust-web-src lld-22 >/dev/null
ln -sf /usr/bin/lld-22 /usr/local/bin/rust-lld
rustup toolchain list | grep -q '^web196' || rustup toolchain link web196 /usr
sysroot=$(rustc +web196 --print sysroot)
dest="$sysroot/lib/rustlib/wasm32-unknown-unknown/lib"
stamp="$dest/.spaceframe-stamp"
want=$(rustc +web196 -vV)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  work=$(mktemp -d)
  cargo +web196 init --lib --name wasmstd "$work" -q
  printf '\n[lib]\ncrate-type = ["cdylib"]\n' >> "$work/Cargo.toml"
  (cd "$work" && RUSTC_BOOTSTRAP=1 RUSTFLAGS="-Cembed-bitcode=yes" cargo +web196 build --release \
    --target wasm32-unknown-unknown -Zbuild-std=std,panic_abort,test,proc_macro)
  mkdir -p "$dest"
  cp "$work"/target/wasm32-unknown-unknown/release/deps/lib*.rlib "$dest/"
  echo "$want" > "$stamp"
  rm -rf "$work"
  cargo clean -q 2>/dev/null || true
fi
# Later cargo and wasm-pack calls use this toolchain.
echo 'export RUSTUP_TOOLCHAIN=web196' > "$(dirname "$0")/../target/.rustup-toolchain.sh" 2>/dev/null || true
