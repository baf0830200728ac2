#!/usr/bin/env bash
# The one install command: the gyroflex command, the FMU library it packages,
# and the gyroflex Python package (gyroflex.campaign, gyroflex-campaign):
#   bash scripts/install.sh PREFIX        (for example ~/gyroflex)
# 1. builds gyroflex and the FMU library in release (cargo build --release
#    --workspace: the crates Cargo.lock names) and copies
#      target/release/gyroflex            -> PREFIX/bin/gyroflex
#      target/release/libgyroflex_fmu.so  -> PREFIX/lib/gyroflex/libgyroflex_fmu.so
#    (`gyroflex build` finds the library at ../lib/gyroflex next to its own
#    folder, so it packages FMUs from any folder with the source tree gone);
# 2. installs the Python package of ./python with its dependencies (from
#    PyPI: dask[distributed], fmpy, numpy, pyarrow, matplotlib) into a venv:
#    PREFIX itself when PREFIX is a venv, new or empty (python3 -m venv
#    PREFIX: then PREFIX/bin/python imports gyroflex and finds
#    PREFIX/bin/gyroflex), else PREFIX/lib/gyroflex/venv, linked as
#    PREFIX/bin/gyroflex-campaign (a PREFIX such as ~/.local is never turned
#    into a venv: its bin/python would shadow the system's).
set -euo pipefail
if [ "$#" -ne 1 ]; then
    echo "usage: bash scripts/install.sh PREFIX" >&2
    exit 2
fi
mkdir -p "$1"
prefix="$(cd "$1" && pwd)"
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
python="${PYTHON:-python3}"

if [ -f "$prefix/pyvenv.cfg" ] || [ -z "$(ls -A "$prefix")" ]; then
    venv="$prefix"
else
    venv="$prefix/lib/gyroflex/venv"
fi

echo "== cargo build --release --workspace"
cargo build --release --workspace
mkdir -p "$prefix/bin" "$prefix/lib/gyroflex"
if [ ! -x "$venv/bin/python" ]; then
    echo "== $python -m venv $venv"
    "$python" -m venv "$venv"
fi
install -m 755 "$target/release/gyroflex" "$prefix/bin/gyroflex"
install -m 644 "$target/release/libgyroflex_fmu.so" "$prefix/lib/gyroflex/libgyroflex_fmu.so"

echo "== $venv/bin/pip install ./python (and its dependencies)"
# A copy of ./python: pip's build writes build/ and *.egg-info beside the
# sources, which must not touch the work tree.
src="$(mktemp -d)"
trap 'rm -rf "$src"' EXIT
cp -r python/. "$src/"
rm -rf "$src/build" "$src"/*.egg-info
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "$src"
if [ "$venv" != "$prefix" ]; then
    ln -sf "$venv/bin/gyroflex-campaign" "$prefix/bin/gyroflex-campaign"
fi

echo "installed $prefix/bin/gyroflex, $prefix/lib/gyroflex/libgyroflex_fmu.so,"
echo "          the gyroflex Python package in $venv ($venv/bin/python -c 'import gyroflex')"
echo "          and $prefix/bin/gyroflex-campaign"
case ":$PATH:" in
    *":$prefix/bin:"*) ;;
    *) echo "note: $prefix/bin is not on PATH" ;;
esac
