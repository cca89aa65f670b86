#!/usr/bin/env python3
"""Run a deltafmu study on a Dask cluster and gather the same table as the local run.

    python scripts/study_dask.py STUDY.toml --fmu DeltaRobot.fmu --binary target/release/deltafmu \
        --table out/<name>/cases.csv [--scheduler tcp://HOST:8786 | --workers N] [--batch 10]

(`deltafmu study STUDY.toml --dask tcp://HOST:8786` or `--dask local` runs this for you and then
writes the report.)

What it does:

1. asks the binary for the study's case count and table header (`deltafmu study --describe`);
2. connects to the scheduler at --scheduler, or starts a LocalCluster of --workers processes
   (one thread each);
3. ships the FMU, the deltafmu binary and the study file to the workers (scattered once,
   broadcast; each worker writes them to its own temporary folder once, keyed by their
   SHA-256), so the workers need nothing installed but a compatible Linux;
4. submits one task per batch of missing cases; a task runs
   `deltafmu study STUDY --fmu FMU --cases A-B --jobs 1` on its worker, the very code the local
   run uses, and returns the rows it prints;
5. appends each batch's rows to --table as it arrives (so an interrupted run resumes: rows
   already in the table are not run again), and when every case is in, rewrites the table
   sorted by case: byte for byte the table `deltafmu study` writes locally.
"""

import argparse
import hashlib
import json
import os
import pathlib
import shutil
import stat
import subprocess
import sys
import tempfile
import time

def _materialised(worker=None):
    """The worker's folders of shipped files by payload key, kept on the worker object: each
    task gets its own copy of this module's globals (its function is unpickled anew), so a
    module-level dict would be empty in every task."""
    if worker is None:
        try:
            from distributed import get_worker

            worker = get_worker()
        except (ImportError, ValueError):  # not on a Dask worker (called directly)
            worker = sys.modules[__name__]
    if not hasattr(worker, "deltafmu_materialised"):
        worker.deltafmu_materialised = {}
    return worker.deltafmu_materialised


def materialise(payload):
    """Write the shipped files into a per-worker folder once; return their paths."""
    key = payload["key"]
    store = _materialised()
    if key not in store:
        folder = pathlib.Path(tempfile.mkdtemp(prefix="deltafmu-study-"))
        paths = {}
        for name, data in payload["files"].items():
            path = folder / name
            path.write_bytes(data)
            paths[name] = path
        paths["deltafmu"].chmod(paths["deltafmu"].stat().st_mode | stat.S_IXUSR)
        store[key] = paths
    return store[key]


def forget_materialised(dask_worker=None):
    """Remove this worker's folders of shipped files (run on every worker when a study ends);
    returns how many."""
    store = _materialised(dask_worker)
    for paths in store.values():
        shutil.rmtree(paths["deltafmu"].parent, ignore_errors=True)
    count = len(store)
    store.clear()
    return count


def run_batch(payload, start, end):
    """Run cases start..end-1 on this worker; return (start, end, data rows as CSV lines)."""
    paths = materialise(payload)
    cmd = [
        str(paths["deltafmu"]), "study", str(paths["study.toml"]),
        "--fmu", str(paths["DeltaRobot.fmu"]), "--cases", f"{start}-{end}", "--jobs", "1",
    ]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({out.returncode}): {out.stderr.strip()}")
    lines = out.stdout.splitlines()
    return start, end, lines[1:]


def case_of(line):
    return int(line.split(",", 1)[0])


def read_existing(table, header_line):
    """Rows already in the table by case (a last line cut short is dropped)."""
    if not table.exists():
        return {}
    data = table.read_bytes()
    cut = data.rfind(b"\n")
    if cut + 1 != len(data):
        data = data[: cut + 1]
        table.write_bytes(data)
    lines = data.decode().splitlines()
    if not lines:
        return {}
    if lines[0] != header_line:
        sys.exit(f"{table} has the columns of another study; pass --restart or choose another table")
    rows = {}
    for line in lines[1:]:
        rows.setdefault(case_of(line), line)
    return rows


