"""The paper's `gate` pick-and-place program on the real DeltaRobot.fmu, with
fmpy 0.3.32 as the master.

What is checked, the numbers measured (default parameters, linux64, release
build) and the bounds chosen:

1. `simulate_fmu(fmi_type='CoSimulation')`, `mode = 1` (internal program),
   stop time = cycle time rounded up to 10 ms (4.11 s), output every 1 ms:
   the run completes (`done` false before the cycle ends and true at the end,
   `segment` rises 1..7 monotonically) and the tool passes every Table 1
   node R0..R4. Per node we measure
   - the closest approach over all 1 ms samples (worst: R1, 0.085 mm), and
   - the distance at the node instants of `deltafmu plan --out plan.csv`
     (the last row of each segment, plus the first row at R2 / R4, i.e. the
     arrival before the 0.2 s magnet dwell), the simulated tool linearly
     interpolated between 1 ms samples (the commanded velocity is zero there,
     so interpolation costs nothing). Worst: 0.126 mm (R1 at 1.876 s,
     carrying the payload); R0 at t = 0 is already 0.025 mm off (the static
     sag of the compliant rods under gravity).
   Bound: NODE_TOL = 0.5 mm, about 4x the worst measurement. What remains
   is the rods' elastic deflection and the vibration the moves excite, which
   is tenths of a millimetre for this robot; an error in the planner,
   kinematics, units (m vs mm) or timing gives millimetres or more.

2. The same run with output intervals 1 ms and 10 ms: every Real output we
   read (tool, joints, deviation) agrees at the 412 shared sample times:
   measured difference exactly 0 (bit-identical: the dynamics integrates on
   a fixed internal grid of 1 ms / n and the FMU splits a step at the magnet
   instants whatever the communication step, so both runs do the same
   arithmetic). `segment`, `magnet_on`, `done` are identical. Bound:
   STEP_TOL = 1e-12 (m, rad), i.e. round-off level with room for a
   platform/compiler that does not reproduce bits.

3. External joint commands (`mode = 2`) fed the table of
   `deltafmu plan --program gate --profile sine --out FILE.csv` (degrees ->
   rad for `theta_cmd[1..3]`, `magnet` from the `magnet` column), compared
   with the internal run (10 ms) at the shared 10 ms sample times.

   fmpy's `Input` (fmpy/simulation.py): Real inputs with continuous
   variability are linearly interpolated in the table *at the communication
   point* and set once per step; input derivatives are only set when
   `set_input_derivatives=True` (default False; unusable for this FMU in fmpy 0.3.32:
   `Input.__init__` allocates the derivative buffer as `(fmi2Real * 9)()`, and assigning
   the 3 slopes raises "ValueError: Can only assign sequence of same size"). The discrete
   `magnet` input's changes are input events: fmpy inserts a communication point at each
   (1.177970 s, 2.887379 s), so the steps are not all 10 ms.
   - values only, the FMU's default rule (`input_interpolation = 1`, a C1 cubic through
     the setpoints, two steps late): peak torques within 10 % of the internal program's
     (measured +5.5 % / +3.8 %), tool path within 0.5 mm of the internal program's 20 ms
     earlier (measured 0.05 mm);
   - `input_interpolation = 2` (linear, one step late): the From Workspace artefact,
     torques up to +40 %; 3 (hold): the joints jump to each setpoint (rate 0 at every
     communication point, torques of tens of N m).
   - own `FMU2Slave` loop stepping from plan row to plan row, each step
     given the row's value and `setRealInputDerivatives` order 1 = the slope
     to the next row (linear interpolation, as Simulink's From Workspace):
     0.072 mm (max at 0.60 s, mid-move: piecewise-constant joint rates
     against the exact profile). Bound SLOPES_TOL = 0.15 mm. (The Rust test
     of the model measures 0.27 mm with 10 ms samples only; the planner's
     table also has rows at the exact node/magnet instants, which helps.)

All runs together take well under a second (plus the FMU fixture's build).
"""

import math
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave

from conftest import initialize

ROOT = pathlib.Path(__file__).resolve().parents[2]

NODES_MM = {
    "R0": (0.0, 0.0, -276.0),
    "R1": (0.0, 82.0, -320.0),
    "R2": (0.0, 82.0, -373.5),
    "R3": (0.0, -25.0, -320.0),
    "R4": (0.0, -25.0, -373.5),
}
SEGMENTS = 7

NODE_TOL = 0.5e-3  # m
STEP_TOL = 1e-12  # m, rad
SLOPES_TOL = 0.15e-3  # m

TOOL = ["tool.x", "tool.y", "tool.z"]
JOINTS = ["theta[1]", "theta[2]", "theta[3]"]
REALS = TOOL + JOINTS + ["deviation.x", "deviation.y", "deviation.z", "deviation_norm"]
TAU = ["tau[1]", "tau[2]", "tau[3]"]
OMEGA = ["omega[1]", "omega[2]", "omega[3]"]
DISCRETE = ["segment", "magnet_on", "done"]
CMD = ["theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]"]


