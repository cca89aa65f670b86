#!/usr/bin/env bash
# Install everything deltafmu needs to build, run and test on a fresh Debian machine, and check
# what it takes from the base image. Idempotent: what is already there is not installed again,
# so a second run costs about a second.
#
# What the project relies on outside cargo, and how each is ensured:
#   tool / file                      used by                                   ensured by
#   cargo, rustc (rustup)            everything                                base image (~/.cargo/bin; checked below)
#   libclang (the C API)             bindgen in fmi-sys / fmi build scripts    installed here (libclang-dev) unless
#                                                                              scripts/lib/libclang.sh finds one as bindgen would
#   cc (gcc), C headers              cc crate (master logger shim), C test     installed here (gcc, libc6-dev) if missing
#                                    FMUs of tests/ and benches/
#   nm (binutils)                    tests/fmi/symbols.rs                      installed here (binutils) if missing
#   git                              report.md's commit line (optional: the    installed here (git) if missing
#                                    report says "unknown" without it)
#   python3 with venv + ensurepip    the test virtualenv                       installed here (python3, python3-venv) if missing
#   a shared libpython               pythonfmu FMUs hosted by the Rust master  installed here (libpython3.X) if the venv's
#                                    (tests/master/pythonfmu.rs)               interpreter has none
#   fmpy, pythonfmu, pytest, numpy,  tests/python, scripts/gate_fmpy.py,       .venv from PyPI, pinned in
#   lxml                             the master-vs-fmpy tests                  scripts/requirements.txt
#   fonts                            plots                                     none needed: assets/fonts/DejaVuSans.ttf is in the repo
#   chromium (headless)              tests/animation (the HTML animation in a  installed here for the tests only
#                                    real browser: console, screenshots)       (DELTAFMU_SETUP_TESTS=1, set by test.sh) if no
#                                                                              chromium on PATH (~20 s: 124 MB, 414 MB on disk)
#   valgrind                         tests/fmi/unload.rs (load-run-unload      installed here for the tests only
#                                    cycles lose no memory)                    (DELTAFMU_SETUP_TESTS=1) if not on PATH
#   three.js                         deltafmu animate's HTML                   none needed: assets/three/ is in the repo
#   zip/unzip programs               nothing (the zip crate does it)           not needed
#   network                          crates.io (cargo), PyPI (pip), Debian     the registries this project's machines reach
#                                    (apt-get); nothing else is downloaded
#
# Environment: DELTAFMU_VENV (default .venv) is the virtualenv; DELTAFMU_SETUP_ROOT (default /)
# is the root under which libclang is looked for (tests point it at fake trees);
# DELTAFMU_SETUP_DRY_RUN=1 prints what would be installed instead of installing it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${DELTAFMU_VENV:-$root/.venv}"
dry_run="${DELTAFMU_SETUP_DRY_RUN:-0}"
# shellcheck source=scripts/lib/libclang.sh
source "$root/scripts/lib/libclang.sh"

say() { echo "setup: $*" >&2; }

# Debian packages to install, collected first so apt-get runs (and updates) once.
packages=()
need() { packages+=("$@"); }

command -v cargo >/dev/null 2>&1 || export PATH="$HOME/.cargo/bin:$PATH"
if ! command -v cargo >/dev/null 2>&1; then
    say "no cargo on PATH or in ~/.cargo/bin: install the Rust toolchain (https://rustup.rs) first"
    exit 1
fi

if lib=$(libclang_find "${DELTAFMU_SETUP_ROOT:-/}"); then
    [ "$dry_run" = 1 ] && say "libclang found: $lib"
else
    say "no libclang that bindgen can load (libclang-cpp does not count): will install libclang-dev"
    need libclang-dev
fi
command -v cc >/dev/null 2>&1 || need gcc
[ -f /usr/include/stdio.h ] || need libc6-dev
command -v nm >/dev/null 2>&1 || need binutils
command -v git >/dev/null 2>&1 || need git
# Only the test suite needs a browser: scripts/test.sh sets DELTAFMU_SETUP_TESTS=1.
if [ "${DELTAFMU_SETUP_TESTS:-0}" = 1 ]; then
    command -v chromium >/dev/null 2>&1 || need chromium
    command -v valgrind >/dev/null 2>&1 || need valgrind
fi

# The interpreter the virtualenv is made from: the first python3 on PATH (pyenv's or Debian's).
python=$(command -v python3 || true)
if [ -z "$python" ]; then
    need python3 python3-venv
elif ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
    need python3-venv
fi

# A shared libpython for the interpreter (pythonfmu slaves take the Python C API from their host).
python_has_libpython() {
    "$1" - <<'EOF' >/dev/null 2>&1
import os, sys, sysconfig as s
d, m = s.get_config_var("LIBDIR") or "", s.get_config_var("MULTIARCH") or ""
names = [s.get_config_var("LDLIBRARY"), s.get_config_var("INSTSONAME")]
ok = any(".so" in os.path.basename(os.path.join(b, n or "")) and os.path.isfile(os.path.join(b, n or ""))
         for n in names for b in (d, os.path.join(d, m)))
sys.exit(0 if ok else 1)
EOF
}
if [ -n "$python" ] && ! python_has_libpython "$python"; then
    ver=$("$python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
    say "$python has no shared libpython: will install libpython$ver"
    need "libpython$ver"
fi

if [ ${#packages[@]} -gt 0 ]; then
    if [ "$dry_run" = 1 ]; then
        echo "setup: would install: ${packages[*]}"
    else
        say "installing Debian packages: ${packages[*]}"
        if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
        $SUDO apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
        if ! lib=$(libclang_find "${DELTAFMU_SETUP_ROOT:-/}"); then
            say "libclang-dev is installed but no libclang that bindgen accepts was found"
            exit 1
        fi
    fi
fi
[ "$dry_run" = 1 ] && exit 0
python=$(command -v python3)

stamp="$venv/.requirements.sha"
want="$(sha256sum "$root/scripts/requirements.txt" | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    say "creating Python virtualenv $venv (pinned packages of scripts/requirements.txt from PyPI)"
    "$python" -m venv --clear "$venv"
    "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$root/scripts/requirements.txt"
    echo "$want" > "$stamp"
fi
