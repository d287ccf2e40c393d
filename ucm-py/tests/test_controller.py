"""A closed loop in Python: a Cartesian point mass pressing a wall."""

import numpy as np
import pytest

import ucm
from conftest import POINT_MASS_URDF

WALL = 0.005  # m, wall at x = 5 mm
K_WALL, D_WALL = 10_000.0, 100.0  # N/m, N·s/m (the table of the arm scenarios)


def wall_force(x, xd):
    """Force the robot exerts on the wall (positive: pressing along +x); never pulls."""
    return max(0.0, K_WALL * (x - WALL) + D_WALL * xd) if x > WALL else 0.0


def run(force_source, seconds=2.0, dt=1e-3, sub=10):
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    ctrl = ucm.Controller(robot, task="position", dt=dt, force_source=force_source,
                          f_pos=2.0)
    q, qd = np.zeros(3), np.zeros(3)
    x_ref = np.array([0.02, 0.01, -0.01])  # x: 15 mm behind the wall
    log = []
    for k in range(int(seconds / dt)):
        f = np.array([wall_force(q[0], qd[0]), 0.0, 0.0])
        tau = ctrl.step(q, qd, x_ref, force=f if force_source == "sensor" else None)
        assert np.all(np.isfinite(tau))
        for _ in range(sub):  # the plant: A q̈ = τ − g − Jᵀ F, semi-implicit Euler
            kin = robot.kinematics(q, qd)
            f = np.array([wall_force(q[0], qd[0]), 0.0, 0.0])
            qdd = np.linalg.solve(kin["mass_matrix"], tau - kin["bias"] - f)
            qd = qd + dt / sub * qdd
            q = q + dt / sub * qd
        log.append((k * dt, q.copy(), f[0], list(ctrl.mode), ctrl.force.copy()))
    return robot, ctrl, q, log


@pytest.mark.parametrize("source", [
    "sensor",
    # Known regression since the issue-12 merge (RFOB inertia fraction β = 0.8 by default):
    # the y axis of the free point mass saturates into force mode. Open in issue 14's note.
    pytest.param("rfob", marks=pytest.mark.xfail(strict=True, reason=(
        "RFOB with the default inertia fraction 0.8 reads 0.2·A_n·q̈ as force on the free axes"))),
])
def test_point_mass_presses_the_wall(source):
    robot, ctrl, q, log = run(source)
    t, _, f, mode, used = log[-1]
    # axis x saturated into force control and presses 2 N; y and z track their positions
    assert mode == ["force+", "position", "position"]
    assert abs(f - 2.0) < 0.02, f
    assert abs(used[0] - 2.0) < 0.05, used
    assert abs(q[1] - 0.01) < 1e-4 and abs(q[2] + 0.01) < 1e-4, q
    # the tool stopped at the wall, 2 N / 5000 N/m = 0.4 mm into it
    assert abs(q[0] - (WALL + 2.0 / K_WALL)) < 2e-5, q[0]
    # free motion before contact: position mode on every axis at the start
    assert log[0][3] == ["position"] * 3
    # force error over the last second, relative
    tail = np.array([e[2] for e in log if e[0] >= 1.0])
    assert np.sqrt(np.mean((tail - 2.0) ** 2)) / 2.0 < 0.01


def test_point_mass_position_only_without_wall():
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    ctrl = ucm.Controller(robot, task="position", f_pos=2.0)
    q, qd, dt = np.zeros(3), np.zeros(3), 1e-3
    ref = np.array([0.003, -0.004, 0.002])
    for _ in range(1500):
        tau = ctrl.step(q, qd, ref, force=np.zeros(3))
        for _ in range(10):
            kin = robot.kinematics(q, qd)
            qd = qd + dt / 10 * np.linalg.solve(kin["mass_matrix"], tau - kin["bias"])
            q = q + dt / 10 * qd
    np.testing.assert_allclose(q, ref, atol=2e-5)
    assert ctrl.mode == ["position"] * 3
    d = ctrl.diagnostics()
    assert d["e"].shape == (3,) and np.max(np.abs(d["e"])) < 2e-5