# --------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def robot(md):
    if md.modelName != "DeltaRobot":
        pytest.skip(f"FMU model is {md.modelName!r}, not DeltaRobot")
    return {v.name: v for v in md.modelVariables}


@pytest.fixture(scope="module")
def plan(robot, tmp_path_factory):
    """The planner's sampled joint table of `gate` (sine), as a numpy record array."""
    exe = ROOT / "target" / "release" / "deltafmu"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    out = tmp_path_factory.mktemp("plan") / "plan.csv"
    subprocess.run(
        [str(exe), "plan", "--program", "gate", "--profile", "sine", "--out", str(out)],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert len(table) > 100
    return table


@pytest.fixture(scope="module")
def stop_time(plan):
    """The cycle time rounded up to the next 10 ms (the default experiment's 4.11 s)."""
    return round(math.ceil(plan["time_s"][-1] / 0.01 - 1e-9) * 0.01, 10)


def run_internal(fmu_path, stop, interval):
    return simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        stop_time=stop,
        output_interval=interval,
        output=REALS + DISCRETE,
    )


@pytest.fixture(scope="module")
def internal_1ms(fmu_path, stop_time):
    return run_internal(fmu_path, stop_time, 0.001)


@pytest.fixture(scope="module")
def internal_10ms(fmu_path, stop_time):
    return run_internal(fmu_path, stop_time, 0.01)


@pytest.fixture(scope="module")
def commands(plan):
    """The plan as fmpy input signals: time, theta_cmd[1..3] (rad), magnet."""
    dtype = [("time", np.double)] + [(n, np.double) for n in CMD] + [("magnet", np.bool_)]
    sig = np.zeros(len(plan), dtype=dtype)
    sig["time"] = plan["time_s"]
    for i, n in enumerate(CMD):
        sig[n] = np.deg2rad(plan[f"theta{i + 1}_deg"])
    sig["magnet"] = plan["magnet"] > 0.5
    assert np.all(np.diff(sig["time"]) > 0)
    return sig


# --------------------------------------------------------------------------
# helpers


def xyz(result):
    return np.column_stack([result[n] for n in TOOL])


def at_times(result, times):
    """Tool positions (m) at `times`, linearly interpolated between samples."""
    t = result["time"]
    return np.column_stack([np.interp(times, t, result[n]) for n in TOOL])


def on_grid(times, h):
    """{sample index on the grid k*h: row index} for rows lying on that grid."""
    k = np.rint(np.asarray(times) / h)
    ok = np.abs(np.asarray(times) / h - k) < 1e-6
    return {int(kk): i for i, kk in zip(np.flatnonzero(ok), k[ok])}


def max_tool_difference(result, reference, h=0.01):
    """Largest |tool - tool_ref| component (m) at shared grid times, and how many."""
    a, b = on_grid(result["time"], h), on_grid(reference["time"], h)
    shared = sorted(set(a) & set(b))
    pa, pb = xyz(result), xyz(reference)
    diffs = np.array([np.abs(pa[a[k]] - pb[b[k]]).max() for k in shared])
    assert all(
        bool(result["magnet_on"][a[k]]) == bool(reference["magnet_on"][b[k]]) for k in shared
    ), "the payload is attached at different times"
    return diffs.max(), len(shared)


def node_instants(plan):
    """(node name, planned time) of the plan's node rows: the last row of each
    segment, and the first row at a node after being elsewhere (arrival)."""
    p = np.column_stack([plan["x_mm"], plan["y_mm"], plan["z_mm"]])
    seg = plan["segment"]
    last_of_segment = np.r_[np.diff(seg) != 0, True]
    out = []
    for name, node in NODES_MM.items():
        at = np.linalg.norm(p - np.array(node), axis=1) < 1e-6
        arrival = at & ~np.r_[False, at[:-1]]
        for i in np.flatnonzero(at & (arrival | last_of_segment)):
            out.append((name, float(plan["time_s"][i])))
    return sorted(out, key=lambda x: x[1])


# --------------------------------------------------------------------------
# 1. the internal program


def test_plan_table_visits_every_node_in_order(plan):
    seg = plan["segment"]
    assert seg[0] == 1 and seg[-1] == SEGMENTS
    assert np.all(np.diff(seg) >= 0)
    p = np.column_stack([plan["x_mm"], plan["y_mm"], plan["z_mm"]])
    ends = np.flatnonzero(np.r_[np.diff(seg) != 0, True])
    visited = [
        min(NODES_MM, key=lambda n: np.linalg.norm(p[i] - np.array(NODES_MM[n]))) for i in ends
    ]
    assert visited == ["R1", "R2", "R1", "R3", "R4", "R3", "R0"]
    for i, name in zip(ends, visited):
        assert np.linalg.norm(p[i] - np.array(NODES_MM[name])) < 1e-6, name


