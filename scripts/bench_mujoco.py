#!/usr/bin/env python3
"""Peer benchmark: the gate program on MuJoCo and on DeltaRobot.fmu, timed side by side.

Usage: bench_mujoco.py [--fmu out/DeltaRobot.fmu] [--deltafmu target/release/deltafmu]
                       [--repeat 7] [--tolerance 0.02]

The same robot in both (default parameters of DeltaRobot.fmu, prescribed drive):

* the platform one free rigid body with the mass, centre of mass and inertia of the FMU's
  lumped masses: plate (a thin disc of radius r at O'), tool/electromagnet point mass at
  (0, 0, -tool_com_depth), payload point mass at the tool point (0, 0, -d) while the magnet
  is on, and the platform halves of the six rods at the platform ball joints
  rho_ij = r e_i +- (w/2) u_i (one body, not one per mass: MuJoCo's fastest form);
* the six rods spatial tendons from the elbow ball joint B_i(theta_i) +- (w/2) u_i to the
  platform joint, stiffness k_rod = 3e4 N/m, damping c_rod = 3.5 N s/m, rest length L2;
* the arms follow the gate program exactly (the FMU's prescribed drive): each arm is a hinge
  about its motor axis with an armature of 1e9 kg m^2 and a motor whose torque is that
  armature times the plan's acceleration at mid-step (gear = armature, control = acceleration), so the rods' reactions move it by far
  less than a nanometre; angle and rate start on the plan;
* gravity 9.81 m/s^2; RK4 with a 1 ms step in MuJoCo (`integrator="RK4"`) and, with
  `--dynamics-model nonlinear`, in the FMU (that model's internal step; by default the FMU
  runs its modal model); the payload attached and released at the plan's magnet instants
  (the times the FMU logs; MuJoCo splits the step that holds an event into two, so that
  its grid stays on whole milliseconds, the FMU restarts its grid there); both start at rest in static equilibrium
  (MuJoCo settles with extra damping first, untimed).

Timed (minimum of --repeat runs, one process, peers alternated):

* MuJoCo: `mujoco.rollout` of the whole program (4,110 steps, in C), split at the magnet
  events to switch the payload mass;
* DeltaRobot.fmu (mode 1, its own gate program) through fmpy's ctypes bindings: instantiate
  to terminate, 10 ms communication steps, the deviation read after every step (the Python
  loop's per-call cost, about 2 us a call, is counted against the FMU).

Correctness check: the tool's deviation from the ideal path (the plan's FK) of both, at every
10 ms point; the largest difference must be within --tolerance (default 2 %) of the FMU's
largest deviation. Exit status 1 if not. Prints both times, the ratio and the difference.
`--dynamics-model nonlinear` runs the FMU's nonlinear model (RK4 at 1 ms, MuJoCo's method) instead
of its default, the modal model.

Needs `mujoco` and `fmpy` (pinned in scripts/requirements.txt) and the deltafmu binary (for
the plan table and, without --fmu, to package the FMU).
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import mujoco
from mujoco import rollout
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# Default geometry (m) and parameters of DeltaRobot.fmu.
R, r, L1, L2, D, d = 0.100, 0.0378, 0.1172, 0.2912, 0.0262, 0.050
ROD_MASS, ROD_WIDTH, K_ROD, C_ROD = 0.015, 0.05, 3.0e4, 3.5
PLATE, TOOL, TOOL_DEPTH, PAYLOAD = 0.10, 0.15, 0.03, 0.15
GRAVITY = 9.81
H = 1e-3  # internal step of both
COMM = 0.01  # communication step of the FMU
ARMATURE = 1e9
S3_2 = math.sqrt(3.0) / 2.0
DIRECTIONS = [(S3_2, -0.5), (0.0, 1.0), (-S3_2, -0.5)]


def plan_table(deltafmu, dt):
    """The gate plan sampled every dt: time, angles, rates, accelerations (rad), tool (m), magnet."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "plan.csv")
        subprocess.run([deltafmu, "plan", "--dt", repr(dt), "--out", path], check=True,
                       stdout=subprocess.DEVNULL)
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    deg = math.pi / 180.0
    col = lambda fmt: np.array([[float(row[fmt.format(i)]) for i in (1, 2, 3)] for row in rows])
    return {
        "t": np.array([float(row["time_s"]) for row in rows]),
        "q": col("theta{}_deg") * deg,
        "qd": col("omega{}_deg_s") * deg,
        "qdd": col("alpha{}_deg_s2") * deg,
        "tool": np.array([[float(row[k]) for k in ("x_mm", "y_mm", "z_mm")] for row in rows]) * 1e-3,
        "magnet": np.array([row["magnet"] == "1" for row in rows]),
    }


