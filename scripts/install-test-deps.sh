#!/usr/bin/env bash
# The one system package the tests need: libclang (the `fmi` crate, a second
# FMU importer in fmu/tests/fmu_rust_fmi.rs, generates its FMI bindings with
# bindgen, which loads libclang). Installs Debian's libclang-dev with apt-get
# if no libclang is found; prints apt's plan first (the packages it would
# install or upgrade), so nothing changes unannounced.
#   bash scripts/install-test-deps.sh          # as root (or with sudo)
set -euo pipefail
if ldconfig -p 2>/dev/null | grep -q 'libclang\(-[0-9.]*\)\?\.so'; then
    echo "libclang is installed: nothing to do"
    exit 0
fi
if ! command -v apt-get >/dev/null; then
    echo "error: libclang is missing and apt-get is not available; install libclang (clang's shared library) with your package manager" >&2
    exit 1
fi
sudo=""
if [ "$(id -u)" != 0 ]; then
    sudo="sudo"
fi
echo "== apt-get update"
$sudo apt-get update -qq
echo "== apt-get would install or upgrade for libclang-dev:"
apt-get install -s libclang-dev | grep -E '^(Inst|Conf)' | sed 's/^/   /' || true
echo "== installing libclang-dev"
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq libclang-dev