def test_internal_gate_program_runs_to_completion(robot, internal_1ms, plan, stop_time):
    r = internal_1ms
    assert r["time"][-1] == pytest.approx(stop_time)
    assert np.all(np.isfinite(xyz(r)))
    seg = r["segment"]
    assert np.all(np.diff(seg) >= 0), "segment went backwards"
    assert set(np.unique(seg)) == set(range(1, SEGMENTS + 1))
    assert seg[-1] == SEGMENTS
    assert bool(r["done"][-1])
    cycle = plan["time_s"][-1]
    assert not np.any(r["done"][r["time"] < cycle - 1e-6]), "done before the cycle ended"
    # The payload is carried from the arrival at R2 to the arrival at R4.
    # The plan switches it at rows of its own (1.177970 s on, 2.887379 s off);
    # the 1 ms samples see it on from the first sample after the switch on
    # to the last one before the switch off.
    on = r["time"][r["magnet_on"].astype(bool)]
    change = np.flatnonzero(np.diff((plan["magnet"] > 0.5).astype(int))) + 1
    assert len(change) == 2
    t_on, t_off = plan["time_s"][change]
    assert 0 <= on.min() - t_on < 1e-3 + 1e-9
    assert 0 < t_off - on.max() <= 1e-3 + 1e-9
    assert len(on) == pytest.approx((t_off - t_on) / 1e-3, abs=1.5)


def test_tool_passes_every_node(robot, internal_1ms, plan):
    r = internal_1ms
    p = xyz(r)
    closest = {}
    for name, node in NODES_MM.items():
        d = np.linalg.norm(p - np.array(node) * 1e-3, axis=1)
        closest[name] = d.min()
    at_instants = []
    for name, t in node_instants(plan):
        q = at_times(r, [t])[0]
        at_instants.append((name, t, np.linalg.norm(q - np.array(NODES_MM[name]) * 1e-3)))
    # 10 instants: R0 at start and end, R1 x2, R2 and R4 arrival + departure
    # (the 0.2 s magnet dwell), R3 x2.
    assert [n for n, _, _ in at_instants] == [
        "R0", "R1", "R2", "R2", "R1", "R3", "R4", "R4", "R3", "R0"
    ]
    report = "; ".join(f"{n}@{t:.3f}s {d * 1e3:.3f} mm" for n, t, d in at_instants)
    for name, d in closest.items():
        assert d < NODE_TOL, f"{name}: closest approach {d * 1e3:.3f} mm"
    for name, t, d in at_instants:
        assert d < NODE_TOL, f"{name} at t = {t:.6f} s: {d * 1e3:.3f} mm ({report})"


# --------------------------------------------------------------------------
# 2. communication step size


def test_output_interval_does_not_change_the_run(robot, internal_1ms, internal_10ms):
    fine, coarse = internal_1ms, internal_10ms
    a = on_grid(fine["time"], 0.01)
    b = on_grid(coarse["time"], 0.01)
    shared = sorted(set(a) & set(b))
    assert len(shared) == len(coarse["time"])  # every 10 ms sample is also a 1 ms one
    ia = np.array([a[k] for k in shared])
    ib = np.array([b[k] for k in shared])
    worst = max(np.abs(fine[n][ia] - coarse[n][ib]).max() for n in REALS)
    assert worst < STEP_TOL, f"1 ms vs 10 ms outputs differ by {worst:.3e}"
    for n in DISCRETE:
        assert np.array_equal(fine[n][ia], coarse[n][ib]), n


# --------------------------------------------------------------------------
# 3. external joint commands


def run_external_rule(fmu_path, commands, stop, rule):
    return simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        stop_time=stop,
        output_interval=0.01,
        start_values={"mode": 2, "input_interpolation": rule},
        input=commands,
        output=REALS + DISCRETE + TAU + OMEGA,
    )


@pytest.fixture(scope="module")
def internal_torques(fmu_path, stop_time):
    return simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        stop_time=stop_time,
        output_interval=0.01,
        output=TOOL + TAU + ["magnet_on"],
    )


def delayed_tool_difference(result, reference, delay, stop):
    """Largest |tool(t) - tool_ref(t - delay)| component (m) over the run."""
    t = result["time"]
    keep = (t > delay + 0.01) & (t < stop - 0.01)
    worst = 0.0
    for n in TOOL:
        ref = np.interp(t[keep] - delay, reference["time"], reference[n])
        worst = max(worst, float(np.abs(result[n][keep] - ref).max()))
    return worst


