#!/usr/bin/env bash
# The single test command: Rust tests, then the packaged FMUs in fmpy.
#   bash scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# The `fmi` crate (a second importer, in a Rust test) generates its bindings
# with bindgen, which needs libclang. When it is missing this script runs
# scripts/install-test-deps.sh, which prints apt's plan (every package it
# would install or upgrade) before installing libclang-dev; with
# GYROFLEX_NO_APT=1 it stops instead and says so.
if ! ldconfig -p 2>/dev/null | grep -q 'libclang\(-[0-9.]*\)\?\.so'; then
    if [ "${GYROFLEX_NO_APT:-0}" = 1 ]; then
        echo "error: libclang is missing (bindgen in the fmi crate needs it); run" >&2
        echo "       bash scripts/install-test-deps.sh   (apt-get install libclang-dev)" >&2
        exit 1
    fi
    echo "== libclang is missing: bash scripts/install-test-deps.sh (set GYROFLEX_NO_APT=1 to stop here instead)"
    bash scripts/install-test-deps.sh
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
[ "$rc" = 0 ] || exit "$rc"

# The installed command away from the source tree: scripts/install.sh into a
# fresh prefix, then `gyroflex build` in an empty folder (the packager finds
# PREFIX/lib/gyroflex/libgyroflex_fmu.so) and the FMU simulated in fmpy.
echo "== scripts/install.sh into a fresh prefix; build and simulate from elsewhere"
prefix="$fmus/prefix"
bash scripts/install.sh "$prefix"
venv_python="$PWD/.venv/bin/python"
(
    mkdir -p "$fmus/elsewhere" && cd "$fmus/elsewhere"
    "$prefix/bin/gyroflex" build -o bus.fmu 2>&1 | tee build.log
    if grep -q "cargo build" build.log || ! grep -q "$prefix/lib/gyroflex/libgyroflex_fmu.so" build.log; then
        echo "error: the installed gyroflex did not bundle the installed library" >&2
        exit 1
    fi
    "$venv_python" -m fmpy simulate bus.fmu --stop-time 1 --output-interval 0.1 --output-file r.csv
    rows=$(grep -vc '^"time"' r.csv)
    if [ "$rows" -lt 11 ]; then
        echo "error: fmpy wrote $rows rows of the installed FMU" >&2
        exit 1
    fi
    echo "ok: installed gyroflex packaged an FMU from $PWD; fmpy simulated $rows rows"
)
