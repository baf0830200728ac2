#!/usr/bin/env bash
# The single test command: Rust tests, then the packaged FMUs in fmpy.
#   bash scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# The `fmi` crate (a second importer, in a Rust test) generates its bindings
# with bindgen, which needs libclang. CI runs as root: install it if missing.
if ! ldconfig -p 2>/dev/null | grep -q 'libclang\(-[0-9.]*\)\?\.so'; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "== installing libclang-dev (for bindgen in the fmi crate)"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev
    else
        echo "error: libclang is missing; install libclang-dev" >&2
        exit 1
    fi
fi

# Release: the physics tests integrate long, tight-tolerance runs that an
# unoptimised build takes minutes over, and the FMUs are packaged from the
# release build anyway.
echo "== release build (gyroflex and libgyroflex_fmu.so)"
cargo build --release --workspace

echo "== cargo test --workspace --release"
cargo test --workspace --release

if [ ! -x .venv/bin/python ]; then
    echo "== creating .venv"
    python3 -m venv .venv
fi
echo "== Python packages (scripts/python-requirements.txt: fmpy, pytest, numpy, scipy)"
.venv/bin/pip install --quiet -r scripts/python-requirements.txt

fmus="$(mktemp -d)"
trap 'rm -rf "$fmus"' EXIT
echo "== packaging every model into $fmus"
for m in models/*.toml; do
    target/release/gyroflex build "$m" -o "$fmus/$(basename "$m" .toml).fmu"
done

echo "== pytest tests/python"
set +e
GYROFLEX_BIN="$PWD/target/release/gyroflex" GYROFLEX_FMU_DIR="$fmus" \
    .venv/bin/python -m pytest -q tests/python
rc=$?
set -e
if [ "$rc" = 5 ]; then
    echo "error: pytest collected no tests" >&2
    exit 1
fi
exit "$rc"
