#!/usr/bin/env python3
"""Mutation check of the dynamics and the robot model: put one deliberate fault at a time into a
scratch copy of the committed tree, run the physics tests, and report which test caught it.

    python3 scripts/mutants.py              # every mutation (about 20-30 min on 2 cores)
    python3 scripts/mutants.py --list       # the mutations
    python3 scripts/mutants.py gyro ff      # some of them
    python3 scripts/mutants.py --quick      # without the gate job (no release build)

The scratch copy is `git archive HEAD` in target/mutants/src with its own CARGO_TARGET_DIR
(target/mutants/target), so the work tree is never touched and only committed code is mutated.
Exit status 1 if any mutation survives (no test failed). The report is printed and written to
target/mutants/report.md.

Each mutation is an exact text replacement that must match once; a mutation that no longer
applies (the code moved) is reported as an error, not silently skipped.
"""

import argparse
import io
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tarfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORK = ROOT / "target" / "mutants"

# Test targets that guard the physics (cargo test --test NAME), and the library's unit tests.
PHYSICS = [
    "dynamics",
    "dynamics_modes",
    "dynamics_rigid_body",
    "fmu_parameters",
]
GATE = ["experiment"]

# name, description, [(file, old, new), ...], extra targets
MUTATIONS = [
    ("gyro", "sign of the gyroscopic term w x (I w) in Euler's equations flipped",
     [("crates/delta-robot/src/dynamics/model.rs", "(tb - wb.cross(&iw))", "(tb + wb.cross(&iw))")], []),
    ("payload-velocity", "platform COM velocity not re-expressed when the payload is picked up",
     [("crates/delta-robot/src/dynamics/model.rs", "        s.set_com_velocity(&(v_o + w.cross(&c_new)));\n", "")], []),
    ("ff", "servo feed-forward dropped",
     [("crates/delta-robot/src/dynamics/servo.rs", "let ff = if s.feedforward { feedforward } else { 0.0 };",
       "let ff = if s.feedforward { 0.0 * feedforward } else { 0.0 };")], []),
    ("arm-mass-model", "arm mass +5 % inside the model (arm inertia and gravity moment)",
     [("crates/delta-robot/src/dynamics/arm_model.rs",
       "            inertia: p.arm_inertia_total() + p.rod.mass * l1 * l1,",
       "            inertia: p.arm_inertia_total() + 0.05 * p.arm.inertia + p.rod.mass * l1 * l1,"),
      ("crates/delta-robot/src/dynamics/arm_model.rs",
       "            gravity_moment: p.arm.mass * p.arm.com_distance + p.rod.mass * l1,",
       "            gravity_moment: 1.05 * p.arm.mass * p.arm.com_distance + p.rod.mass * l1,")], []),
    ("arm-mass", "arm mass +5 % in the defaults (consistently in inertia and gravity)",
     [("crates/delta-robot/src/dynamics/parameters.rs", "            mass: 0.060,", "            mass: 0.063,"),
      ("crates/delta-robot/src/dynamics/parameters.rs", "            inertia: 2.75e-4,", "            inertia: 2.8875e-4,")], []),
    ("plate-inertia", "plate inertia -10 %",
     [("crates/delta-robot/src/dynamics/platform.rs", "        let mut inertia = Matrix3::from_diagonal(&Vector3::new(",
       "        let mut inertia = 0.9 * Matrix3::from_diagonal(&Vector3::new(")], []),
    ("soft-rods", "rod stiffness 6x too soft (the default, so the gate job runs with it)",
     [("crates/delta-robot/src/dynamics/parameters.rs", "            stiffness: 3.0e4,", "            stiffness: 5.0e3,")], GATE),
    ("damping-sign", "rod damping sign flipped",
     [("crates/delta-robot/src/dynamics/rod_model.rs", "+ self.damping * length_rate", "- self.damping * length_rate")], []),
    ("coulomb-sign", "Coulomb friction sign flipped",
     [("crates/delta-robot/src/dynamics/arm_model.rs", "+ self.coulomb * (omega / self.coulomb_smoothing).tanh()",
       "- self.coulomb * (omega / self.coulomb_smoothing).tanh()")], []),
    ("rk4-weights", "RK4 weights wrong (k2 + k3 once instead of twice)",
     [("crates/delta-robot/src/dynamics/integrator.rs", "(k1 + (k2 + k3) * 2.0 + k4)", "(k1 + (k2 + k3) * 1.0 + k4 * 2.0)")], []),
    ("rod-lumping", "rod mass lumped 1/3 instead of 1/2 at the platform",
     [("crates/delta-robot/src/dynamics/platform.rs", "points.push((p.rod.mass / 2.0,", "points.push((p.rod.mass / 3.0,")], []),
]


