#!/usr/bin/env bash
# Installs the gyroflex command and the FMU library it packages:
#   bash scripts/install.sh PREFIX        (for example ~/.local)
# builds both in release (cargo build --release --workspace; nothing else is
# installed or downloaded beyond the crates Cargo.lock names) and copies
#   target/release/gyroflex            -> PREFIX/bin/gyroflex
#   target/release/libgyroflex_fmu.so  -> PREFIX/lib/gyroflex/libgyroflex_fmu.so
# `gyroflex build` then packages FMUs from any folder, with the source tree
# gone (it finds the library at ../lib/gyroflex next to its own folder).
set -euo pipefail
if [ "$#" -ne 1 ]; then
    echo "usage: bash scripts/install.sh PREFIX" >&2
    exit 2
fi
prefix="$1"
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
echo "== cargo build --release --workspace"
cargo build --release --workspace
mkdir -p "$prefix/bin" "$prefix/lib/gyroflex"
install -m 755 "$target/release/gyroflex" "$prefix/bin/gyroflex"
install -m 644 "$target/release/libgyroflex_fmu.so" "$prefix/lib/gyroflex/libgyroflex_fmu.so"
echo "installed $prefix/bin/gyroflex and $prefix/lib/gyroflex/libgyroflex_fmu.so"
case ":$PATH:" in
    *":$prefix/bin:"*) ;;
    *) echo "note: $prefix/bin is not on PATH" ;;
esac
