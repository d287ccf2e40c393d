"""The MuJoCo model: the contact mapping presses a known force to the spring's depth, and the
table task runs in MuJoCo with the Controller in the loop."""

import os
import subprocess
import sys
import json

import numpy as np
import pytest

import mujoco  # required: .ci/run installs it; a missing mujoco fails, never skips

import ucm
from ucm import mj
from conftest import MODELS, REPO


@pytest.mark.parametrize("stiffness,damping", [(10_000.0, 100.0), (5000.0, 17.0), (50_000.0, 300.0)])
def test_contact_mapping_static_stiffness(point_mass_urdf, stiffness, damping):
    robot = ucm.Robot.from_urdf(point_mass_urdf)
    tm = mj.table_model(point_mass_urdf, robot, [0.0, 0.0, 0.0], stiffness=stiffness,
                        damping=damping, gap=0.0)
    # the effective mass along z is the link on joint z: 0.5 kg
    assert tm.inv_mass == pytest.approx(1 / 0.5, rel=1e-9)
    assert 0 < tm.inv_mass_approx
    m, d = tm.model, tm.data
    push = 20.0  # N, downwards, on top of the weight of the link on joint z
    weight = 0.5 * 9.81
    for _ in range(40_000):  # 4 s: the contact's damping settles it
        d.qfrc_applied[tm.dof[2]] = -push
        mujoco.mj_step(m, d)
    f = tm.contact_force()
    assert f[2] == pytest.approx(-(push + weight), rel=1e-3)
    assert abs(f[0]) < 1e-9 and abs(f[1]) < 1e-9
    # static stiffness: depth = F / K
    assert tm.penetration() == pytest.approx((push + weight) / stiffness, rel=1e-3)


def test_contact_mapping_damping(point_mass_urdf):
    """Pressed at constant speed into the surface, the force grows as K r + D v."""
    robot = ucm.Robot.from_urdf(point_mass_urdf)
    K, D = 10_000.0, 400.0
    tm = mj.table_model(point_mass_urdf, robot, [0.0, 0.0, 0.0], stiffness=K, damping=D, gap=0.0)
    m, d = tm.model, tm.data
    v = -0.01  # m/s into the table
    samples = []
    for k in range(3000):
        d.qvel[tm.dof[2]] = v  # prescribe the velocity: a kinematic press
        mujoco.mj_step(m, d)
        if k > 500 and k % 100 == 0:
            r = tm.penetration()
            samples.append((r, -tm.contact_force()[2]))
    r, f = np.array(samples).T
    expected = K * r + D * (-v)
    np.testing.assert_allclose(f, expected, rtol=0.03)


def test_mesh_elements_with_missing_files_are_dropped_and_listed(tmp_path):
    from conftest import POINT_MASS_URDF
    text = POINT_MASS_URDF.replace(
        '<link name="lz">',
        '<link name="lz"><visual><geometry><mesh filename="package://x/meshes/hand.dae"/>'
        '</geometry></visual><collision><geometry><mesh filename="missing.stl"/></geometry>'
        '</collision>')
    out, dropped = mj.urdf_for_mujoco(text, str(tmp_path))
    assert "mesh" not in out
    assert len(dropped) == 2 and "hand.dae" in dropped[0] and "missing.stl" in dropped[1]


def test_panda_table_task_runs_in_mujoco():
    """`ucm simulate table`'s task in MuJoCo: pressing down on the table is force- on z."""
    sys.path.insert(0, os.path.join(REPO, "ucm-py", "examples"))
    import mujoco_table
    for source in ("sensor", "rfob"):
        a = mujoco_table.parse([
            "--urdf", os.path.join(MODELS, "panda.urdf"), "--base", "panda_link0",
            "--tip", "panda_link8", "--q0", "0,-0.6,0,-2.4,0,1.8,0.785", "--force", "5",
            "--force-source", source])
        rec = mujoco_table.run(a)
        m = rec["metrics"]
        assert m["diverged"] is False and m["faulted"] is False
        c, t = rec["columns"], rec["time"]
        # pressing during the circle: z in force mode on the F⁻ side, in contact
        press = (t > 1.0) & (t < 3.2)
        assert np.all(c["mode_z"][press] == -1.0), source
        assert np.all(c["contact"][press] == 1.0), source
        # the force the robot exerts on the table points down and holds -5 N
        assert np.all(np.abs(c["fz"][press] + 5.0) < 0.25), source
        # x and y track their positions (the circle) while z presses
        assert np.all(c["mode_x"] == 0.0) and np.all(c["mode_y"] == 0.0), source
        # the bounds of the issue, in MuJoCo
        assert m["force_rms_error_rel"] <= 0.05, (source, m)
        assert m["peak_force_ratio"] <= 2.5, (source, m)
        assert m["contact_rms_tangential_error_m"] < 1e-3, (source, m)
        # lifted off: free motion, away from the table
        assert np.all(c["contact"][t > 4.2] == 0.0) and np.all(c["mode_z"][t > 4.2] == 0.0)


def test_example_prints_the_json_of_ucm_simulate_table(cli_table_ur5):
    """mujoco_table.py takes the flags of `ucm simulate table` and prints its JSON shape."""
    from conftest import UR5_TABLE
    out = subprocess.run(
        [sys.executable, os.path.join(REPO, "ucm-py", "examples", "mujoco_table.py"),
         *UR5_TABLE, "--json"], check=True, capture_output=True, text=True)
    obj = json.loads(out.stdout)
    cli, _ = cli_table_ur5
    assert set(obj) == set(cli)
    assert (obj["scenario"], obj["controller"], obj["force_source"]) == \
        (cli["scenario"], cli["controller"], cli["force_source"]) == ("table", "umc", "sensor")
    assert set(obj["metrics"]) == set(cli["metrics"])
    assert obj["metrics"]["diverged"] is False and cli["metrics"]["diverged"] is False
    # both press the table: the bounds of the issue on both sides
    for m in (obj["metrics"], cli["metrics"]):
        assert m["force_rms_error_rel"] <= 0.05 and m["peak_force_ratio"] <= 2.5, m


@pytest.mark.parametrize("file,base,tip,q,tool", [
    ("panda.urdf", "panda_link0", "panda_link8", [0.1, -0.6, 0.2, -2.4, 0.3, 1.8, 0.785], [0, 0, 0.1]),
    ("ur5.urdf", "base_link", "tool0", [0.1, -1.9, 1.9, -1.571, -1.571, 0.2], [0, 0, 0.05]),
])
def test_mujoco_dynamics_equal_ucms(file, base, tip, q, tool):
    """MuJoCo's own URDF import gives ucm's mass matrix, bias torques and tool point."""
    path = os.path.join(MODELS, file)
    robot = ucm.Robot.from_urdf(path, base, tip, tool_offset=tool)
    tm = mj.table_model(path, robot, q)
    qd = np.linspace(-0.5, 0.5, robot.dof)
    tm.set_state(q, qd)
    full = np.zeros((tm.model.nv, tm.model.nv))
    mujoco.mj_fullM(tm.model, tm.data, full)
    k = robot.kinematics(q, qd)
    np.testing.assert_allclose(full[np.ix_(tm.dof, tm.dof)], k["mass_matrix"], atol=1e-12)
    np.testing.assert_allclose(tm.data.qfrc_bias[tm.dof], k["bias"], atol=1e-12)
    np.testing.assert_allclose(tm.tool_position(), k["position"], atol=1e-12)
