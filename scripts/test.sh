#!/usr/bin/env bash
# The whole test suite: formatting, lints, Rust tests, then the Python-master
# tests (pytest in the project's virtualenv). Installs what it needs first.
set -euo pipefail
# rustup installs cargo under ~/.cargo/bin, which a bare environment may not have on PATH.
command -v cargo >/dev/null 2>&1 || export PATH="$HOME/.cargo/bin:$PATH"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
DELTAFMU_SETUP_TESTS=1 bash scripts/setup.sh
export DELTAFMU_VENV="${DELTAFMU_VENV:-$root/.venv}"
# A test whose prerequisite (venv, shared libpython, C compiler, release library) is missing
# fails here instead of passing as a skip.
export DELTAFMU_REQUIRE_ALL=1

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
echo "== cargo build --release (the FMU binary and CLI used by the master tests)"
cargo build --release
echo "== cargo test"
cargo test --all-targets
cargo test --doc

if ls tests/python/test_*.py >/dev/null 2>&1; then
    echo "== pytest tests/python"
    "$DELTAFMU_VENV/bin/python" -m pytest -q tests/python
fi
