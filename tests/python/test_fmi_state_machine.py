"""Every FMI function called in a wrong state returns fmi2Error, logs why,
and leaves the instance (and the process) usable."""

from fmpy.fmi2 import fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2PendingStatus, fmi2Terminated

from conftest import FMI2_ERROR, initialize, status_of, variables


def first(vs):
    return vs[0] if vs else None


def probes(s, md):
    """(label, callable) for every function that has illegal states."""
    out_r = first(variables(md, "output", "Real"))
    out_i = first(variables(md, "output", "Integer")) or out_r
    out_b = first(variables(md, "output", "Boolean")) or out_r
    any_s = first(variables(md, type_="String"))
    in_r = first(variables(md, "input", "Real"))
    vr = lambda v: [v.valueReference] if v else []
    p = {
        "doStep": lambda: s.doStep(0.0, 0.01),
        "getReal": lambda: s.getReal(vr(out_r)),
        "getInteger": lambda: s.getInteger(vr(out_i)) if out_i.type == "Integer" else s.getReal(vr(out_r)),
        "getBoolean": lambda: s.getBoolean(vr(out_b)) if out_b.type == "Boolean" else s.getReal(vr(out_r)),
        "getString": lambda: s.getString(vr(any_s)) if any_s else s.getReal(vr(out_r)),
        "exitInitializationMode": s.exitInitializationMode,
        "enterInitializationMode": s.enterInitializationMode,
        "setupExperiment": lambda: s.setupExperiment(startTime=0.0),
        "terminate": s.terminate,
        "cancelStep": s.cancelStep,
        "getStatus": lambda: s.getStatus(fmi2DoStepStatus),
        "getRealStatus": lambda: s.getRealStatus(fmi2LastSuccessfulTime),
        "getIntegerStatus": lambda: s.getIntegerStatus(fmi2PendingStatus),
        "getBooleanStatus": lambda: s.getBooleanStatus(fmi2Terminated),
        "getStringStatus": lambda: s.getStringStatus(fmi2PendingStatus),
        "getRealOutputDerivatives": lambda: s.getRealOutputDerivatives(vr(out_r), [1]),
        "getDirectionalDerivative": lambda: s.getDirectionalDerivative(vr(out_r), vr(in_r or out_r), [1.0]),
    }
    if in_r is not None:
        p["setReal(input)"] = lambda: s.setReal(vr(in_r), [float(in_r.start or 0.0)])
        p["setRealInputDerivatives"] = lambda: s.setRealInputDerivatives(vr(in_r), [1], [0.0])
    return p


# Functions illegal in each state (FMI 2.0 CS state table, section 4.2.4).
ILLEGAL = {
    "instantiated": [
        "doStep", "getReal", "getInteger", "getBoolean", "getString",
        "exitInitializationMode", "terminate", "cancelStep", "getStatus", "getRealStatus",
        "getIntegerStatus", "getBooleanStatus", "getStringStatus",
        "getRealOutputDerivatives", "getDirectionalDerivative",
    ],
    "initializationMode": [
        "doStep", "setupExperiment", "enterInitializationMode", "terminate", "cancelStep",
        "getStatus", "getRealStatus", "getRealOutputDerivatives",
    ],
    "stepComplete": [
        "setupExperiment", "enterInitializationMode", "exitInitializationMode", "cancelStep",
        "getStatus", "getIntegerStatus", "getStringStatus", "getDirectionalDerivative",
    ],
    "terminated": [
        "doStep", "setupExperiment", "enterInitializationMode", "exitInitializationMode",
        "terminate", "cancelStep", "setReal(input)", "setRealInputDerivatives",
    ],
}


def go_to(s, md, state):
    if state == "instantiated":
        return
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if state == "initializationMode":
        return
    s.exitInitializationMode()
    if state == "stepComplete":
        return
    s.doStep(0.0, 0.01)
    s.terminate()


def test_every_function_in_every_wrong_state(md, slave, log):
    for state, names in ILLEGAL.items():
        s = slave(f"sm-{state}")
        go_to(s, md, state)
        p = probes(s, md)
        for name in names:
            if name not in p:
                continue
            assert status_of(p[name]) == FMI2_ERROR, f"{name} in {state}"
        assert "illegal call sequence" in log.text(f"sm-{state}") or state == "stepComplete"
        # Still usable: a reset brings it back and a normal run works.
        s.reset()
        initialize(s, md)
        s.doStep(0.0, 0.01)
        s.terminate()


def test_unsupported_but_legal_calls_fail_cleanly(md, slave, log):
    s = slave("sm-unsupported")
    initialize(s, md)
    p = probes(s, md)
    for name in ["cancelStep", "getStatus", "getDirectionalDerivative"]:
        assert status_of(p[name]) == FMI2_ERROR
    assert "not provided" in log.text("sm-unsupported")
    s.doStep(0.0, 0.01)
    assert abs(s.getRealStatus(fmi2LastSuccessfulTime) - 0.01) < 1e-12
    assert s.getBooleanStatus(fmi2Terminated) is False


def test_parameters_and_outputs_cannot_be_set_after_initialisation(md, slave, log):
    s = slave("sm-set")
    initialize(s, md)
    fixed = [v for v in variables(md, "parameter", "Real") if v.variability == "fixed"]
    outs = variables(md, "output", "Real")
    if fixed:
        v = fixed[0]
        assert status_of(s.setReal, [v.valueReference], [float(v.start)]) == FMI2_ERROR
        assert f"{v.name} (Parameter Fixed) cannot be set in state StepComplete" in log.text("sm-set")
    assert status_of(s.setReal, [outs[0].valueReference], [0.0]) == FMI2_ERROR
    s.doStep(0.0, 0.01)


def test_communication_point_and_stop_time_are_checked(md, slave, log):
    s = slave("sm-time")
    s.setupExperiment(startTime=0.0, stopTime=0.05)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert status_of(s.doStep, 0.02, 0.01) == FMI2_ERROR
    assert status_of(s.doStep, 0.0, 0.0) == FMI2_ERROR
    assert status_of(s.doStep, 0.0, -0.01) == FMI2_ERROR
    s.doStep(0.0, 0.02)  # variable step sizes
    s.doStep(0.02, 0.03)
    assert status_of(s.doStep, 0.05, 0.01) == FMI2_ERROR
    text = log.text("sm-time")
    assert "currentCommunicationPoint = 0.02" in text
    assert "beyond stopTime = 0.05" in text