def test_fmpy_values_only_get_physical_motion_by_the_default_rule(
    robot, fmu_path, commands, internal_torques, stop_time
):
    """fmpy's default input path passes values only. The FMU's default rule
    (input_interpolation = 1: a C1 cubic through the setpoints, two communication
    steps = 20 ms late) gives real joint rates, torques within 10 % of the
    internal program's, and the internal program's tool path 20 ms later."""
    assert int(robot["input_interpolation"].start) == 1
    r = run_external_rule(fmu_path, commands, stop_time + 0.02, 1)
    assert np.abs(r["omega[1]"]).max() > 1.0, "the joints do not move smoothly"
    for n in TAU:
        ours, ref = np.abs(r[n]).max(), np.abs(internal_torques[n]).max()
        assert abs(ours / ref - 1) < 0.10, f"{n}: peak {ours:.3f} vs {ref:.3f} N m"
    worst = delayed_tool_difference(r, internal_torques, 0.02, stop_time)
    assert worst < 0.5e-3, f"tool path 20 ms late differs by {worst * 1e3:.3f} mm"


def test_linear_and_hold_rules_stay_selectable(robot, fmu_path, commands, internal_torques, stop_time):
    """input_interpolation = 2 (linear, one step late) reproduces the From Workspace
    artefact (piecewise-constant rates: higher torques than the smooth rule);
    3 (hold) makes the joints jump: no rate at the communication points, huge torques."""
    smooth = run_external_rule(fmu_path, commands, stop_time, 1)
    linear = run_external_rule(fmu_path, commands, stop_time, 2)
    held = run_external_rule(fmu_path, commands, stop_time, 3)
    assert delayed_tool_difference(linear, internal_torques, 0.01, stop_time) < 0.5e-3
    assert np.abs(linear["tau[2]"]).max() > 1.15 * np.abs(smooth["tau[2]"]).max()
    assert np.abs(held["omega[1]"]).max() < 1e-9
    assert np.abs(held["tau[2]"]).max() > 10 * np.abs(smooth["tau[2]"]).max()


def test_the_rule_is_logged_once(robot, md, slave, log):
    s = slave("rule-log", logging_on=True)
    s.setDebugLogging(True, ["logEvents"])
    s.setInteger([robot["mode"].valueReference], [2])
    initialize(s, md)
    vrs = [robot[f"theta_cmd[{i}]"].valueReference for i in (1, 2, 3)]
    q = s.getReal(vrs)
    for k in range(3):
        s.setReal(vrs, [x + 0.001 * k for x in q])
        s.doStep(0.01 * k, 0.01)
    text = log.text("rule-log")
    assert text.count("no input derivatives") == 1, text
    assert "two communication steps late" in text and "input_interpolation = 1" in text, text


def test_external_mode_with_input_slopes(robot, md, unzipdir, commands, internal_10ms, stop_time):
    vr = {n: v.valueReference for n, v in robot.items()}
    cmd_vrs = [vr[n] for n in CMD]
    tool_vrs = [vr[n] for n in TOOL]
    th = np.column_stack([commands[n] for n in CMD])
    t = commands["time"]
    magnet = commands["magnet"]

    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="gate-slopes",
    )
    s.instantiate()
    try:
        s.setInteger([vr["mode"]], [2])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal(cmd_vrs, list(th[0]))
        s.setBoolean([vr["magnet"]], [bool(magnet[0])])
        s.exitInitializationMode()
        times, tools, attached = [0.0], [s.getReal(tool_vrs)], [s.getBoolean([vr["magnet_on"]])[0]]

        def record(time):
            times.append(time)
            tools.append(s.getReal(tool_vrs))
            attached.append(s.getBoolean([vr["magnet_on"]])[0])

        for i in range(len(t) - 1):
            h = t[i + 1] - t[i]
            s.setReal(cmd_vrs, list(th[i]))
            s.setRealInputDerivatives(cmd_vrs, [1, 1, 1], list((th[i + 1] - th[i]) / h))
            s.setBoolean([vr["magnet"]], [bool(magnet[i])])
            s.doStep(t[i], h)
            record(t[i + 1])
        now = t[-1]
        while now < stop_time - 1e-9:  # hold the last row to the internal run's end
            h = min(0.01, stop_time - now)
            s.setReal(cmd_vrs, list(th[-1]))
            s.doStep(now, h)
            now += h
            record(now)
        s.terminate()
    finally:
        s.freeInstance()

    tools = np.array(tools)
    result = {
        "time": np.array(times),
        **{n: tools[:, i] for i, n in enumerate(TOOL)},
        "magnet_on": np.array(attached, dtype=bool),
    }
    worst, n = max_tool_difference(result, internal_10ms)
    assert n == len(internal_10ms["time"])
    assert worst < SLOPES_TOL, f"external with slopes vs internal: {worst * 1e3:.3f} mm"
