#!/usr/bin/env python3
"""The RFOB inertia fraction β (``rfob_inertia_fraction``) on the point mass and the Panda:
the measurements behind the Python ``Controller``'s default β = 1 (docs/python.md, "RFOB").

    python ucm-py/examples/rfob_beta.py [--json]

- Point mass (``tests/test_controller.py``: three prismatic joints, 1.5/1.0/0.5 kg on x/y/z,
  a 10 000 N/m wall 15 mm short of the x reference, 2 N): RMS force error over the last of
  2 s, relative, and whether the tool reached the wall; RFOB at 2000 and 600 rad/s.
- Panda in MuJoCo, ``ucm simulate table``'s task (``mujoco_table.py``'s loop and q0 of the
  cross-check), RFOB 2000 rad/s (and 600 at β = 0.8): force RMS error and peak ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

import ucm

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
from conftest import MODELS, POINT_MASS_URDF  # noqa: E402
from test_controller import WALL, wall_force  # noqa: E402


def point_mass(beta: float, bandwidth: float, seconds: float = 2.0) -> dict:
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF)
    ctrl = ucm.Controller(robot, task="position", force_source="rfob", f_pos=2.0,
                          rfob_inertia_fraction=beta, rfob_bandwidth=bandwidth)
    q, qd, dt = np.zeros(3), np.zeros(3), 1e-3
    x_ref = np.array([0.02, 0.01, -0.01])
    tail = []
    for k in range(int(seconds / dt)):
        tau = ctrl.step(q, qd, x_ref)
        for _ in range(10):
            kin = robot.kinematics(q, qd)
            f = np.array([wall_force(q[0], qd[0]), 0.0, 0.0])
            qd = qd + dt / 10 * np.linalg.solve(kin["mass_matrix"], tau - kin["bias"] - f)
            q = q + dt / 10 * qd
        if k * dt >= 1.0:
            tail.append(f[0])
    tail = np.array(tail)
    return {"case": "point mass", "beta": beta, "rfob_bandwidth": bandwidth,
            "force_rms_error_rel": float(np.sqrt(np.mean((tail - 2.0) ** 2)) / 2.0),
            "reached_wall": bool(q[0] >= WALL)}


def panda(beta: float, bandwidth: float) -> dict:
    from ucm import mj, tasks
    urdf = os.path.join(MODELS, "panda.urdf")
    q0 = [0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785]
    robot = ucm.Robot.from_urdf(urdf, "panda_link0", "panda_link8")
    tm = mj.table_model(urdf, robot, q0)
    ctrl = ucm.Controller(robot, task="pose", q0=q0, force_source="rfob",
                          rfob_inertia_fraction=beta, rfob_bandwidth=bandwidth)
    m = mj.run_task(tm, robot, ctrl, tasks.table(5.0), ucm.TABLE["duration"], q0)["metrics"]
    return {"case": "Panda in MuJoCo", "beta": beta, "rfob_bandwidth": bandwidth,
            "force_rms_error_rel": m["force_rms_error_rel"],
            "peak_force_ratio": m["peak_force_ratio"], "diverged": m["diverged"]}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    rows = [point_mass(b, g) for g in (2000.0, 600.0) for b in (1.0, 0.9, 0.8)]
    rows += [panda(b, 2000.0) for b in (1.0, 0.9, 0.8)] + [panda(0.8, 600.0)]
    if a.json:
        print(json.dumps(rows))
    else:
        for r in rows:
            print(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
