#!/usr/bin/env bash
# Install everything deltafmu needs to build and test on a fresh Debian machine:
# libclang (bindgen, for the fmi-sys / fmi crates) and a Python virtualenv
# (.venv, or $DELTAFMU_VENV) with the pinned FMI masters of scripts/requirements.txt.
# Idempotent: does nothing that is already done.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${DELTAFMU_VENV:-$root/.venv}"

have_libclang() {
    ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || ls /usr/lib/x86_64-linux-gnu/libclang*.so* >/dev/null 2>&1
}
if ! have_libclang; then
    echo "setup: installing libclang-dev (needed by bindgen)" >&2
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libclang-dev >/dev/null
fi

stamp="$venv/.requirements.sha"
want="$(sha256sum "$root/scripts/requirements.txt" | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "setup: creating Python virtualenv $venv" >&2
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$root/scripts/requirements.txt"
    echo "$want" > "$stamp"
fi
