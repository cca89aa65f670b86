"""Shared fixtures for the FMI behaviour tests (fmpy as the master).

The FMU comes from $DELTAFMU_FMU, or is built once per session with
`cargo run --release -- build-fmu -o <tmp>`. Tests read variable names from
the FMU's model description, so the model-agnostic ones run against whatever
model the library exports.
"""

import os
import pathlib
import subprocess
import threading
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMI2_ERROR = 3
# scripts/test.sh sets DELTAFMU_REQUIRE_ALL=1: there a skipped test is a failure, so a missing
# prerequisite (or a model that is not the one expected) cannot pass as green.
REQUIRE_ALL = os.environ.get("DELTAFMU_REQUIRE_ALL") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if REQUIRE_ALL and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"skipped under DELTAFMU_REQUIRE_ALL=1, which makes a skip a failure: {reason}"


@pytest.fixture(scope="session", autouse=True)
def _temporary_directory_of_the_session(tmp_path_factory):
    """Python's and the subprocesses' temporary directory is one of pytest's for the whole
    session: fmpy extracts FMUs and SSPs there (`extract` without a directory,
    `fmpy.ssp.simulation.simulate_ssp`) and never removes them, which left about 9 MB in /tmp
    on every run; pytest keeps only its last few sessions' directories."""
    import tempfile

    d = str(tmp_path_factory.mktemp("tmp"))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(tempfile, "tempdir", d)
        patch.setenv("TMPDIR", d)
        yield d


# Every FMU of the workspace runs the model-agnostic tests; the DeltaRobot-specific modules run
# against DeltaRobot only. With $DELTAFMU_FMU set, that one FMU is tested instead.
MODELS = ["DeltaRobot", "DeltaPlant", "DeltaPlanner", "DevModel"]
ROBOT_ONLY_MODULES = {"test_fmi_robot", "test_fmi_gate"}


def pytest_generate_tests(metafunc):
    if "model" in metafunc.fixturenames:
        if os.environ.get("DELTAFMU_FMU"):
            models = ["given"]
        elif metafunc.module.__name__ in ROBOT_ONLY_MODULES:
            models = ["DeltaRobot"]
        else:
            models = MODELS
        metafunc.parametrize("model", models, scope="session")


@pytest.fixture(scope="session")
def fmu_path(model, tmp_path_factory):
    given = os.environ.get("DELTAFMU_FMU")
    if given:
        return pathlib.Path(given)
    out = tmp_path_factory.mktemp("fmu") / f"{model}.fmu"
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run(
        [cargo, "run", "--release", "--quiet", "--", "build-fmu", "--model", model, "-o", str(out)],
        cwd=ROOT,
        check=True,
    )
    return out


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(str(fmu_path), validate=True)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    return extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("unzipped")))


class Log:
    """Messages the FMU sent to the master's logger, thread-safe."""

    def __init__(self):
        self.lock = threading.Lock()
        self.records = []  # (instance name, status, category, message)

    def add(self, name, status, category, message):
        with self.lock:
            self.records.append((name, status, category, message))

    def text(self, name=None):
        with self.lock:
            return "\n".join(r[3] for r in self.records if name is None or r[0] == name)


def make_callbacks(log):
    """fmi2CallbackFunctions whose logger (behind fmpy's C varargs proxy) records into `log`."""

    def logger(env, name, status, category, message):
        log.add(
            (name or b"").decode("utf-8", "replace"),
            status,
            (category or b"").decode("utf-8", "replace"),
            (message or b"").decode("utf-8", "replace"),
        )

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    cb._keep = logger  # keep the Python function alive with the struct
    return cb


# fmpy's C varargs proxy (fmpy/logging) keeps ONE process-wide pointer to the Python logger of the
# callbacks it was last given, and fmpy's own default callbacks (simulate_fmu, simulate_ssp) go
# through the same proxy. After a test's callbacks are freed that pointer would dangle, and the
# next FMU message logged through fmpy's defaults would crash the process (SIGSEGV in
# logMessage). So after every test the proxy is pointed back at a printing logger that lives
# for the whole session.
_PRINTING_LOGGERS = []


def _restore_fmpy_logger_proxy():
    from fmpy.fmi2 import printLogMessage

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    _PRINTING_LOGGERS.append(cb)  # the struct keeps its ctypes callback objects alive


@pytest.fixture
def log():
    yield Log()
    _restore_fmpy_logger_proxy()


@pytest.fixture
def slave(md, unzipdir, log):
    """Factory: slave(name) -> an instantiated FMU2Slave logging into `log`."""
    made = []

    def make(name="inst", logging_on=False):
        s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        s.callbacks_keep = make_callbacks(log)
        s.instantiate(callbacks=s.callbacks_keep, loggingOn=logging_on)
        made.append(s)
        return s

    yield make
    for s in made:
        if s.component:
            s.freeInstance()


def status_of(fn, *args):
    """Call a wrapper of fmpy; return 0 on success or the FMI status it raised."""
    try:
        fn(*args)
        return 0
    except FMICallException as e:
        return e.status


def variables(md, causality=None, type_=None, variability=None):
    return [
        v
        for v in md.modelVariables
        if (causality is None or v.causality == causality)
        and (type_ is None or v.type == type_)
        and (variability is None or v.variability == variability)
    ]


def input_value(v, t):
    """A smooth, in-range value for Real input `v` at time `t`."""
    import math

    start = float(v.start or 0.0)
    lo = float(v.min) if v.min is not None else start - 1.0
    hi = float(v.max) if v.max is not None else start + 1.0
    amp = 0.05 * min(hi - start, start - lo, 1.0) if hi > start and start > lo else 0.0
    return start + amp * math.sin(3.0 * t)


def experiment(md, attr, default):
    """A DefaultExperiment attribute as float (fmpy keeps them as strings)."""
    value = getattr(md.defaultExperiment, attr, None) if md.defaultExperiment else None
    return float(value) if value is not None else default


def step_size(md):
    return experiment(md, "stepSize", 0.01)


def initialize(s, md, stop=None):
    s.setupExperiment(startTime=experiment(md, "startTime", 0.0), stopTime=stop)
    s.enterInitializationMode()
    s.exitInitializationMode()


def trajectory(s, md, t0, n, h=None):
    """Step `n` times from t0, driving Real inputs smoothly; return all outputs."""
    h = h or step_size(md)
    ins = variables(md, "input", "Real")
    outs = [v.valueReference for v in variables(md, "output", "Real")]
    rows = []
    t = t0
    for _ in range(n):
        if ins:
            s.setReal([v.valueReference for v in ins], [input_value(v, t) for v in ins])
        s.doStep(t, h)
        t += h
        rows.append(tuple(s.getReal(outs)))
    return rows
