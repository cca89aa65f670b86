"""The FMI 3.0 Co-Simulation FMUs (`deltafmu build-fmu --fmi 3 --model M`) of DeltaRobot,
DeltaPlant and DeltaPlanner, with fmpy 0.3.32 as the master, against their FMI 2.0 builds.

- the descriptions: fmpy's validation is clean; <CoSimulation> declares what is implemented
  (FMU states and their serialisation, output derivatives up to order 2 for the planner and
  none for the others, no Event Mode, no intermediate update); each FMI 2.0 run `x[1..n]` is
  one FMI 3.0 array with <Dimension start="n"/>, with the FMI 2.0 variables' units, display
  units, bounds and start values, and the same unit definitions;
- behaviour: mode 1 (DeltaRobot's gate program, default experiment) and mode 2 (joint
  commands as one Float64 array per step, DeltaRobot and DeltaPlant) give every output of the
  FMI 2.0 FMU to 1e-12; the planner's fmi3GetOutputDerivatives equal fmi2's and the central
  differences of theta_cmd;
- FMU states: get/set, serialise into a fresh instance, free, corrupted bytes refused;
- the state machine: illegal calls and bad values return fmi3Error with a message naming the
  function (and the value and the limit), leave the instance as it was, and the functions this
  FMU does not provide say why; reset restarts; instances are independent, also in threads.

Logging: fmpy's FMI 3.0 logger is a plain ctypes callback, kept alive on the fmpy slave
(`FMU3Slave.logMessage`) for as long as the instance lives; the FMI 2.0 runs use conftest's
callbacks, and conftest's `log` fixture points fmpy's process-global FMI 2.0 logger proxy back
at a session-long logger after every test (autouse below).
"""

import os
import pathlib
import re
import shutil
import subprocess
import threading
import xml.etree.ElementTree as ET
import zipfile
from ctypes import POINTER, byref, c_size_t, c_void_p, cast, create_string_buffer

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import (
    FMU3Slave,
    fmi3Boolean,
    fmi3ClockUpdateCallback,
    fmi3LockPreemptionCallback,
    fmi3UnlockPreemptionCallback,
    fmi3Byte,
    fmi3Float64,
    fmi3FMUState,
    fmi3Int32,
    fmi3LogMessageCallback,
    fmi3ValueReference,
)
from fmpy.validation import validate_fmu

from conftest import make_callbacks

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ("DeltaRobot", "DeltaPlant", "DeltaPlanner")
FMI3_ERROR = 3
TOL = 1e-12
H = 0.01
STOP = 4.73  # the default experiment: the gate program (4.10 s) and its rest
N_STEPS = 473
TYPE3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


# ------------------------------------------------------------------------------------------
# building and loading


class Built:
    def __init__(self, path, md, unzip):
        self.path = path
        self.md = md
        self.unzip = unzip
        with zipfile.ZipFile(path) as z:
            self.xml_text = z.read("modelDescription.xml").decode("utf-8")
        self.xml = ET.fromstring(self.xml_text)
        self.vars = {v.name: v for v in md.modelVariables}

    def vr(self, name):
        return self.vars[name].valueReference


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    cargo = os.environ.get("CARGO", "cargo")
    if shutil.which(cargo) is None:
        pytest.skip("cargo is needed to build the FMUs")
    tmp = tmp_path_factory.mktemp("fmi3")
    built = {}
    for model in MODELS:
        for fmi in (2, 3):
            out = tmp / f"{model}-fmi{fmi}.fmu"
            subprocess.run(
                [cargo, "run", "--release", "--quiet", "--", "build-fmu", "--fmi", str(fmi),
                 "--model", model, "-o", str(out)],
                cwd=ROOT,
                check=True,
                stdout=subprocess.DEVNULL,
            )
            md = read_model_description(str(out), validate=True)
            unzip = extract(str(out), str(tmp / f"{model}-fmi{fmi}"))
            built[model, fmi] = Built(out, md, unzip)
    return built


@pytest.fixture(autouse=True)
def log2(log):
    """conftest's Log for the FMI 2.0 instances; its teardown restores fmpy's logger proxy
    (also after the fmpy defaults that simulate_fmu of an FMI 2.0 FMU installs)."""
    return log


