"""Drive DeltaRobot.fmu's plant from your own code with fmpy: your trajectory, values only.

    python scripts/examples/drive_plant.py out/DeltaRobot.fmu

Mode 2 makes the FMU follow the joint commands `theta_cmd[1..3]` (rad) it is given at every
communication point. fmpy's `simulate_fmu` passes values only (no derivatives); the FMU turns
them into smooth motion by its documented rule (`input_interpolation`, default 1: a C1 cubic
through the setpoints, two communication steps late; 2 linear, one step late; 3 hold), so the
arms, rates and torques stay physical. A master that knows the rates can pass them with
`fmi2SetRealInputDerivatives` instead (orders 1 and 2), and the FMU follows them exactly.
"""

import sys

import numpy as np
from fmpy import simulate_fmu


def trajectory(t):
    """Your own joint trajectory (rad): a smooth 0.4 s excursion of all three arms from the
    home pose and back, arm 2 half as far (any smooth signal works)."""
    home = -0.2877857934113856  # the home pose R0, rad (deltafmu ik 0 0 -276)
    bump = np.where((t > 0.1) & (t < 0.9), np.sin(np.pi * (t - 0.1) / 0.8) ** 2, 0.0)
    return home + 0.35 * bump, home + 0.175 * bump, home + 0.35 * bump


def main(fmu):
    t = np.arange(0.0, 1.2 + 1e-9, 0.01)
    q1, q2, q3 = trajectory(t)
    magnet = np.zeros_like(t, dtype=bool)  # no payload
    signals = np.array(
        list(zip(t, q1, q2, q3, magnet)),
        dtype=[
            ("time", float),
            ("theta_cmd[1]", float),
            ("theta_cmd[2]", float),
            ("theta_cmd[3]", float),
            ("magnet", bool),
        ],
    )
    result = simulate_fmu(
        fmu,
        start_values={"mode": 2},  # external joint commands
        input=signals,
        stop_time=1.2,
        output_interval=0.01,
        output=["theta[1]", "omega[1]", "tau[1]", "tool.z", "deviation_norm"],
    )
    print(f"{'t (s)':>6} {'theta1 (deg)':>13} {'omega1 (deg/s)':>15} {'tau1 (N m)':>11} {'tool z (mm)':>12}")
    for row in result[::10]:
        print(
            f"{row['time']:6.2f} {np.degrees(row['theta[1]']):13.3f} {np.degrees(row['omega[1]']):15.3f}"
            f" {row['tau[1]']:11.4f} {row['tool.z'] * 1e3:12.3f}"
        )
    print(f"peak |tau1| = {np.abs(result['tau[1]']).max():.4f} N m, "
          f"largest tool deviation = {result['deviation_norm'].max() * 1e3:.4f} mm")
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/DeltaRobot.fmu")
