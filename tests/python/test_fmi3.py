"""DeltaRobot as an FMI 3.0 Co-Simulation FMU (`deltafmu build-fmu --fmi 3`), with fmpy 0.3.32.

- fmpy's validation is clean and the description declares what is implemented (no FMU
  states, arrays with <Dimension> for the joint vectors);
- mode 1 (the internal gate program) at 10 ms: every tool output of the FMI 3.0 FMU equals
  the FMI 2.0 FMU's to 1e-12 m, the joint arrays the FMI 2.0 scalars to 1e-12 rad;
- mode 2: joint commands set as one Float64 array per step give the FMI 2.0 FMU's result fed
  the same setpoints as three Reals;
- the state machine: illegal calls and bad values return fmi3Error with a log message naming
  the value and the limit, the FMU-state functions refuse (logged, no crash), reset restarts,
  many instances are independent.
"""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
TOL = 1e-12
H = 0.01
N_STEPS = 420  # 4.2 s: the whole gate cycle (4.10 s) and a little rest


def _build(tmp, fmi):
    out = tmp / f"DeltaRobot-fmi{fmi}.fmu"
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run(
        [cargo, "run", "--release", "--quiet", "--", "build-fmu", "--fmi", str(fmi), "-o", str(out)],
        cwd=ROOT,
        check=True,
    )
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    if shutil.which(os.environ.get("CARGO", "cargo")) is None:
        pytest.skip("cargo is needed to build the FMUs")
    tmp = tmp_path_factory.mktemp("fmi3")
    paths = {v: _build(tmp, v) for v in (2, 3)}
    return {
        v: (p, read_model_description(str(p)), extract(str(p), str(tmp / f"x{v}")))
        for v, p in paths.items()
    }


class Log:
    def __init__(self):
        self.lines = []
        self.callback = fmi3LogMessageCallback(self._add)

    def _add(self, env, status, category, message):
        self.lines.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.lines)


