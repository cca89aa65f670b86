"""DeltaRobot-specific interface checks (skipped for other models, e.g. the
development model the library exports before the robot exists)."""

import math
import pathlib

import pytest
from fmpy import simulate_fmu

from conftest import FMI2_ERROR, initialize, status_of

GEOMETRY = ["R", "r", "L1", "L2", "D", "d"]
INPUTS = ["theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]", "magnet"]
OUTPUTS = (
    [f"{n}[{i}]" for n in ("theta", "omega", "tau", "theta_ref") for i in (1, 2, 3)]
    + [f"{n}.{a}" for n in ("tool", "tool_ideal", "deviation") for a in "xyz"]
    + ["deviation_norm", "tilt", "energy_kinetic", "energy_potential", "segment", "magnet_on", "done"]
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
    result = simulate_fmu(str(fmu_path), output=["tool.z", "deviation_norm", "done"])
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


def test_the_readme_example_drives_the_plant_smoothly(robot, fmu_path):
    """scripts/examples/drive_plant.py (the README's "Drive the plant from your own code"):
    values only through fmpy; the arm follows the trajectory two steps late, with real rates
    and torques near the rigid-body need (no jumps)."""
    import importlib.util
    import numpy as np

    spec = importlib.util.spec_from_file_location(
        "drive_plant", pathlib.Path(__file__).resolve().parents[2] / "scripts/examples/drive_plant.py"
    )
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    r = example.main(str(fmu_path))
    q1, _, _ = example.trajectory(r["time"] - 0.02)
    assert np.abs(r["theta[1]"] - q1).max() < 2e-3  # rad: the cubic's error on a 0.8 s bump
    assert np.abs(r["omega[1]"]).max() > 1.0  # rad/s
    assert np.abs(r["tau[1]"]).max() < 1.0  # N m: no jumps (held values give tens)
