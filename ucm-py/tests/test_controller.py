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


@pytest.mark.parametrize("source", ["sensor", "rfob"])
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


def rfob_point_mass(beta, steps=500, **gains):
    """The point mass pressing the wall with the RFOB; returns (ticks on which the free y axis
    was not in position mode, final q, final wall force)."""
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    ctrl = ucm.Controller(robot, task="position", force_source="rfob", f_pos=2.0,
                          rfob_inertia_fraction=beta, **gains)
    q, qd, dt = np.zeros(3), np.zeros(3), 1e-3
    x_ref = np.array([0.02, 0.01, -0.01])
    saturated_y, f = 0, 0.0
    for _ in range(steps):
        tau = ctrl.step(q, qd, x_ref)
        saturated_y += ctrl.mode[1] != "position"
        for _ in range(10):
            kin = robot.kinematics(q, qd)
            f = wall_force(q[0], qd[0])
            qd = qd + dt / 10 * np.linalg.solve(kin["mass_matrix"],
                                                tau - kin["bias"] - np.array([f, 0.0, 0.0]))
            q = q + dt / 10 * qd
    return saturated_y, q, f


# The gains of the earlier arm rule (g_d = g_σ = 0.6/Δt, K = 0.4/Δt at 1 kHz).
OLD_RULE_GAINS = dict(dob_bandwidth=600.0, sigma_bandwidth=600.0, k=400.0)


def test_rfob_inertia_fraction_below_one_breaks_the_point_mass_at_high_gains():
    """Regression (issue 14): with ucm_core's default β = 0.8 the RFOB reads 0.2·A_n·q̈ as
    contact force. With the earlier rule's observer and law gains (600 rad/s, 400 1/s) that
    loop oscillates on the point mass and the free y axis saturates; β = 1 (the Python
    Controller's default) does not. With the rule's current, lower gains (50 rad/s, 100 1/s
    at 1 kHz, issue 13) both values of β press the wall."""
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    assert ucm.Controller(robot, force_source="rfob").params()["rfob_inertia_fraction"] == 1.0
    saturated_y, q, f = rfob_point_mass(0.8, **OLD_RULE_GAINS)
    assert saturated_y > 50  # the free axis left position mode on many ticks
    assert q[0] < WALL  # and the robot never reached the wall
    saturated_y, q, f = rfob_point_mass(1.0, **OLD_RULE_GAINS)
    assert saturated_y == 0 and abs(f - 2.0) < 0.02, (saturated_y, f)
    for beta in (0.8, 1.0):
        saturated_y, q, f = rfob_point_mass(beta)
        assert abs(f - 2.0) < 0.02 and abs(q[1] - 0.01) < 1e-4, (beta, f, q)


def test_gains_are_those_of_the_table_rule():
    """The default gains are ucm_kinematics::for_chain's at q0 (what `ucm simulate table`
    uses), the overrides on top."""
    import os
    from conftest import MODELS
    robot = ucm.Robot.from_urdf(os.path.join(MODELS, "panda.urdf"), "panda_link0",
                                "panda_link8")
    q0 = [0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785]
    p = ucm.Controller(robot, task="pose", q0=q0).params()
    # the rate rule at 1 kHz (g = 0.05/Δt, K = 0.1/Δt, C = 0.02/Δt; the shipped Panda's URDF
    # declares no joint friction, so g_σ stays at g = 0.05/Δt), K capped by the effort limits
    # on some axes (warnings say which)
    assert p["dob_bandwidth"] == [50.0] * 7 and p["sigma_bandwidth"] == [50.0] * 6
    assert p["governor_bandwidth"] == 200.0
    assert p["rho"] == [0.01] * 6 and p["d_en"] == [100.0] * 6
    assert p["torque_limit"] == [87.0] * 4 + [12.0] * 3
    assert all(0 < k <= 100.0 for k in p["k"]) and min(p["k"]) < 100.0
    assert all(c == min(20.0, k / 2) for c, k in zip(p["c"], p["k"]))
    ctrl = ucm.Controller(robot, task="pose", q0=q0, k=50.0, c=[5.0] * 6)
    assert ctrl.params()["k"] == [50.0] * 6 and ctrl.params()["c"] == [5.0] * 6
    assert any("K lowered" in w for w in ctrl.gain_warnings)
    # without q0: the gains at the table's default q0
    d = ucm.Controller(robot, task="pose").params()
    d0 = ucm.Controller(robot, task="pose", q0=robot.default_q0()).params()
    assert d["k"] == d0["k"]
    # a pose task on 3 joints: the rule refuses, with its reason
    pm = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    with pytest.raises(ValueError, match="gain rule"):
        ucm.Controller(pm, task="pose", q0=[0.0, 0.0, 0.0])
