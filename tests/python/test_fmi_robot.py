"""DeltaRobot-specific interface checks (skipped for other models, e.g. the
development model the library exports before the robot exists)."""

import math

import pytest
from fmpy import simulate_fmu

from conftest import FMI2_ERROR, initialize, status_of

GEOMETRY = ["R", "r", "L1", "L2", "D", "d"]
INPUTS = ["theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]", "magnet"]
OUTPUTS = (
    [f"{n}[{i}]" for n in ("theta", "omega", "tau", "theta_ref") for i in (1, 2, 3)]
    + [f"{n}.{a}" for n in ("tool", "tool_ideal", "deviation") for a in "xyz"]
    + ["deviation", "tilt", "energy_kinetic", "energy_potential", "segment", "magnet_on", "done"]
    + [f"rod_force[{i}]" for i in range(1, 7)]
)


@pytest.fixture
def robot(md):
    if md.modelName != "DeltaRobot":
        pytest.skip(f"FMU model is {md.modelName!r}, not DeltaRobot")
    return {v.name: v for v in md.modelVariables}


def test_interface_matches_the_planned_table(robot):
    for name in GEOMETRY:
        v = robot[name]
        assert v.causality == "parameter" and v.type == "Real"
        assert v.unit == "m" and v.displayUnit == "mm", name
    for name in ["mode", "drive", "profile"]:
        assert robot[name].type == "Integer" and robot[name].causality == "parameter"
    assert robot["feedforward"].type == "Boolean"
    assert robot["program"].type == "String"
    for name in INPUTS:
        assert robot[name].causality == "input", name
    for name in OUTPUTS:
        assert robot[name].causality == "output", name
    for i in (1, 2, 3):
        assert robot[f"theta[{i}]"].unit == "rad"
        assert robot[f"theta[{i}]"].displayUnit == "deg"


def test_negative_arm_length_is_refused(robot, slave, log):
    s = slave("robot-range")
    v = robot["L1"]
    assert status_of(s.setReal, [v.valueReference], [-0.1]) == FMI2_ERROR
    assert "L1" in log.text("robot-range")


def test_default_experiment_runs_to_the_end(robot, fmu_path, md):
    result = simulate_fmu(str(fmu_path), output=["tool.z", "deviation", "done"])
    assert len(result) > 10
    assert all(math.isfinite(z) for z in result["tool.z"])
    assert all(z < 0 for z in result["tool.z"])
    assert bool(result["done"][-1])


def test_external_commands_mode_accepts_ramped_inputs(robot, slave, md):
    """Mode 2 with the prescribed drive: the arms follow value + slope * t exactly, so after
    one 10 ms step with slope 0.1 rad/s each angle moved by 1 mrad and its rate is 0.1 rad/s."""
    s = slave("robot-ext")
    s.setInteger([robot["mode"].valueReference], [2])
    initialize(s, md)
    vrs = [robot[f"theta_cmd[{i}]"].valueReference for i in (1, 2, 3)]
    start = s.getReal(vrs)
    theta = [robot[f"theta[{i}]"].valueReference for i in (1, 2, 3)]
    omega = [robot[f"omega[{i}]"].valueReference for i in (1, 2, 3)]
    assert s.getReal(theta) == pytest.approx(start, abs=1e-15)
    s.setRealInputDerivatives(vrs, [1, 1, 1], [0.1, 0.1, 0.1])
    s.doStep(0.0, 0.01)
    # round-off only: the prescribed drive evaluates the command polynomial directly
    assert s.getReal(theta) == pytest.approx([q + 0.1 * 0.01 for q in start], abs=1e-12)
    assert s.getReal(omega) == pytest.approx([0.1] * 3, abs=1e-12)