def vec(v):
    """An MJCF vector attribute, full precision."""
    return " ".join(repr(float(x)) for x in v)


def platform_joints():
    """The platform ball joints rho_ij (body frame, relative to O'), arm-major."""
    out = []
    for c, s in DIRECTIONS:
        e, u = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
        out += [r * e + sg * ROD_WIDTH / 2 * u for sg in (1.0, -1.0)]
    return out


def mass_properties(payload):
    """Mass, centre of mass (body frame) and principal inertia about it of the platform
    assembly (the FMU's MassProperties: plate disc, tool and payload point masses, rod
    halves). The three-fold symmetry makes the inertia diagonal in the body axes."""
    points = [(PLATE, np.zeros(3)), (TOOL, np.array([0.0, 0.0, -TOOL_DEPTH]))]
    if payload:
        points.append((PAYLOAD, np.array([0.0, 0.0, -d])))
    points += [(ROD_MASS / 2, p) for p in platform_joints()]
    mass = sum(m for m, _ in points)
    com = sum(m * p for m, p in points) / mass
    inertia = np.diag([PLATE * r * r / 4, PLATE * r * r / 4, PLATE * r * r / 2])
    for m, p in points:
        q = p - com
        inertia = inertia + m * (np.dot(q, q) * np.eye(3) - np.outer(q, q))
    assert np.allclose(inertia, np.diag(np.diag(inertia)), atol=1e-15)
    return mass, com, np.diag(inertia).copy()


def mjcf():
    """The MJCF model (see the module docs)."""
    arms, rods, sites = [], [], []
    for i, (c, s) in enumerate(DIRECTIONS):
        e = np.array([c, s, 0.0])
        u = np.array([-s, c, 0.0])
        ends = "".join(
            f'<site name="e{i}{j}" pos="{vec(L1 * e + sg * ROD_WIDTH / 2 * u)}"/>'
            for j, sg in enumerate((1.0, -1.0))
        )
        arms.append(
            f'<body name="arm{i}" pos="{R * c!r} {R * s!r} {-D!r}">'
            f'<joint name="hinge{i}" type="hinge" axis="{-s!r} {c!r} 0" armature="{ARMATURE!r}"/>'
            f'<inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>{ends}</body>'
        )
        for j, sg in enumerate((1.0, -1.0)):
            rho = r * e + sg * ROD_WIDTH / 2 * u
            sites.append(f'<site name="p{i}{j}" pos="{vec(rho)}"/>')
            rods.append(
                f'<spatial name="rod{i}{j}" stiffness="{K_ROD!r}" damping="{C_ROD!r}" '
                f'springlength="{L2!r}"><site site="e{i}{j}"/><site site="p{i}{j}"/></spatial>'
            )
    # Torque = gear * ctrl: with gear = armature the control is the acceleration itself (MuJoCo
    # refuses controls above 1e10).
    mass, com, inertia = mass_properties(False)
    motors = "".join(f'<motor joint="hinge{i}" gear="{ARMATURE!r}"/>' for i in range(3))
    return f"""<mujoco model="delta_gate">
  <option timestep="{H!r}" integrator="RK4" gravity="0 0 {-GRAVITY!r}">
    <flag contact="disable" constraint="disable"/>
  </option>
  <worldbody>
    {''.join(arms)}
    <body name="platform" pos="0 0 -0.226">
      <freejoint name="platform"/>
      <inertial pos="{vec(com)}" mass="{mass!r}" diaginertia="{vec(inertia)}"/>
      {''.join(sites)}
    </body>
  </worldbody>
  <tendon>{''.join(rods)}</tendon>
  <actuator>{motors}</actuator>
</mujoco>"""


def platform_start(plan):
    """O' at the plan's start pose: the tool point (plan FK) plus d, level."""
    return plan["tool"][0] + np.array([0.0, 0.0, d])


def set_payload(model, on):
    """The platform's mass properties with or without the payload (O' is the free joint's
    frame, so its velocity and the angular velocity stay continuous, as in the FMU)."""
    mass, com, inertia = mass_properties(on)
    body = model.body("platform").id
    model.body_mass[body] = mass
    model.body_ipos[body] = com
    model.body_inertia[body] = inertia


