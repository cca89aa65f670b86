#!/usr/bin/env bash
# Benchmark (not a test): cases per second of the 1,000-case tolerance Monte Carlo
# (data/studies/tolerance_mc.toml) with 1 and 2 workers, locally (threads) and on Dask
# (a LocalCluster of 1 and 2 worker processes). Prints one line per configuration.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --quiet
bin="$root/target/release/deltafmu"
py="${DELTAFMU_PYTHON:-$root/.venv/bin/python}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$bin" build-fmu --no-build -o "$work/DeltaRobot.fmu" >/dev/null
study="$root/data/studies/tolerance_mc.toml"
n=$("$bin" study "$study" --describe | "$py" -c 'import json,sys; print(json.load(sys.stdin)["cases"])')
rate() { "$py" -c "print(f'{$1 / $2:.1f}')"; }
for jobs in 1 2; do
    t0=$(date +%s.%N)
    "$bin" study "$study" --fmu "$work/DeltaRobot.fmu" --out "$work/local$jobs" --jobs "$jobs" --no-report >/dev/null
    t1=$(date +%s.%N)
    dt=$("$py" -c "print($t1 - $t0)")
    echo "local, $jobs thread(s):       $n cases in $(printf %.1f "$dt") s = $(rate "$n" "$dt") cases/s"
done
for workers in 1 2; do
    t0=$(date +%s.%N)
    "$py" scripts/study_dask.py "$study" --fmu "$work/DeltaRobot.fmu" --binary "$bin" \
        --table "$work/dask$workers.csv" --workers "$workers" --batch 25 2>/dev/null
    t1=$(date +%s.%N)
    dt=$("$py" -c "print($t1 - $t0)")
    echo "Dask LocalCluster, $workers worker(s): $n cases in $(printf %.1f "$dt") s = $(rate "$n" "$dt") cases/s (cluster start-up included)"
done
cmp -s "$work/local1/tolerance_mc/cases.csv" "$work/dask2.csv" && echo "tables: local and Dask identical" || { echo "tables differ"; exit 1; }
