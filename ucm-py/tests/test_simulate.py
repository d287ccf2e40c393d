"""ucm.simulate returns what `ucm simulate --json` prints."""

import math

import pytest

import ucm
from conftest import run_cli


def same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], float) and isinstance(b[k], float):
            assert math.isclose(a[k], b[k], rel_tol=1e-9, abs_tol=1e-15), (k, a[k], b[k])
        else:
            assert a[k] == b[k], (k, a[k], b[k])


@pytest.mark.parametrize("py_kw,cli_args", [
    (dict(force_source="rfob"), ["--force-source", "rfob"]),
    (dict(force_source="sensor", initial_offset=(0.0, -0.03), stiffness=20000.0),
     ["--initial-offset", "0", "-0.03", "--stiffness", "20000"]),
])
def test_exp1_equals_cli(py_kw, cli_args):
    py = ucm.simulate("exp1", **py_kw)
    cli = run_cli("simulate", "exp1", *cli_args, "--json")
    assert {k: py[k] for k in ("scenario", "controller", "force_source")} == \
        {k: cli[k] for k in ("scenario", "controller", "force_source")}
    same(py["metrics"], cli["metrics"])
    assert py["metrics"]["diverged"] is False


@pytest.mark.xfail(strict=True, reason=(
    "ucm.tasks.arm_metrics is a port of the old arm metrics; the one metrics function and "
    "column vocabulary of issue 10 (fx_ref_pos, mode_x, no position_error column) replaced "
    "them; open in issue 14's note"))
def test_record_and_the_python_metrics_equal_rusts():
    """ucm.tasks.arm_metrics (used for MuJoCo runs) computes ucm's own metrics from ucm's record."""
    import numpy as np
    from ucm import tasks
    out = ucm.simulate("ur5_wall", record=True)
    r = out["record"]
    cols = {"fx": r["fx"], "fy": r["fy"], "fz": r["fz"], "f_ref": r["fx_ref"], "mode": r["mode"],
            "contact": r["contact"], "position_error": r["position_error"],
            "tangential_error": np.zeros_like(r["fx"]),
            "tau": np.column_stack([r[f"tau{i}"] for i in range(1, 7)])}
    m = tasks.arm_metrics(r["time"], cols, 0)
    for k in ("force_rms_error_rel", "peak_force_ratio", "free_rms_position_error_m",
              "chatter_tv_per_s", "max_abs_torque_nm"):
        assert math.isclose(m[k], out["metrics"][k], rel_tol=1e-9), (k, m[k], out["metrics"][k])


def test_another_robot_on_an_arm_task(tmp_path):
    """The ur5_wall task on a copy of the UR5 file gives the same run as the built-in UR5."""
    import os
    from conftest import MODELS
    src = os.path.join(MODELS, "ur5.urdf")
    copy = tmp_path / "robot.urdf"
    copy.write_text(open(src).read())
    a = ucm.simulate("ur5_wall")
    b = ucm.simulate("ur5_wall", urdf=str(copy), base="base_link", tip="tool0",
                     q0=[0.0, -1.9, 1.9, -1.571, -1.571, 0.0])
    same(a["metrics"], b["metrics"])
    with pytest.raises(ValueError, match="urdf needs base, tip and q0"):
        ucm.simulate("ur5_wall", urdf=str(copy))
    with pytest.raises(ValueError, match="not supported for the pantograph"):
        ucm.simulate("exp1", q0=[0.0, 0.0])