def settled_state(model, data, plan):
    """The platform at rest in static equilibrium with the arms at the plan's start."""
    mujoco.mj_resetData(model, data)
    free = model.joint("platform").qposadr[0]
    data.qpos[free:free + 3] = platform_start(plan)
    data.qpos[free + 3:free + 7] = [1.0, 0.0, 0.0, 0.0]
    for i in range(3):
        data.qpos[model.joint(f"hinge{i}").qposadr[0]] = plan["q"][0][i]
    set_payload(model, plan["magnet"][0])
    dofs = model.joint("platform").dofadr[0]
    saved = model.dof_damping.copy()
    model.dof_damping[dofs:dofs + 6] = [300.0] * 3 + [0.01] * 3
    for _ in range(3000):
        data.ctrl[:] = 0.0
        mujoco.mj_step(model, data)
        for i in range(3):
            data.qpos[model.joint(f"hinge{i}").qposadr[0]] = plan["q"][0][i]
            data.qvel[model.joint(f"hinge{i}").dofadr[0]] = 0.0
    model.dof_damping[:] = saved
    data.qvel[:] = 0.0
    for i in range(3):
        data.qvel[model.joint(f"hinge{i}").dofadr[0]] = plan["qd"][0][i]
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return state


def mujoco_run(model, data, start, controls, events):
    """One whole gate run; returns the states after every 1 ms step (n, state size). At a
    magnet event inside step k (from t_k to t_k + h) the step is split in two, the payload
    switched at the event's time, so that the grid stays on whole milliseconds."""
    out, state, a = [], start, 0
    n = len(controls)
    for (te, on) in events + [(None, None)]:
        k = n if te is None else min(int(te // H), n)
        if k > a:
            st, _ = rollout.rollout(model, data, state, controls[a:k][None, :, :])
            out.append(st[0])
            state = st[0][-1]
        if on is None:
            break
        # The split step: to the event, switch, to the grid point.
        first = te - k * H
        for dt, switch in ((first, False), (H - first, True)):
            if switch:
                set_payload(model, on)
            if dt > 1e-12:
                model.opt.timestep = dt
                st, _ = rollout.rollout(model, data, state, controls[k:k + 1][None, :, :])
                state = st[0][-1]
        model.opt.timestep = H
        out.append(state[None, :])
        a = k + 1
    return np.concatenate(out)


def magnet_events(fmu, n_steps):
    """The plan's magnet events (time, on), as the FMU logs them (category logEvents)."""
    import re
    from ctypes import byref
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage)
    from fmpy.logging import addLoggerProxy

    messages = []

    def logger(env, name, status, category, message):
        messages.append((message or b"").decode("utf-8", "replace"))

    def callbacks(function):
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(function)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        return cb

    cb = callbacks(logger)
    fmu.instantiate(callbacks=cb, loggingOn=True)
    fmu.setDebugLogging(True, ["logEvents"])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(n_steps):
        fmu.doStep(currentCommunicationPoint=k * COMM, communicationStepSize=COMM)
    fmu.terminate()
    fmu.freeInstance()
    # Point fmpy's process-wide logger proxy back at a logger that lives on.
    global _KEEP
    _KEEP = (cb, callbacks(printLogMessage))
    events = []
    for m in messages:
        hit = re.match(r"t = ([0-9.eE+-]+) s: magnet (on|off)", m)
        if hit:
            events.append((float(hit.group(1)), hit.group(2) == "on"))
    return events


def tool_of(model, states):
    """Tool points (n, 3) from MuJoCo full-physics states."""
    free = model.joint("platform").qposadr[0]
    # FULLPHYSICS = [time, qpos, qvel, act, ...]
    pos = states[:, 1 + free:1 + free + 3]
    w, x, y, z = (states[:, 1 + free + 3 + k] for k in range(4))
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    # R (0, 0, -d): the third column of R times -d.
    col = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return pos - d * col


def fmu_run(fmu, vrs, n_steps, model_vr=None, model=None):
    """One whole gate run of the FMU through fmpy's ctypes functions (instantiate to
    terminate, the arrays for fmi2GetReal allocated once), with the String parameter
    `dynamics_model` set to `model` if given; returns the deviations (n, 3)."""
    import ctypes
    fmu.instantiate(loggingOn=False)
    if model is not None:
        fmu.setString([model_vr], [model])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = (ctypes.c_uint * 3)(*vrs)
    value = (ctypes.c_double * 3)()
    out = np.empty((n_steps, 3))
    # The ctypes functions themselves (fmpy's wrappers add a Python call and a check each).
    do_step, get_real = fmu._functions["fmi2DoStep"], fmu._functions["fmi2GetReal"]
    c = fmu.component
    for k in range(n_steps):
        t = k * COMM
        if do_step(c, t, (k + 1) * COMM - t, 1) != 0:
            raise SystemExit(f"fmi2DoStep failed at t = {t}")
        get_real(c, vr, 3, value)
        out[k] = value
    fmu.terminate()
    fmu.freeInstance()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap.add_argument("--fmu", help="DeltaRobot.fmu [default: packaged with deltafmu build-fmu]")
    ap.add_argument("--deltafmu", default=os.path.join(root, "target", "release", "deltafmu"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--tolerance", type=float, default=0.02,
                    help="largest deviation difference, relative to the FMU's largest deviation")
    ap.add_argument("--dynamics-model", choices=["nonlinear", "modal"],
                    help="the FMU's dynamics_model [default: the FMU's default, modal]")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        fmu_path = args.fmu
        if fmu_path is None:
            fmu_path = os.path.join(tmp, "DeltaRobot.fmu")
            subprocess.run([args.deltafmu, "build-fmu", "--no-build", "-o", fmu_path], check=True,
                           stdout=subprocess.DEVNULL)
        md = read_model_description(fmu_path)
        unzipped = extract(fmu_path, os.path.join(tmp, "fmu"))
        names = {v.name: v.valueReference for v in md.modelVariables}
        vrs = [names[f"deviation.{c}"] for c in "xyz"]

        plan = plan_table(args.deltafmu, H / 2)  # half steps: the mid-step accelerations
        t_end = plan["t"][-1]
        n_comm = int(math.ceil(t_end / COMM - 1e-9))
        n_steps = n_comm * round(COMM / H)
        mid = np.minimum(np.arange(n_steps) * 2 + 1, len(plan["t"]) - 1)
        controls = plan["qdd"][mid]
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        events = magnet_events(fmu, n_comm)
        if not events:
            raise SystemExit("the FMU logged no magnet events")

        model = mujoco.MjModel.from_xml_string(mjcf())
        data = mujoco.MjData(model)
        start = settled_state(model, data, plan)

        mj_times, fmu_times = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            states = mujoco_run(model, data, start, controls, events)
            mj_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            dev_fmu = fmu_run(fmu, vrs, n_comm, names.get("dynamics_model"), args.dynamics_model)
            fmu_times.append(time.perf_counter() - t0)

        # Deviation of MuJoCo's tool from the plan's FK at the 10 ms points.
        every = round(COMM / H)
        tool = tool_of(model, states)[every - 1::every][:n_comm]
        ideal = plan["tool"][np.minimum(np.arange(1, n_comm + 1) * every * 2, len(plan["t"]) - 1)]
        dev_mj = tool - ideal
        # Both relative to the static sag at the start pose (the FMU's equilibrium and
        # MuJoCo's settled one agree to the settling's accuracy).
        largest = np.max(np.linalg.norm(dev_fmu, axis=1))
        diff = np.max(np.linalg.norm(dev_mj - dev_fmu, axis=1))

    simulated = n_comm * COMM
    mj, ours = min(mj_times), min(fmu_times)
    method = (f"RK4 at {H * 1e3:g} ms in both" if args.dynamics_model == "nonlinear" else
              f"MuJoCo RK4 at {H * 1e3:g} ms, the FMU's modal model")
    print(f"gate program, {simulated:.2f} s simulated, {method}, minimum of {args.repeat} runs")
    print(f"  MuJoCo {mujoco.__version__} (rollout, {n_steps} steps): {mj * 1e3:8.3f} ms "
          f"({simulated / mj:8.0f}x real time)")
    print(f"  DeltaRobot.fmu (fmpy, {n_comm} steps of {COMM * 1e3:g} ms): {ours * 1e3:8.3f} ms "
          f"({simulated / ours:8.0f}x real time)")
    print(f"  ratio MuJoCo / DeltaRobot.fmu: {mj / ours:.2f}")
    print(f"  largest deviation (FMU) {largest * 1e3:.4f} mm; largest MuJoCo - FMU difference "
          f"{diff * 1e3:.4f} mm = {diff / largest * 100:.2f} % (tolerance "
          f"{args.tolerance * 100:g} %)")
    if not diff <= args.tolerance * largest:
        print("FAILED: the MuJoCo model's tool path does not match the FMU's", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