def slave3(fmus, name="inst", log=None, logging_on=False):
    path, md, unzip = fmus[3]
    s = FMU3Slave(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    log = log or Log()
    s.instantiate(loggingOn=logging_on, logMessage=log.callback)
    # fmpy keeps its own reference to the callback only through `logMessage`: keep ours too
    s._test_log = log
    return s


def vr3(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def vr2(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_fmi3_fmpy_validate_is_clean_and_flags_are_what_is_implemented(fmus):
    path, md, _ = fmus[3]
    assert validate_fmu(str(path)) == []
    assert md.fmiVersion == "3.0"
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate is False and cs.canSerializeFMUstate is False
    with open(os.path.join(str(fmus[3][2]), "modelDescription.xml")) as f:
        xml = f.read()
    assert 'providesIntermediateUpdate="false"' in xml and 'hasEventMode="false"' in xml
    arrays = {v.name: [d.start for d in v.dimensions] for v in md.modelVariables if v.dimensions}
    for name, n in [("theta_cmd", 3), ("theta", 3), ("omega", 3), ("tau", 3), ("rod_force", 6)]:
        assert arrays.get(name) == [n], (name, arrays.get(name))
    units = {v.name: (v.unit, v.displayUnit) for v in md.modelVariables}
    assert units["tool.x"] == ("m", "mm") and units["theta"] == ("rad", "deg")


def run3(fmus, steps, mode, commands=None, name="a"):
    _, md, _ = fmus[3]
    s = slave3(fmus, name)
    s.enterInitializationMode(startTime=0.0)
    s.setInt32([vr3(md, "mode")], [mode])
    cmd = vr3(md, "theta_cmd")
    if commands is not None:  # the plant starts at rest at the initial command
        s.setFloat64([cmd], list(commands[0]))
    s.exitInitializationMode()
    tools = [vr3(md, n) for n in ("tool.x", "tool.y", "tool.z")]
    theta = vr3(md, "theta")
    rows = []
    for k in range(steps):
        if commands is not None:
            s.setFloat64([cmd], list(commands[k]))
        try:
            s.doStep(k * H, H)
        except FMICallException:
            raise AssertionError(f"step {k}: " + s._test_log.text())
        rows.append(list(s.getFloat64(tools)) + list(s.getFloat64([theta], nValues=3)))
    s.terminate()
    s.freeInstance()
    return np.array(rows)


def run2(fmus, steps, mode, commands=None, name="b"):
    _, md, unzip = fmus[2]
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([vr2(md, "mode")], [mode])
    cmd = [vr2(md, f"theta_cmd[{i}]") for i in (1, 2, 3)]
    if commands is not None:
        s.setReal(cmd, list(commands[0]))
    s.exitInitializationMode()
    names = ["tool.x", "tool.y", "tool.z", "theta[1]", "theta[2]", "theta[3]"]
    vrs = [vr2(md, n) for n in names]
    rows = []
    for k in range(steps):
        if commands is not None:
            s.setReal(cmd, list(commands[k]))
        s.doStep(k * H, H)
        rows.append(s.getReal(vrs))
    s.terminate()
    s.freeInstance()
    return np.array(rows)


def test_fmi3_mode1_gate_equals_the_fmi2_fmu(fmus):
    a = run3(fmus, N_STEPS, 1)
    b = run2(fmus, N_STEPS, 1)
    # The program really moved the tool (a run that stays put cannot pass).
    assert np.ptp(a[:, 1]) > 0.05 and np.ptp(a[:, 2]) > 0.02
    assert np.max(np.abs(a - b)) <= TOL


def test_fmi3_mode2_array_inputs_equal_the_fmi2_scalars(fmus):
    home = -0.2877857934113856
    t = np.arange(1, 101) * H
    bump = np.where((t > 0.1) & (t < 0.9), np.sin(np.pi * (t - 0.1) / 0.8) ** 2, 0.0)
    commands = np.stack([home + 0.35 * bump, home + 0.175 * bump, home + 0.35 * bump], axis=1)
    a = run3(fmus, len(t), 2, commands)
    b = run2(fmus, len(t), 2, commands)
    assert np.ptp(a[:, 3]) > 0.2, "the joints followed the commands"
    assert np.max(np.abs(a - b)) <= TOL


def test_fmi3_illegal_calls_return_error_with_a_log_message(fmus):
    _, md, _ = fmus[3]
    s = slave3(fmus)
    log = s._test_log
    with pytest.raises(FMICallException):
        s.doStep(0.0, H)
    assert "invalid state" in log.text()
    s.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException):
        s.setFloat64([vr3(md, "k_rod")], [-5.0])
    assert "k_rod = -5 rejected: outside [" in log.text(), log.text()
    with pytest.raises(FMICallException):
        s.setFloat64([vr3(md, "tool.x")], [0.0])
    assert "only parameters and inputs can be set" in log.text()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setFloat64([vr3(md, "k_rod")], [5000.0])
    assert "fixed parameter" in log.text()
    with pytest.raises(FMICallException):
        s.doStep(1.0, H)
    assert "currentCommunicationPoint = 1 rejected" in log.text()
    with pytest.raises(FMICallException):
        s.doStep(0.0, -H)
    assert "communicationStepSize = -0.01 rejected" in log.text()
    with pytest.raises(FMICallException):
        s.getFMUState()
    assert "fmi3GetFMUState: not supported" in log.text()
    try:
        s.doStep(0.0, H)  # the instance is still usable after the refusals
    except FMICallException:
        raise AssertionError(log.text())
    s.terminate()
    s.freeInstance()


def test_fmi3_wrong_token_is_refused_with_a_log_message(fmus):
    path, md, unzip = fmus[3]
    log = Log()
    s = FMU3Slave(guid="{not-the-token}", unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    with pytest.raises(Exception):
        s.instantiate(logMessage=log.callback)
    assert "does not match" in log.text()


def test_fmi3_reset_restarts_and_instances_are_independent(fmus):
    _, md, _ = fmus[3]
    tools = [vr3(md, n) for n in ("tool.x", "tool.y", "tool.z")]
    insts = [slave3(fmus, f"i{k}") for k in range(6)]
    for k, s in enumerate(insts):
        s.enterInitializationMode(startTime=0.0)
        s.setFloat64([vr3(md, "k_rod")], [[2.0e5, 1.0e5][k % 2]])
        s.exitInitializationMode()
    for step in range(60):
        for s in insts:
            s.doStep(step * H, H)
    ends = [s.getFloat64(tools) for s in insts]
    assert ends[0] == ends[2] == ends[4] and ends[1] == ends[3] == ends[5]
    assert ends[0] != ends[1]
    s = insts[0]
    s.reset()
    s.enterInitializationMode(startTime=0.0)
    s.setFloat64([vr3(md, "k_rod")], [2.0e5])
    s.exitInitializationMode()
    for step in range(60):
        s.doStep(step * H, H)
    assert s.getFloat64(tools) == ends[0]
    for s in insts:
        s.terminate()
        s.freeInstance()