class Log3:
    """The messages of one FMI 3.0 instance (thread-safe)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.records = []  # (status, category, message)

    def add(self, env, status, category, message):
        with self.lock:
            self.records.append(
                (status, (category or b"").decode("utf-8", "replace"),
                 (message or b"").decode("utf-8", "replace"))
            )

    def text(self):
        with self.lock:
            return "\n".join(r[2] for r in self.records)


@pytest.fixture
def inst3(fmus):
    """Factory: inst3(model) -> an instantiated FMU3Slave with `.log` (a Log3); freed at the
    end of the test unless freed with `free3` before."""
    made = []

    def make(model="DeltaRobot", name="inst", logging_on=False):
        b = fmus[model, 3]
        s = FMU3Slave(guid=b.md.guid, unzipDirectory=b.unzip,
                      modelIdentifier=b.md.coSimulation.modelIdentifier, instanceName=name)
        s.log = Log3()
        # fmpy wraps the function in a ctypes callback kept as s.logMessage, alive with `s`.
        s.instantiate(loggingOn=logging_on, logMessage=s.log.add)
        s.built = b
        made.append(s)
        return s

    yield make
    for s in made:
        if s.component:
            free3(s)


def free3(s):
    s.freeInstance()
    s.component = None


def make2(fmus, model, log, name="fmi2"):
    b = fmus[model, 2]
    s = FMU2Slave(guid=b.md.guid, unzipDirectory=b.unzip,
                  modelIdentifier=b.md.coSimulation.modelIdentifier, instanceName=name)
    s.callbacks_keep = make_callbacks(log)
    # fmpy's proxy now calls these callbacks for every FMI 2.0 instance: keep them alive
    # with the test's Log until conftest re-points the proxy after the test
    log.__dict__.setdefault("keep", []).append(s.callbacks_keep)
    s.instantiate(callbacks=s.callbacks_keep)
    s.built = b
    return s


def refused(s, fn, *args, says=()):
    """`fn(*args)` returns fmi3Error and logs (through this instance's logger, during this
    call) an error message containing every string of `says`; return the message."""
    before = len(s.log.records)
    with pytest.raises(FMICallException) as e:
        fn(*args)
    assert e.value.status == FMI3_ERROR, e.value
    new = [r for r in s.log.records[before:] if r[0] == FMI3_ERROR]
    assert new, f"{e.value.function}: no error message logged"
    text = "\n".join(r[2] for r in new)
    for part in says:
        assert part in text, (part, text)
    return text


# ------------------------------------------------------------------------------------------
# reading all outputs, by FMI 2.0 element name


def outputs(b):
    return [v for v in b.md.modelVariables if v.causality == "output"]


def read3(s):
    """All outputs of an FMI 3.0 instance as {FMI 2.0 name: value} (arrays by element)."""
    row = {}
    for v in outputs(s.built):
        n = v.dimensions[0].start if v.dimensions else 1
        get = {"Float64": s.getFloat64, "Int32": s.getInt32, "Boolean": s.getBoolean}[v.type]
        values = get([v.valueReference], nValues=n)
        assert len(values) == n
        if v.dimensions:
            row.update({f"{v.name}[{i + 1}]": x for i, x in enumerate(values)})
        else:
            row[v.name] = values[0]
    return row


def read2(s):
    row = {}
    for v in outputs(s.built):
        get = {"Real": s.getReal, "Integer": s.getInteger, "Boolean": s.getBoolean}[v.type]
        row[v.name] = get([v.valueReference])[0]
    return row


def table(rows):
    """[{name: value}] -> (sorted names, float array)."""
    names = sorted(rows[0])
    return names, np.array([[float(r[n]) for n in names] for r in rows])


def same_to(a, b, tol):
    (na, xa), (nb, xb) = table(a), table(b)
    assert na == nb
    assert xa.shape == xb.shape
    worst = np.max(np.abs(xa - xb), axis=0)
    bad = [(n, w) for n, w in zip(na, worst) if not w <= tol]
    assert not bad, bad


# ------------------------------------------------------------------------------------------
# runs


def planner_commands(fmus, log, steps=N_STEPS):
    """theta_cmd and magnet of the FMI 2.0 planner at t = 0, H, ... (the gate program): the
    smooth joint trajectory the plant follows in the SSP system, starting at the plant's
    initial pose (test_ssp: the plant starts where the planner starts)."""
    s = make2(fmus, "DeltaPlanner", log, "planner")
    b = s.built
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    cmd = [b.vr(f"theta_cmd[{i}]") for i in (1, 2, 3)]
    rows = []
    for k in range(steps + 1):
        rows.append((s.getReal(cmd), s.getBoolean([b.vr("magnet")])[0]))
        if k < steps:
            s.doStep(k * H, H)
    s.terminate()
    s.freeInstance()
    return rows


def init3(s, params=(), commands=None):
    b = s.built
    s.enterInitializationMode(startTime=0.0)
    for name, value in params:
        {"Float64": s.setFloat64, "Int32": s.setInt32}[b.vars[name].type]([b.vr(name)], [value])
    if commands is not None:  # the plant starts at rest at the first command
        s.setFloat64([b.vr("theta_cmd")], list(commands[0][0]))
    s.exitInitializationMode()


def steps3(s, k0, k1, commands=None):
    """Steps k0..k1-1 (t = k H), the commands of step k set before it; the outputs after each."""
    b = s.built
    rows = []
    for k in range(k0, k1):
        if commands is not None:
            s.setFloat64([b.vr("theta_cmd")], list(commands[k][0]))
            s.setBoolean([b.vr("magnet")], [commands[k][1]])
        try:
            s.doStep(k * H, H)
        except FMICallException:
            raise AssertionError(f"step {k}: " + s.log.text())
        rows.append(read3(s))
    return rows


def run2(fmus, model, log, steps, params=(), commands=None):
    s = make2(fmus, model, log)
    b = s.built
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for name, value in params:
        {"Real": s.setReal, "Integer": s.setInteger}[b.vars[name].type]([b.vr(name)], [value])
    cmd = [b.vr(f"theta_cmd[{i}]") for i in (1, 2, 3)] if commands is not None else None
    if commands is not None:
        s.setReal(cmd, list(commands[0][0]))
    s.exitInitializationMode()
    rows = []
    for k in range(steps):
        if commands is not None:
            s.setReal(cmd, list(commands[k][0]))
            s.setBoolean([b.vr("magnet")], [commands[k][1]])
        s.doStep(k * H, H)
        rows.append(read2(s))
    s.terminate()
    s.freeInstance()
    return rows


def inputs_of(model, fmus, log):
    """What drives `model` in the tests below: DeltaPlant follows the planner's commands,
    DeltaRobot runs its program (mode 1), DeltaPlanner has no inputs."""
    return planner_commands(fmus, log) if model == "DeltaPlant" else None


# ------------------------------------------------------------------------------------------
# 1. the model descriptions


@pytest.mark.parametrize("which", MODELS)
def test_fmi3_fmpy_validation_is_clean_and_cosimulation_flags_say_what_is_implemented(fmus, which):
    b = fmus[which, 3]
    assert validate_fmu(str(b.path)) == []
    assert b.md.fmiVersion == "3.0"
    assert b.xml.find("ModelExchange") is None and b.xml.find("ScheduledExecution") is None
    cs = b.xml.find("CoSimulation").attrib
    expected = {
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "maxOutputDerivativeOrder": "2" if which == "DeltaPlanner" else "0",
        "hasEventMode": "false",
        "providesIntermediateUpdate": "false",
        "mightReturnEarlyFromDoStep": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false",
        "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false",
        "providesEvaluateDiscreteStates": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
    }
    assert {k: cs.get(k) for k in expected} == expected
    # the instantiation token is the one the FMU checks (a wrong one is refused below)
    assert b.md.guid == b.xml.attrib["instantiationToken"]
    # The committed description is the packaged one (modelDescription/<model>-fmi3.xml).
    # (but for the packaging time)
    committed = (ROOT / "modelDescription" / f"{which}-fmi3.xml").read_text()
    packaged = re.sub(r' generationDateAndTime="[^"]*"', "", b.xml_text)
    assert committed.strip() == packaged.strip()


def attribute(v, attr):
    """A variable's attribute, or its declared type's (unit and displayUnit may be given
    either way)."""
    value = getattr(v, attr)
    if value is None and attr in ("unit", "displayUnit") and v.declaredType is not None:
        value = getattr(v.declaredType, attr, None)
    return value


@pytest.mark.parametrize("which", MODELS)
def test_fmi3_arrays_have_dimensions_and_the_fmi2_units_bounds_and_starts(fmus, which):
    b2, b3 = fmus[which, 2], fmus[which, 3]
    two = {v.name: v for v in b2.md.modelVariables}
    covered = set()
    arrays = {}
    for el in b3.xml.find("ModelVariables"):
        name = el.attrib["name"]
        if name == "time":
            assert el.attrib["causality"] == "independent" and el.attrib["valueReference"] == "0"
            continue
        dims = el.findall("Dimension")
        if dims:
            assert len(dims) == 1 and dims[0].attrib == {"start": dims[0].attrib["start"]}
            n = int(dims[0].attrib["start"])
            elements = [two[f"{name}[{i}]"] for i in range(1, n + 1)]
            assert f"{name}[{n + 1}]" not in two, name  # the whole run
            arrays[name] = n
        else:
            elements = [two[name]]
        covered.update(v.name for v in elements)
        v3 = b3.vars[name]
        for v2 in elements:
            assert TYPE3[v2.type] == v3.type, name
            for attr in ("causality", "variability", "unit", "displayUnit", "min", "max"):
                a2, a3 = attribute(v2, attr), attribute(v3, attr)
                if attr in ("min", "max") and a2 is not None:
                    a2, a3 = float(a2), float(a3)
                assert a2 == a3, (name, attr, a2, a3)
        starts = [v2.start for v2 in elements]
        if starts[0] is None:
            assert v3.start is None, name
        elif v3.type == "Float64":
            assert [float(x) for x in str(v3.start).split()] == [float(x) for x in starts], name
        elif v3.type == "Boolean":
            assert str(v3.start).lower() == str(starts[0]).lower(), name
        else:
            assert str(v3.start) == str(starts[0]), name
    assert covered == set(two), set(two) - covered
    expected = {"theta": 3, "omega": 3, "tau": 3, "rod_force": 6}
    if which != "DeltaPlanner":
        expected["theta_cmd"] = 3
        assert {k: arrays.get(k) for k in expected} == expected
    else:
        assert arrays.get("theta_cmd") == 3
    # the same unit definitions (base units, display units with factor and offset)
    def units(md):
        return {
            u.name: (
                str(u.baseUnit) if u.baseUnit else None,
                sorted((d.name, float(d.factor), float(d.offset)) for d in u.displayUnits),
            )
            for u in md.unitDefinitions
        }
    assert units(b3.md) == units(b2.md)
    tool = b3.vars["tool.x" if which != "DeltaPlanner" else "tool_ref.x"]
    theta = b3.vars["theta" if which != "DeltaPlanner" else "theta_cmd"]
    assert (attribute(tool, "unit"), attribute(tool, "displayUnit")) == ("m", "mm")
    assert (attribute(theta, "unit"), attribute(theta, "displayUnit")) == ("rad", "deg")
    assert attribute(b3.vars["time"], "unit") == "s"


# ------------------------------------------------------------------------------------------
# 2. mode 1 and 3. mode 2: the FMI 2.0 results


@pytest.mark.parametrize("which", ["DeltaRobot", "DeltaPlanner"])
def test_fmi3_mode1_default_experiment_equals_the_fmi2_fmu(fmus, which):
    """simulate_fmu with the default experiment (10 ms, 4.73 s) on both FMUs: every output,
    arrays element by element against the FMI 2.0 scalars."""
    b2, b3 = fmus[which, 2], fmus[which, 3]
    out3 = [v.name for v in outputs(b3)]
    out2 = [v.name for v in outputs(b2)]
    r3 = simulate_fmu(str(b3.path), output=out3)
    r2 = simulate_fmu(str(b2.path), output=out2)
    assert len(r3) == len(r2) == N_STEPS + 1
    assert np.array_equal(r3["time"], r2["time"])
    assert abs(r3["time"][1] - H) < 1e-15 and abs(r3["time"][-1] - STOP) < 1e-9
    rows3 = []
    for row in r3:
        d = {}
        for name in out3:
            x = row[name]
            if np.ndim(x):
                d.update({f"{name}[{i + 1}]": y for i, y in enumerate(x)})
            else:
                d[name] = x
        rows3.append(d)
    rows2 = [{name: row[name] for name in out2} for row in r2]
    same_to(rows3, rows2, TOL)
    # the program really ran: the tool crossed the gate, the program finished
    tool = "tool.y" if which == "DeltaRobot" else "tool_ref.y"
    assert np.ptp(r3[tool]) > 0.1
    assert not r3["done"][0] and r3["done"][-1]
    assert np.ptp(r3["theta" if which == "DeltaRobot" else "theta_cmd"][:, 0]) > 0.3


@pytest.mark.parametrize("which", ["DeltaRobot", "DeltaPlant"])
def test_fmi3_mode2_array_commands_equal_the_fmi2_scalars(fmus, which, log2, inst3):
    """theta_cmd as one Float64 array (and the magnet as a Boolean) per step, the planner's
    commands, against the FMI 2.0 FMU given the same commands as three Reals."""
    commands = planner_commands(fmus, log2)
    params = [("mode", 2)] if which == "DeltaRobot" else []
    s = inst3(which)
    init3(s, params, commands)
    a = steps3(s, 0, N_STEPS, commands)
    s.terminate()
    b = run2(fmus, which, log2, N_STEPS, params, commands)
    same_to(a, b, TOL)
    names, x = table(a)
    # The commands arrived, element by element: with the prescribed drive (drive = 1) and the
    # C1 cubic through the setpoints (input_interpolation = 1, two communication steps late),
    # theta after step k (t = (k + 1) H) is the command of t = (k - 1) H. And the payload
    # was carried (the Boolean input).
    theta = x[:, [names.index(f"theta[{i}]") for i in (1, 2, 3)]]
    cmd = np.array([c[0] for c in commands])
    assert np.ptp(theta[:, 0]) > 0.3 and np.ptp(theta[:, 1] - theta[:, 0]) > 0.05
    assert np.max(np.abs(theta[2:] - cmd[1 : N_STEPS - 1])) <= TOL
    assert x[:, names.index("magnet_on")].max() == 1.0


# ------------------------------------------------------------------------------------------
# 4. output derivatives


def output_derivatives(s, vrs, orders, n_values):
    vr = (fmi3ValueReference * len(vrs))(*vrs)
    order = (fmi3Int32 * len(vrs))(*orders)
    values = (fmi3Float64 * n_values)()
    s.fmi3GetOutputDerivatives(s.component, vr, len(vrs), order, values, n_values)
    return list(values)


def test_fmi3_planner_output_derivatives_equal_fmi2_and_the_central_differences(fmus, inst3, log2):
    """fmi3GetOutputDerivatives(theta_cmd, order) returns the 3 elements in one call, equal
    to fmi2GetRealOutputDerivatives to 1e-12 at every 1 ms point of the program.

    Against central differences at h = 1 ms: with |q'''| <= j_max (the plan's jerk limit,
    246.74 rad/s^3, the leading axis at most, the others scaled down), Taylor's theorem gives
    |(q(t+h) - q(t-h)) / 2h - q'(t)| <= j_max h^2 / 6 = 4.1e-5 rad/s, and, since
    (q'(t+h) - q'(t-h)) / 2h is the mean of q'' over [t-h, t+h],
    |(q'(t+h) - q'(t-h)) / 2h - q''(t)| <= j_max h / 2 = 0.123 rad/s^2 (no smoothness of the
    jerk needed). Rounding adds eps * |q| / h ~ 1e-13. Both bounds are far below the signals
    (|q'| up to > 1 rad/s, |q''| > 5 rad/s^2), so a wrong derivative cannot pass."""
    b3 = fmus["DeltaPlanner", 3]
    jmax = float(b3.vars["j_max"].start)
    s = inst3("DeltaPlanner")
    s2 = make2(fmus, "DeltaPlanner", log2)
    init3(s)
    s2.setupExperiment(startTime=0.0)
    s2.enterInitializationMode()
    s2.exitInitializationMode()
    vr = b3.vr("theta_cmd")
    vr2 = [fmus["DeltaPlanner", 2].vr(f"theta_cmd[{i}]") for i in (1, 2, 3)]
    h = 1e-3
    q, d1, d2 = [], [], []
    worst2 = 0.0
    for k in range(4300):
        if k:
            s.doStep((k - 1) * h, h)
            s2.doStep((k - 1) * h, h)
        q.append(s.getFloat64([vr], nValues=3))
        d1.append(output_derivatives(s, [vr], [1], 3))
        d2.append(output_derivatives(s, [vr], [2], 3))
        both = output_derivatives(s, [vr, vr], [1, 2], 6)
        assert both == d1[-1] + d2[-1]
        assert s2.getReal(vr2) == q[-1]
        theirs = s2.getRealOutputDerivatives(vr2 * 2, [1, 1, 1, 2, 2, 2])
        worst2 = max(worst2, float(np.max(np.abs(np.array(theirs) - (d1[-1] + d2[-1])))))
    s2.terminate()
    s2.freeInstance()
    assert worst2 <= TOL
    q, d1, d2 = map(np.array, (q, d1, d2))
    assert np.abs(d1).max() > 1.0 and np.abs(d2).max() > 5.0, "the plan moves"
    fd1 = (q[2:] - q[:-2]) / (2 * h)
    fd2 = (d1[2:] - d1[:-2]) / (2 * h)
    assert np.abs(fd1 - d1[1:-1]).max() <= jmax * h * h / 6 + 1e-9
    assert np.abs(fd2 - d2[1:-1]).max() <= jmax * h / 2 + 1e-9
    # order 3 (> maxOutputDerivativeOrder = 2) and order 0 refused, the instance still usable
    refused(s, output_derivatives, s, [vr], [3], 3,
            says=["fmi3GetOutputDerivatives", "order 3", "theta_cmd"])
    refused(s, output_derivatives, s, [vr], [0], 3, says=["fmi3GetOutputDerivatives", "order 0"])
    refused(s, output_derivatives, s, [vr], [1], 1, says=["fmi3GetOutputDerivatives", "nValues = 1"])
    refused(s, output_derivatives, s, [b3.vr("v_max")], [1], 1,
            says=["fmi3GetOutputDerivatives", "v_max"])
    assert output_derivatives(s, [vr], [2], 3) == list(d2[-1])


def test_fmi3_output_derivatives_refused_without_max_order(fmus, inst3):
    s = inst3("DeltaRobot")
    init3(s)
    s.doStep(0.0, H)
    refused(s, output_derivatives, s, [s.built.vr("theta")], [1], 3,
            says=["fmi3GetOutputDerivatives", "no output derivatives", "maxOutputDerivativeOrder = 0"])


# ------------------------------------------------------------------------------------------
# 5. FMU states


def serialize(s, state):
    return s.serializeFMUState(state)


def deserialize(s, data):
    """fmi3DeserializeFMUState of `data` (exactly these bytes) into a new state."""
    state = fmi3FMUState()
    buf = create_string_buffer(data, len(data))
    s.fmi3DeserializeFMUState(s.component, cast(buf, POINTER(fmi3Byte)), len(data), byref(state))
    return state


@pytest.mark.parametrize("which", MODELS)
def test_fmi3_fmu_state_get_set_serialize_into_a_fresh_instance_and_free(fmus, which, inst3, log2):
    commands = inputs_of(which, fmus, log2)
    # a non-default parameter, so that a state that forgot parameters would show
    params = {"DeltaRobot": [("k_rod", 2.0e5)], "DeltaPlant": [("k_rod", 2.0e5)],
              "DeltaPlanner": [("v_max", 1.2)]}[which]
    k0, k1 = 150, 300
    s = inst3(which, "a")
    init3(s, params, commands)
    steps3(s, 0, k0, commands)
    at_k0 = read3(s)
    state = s.getFMUState()
    assert state.value
    a = steps3(s, k0, k1, commands)
    assert a[-1] != at_k0, "the run moves on after the state was taken"

    # set: the outputs at k0, then the same steps, exactly
    s.setFMUState(state)
    assert read3(s) == at_k0
    assert steps3(s, k0, k1, commands) == a
    # once more from the same state (setting it does not consume it), and from Terminated
    # and from Instantiated (after fmi3Reset): the state brings Step Mode back
    s.setFMUState(state)
    assert steps3(s, k0, k1, commands) == a
    s.terminate()
    s.setFMUState(state)
    assert steps3(s, k0, k1, commands) == a
    s.reset()
    s.setFMUState(state)
    assert steps3(s, k0, k1, commands) == a

    # serialise; deserialise into a fresh instance with default parameters, initialised
    data = serialize(s, state)
    size = c_size_t()
    s.fmi3SerializedFMUStateSize(s.component, state, byref(size))
    assert size.value == len(data) > 100
    fresh = inst3(which, "fresh")
    init3(fresh, [], commands)
    restored = deserialize(fresh, data)
    assert serialize(fresh, restored) == data  # the round trip keeps every byte
    fresh.setFMUState(restored)
    assert read3(fresh) == at_k0
    assert steps3(fresh, k0, k1, commands) == a

    # overwrite an existing state: fmi3GetFMUState with *state != NULL
    again = fmi3FMUState(state.value)
    s.fmi3GetFMUState(s.component, byref(again))
    assert again.value == state.value
    assert serialize(s, again) != data  # now the state at k1

    # free: the handle becomes NULL, the freed pointer is refused (never dereferenced)
    stale = c_void_p(state.value)
    s.freeFMUState(state)
    assert not state.value
    refused(s, s.fmi3SetFMUState, s.component, stale, says=["fmi3SetFMUState"])
    refused(s, s.fmi3SetFMUState, s.component, c_void_p(restored.value),
            says=["fmi3SetFMUState"])  # another instance's state is not this one's
    s.freeFMUState(fmi3FMUState())  # freeing NULL is a no-op
    fresh.freeFMUState(restored)
    # both instances are at k1; after the refusals they continue alike
    assert steps3(s, k1, k1 + 5, commands) == steps3(fresh, k1, k1 + 5, commands)


@pytest.mark.parametrize("which", ["DeltaRobot", "DeltaPlanner"])
def test_fmi3_corrupted_serialized_states_are_refused_without_a_crash(fmus, which, inst3):
    s = inst3(which)
    init3(s)
    steps3(s, 0, 50)
    state = s.getFMUState()
    data = serialize(s, state)
    other_model = "DeltaPlanner" if which == "DeltaRobot" else "DeltaRobot"
    o = inst3(other_model, "other")
    init3(o)
    foreign = serialize(o, o.getFMUState())
    at_50 = read3(s)
    bad = [  # (bytes, what the message says besides the function)
        (b"X" + data[1:], "bad magic"),
        (data[: len(data) // 2], "truncated"),
        (data[:-1], "truncated"),
        (data + b"\0", "1 trailing bytes"),
        (b"", ""),
        (bytes(range(256)) * 4, "bad magic"),
        (foreign, f'is of model "{other_model}", not "{which}"'),
    ]
    for blob, says in bad:
        refused(s, deserialize, s, blob, says=["fmi3DeserializeFMUState", says])
    assert read3(s) == at_50
    # an odd byte in the middle: refused or a valid state, never a crash
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    try:
        deserialize(s, bytes(flipped))
    except FMICallException as e:
        assert e.status == FMI3_ERROR
    # still usable: the good bytes restore the state at step 50
    good = deserialize(s, data)
    expected = steps3(s, 50, 60)
    s.setFMUState(good)
    assert steps3(s, 50, 60) == expected
    # serialising into too small a buffer is refused too
    buf = create_string_buffer(8)
    refused(s, s.fmi3SerializeFMUState, s.component, state, cast(buf, POINTER(fmi3Byte)), 8,
            says=["fmi3SerializeFMUState"])


# ------------------------------------------------------------------------------------------
# 6. the state machine


def set_f64(s, vrs, values, n_values=None):
    vr = (fmi3ValueReference * len(vrs))(*vrs)
    vals = (fmi3Float64 * len(values))(*values)
    s.fmi3SetFloat64(s.component, vr, len(vrs), vals, len(values) if n_values is None else n_values)


def test_fmi3_illegal_calls_are_refused_with_their_reason_and_change_nothing(fmus, inst3):
    """Each refusal: fmi3Error, a message naming the function (and the value and the limit),
    no crash; at the end the instance runs exactly as one that saw no refused call."""
    b = fmus["DeltaRobot", 3]
    s = inst3("DeltaRobot", "victim")
    vr = b.vr
    # Instantiated
    refused(s, s.doStep, 0.0, H, says=["fmi3DoStep", "illegal call sequence", "Instantiated"])
    refused(s, s.getFloat64, [vr("tool.x")], says=["fmi3GetFloat64", "Instantiated"])
    refused(s, s.terminate, says=["fmi3Terminate", "Instantiated"])
    refused(s, s.exitInitializationMode, says=["fmi3ExitInitializationMode", "Instantiated"])
    refused(s, s.enterInitializationMode, None, 1.0, 0.5,
            says=["fmi3EnterInitializationMode", "stopTime = 0.5 is before startTime = 1"])
    s.enterInitializationMode(startTime=0.0)
    # Initialization Mode: values
    refused(s, s.setFloat64, [vr("k_rod")], [-5.0],
            says=["fmi3SetFloat64", "k_rod = -5 rejected: outside [1, 1000000000000]"])
    refused(s, s.setFloat64, [vr("theta_cmd")], [0.1, 4.0, 0.1],
            says=["fmi3SetFloat64", "theta_cmd", "= 4 rejected: outside [-3.14159"])
    refused(s, s.setFloat64, [vr("k_rod")], [float("nan")], says=["k_rod", "not a finite number"])
    refused(s, s.setInt32, [vr("mode")], [3], says=["fmi3SetInt32", "mode = 3 rejected: outside [1, 2]"])
    refused(s, s.setFloat64, [vr("tool.x")], [0.0],
            says=["fmi3SetFloat64", "tool.x", "cannot be set"])
    refused(s, set_f64, s, [vr("theta_cmd")], [0.1, 0.2],
            says=["fmi3SetFloat64", "nValues = 2", "hold 3 values"])
    refused(s, s.getFloat64, [vr("theta")], 1, says=["fmi3GetFloat64", "nValues = 1", "hold 3 values"])
    refused(s, s.getFloat64, [vr("rod_force")], 3, says=["fmi3GetFloat64", "hold 6 values"])
    refused(s, s.setInt32, [vr("k_rod")], [1],
            says=["fmi3SetInt32", f"value reference {vr('k_rod')} is k_rod of type Float64, not Int32"])
    refused(s, s.getBoolean, [vr("mode")], says=["fmi3GetBoolean", "of type Int32, not Boolean"])
    refused(s, s.getFloat64, [0], says=["fmi3GetFloat64", "independent variable time"])
    refused(s, s.getFloat64, [99999], says=["fmi3GetFloat64", "no Float64 variable has value reference 99999"])
    refused(s, s.getFloat32, [vr("k_rod")], says=["fmi3GetFloat32", "no Float32 variables"])
    refused(s, s.setString, [vr("program")], [None], says=["fmi3SetString", "program"])
    refused(s, s.doStep, 0.0, H, says=["fmi3DoStep", "InitializationMode"])
    # nothing of the refused values stuck
    assert s.getFloat64([vr("k_rod")]) == [30000.0]
    # A refused call changes nothing: the array set above, refused for its element 2, left
    # the whole array at its start values.
    assert s.getFloat64([vr("theta_cmd")], nValues=3) == [0.0, 0.0, 0.0]
    assert s.getInt32([vr("mode")]) == [1]
    assert s.getString([vr("program")]) == ["gate"]
    s.exitInitializationMode()
    # Step Mode
    refused(s, s.setFloat64, [vr("k_rod")], [5000.0], says=["fmi3SetFloat64", "k_rod", "StepMode"])
    refused(s, s.doStep, 1.0, H, says=["fmi3DoStep", "currentCommunicationPoint = 1"])
    refused(s, s.doStep, 0.0, -H, says=["fmi3DoStep", "communicationStepSize = -0.01 must be > 0"])
    refused(s, s.enterInitializationMode, says=["fmi3EnterInitializationMode", "StepMode"])
    # functions this FMU does not provide, each with its reason
    refused(s, s.enterEventMode, says=["fmi3EnterEventMode", "no Event Mode"])
    refused(s, s.fmi3SetTime, s.component, 0.0, says=["fmi3SetTime", "Co-Simulation only, not Model Exchange"])
    refused(s, s.getClock, [1], says=["fmi3GetClock", "no clocks"])
    refused(s, s.enterConfigurationMode, says=["fmi3EnterConfigurationMode", "no structural parameters"])
    refused(s, s.fmi3EnterStepMode, s.component, says=["fmi3EnterStepMode", "no Event Mode"])
    refused(s, s.fmi3UpdateDiscreteStates, s.component, None, None, None, None, None, None,
            says=["fmi3UpdateDiscreteStates", "no Event Mode"])
    n = c_size_t()
    refused(s, s.fmi3GetNumberOfContinuousStates, s.component, byref(n),
            says=["fmi3GetNumberOfContinuousStates", "not Model Exchange"])
    # still usable, and exactly like an instance that saw none of this
    a = steps3(s, 0, 120)
    clean = inst3("DeltaRobot", "clean")
    init3(clean)
    assert steps3(clean, 0, 120) == a
    s.terminate()
    refused(s, s.doStep, 1.2, H, says=["fmi3DoStep", "Terminated"])
    assert read3(s) == a[-1]  # outputs readable after Terminate


def test_fmi3_doStep_null_out_arguments_are_refused(fmus, inst3):
    s = inst3("DeltaRobot")
    init3(s)
    b = fmi3Boolean()
    t = fmi3Float64()
    refused(s, s.fmi3DoStep, s.component, 0.0, H, True, None, byref(b), byref(b), byref(t),
            says=["fmi3DoStep", "eventHandlingNeeded is NULL"])
    event, terminate, early, last = s.doStep(0.0, H)
    assert (event, terminate, early) == (False, False, False) and last == H


def test_fmi3_instantiation_refusals_return_null_with_a_message(fmus):
    b = fmus["DeltaRobot", 3]
    resources = (os.path.join(b.unzip, "resources") + os.sep).encode()

    def attempt(token=b.md.guid, name="x", **kwargs):
        log = Log3()
        s = FMU3Slave(guid=token, unzipDirectory=b.unzip,
                      modelIdentifier=b.md.coSimulation.modelIdentifier, instanceName=name)
        with pytest.raises(Exception, match="Failed to instantiate"):
            s.instantiate(logMessage=log.add, **kwargs)
        assert not s.component
        s.freeLibrary()
        return log.text()

    text = attempt(token="{00000000-not-the-token}")
    assert "fmi3InstantiateCoSimulation" in text and "does not match" in text
    assert b.md.guid in text  # the message says which token is expected
    assert "no Event Mode" in attempt(eventModeUsed=True)
    assert "no intermediate update" in attempt(requiredIntermediateVariables=[52])
    assert "instanceName is empty or blank" in attempt(name="  ")

    # Model Exchange: NULL, with the reason
    log = Log3()
    s = FMU3Slave(guid=b.md.guid, unzipDirectory=b.unzip,
                  modelIdentifier=b.md.coSimulation.modelIdentifier, instanceName="me")
    callback = fmi3LogMessageCallback(log.add)  # alive during the call
    me = s.fmi3InstantiateModelExchange(b"me", b.md.guid.encode(), resources, False, True,
                                        None, callback)
    assert not me
    assert "fmi3InstantiateModelExchange" in log.text() and "not Model Exchange" in log.text()
    noop = (fmi3ClockUpdateCallback(lambda env: None), fmi3LockPreemptionCallback(lambda: None),
            fmi3UnlockPreemptionCallback(lambda: None))
    assert not s.fmi3InstantiateScheduledExecution(b"se", b.md.guid.encode(), resources, False,
                                                   True, None, callback, *noop)
    assert "not Scheduled Execution" in log.text()
    s.freeLibrary()


# ------------------------------------------------------------------------------------------
# 7. reset and many instances


def test_fmi3_reset_restarts_from_the_start_values(fmus, inst3):
    b = fmus["DeltaRobot", 3]
    clean = inst3("DeltaRobot", "clean")
    init3(clean)
    expected = steps3(clean, 0, 100)

    s = inst3("DeltaRobot", "reset")
    init3(s, [("k_rod", 2.0e5), ("mode", 1), ("profile", 3)])
    changed = steps3(s, 0, 100)
    assert changed != expected
    s.reset()  # from Step Mode
    s.enterInitializationMode(startTime=0.0)
    assert s.getFloat64([b.vr("k_rod")]) == [30000.0]
    assert s.getInt32([b.vr("profile")]) == [1]
    s.exitInitializationMode()
    assert steps3(s, 0, 100) == expected
    s.terminate()
    s.reset()  # from Terminated
    init3(s)
    assert steps3(s, 0, 100) == expected
    s.reset()
    s.reset()  # from Instantiated
    init3(s)
    assert steps3(s, 0, 100) == expected


VARIANTS = [[], [("k_rod", 1.0e5)], [("profile", 3)]]


def test_fmi3_six_instances_interleaved_and_in_threads_equal_one_alone(fmus, inst3):
    n = 80
    alone = []
    for params in VARIANTS:
        s = inst3("DeltaRobot", "alone")
        init3(s, params)
        alone.append(steps3(s, 0, n))
        free3(s)
    assert alone[0] != alone[1] and alone[0] != alone[2] and alone[1] != alone[2]

    insts = [inst3("DeltaRobot", f"i{k}") for k in range(6)]
    for k, s in enumerate(insts):
        init3(s, VARIANTS[k % 3])
    rows = [[] for _ in insts]
    for step in range(n):
        for k, s in enumerate(insts):
            rows[k] += steps3(s, step, step + 1)
    for k in range(6):
        assert rows[k] == alone[k % 3], k

    # threads: each instance stepped by its own thread, all at once
    for k, s in enumerate(insts):
        s.reset()
        init3(s, VARIANTS[k % 3])
    results = [None] * 6
    errors = []
    barrier = threading.Barrier(6)

    def work(k):
        try:
            barrier.wait()
            results[k] = steps3(insts[k], 0, n)
        except BaseException as e:  # reported below
            errors.append((k, e))

    threads = [threading.Thread(target=work, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for k in range(6):
        assert results[k] == alone[k % 3], k
