"""The paper's split through fmpy: `DeltaPlanner.fmu`'s output derivatives, and the SSP system
`DeltaGate.ssp` (planner driving plant) in fmpy's SSP engine against our own system master.

fmpy 0.3.32's `fmpy.ssp.simulation.simulate_ssp` is a fixed-step Jacobi loop like ours, with
two differences that the comparison accounts for:
- it starts every connector at 0.0 and sets those zeros as the inputs of the first step, so
  the plant, initialised at the program's start pose (-16.5 degrees, from the SSV), is
  commanded to 0 rad for 10 ms: the joints jump (shown below). A master should start the
  connectors at the components' initial values (our master initialises in the connections'
  order and passes the initial outputs on); a three-line wrapper of fmpy's `instantiate_fmu`
  does that here, reading each connector's value once the component is initialised;
- it labels each row with the time at the *start* of the step that produced it (our master:
  the end), and accumulates its time (`time += step`) where ours computes `start + k step`,
  so the communication points differ by rounding (1e-16 s): the plant's tool agrees to 1e-9 m.
fmpy passes values only, so our master runs with `--no-input-derivatives` here.
"""

import csv
import os
import pathlib
import subprocess
import tempfile
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
import fmpy.ssp.simulation as ssp_simulation
from fmpy.ssp.ssd import read_ssv

ROOT = pathlib.Path(__file__).resolve().parents[2]
STEP = 0.01
STOP = 4.73
TOOL = ["tool.x", "tool.y", "tool.z"]


def deltafmu(*args):
    cargo = os.environ.get("CARGO", "cargo")
    out = subprocess.run(
        [cargo, "run", "--release", "--quiet", "--", *args], cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "DeltaGate.ssp"
    deltafmu("build-ssp", "-o", str(path))
    return path


@pytest.fixture(scope="module")
def parameter_set(ssp, tmp_path_factory):
    d = tmp_path_factory.mktemp("ssv")
    with zipfile.ZipFile(ssp) as z:
        z.extract("resources/DeltaGate.ssv", d)
    return read_ssv(str(d / "resources" / "DeltaGate.ssv"))


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def fmpy_ssp(ssp, parameter_set, start_connectors_at_initial_values):
    original = ssp_simulation.instantiate_fmu

    def instantiate(component, *args, **kwargs):
        original(component, *args, **kwargs)
        for c in component.connectors:
            c.value = ssp_simulation.get_value(component, c.name)

    if start_connectors_at_initial_values:
        ssp_simulation.instantiate_fmu = instantiate
    try:
        return ssp_simulation.simulate_ssp(
            str(ssp), stop_time=STOP, step_size=STEP, parameter_set=parameter_set
        )
    finally:
        ssp_simulation.instantiate_fmu = original


def test_fmpy_ssp_engine_and_our_master_agree(ssp, parameter_set, tmp_path):
    res = fmpy_ssp(ssp, parameter_set, start_connectors_at_initial_values=True)
    out = tmp_path / "ours.csv"
    deltafmu("simulate", str(ssp), "--no-input-derivatives", "-o", str(out))
    names, ours = read_csv(out)
    # fmpy's row k is our row k + 1 (see the module docs).
    n = min(len(res), len(ours) - 1)
    assert n >= 470
    worst = 0.0
    for name in TOOL + ["theta[1]", "theta[2]", "theta[3]"]:
        theirs = res[f"Plant.{name}"][:n]
        mine = ours[1 : n + 1, names.index(f"Plant.{name}")]
        worst = max(worst, float(np.max(np.abs(theirs - mine))))
    assert worst < 1e-9, worst
    # The program ran: the tool reached the place side (y = +82 mm) and the planner finished.
    assert res["Plant.tool.y"].max() > 0.08
    assert bool(res["Planner.done"][-1])


def test_fmpy_ssp_engine_feeds_zeros_on_its_first_step(ssp, parameter_set, capfd):
    """What the wrapper above corrects: unwrapped, fmpy 0.3.32 commands theta = 0 for the first
    10 ms against the start pose of -16.5 degrees; the prescribed joints would follow, which
    would stretch the rods far beyond any elastic strain, and the plant refuses the step
    (fmi2Error naming the rod and the strain limit) instead of returning nonsense. If a future
    fmpy fixes this, the wrapper becomes unnecessary and this test says so."""
    start = float(parameter_set.parameters[0].value)
    assert abs(start) > 0.2
    with pytest.raises(Exception) as failed:
        fmpy_ssp(ssp, parameter_set, start_connectors_at_initial_values=False)
    assert "fmi2DoStep" in str(failed.value), failed.value
    assert "strain" in capfd.readouterr().out


def test_planner_output_derivatives_are_the_plans_rates(ssp, tmp_path):
    """fmi2GetRealOutputDerivatives of DeltaPlanner.fmu through fmpy's low-level API: orders 1
    and 2 are the time derivatives of theta_cmd (central differences of the outputs at 1 ms
    agree to the O(h^2) error: 1e-4 rad/s and 0.05 rad/s^2 on a profile with 246 rad/s^3 jerk),
    order 3 is refused (maxOutputDerivativeOrder = 2)."""
    with zipfile.ZipFile(ssp) as z:
        z.extract("resources/DeltaPlanner.fmu", tmp_path)
    fmu = str(tmp_path / "resources" / "DeltaPlanner.fmu")
    md = read_model_description(fmu)
    assert md.coSimulation.maxOutputDerivativeOrder == 2
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cmd = [vr[f"theta_cmd[{i}]"] for i in (1, 2, 3)]
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(fmu),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="planner",
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    h = 1e-3
    q, d1, d2 = [], [], []
    for k in range(4100):
        q.append(s.getReal(cmd))
        d1.append(s.getRealOutputDerivatives(cmd, [1, 1, 1]))
        d2.append(s.getRealOutputDerivatives(cmd, [2, 2, 2]))
        s.doStep(k * h, h)
    q, d1, d2 = map(np.array, (q, d1, d2))
    fd1 = (q[2:] - q[:-2]) / (2 * h)
    fd2 = (d1[2:] - d1[:-2]) / (2 * h)
    assert np.abs(d1).max() > 1.0, "the plan moves"
    assert np.abs(fd1 - d1[1:-1]).max() < 1e-4
    assert np.abs(fd2 - d2[1:-1]).max() < 0.05
    with pytest.raises(Exception):
        s.getRealOutputDerivatives(cmd[:1], [3])
    s.terminate()
    s.freeInstance()
