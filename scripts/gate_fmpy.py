#!/usr/bin/env python3
"""Run the gate co-simulation with fmpy and compare it with the Rust master.

Usage: gate_fmpy.py [--fmu out/DeltaRobot.fmu] [--out out] [--tolerance 1e-9]

Steps DeltaRobot.fmu with fmpy's FMI 2.0 Co-Simulation API in the two ways
`deltafmu gate` does with the Rust master:

* external-command mode (mode = 2), fed the planner's sampled joint table
  (out/gate_input.csv, written by `deltafmu gate`) the way Simulink's From
  Workspace block feeds Adams: at every communication point t_k = k h the
  table is interpolated linearly at t_k and t_k + h, the value at t_k is set
  as theta_cmd and the slope as its first derivative
  (fmi2SetRealInputDerivatives), the magnet held from the last row <= t_k;
* internal-program mode (mode = 1, sine profile).

It writes out/gate_fmpy.csv and out/gate_fmpy_internal.csv and compares them,
output by output, with the Rust master's out/gate.csv and
out/gate_cosim1_internal.csv. Exit status 1 if any value differs by more than
the tolerance (default 1e-9, SI units).
"""

import argparse
import bisect
import csv
import math
import shutil
import sys
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def read_table(path):
    """The From Workspace table: time, theta_cmd[1..3] (rad), magnet."""
    time, theta, magnet = [], [], []
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        if header != ["time", "theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]", "magnet"]:
            raise SystemExit(f"{path}: unexpected header {header}")
        for line, row in enumerate(rows, start=2):
            try:
                time.append(float(row[0]))
                theta.append([float(v) for v in row[1:4]])
                magnet.append(row[4] == "1")
            except (ValueError, IndexError) as e:
                raise SystemExit(f"{path}:{line}: {e}")
    return time, theta, magnet


def theta_at(table, i, t):
    """Linear interpolation, held beyond the ends (same operations as the Rust master)."""
    time, theta, _ = table
    if t <= time[0]:
        return theta[0][i]
    if t >= time[-1]:
        return theta[-1][i]
    k = bisect.bisect_right(time, t)
    ta, tb = time[k - 1], time[k]
    a, b = theta[k - 1][i], theta[k][i]
    return a + (b - a) * ((t - ta) / (tb - ta))


def magnet_at(table, t):
    time, _, magnet = table
    k = bisect.bisect_right(time, t)
    return magnet[max(k - 1, 0)]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    return names, [[float(v) for v in r] for r in rows[1:]]


def run(fmu_path, md, unzipdir, mode, steps, h, table=None, name="fmpy"):
    variables = {v.name: v for v in md.modelVariables}
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate(loggingOn=False)
    stop = steps * h
    slave.setupExperiment(startTime=0.0, stopTime=stop)
    slave.setInteger([variables["mode"].valueReference], [mode])
    slave.setInteger([variables["profile"].valueReference], [1])
    cmd = [variables[f"theta_cmd[{i}]"].valueReference for i in (1, 2, 3)]
    magnet_vr = variables["magnet"].valueReference

    def apply(t, with_slope):
        if table is None:
            return
        now = [theta_at(table, i, t) for i in range(3)]
        slave.setReal(cmd, now)
        if with_slope:
            nxt = [theta_at(table, i, t + h) for i in range(3)]
            slave.setRealInputDerivatives(cmd, [1, 1, 1], [(nxt[i] - now[i]) / h for i in range(3)])
        slave.setBoolean([magnet_vr], [magnet_at(table, t)])

    def record(t):
        row = [t]
        for v in outputs:
            if v.type == "Real":
                row.append(slave.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                row.append(float(slave.getInteger([v.valueReference])[0]))
            elif v.type == "Boolean":
                row.append(1.0 if slave.getBoolean([v.valueReference])[0] else 0.0)
            else:
                row.append(math.nan)
        return row

    slave.enterInitializationMode()
    apply(0.0, False)
    slave.exitInitializationMode()
    rows = [record(0.0)]
    for k in range(steps):
        t = k * h
        apply(t, True)
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rows.append(record((k + 1) * h))
    slave.terminate()
    slave.freeInstance()
    return ["time"] + [v.name for v in outputs], rows


def write_csv(path, names, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in rows:
            w.writerow([repr(v) for v in r])


def compare(label, names_a, rows_a, names_b, rows_b):
    if len(rows_a) != len(rows_b):
        raise SystemExit(f"{label}: {len(rows_a)} rows from fmpy, {len(rows_b)} from the Rust master")
    worst, where = 0.0, None
    for j, n in enumerate(names_a):
        if n not in names_b:
            raise SystemExit(f"{label}: output {n} missing from the Rust master's table")
        jb = names_b.index(n)
        for k in range(len(rows_a)):
            d = abs(rows_a[k][j] - rows_b[k][jb])
            if d > worst or math.isnan(d):
                worst, where = d, (n, rows_a[k][0])
    return worst, where


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default="out/DeltaRobot.fmu")
    p.add_argument("--out", default="out")
    p.add_argument("--tolerance", type=float, default=1e-9)
    a = p.parse_args()

    md = read_model_description(a.fmu)
    # Extracted into a directory of our own and removed at the end (fmpy's `extract` alone
    # leaves its temporary directory behind).
    scratch = tempfile.mkdtemp(prefix="gate-fmpy-")
    try:
        return compare_runs(a, md, extract(a.fmu, unzipdir=scratch))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def compare_runs(a, md, unzipdir):
    """Both runs through fmpy from `unzipdir`, compared with the Rust master's CSVs; 1 if
    either is beyond the tolerance."""
    table = read_table(f"{a.out}/gate_input.csv")
    failed = False
    for label, mode, rust_csv, ours, tab in [
        ("external mode (From Workspace table)", 2, "gate.csv", "gate_fmpy.csv", table),
        ("internal program", 1, "gate_cosim1_internal.csv", "gate_fmpy_internal.csv", None),
    ]:
        names_r, rows_r = read_csv(f"{a.out}/{rust_csv}")
        h = rows_r[1][0] - rows_r[0][0]
        h = round(h, 12)
        steps = len(rows_r) - 1
        names, rows = run(a.fmu, md, unzipdir, mode, steps, h, tab, name=f"fmpy-{mode}")
        write_csv(f"{a.out}/{ours}", names, rows)
        worst, where = compare(label, names, rows, names_r, rows_r)
        ok = worst <= a.tolerance
        failed |= not ok
        print(f"{label}: {steps} steps of {h} s; largest |fmpy - Rust master| = {worst:.3e} "
              f"(at {where[0]}, t = {where[1]:.2f} s)" if where else f"{label}: identical",
              "OK" if ok else f"FAILS the tolerance {a.tolerance:g}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