def batches(missing, size):
    """Contiguous runs of missing case numbers, cut into batches of at most `size`."""
    out = []
    run = []
    for c in missing:
        if run and (c != run[-1] + 1 or len(run) == size):
            out.append((run[0], run[-1] + 1))
            run = []
        run.append(c)
    if run:
        out.append((run[0], run[-1] + 1))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=pathlib.Path)
    ap.add_argument("--fmu", type=pathlib.Path, required=True)
    ap.add_argument("--binary", type=pathlib.Path, required=True, help="the deltafmu binary shipped to the workers")
    ap.add_argument("--table", type=pathlib.Path, required=True, help="the table to write (resumed if present)")
    ap.add_argument("--scheduler", help="address of a running scheduler, e.g. tcp://HOST:8786")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster size without --scheduler")
    ap.add_argument("--batch", type=int, default=10, help="cases per task")
    ap.add_argument("--restart", action="store_true", help="discard the table and run every case")
    args = ap.parse_args(argv)
    if args.batch < 1 or args.workers < 1:
        sys.exit("--batch and --workers must be at least 1")

    described = subprocess.run(
        [str(args.binary), "study", str(args.study), "--describe"], capture_output=True, text=True
    )
    if described.returncode != 0:
        sys.exit(described.stderr.strip())
    info = json.loads(described.stdout)
    header_line = ",".join(info["header"])
    total = info["cases"]

    args.table.parent.mkdir(parents=True, exist_ok=True)
    if args.restart and args.table.exists():
        args.table.unlink()
    rows = read_existing(args.table, header_line)
    missing = [c for c in range(total) if c not in rows]
    print(f"study {info['name']}: {total} cases, {len(rows)} already in {args.table}, {len(missing)} to run",
          file=sys.stderr)

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        files = {
            "DeltaRobot.fmu": args.fmu.read_bytes(),
            "deltafmu": args.binary.read_bytes(),
            "study.toml": args.study.read_bytes(),
        }
        digest = hashlib.sha256()
        for name in sorted(files):
            digest.update(name.encode() + b"\0" + files[name])
        payload = {"key": digest.hexdigest(), "files": files}
        shipped = client.scatter(payload, broadcast=True)
        t0 = time.perf_counter()
        new_file = not args.table.exists() or args.table.stat().st_size == 0
        with open(args.table, "a", newline="") as out:
            if new_file:
                out.write(header_line + "\n")
                out.flush()
            futures = [client.submit(run_batch, shipped, a, b, pure=False) for a, b in batches(missing, args.batch)]
            done = 0
            for fut in as_completed(futures):
                _, _, lines = fut.result()
                for line in lines:
                    rows.setdefault(case_of(line), line)
                    out.write(line + "\n")
                out.flush()
                done += len(lines)
                if sys.stderr.isatty():
                    print(f"\r{done}/{len(missing)} cases", end="", file=sys.stderr)
        if sys.stderr.isatty():
            print(file=sys.stderr)
        elapsed = time.perf_counter() - t0
    finally:
        try:
            copies = client.run(forget_materialised)
            print(f"study: removed the workers' {sum(copies.values())} copies of the shipped files",
                  file=sys.stderr)
        except Exception as e:  # a lost worker must not hide the study's own outcome
            print(f"warning: could not remove the workers' copies of the shipped files: {e}", file=sys.stderr)
        client.close()
        if cluster is not None:
            cluster.close()
    if len(rows) == total:
        tmp = args.table.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            f.write(header_line + "\n")
            for c in sorted(rows):
                f.write(rows[c] + "\n")
        os.replace(tmp, args.table)
    print(f"study {info['name']}: {len(missing)} cases run on Dask in {elapsed:.1f} s "
          f"({len(missing) / max(elapsed, 1e-9):.1f} cases/s); table {args.table}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
