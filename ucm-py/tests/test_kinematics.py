"""Robot.kinematics equals `ucm kinematics --json` on the repository's robots."""

import os

import numpy as np
import pytest

import ucm
from conftest import MODELS, ROBOTS, run_cli


@pytest.mark.parametrize("file,base,tip,q", ROBOTS)
@pytest.mark.parametrize("with_qd", [False, True])
def test_matches_cli(file, base, tip, q, with_qd):
    path = os.path.join(MODELS, file)
    n = len(q)
    qd = [0.3 * (i + 1) * (-1) ** i for i in range(n)] if with_qd else None
    args = ["kinematics", path, "--base", base, "--tip", tip, "--q", ",".join(map(repr, q)), "--json"]
    if qd is not None:
        args += ["--qd", ",".join(map(repr, qd))]
    cli = run_cli(*args)
    robot = ucm.Robot.from_urdf(path, base, tip)
    k = robot.kinematics(np.array(q), qd)
    assert k["joints"] == cli["joints"] == robot.joint_names
    for key, shape in [("position", (3,)), ("rotation", (3, 3)), ("jacobian", (6, n)),
                       ("mass_matrix", (n, n)), ("gravity", (n,)), ("bias", (n,))]:
        assert k[key].shape == shape, key
        assert k[key].dtype == np.float64
        np.testing.assert_allclose(k[key], np.array(cli[key]), rtol=1e-12, atol=1e-12, err_msg=key)


def test_bias_is_gravity_at_rest_and_differs_in_motion():
    path = os.path.join(MODELS, "panda.urdf")
    robot = ucm.Robot.from_urdf(path, "panda_link0", "panda_link8")
    q = ROBOTS[0][3]
    rest = robot.kinematics(q)
    np.testing.assert_allclose(rest["bias"], rest["gravity"], atol=1e-12)
    # gravity along -z: the first joint (vertical axis) carries no gravity torque
    assert abs(rest["gravity"][0]) < 1e-9
    moving = robot.kinematics(q, np.full(7, 0.5))
    assert np.max(np.abs(moving["bias"] - moving["gravity"])) > 1e-3


def test_defaults_base_root_tip_only_leaf():
    robot = ucm.Robot.from_urdf(os.path.join(MODELS, "ur5.urdf"))
    assert robot.dof == 6
    assert robot.base == "base_link"  # the URDF root
    assert robot.tip == "tool0"  # the only leaf
    assert robot.warnings == []
    assert robot.joint_names[0] == "shoulder_pan_joint"


def test_tool_offset_moves_the_point():
    path = os.path.join(MODELS, "panda.urdf")
    a = ucm.Robot.from_urdf(path, "panda_link0", "panda_link8")
    b = ucm.Robot.from_urdf(path, "panda_link0", "panda_link8", tool_offset=[0, 0, 0.1])
    q = ROBOTS[0][3]
    ka, kb = a.kinematics(q), b.kinematics(q)
    np.testing.assert_allclose(kb["position"], ka["position"] + ka["rotation"] @ [0, 0, 0.1],
                               atol=1e-12)
    np.testing.assert_allclose(b.position(q), kb["position"], atol=1e-15)
    x = b.task_coordinates(q, "pose")
    assert x.shape == (7,) and abs(np.linalg.norm(x[3:]) - 1) < 1e-12 and x[6] >= 0
