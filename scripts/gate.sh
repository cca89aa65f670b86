#!/usr/bin/env bash
# The main job: build deltafmu and DeltaRobot.fmu, run the paper's gate
# pick-and-place co-simulation through the Rust FMI master, and write CSV,
# plots and report.md under out/ (or the directory given as $1).
set -euo pipefail
# rustup installs cargo under ~/.cargo/bin, which a bare environment may not have on PATH.
command -v cargo >/dev/null 2>&1 || export PATH="$HOME/.cargo/bin:$PATH"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
cargo build --release --quiet
exec target/release/deltafmu gate --out "${1:-out}"
