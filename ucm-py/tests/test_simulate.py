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


def test_python_metrics_of_ucms_record_equal_rusts():
    """ucm.metrics (used for the MuJoCo runs) gives ucm's own metrics on ucm's own record:
    the same Rust function, fed the record's columns."""
    out = ucm.simulate("ur5_wall", record=True)
    r = dict(out["record"])
    t = r.pop("time")
    m = ucm.metrics(t, r, diverged=out["metrics"]["diverged"])
    same(m, out["metrics"])
    assert m["force_rms_error_rel"] < 0.05 and m["diverged"] is False


def test_table_metrics_of_the_cli_csv_equal_the_cli_json(cli_table_ur5):
    """`ucm simulate table --out DIR` writes the run's columns; ucm.metrics(table=True) on
    them gives the metrics `ucm simulate table --json` printed (MuJoCo runs are measured by
    this same function)."""
    import csv
    import numpy as np
    cli, path = cli_table_ur5
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    cols = {h: data[:, i] for i, h in enumerate(header)}
    t = cols.pop("t")
    m = ucm.metrics(t, cols, diverged=cli["metrics"]["diverged"], table=True)
    assert set(m) == set(cli["metrics"])
    for k, v in cli["metrics"].items():
        if isinstance(v, float):
            # the CSV holds the columns to the digits it prints (shortest round trip: exact)
            assert math.isclose(m[k], v, rel_tol=1e-9, abs_tol=1e-15), (k, m[k], v)
        else:
            assert m[k] == v, (k, m[k], v)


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
