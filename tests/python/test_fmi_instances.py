"""Independence of instances, threads, reset, FMU state round trips and
out-of-range parameters, driven by fmpy."""

import pytest
import threading

from conftest import FMI2_ERROR, initialize, status_of, step_size, trajectory, variables


def test_two_instances_stepped_alternately_stay_independent(md, slave):
    a, b, solo = slave("alt-a"), slave("alt-b"), slave("alt-solo")
    # b gets a different (in-range) value of a Real parameter when one exists.
    params = [v for v in variables(md, "parameter", "Real") if v.start is not None]
    changed = None
    for v in params:
        start = float(v.start)
        new = start * 1.1 if start != 0 else 0.001
        if (v.max is None or new <= float(v.max)) and (v.min is None or new >= float(v.min)):
            b.setReal([v.valueReference], [new])
            changed = v
            break
    for s in (a, b, solo):
        initialize(s, md)
    ra, rb, rs = [], [], []
    t, h = 0.0, 0.01
    for i in range(60):
        ra += trajectory(a, md, t, 1, h)
        rb += trajectory(b, md, t, 1, h)
        t += h
    rs = trajectory(solo, md, 0.0, 60, h)
    assert ra == rs
    if changed is not None:
        assert rb != ra, f"changing {changed.name} should change the outputs"


def test_eight_threads_with_separate_instances_give_identical_results(md, slave):
    n = 200
    instances = [slave(f"thread-{i}") for i in range(8)]
    for s in instances:
        initialize(s, md)
    results = [None] * 8
    barrier = threading.Barrier(8)

    def run(i):
        barrier.wait()
        results[i] = trajectory(instances[i], md, 0.0, n)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    reference = slave("thread-ref")
    initialize(reference, md)
    expected = trajectory(reference, md, 0.0, n)
    assert all(r == expected for r in results)


def test_reset_returns_to_start_values_and_time(md, slave):
    s = slave("reset")
    initialize(s, md)
    first = trajectory(s, md, 0.0, 50)
    s.reset()
    # Start values are back (readable again once initialising).
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for v in variables(md, "parameter", "Real"):
        if v.start is not None:
            assert s.getReal([v.valueReference])[0] == float(v.start), v.name
    s.exitInitializationMode()
    assert trajectory(s, md, 0.0, 50) == first


def test_fmu_state_round_trips_reproduce_the_trajectory_bit_for_bit(md, slave):
    a = slave("state-a")
    initialize(a, md)
    trajectory(a, md, 0.0, 30)
    t = 30 * step_size(md)
    state = a.getFMUstate()
    later = trajectory(a, md, t, 80)
    # get/set in the same instance
    a.setFMUstate(state)
    assert trajectory(a, md, t, 80) == later
    # serialise, restore in another instance
    blob = a.serializeFMUstate(state)
    assert blob[:8] == b"DFMUSTAT"
    b = slave("state-b")
    restored = b.deSerializeFMUstate(blob)
    b.setFMUstate(restored)
    assert trajectory(b, md, t, 80) == later
    # a damaged blob is refused, the instance stays usable
    assert status_of(b.deSerializeFMUstate, b"XXXX" + blob[4:]) == FMI2_ERROR
    assert status_of(b.deSerializeFMUstate, blob[:-3]) == FMI2_ERROR
    b.setFMUstate(restored)
    assert trajectory(b, md, t, 5) == later[:5]
    a.freeFMUstate(state)
    b.freeFMUstate(restored)


def test_out_of_range_parameters_are_refused_naming_the_bounds(md, slave, log):
    bounded = [
        v
        for v in variables(md, "parameter")
        if v.type in ("Real", "Integer") and (v.min is not None or v.max is not None)
    ]
    assert bounded, "the model should declare bounds on some parameter"
    for v in bounded:
        s = slave(f"range-{v.name}")
        if v.max is not None:
            bad = float(v.max) + abs(float(v.max)) + 1.0
        else:
            bad = float(v.min) - abs(float(v.min)) - 1.0
        setter = s.setReal if v.type == "Real" else s.setInteger
        value = bad if v.type == "Real" else int(bad)
        assert status_of(setter, [v.valueReference], [value]) == FMI2_ERROR, v.name
        text = log.text(f"range-{v.name}")
        assert f"{v.name} = " in text and "rejected: outside [" in text, text
        # the start value is kept
        initialize(s, md)
        got = (s.getReal if v.type == "Real" else s.getInteger)([v.valueReference])[0]
        assert got == (float(v.start) if v.type == "Real" else int(v.start))


def test_input_derivatives_are_accepted_when_declared(md, slave, log):
    ins = variables(md, "input", "Real")
    if not ins:
        # No Real input (the planner): a derivative of an output is refused, with a reason.
        outs = variables(md, "output", "Real")
        s = slave("no-inputs")
        initialize(s, md)
        assert status_of(s.setRealInputDerivatives, [outs[0].valueReference], [1], [0.0]) == FMI2_ERROR
        assert log.text("no-inputs"), "refused without a message"
        return
    vrs = [v.valueReference for v in ins]
    s = slave("ramp")
    initialize(s, md)
    if not md.coSimulation.canInterpolateInputs:
        # Not declared: the call must be refused, with a reason.
        assert status_of(s.setRealInputDerivatives, vrs, [1] * len(vrs), [0.0] * len(vrs)) == FMI2_ERROR
        assert "interpolate" in log.text("ramp")
        return
    assert status_of(s.setRealInputDerivatives, vrs, [1] * len(vrs), [0.0] * len(vrs)) == 0
    assert status_of(s.doStep, 0.0, step_size(md)) == 0
    # Order 0 is a value, not a derivative: refused with a message naming the variable.
    s2 = slave("ramp-order0")
    initialize(s2, md)
    assert status_of(s2.setRealInputDerivatives, vrs[:1], [0], [0.0]) == FMI2_ERROR
    text = log.text("ramp-order0")
    assert "order 0" in text and ins[0].name in text, text
    # A derivative of a variable that is not an input is refused too.
    outs = variables(md, "output", "Real")
    if outs:
        s3 = slave("ramp-output")
        initialize(s3, md)
        assert status_of(s3.setRealInputDerivatives, [outs[0].valueReference], [1], [0.0]) == FMI2_ERROR
        assert "not an input" in log.text("ramp-output")
