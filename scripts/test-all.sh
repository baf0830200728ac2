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
echo "== Python packages (scripts/python-requirements.txt: fmpy, pytest, numpy, scipy; ./python with dask[distributed], pyarrow, matplotlib)"
.venv/bin/pip install --quiet -r scripts/python-requirements.txt
# Editable: the tests run the package's sources as they are in the work tree
# (the install test below installs a real copy into a fresh prefix).
.venv/bin/pip install --quiet -e ./python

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

# The one install command away from the source tree: scripts/install.sh into
# a fresh prefix (which it makes a venv holding the gyroflex Python package),
# then, in an empty folder with neither the work tree's target/ nor .venv on
# PATH and no GYROFLEX_BIN: the installed `gyroflex build` (bundling
# PREFIX/lib/gyroflex/libgyroflex_fmu.so), the same through the installed
# Python package (which finds PREFIX/bin/gyroflex as sys.prefix/bin), both
# FMUs simulated in the prefix's fmpy, and a tiny campaign with the installed
# gyroflex-campaign (a model file packaged on the fly, 2 local workers).
echo "== scripts/install.sh into a fresh prefix; build, simulate and run a campaign from elsewhere"
prefix="$fmus/prefix"
bash scripts/install.sh "$prefix"
cp models/bus_4vscmg.toml "$fmus/user_model.toml"
(
    mkdir -p "$fmus/elsewhere" && cd "$fmus/elsewhere"
    unset GYROFLEX_BIN GYROFLEX_FMU_DIR VIRTUAL_ENV PYTHONPATH
    export PATH=/usr/bin:/bin
    "$prefix/bin/gyroflex" build -o bus.fmu 2>&1 | tee build.log
    if grep -q "cargo build" build.log || ! grep -q "$prefix/lib/gyroflex/libgyroflex_fmu.so" build.log; then
        echo "error: the installed gyroflex did not bundle the installed library" >&2
        exit 1
    fi
    "$prefix/bin/python" - "$prefix" <<'PY'
import pathlib, sys
import gyroflex
prefix = pathlib.Path(sys.argv[1]).resolve()
where = pathlib.Path(gyroflex.__file__).resolve()
assert prefix in where.parents, f"gyroflex imported from {where}, not from the prefix {prefix}"
assert gyroflex.find_executable() == prefix / "bin" / "gyroflex", gyroflex.find_executable()
gyroflex.build_fmu(None, "bus_py.fmu")
print(f"ok: the installed Python package ({where}) packaged bus_py.fmu with {gyroflex.find_executable()}")
PY
    for fmu in bus.fmu bus_py.fmu; do
        "$prefix/bin/python" -m fmpy simulate "$fmu" --stop-time 1 --output-interval 0.1 --output-file r.csv
        rows=$(grep -vc '^"time"' r.csv)
        if [ "$rows" -lt 11 ]; then
            echo "error: fmpy wrote $rows rows of the installed $fmu" >&2
            exit 1
        fi
        echo "ok: fmpy simulated $rows rows of $fmu, packaged from $PWD"
    done
    cat > tiny.toml <<TOML
[campaign]
model = "$fmus/user_model.toml"
stop_time = 1.0
step = 0.1
runs = 4
seed = 1
[[dispersion]]
parameter = "cmg1.Omega0"
distribution = "uniform"
relative = 0.02
[[metric]]
name = "final_gamma"
output = "cmg1.gamma"
reduce = "final"
TOML
    "$prefix/bin/gyroflex-campaign" run tiny.toml -o tiny --workers 2
    "$prefix/bin/gyroflex-campaign" report tiny
    "$prefix/bin/python" - <<'PY'
import pyarrow.parquet as pq
d = pq.read_table("tiny/results.parquet").to_pydict()
assert d["run_id"] == [0, 1, 2, 3] and set(d["status"]) == {"ok"}, d
assert len(set(d["param.cmg1.Omega0"])) == 4
print("ok: the installed gyroflex-campaign ran 4 runs on 2 workers and wrote tiny/report.md")
PY
)