def sh(cmd, cwd, env=None, timeout=None, log=None):
    start = time.time()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, timeout=timeout,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        out, code = p.stdout, p.returncode
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        code = "timeout"
    if log:
        log.write_text(out)
    return code, out, time.time() - start


def failing_tests(output):
    """Names of the failed tests in cargo test output ("test NAME ... FAILED")."""
    return sorted(set(re.findall(r"^test (\S+) \.\.\. FAILED", output, re.M)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="mutations to run (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--quick", action="store_true", help="leave out the gate job targets")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per mutation (default 1800)")
    a = ap.parse_args()
    if a.list:
        for name, desc, _, extra in MUTATIONS:
            print(f"{name:18} {desc}" + (f"  [+{', '.join(extra)}]" if extra else ""))
        return 0
    known = {m[0] for m in MUTATIONS}
    unknown = [n for n in a.names if n not in known]
    if unknown:
        print(f"unknown mutation(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}", file=sys.stderr)
        return 2
    chosen = [m for m in MUTATIONS if not a.names or m[0] in a.names]

    src = WORK / "src"
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, check=True, stdout=subprocess.PIPE).stdout
    tarfile.open(fileobj=io.BytesIO(archive)).extractall(src)
    env = dict(os.environ, CARGO_TARGET_DIR=str(WORK / "target"))
    env.setdefault("DELTAFMU_VENV", str(ROOT / ".venv"))

    def targets(extra):
        names = PHYSICS + ([] if a.quick else extra)
        return ["cargo", "test", "--no-fail-fast", "-p", "deltafmu", "-p", "delta-robot", "--lib"] + [
            x for n in names for x in ("--test", n)
        ]

    # The unmutated tree must pass, else a "caught" would mean nothing.
    print("baseline (no mutation) ...", flush=True)
    all_extra = sorted({t for m in chosen for t in m[3]})
    code, out, secs = sh(targets(all_extra), src, env, a.timeout, WORK / "baseline.log")
    if code != 0:
        print(f"the unmutated tree fails its tests ({code}); see {WORK / 'baseline.log'}", file=sys.stderr)
        return 2
    print(f"baseline passes ({secs:.0f} s)")

    rows, survived, broken = [], 0, 0
    for name, desc, edits, extra in chosen:
        originals = {}
        ok = True
        for file, old, new in edits:
            path = src / file
            originals.setdefault(file, path.read_text())
            text = path.read_text()
            if text.count(old) != 1:
                ok = False
                rows.append((name, desc, f"ERROR: the text to mutate occurs {text.count(old)} times in {file}", ""))
                break
            path.write_text(text.replace(old, new))
        if not ok:
            broken += 1
        else:
            print(f"{name}: {desc} ...", flush=True)
            code, out, secs = sh(targets(extra), src, env, a.timeout, WORK / f"{name}.log")
            if code == 0:
                survived += 1
                rows.append((name, desc, "SURVIVED (no test failed)", f"{secs:.0f} s"))
            elif code == "timeout":
                rows.append((name, desc, "caught: timeout", f"{secs:.0f} s"))
            else:
                failed = failing_tests(out)
                what = ", ".join(failed) if failed else "build or test harness failed (see log)"
                rows.append((name, desc, f"caught by {what}", f"{secs:.0f} s"))
            print(f"  {rows[-1][2]}")
        for file, text in originals.items():
            (src / file).write_text(text)

    report = ["| mutation | fault | result | time |", "|---|---|---|---|"]
    report += [f"| {n} | {d} | {r} | {t} |" for n, d, r, t in rows]
    text = "\n".join(report) + "\n"
    (WORK / "report.md").write_text(text)
    print()
    print(text)
    print(f"{len(rows) - survived - broken} caught, {survived} survived, {broken} could not be applied")
    return 1 if survived or broken else 0


if __name__ == "__main__":
    sys.exit(main())
