#!/usr/bin/env python3
"""The cross-check of docs/results.md: each arm task in ucm's own simulation
(``ucm.simulate``, the Rust code of ``ucm simulate``) and in MuJoCo (``mujoco_table.py``'s
loop), the same task, gains and torque limits, and one table of metrics.

    python ucm-py/examples/cross_check.py [--erd-urdf UR10.urdf] [--json] [--out DIR]

Cases: the Panda (``panda_table``), the UR5 (``ur5_wall``), and the UR10 of
example-robot-data (``pip install example-robot-data``) on the ``ur5_wall`` task. Both sides
feed the controller with the force sensor; the metrics are those of ``ucm.tasks.arm_metrics``
computed the same way on both records (equal to ucm's own Rust metrics on ucm's record, to
rounding: ``tests/test_simulate.py``). ``ucm_no_ft_noise`` is ucm's run with ``ft_noise=0``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

import ucm
from ucm import tasks

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_table  # noqa: E402

KEYS = ["force_rms_error_rel", "peak_force_ratio", "free_rms_position_error_m",
        "tangential_rms_error_m", "chatter_tv_per_s", "diverged"]


def erd_ur10() -> str | None:
    try:
        import example_robot_data  # noqa: F401
    except ImportError:
        pass
    import site
    for d in site.getsitepackages():
        p = os.path.join(d, "cmeel.prefix", "share", "example-robot-data", "robots",
                         "ur_description", "urdf", "ur10_robot.urdf")
        if os.path.isfile(p):
            return p
    return None


def ucm_side(scenario: str, axis: int, **robot) -> dict:
    """ucm's own simulation, with the arm metrics recomputed from its record."""
    out = ucm.simulate(scenario, record=True, **robot)
    r = out["record"]
    t = r["time"]
    fname = ["fx", "fy", "fz"][axis]
    p = np.column_stack([r["x"], r["y"], r["z"]])
    ref = np.column_stack([r["x_ref"], r["y_ref"], r["z_ref"]])
    # x, y, z are recorded after the period, the references at its start: compare the
    # position at the start of each period (the previous row) with that period's reference.
    start = np.vstack([p[:1], p[:-1]])
    tan = start - ref
    tan[:, axis] = 0.0
    n = 1
    while f"tau{n + 1}" in r:
        n += 1
    cols = {"fx": r["fx"], "fy": r["fy"], "fz": r["fz"], "f_ref": r[f"{fname}_ref"],
            "mode": r["mode"], "contact": r["contact"], "position_error": r["position_error"],
            "tangential_error": np.linalg.norm(tan, axis=1),
            "tau": np.column_stack([r[f"tau{i + 1}"] for i in range(n)])}
    m = tasks.arm_metrics(t, cols, axis)
    m["diverged"] = out["metrics"].get("diverged")
    return {"metrics": m, "rust_metrics": out["metrics"]}


def mujoco_side(scenario: str, urdf: str | None, base: str | None, tip: str | None,
                q0: str | None) -> dict:
    argv = ["--scenario", scenario]
    for k, v in (("--urdf", urdf), ("--base", base), ("--tip", tip), ("--q0", q0)):
        if v:
            argv += [k, v]
    rec = mujoco_table.run(mujoco_table.parse(argv))
    return rec


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--erd-urdf", default=None, help="the example-robot-data UR10 URDF")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default=None, help="write the MuJoCo records and plots here")
    a = p.parse_args()
    ur10 = a.erd_urdf or erd_ur10()
    q0_ur = "0,-1.9,1.9,-1.571,-1.571,0"
    cases = [("Panda", "panda_table", 2, {}, (None, None, None, None)),
             ("UR5", "ur5_wall", 0, {}, (None, None, None, None))]
    if ur10:
        cases.append(("UR10 (example-robot-data)", "ur5_wall", 0,
                      dict(urdf=ur10, base="base_link", tip="tool0",
                           q0=[float(v) for v in q0_ur.split(",")]),
                      (ur10, "base_link", "tool0", q0_ur)))
    else:
        print("cross_check: example-robot-data not installed: no UR10 row", file=sys.stderr)
    rows = []
    for name, scenario, axis, robot, mj_args in cases:
        u = ucm_side(scenario, axis, **robot)
        quiet = ucm_side(scenario, axis, ft_noise=0.0, **robot)
        m = mujoco_side(scenario, *mj_args)
        if a.out:
            mujoco_table.write(m, a.out)
        rows.append({"robot": name, "task": scenario, "ucm": u["metrics"],
                     "ucm_no_ft_noise": quiet["metrics"],
                     "ucm_rust": u["rust_metrics"], "mujoco": m["metrics"],
                     "contact_model": m["contact_model"]})
    if a.json:
        print(json.dumps(rows, default=float))
        return 0

    def fmt(v):
        if isinstance(v, bool) or v is None:
            return str(v)
        if not math.isfinite(v):
            return "n/a"
        return f"{v:.3g}"

    print("| robot | task | simulation | force RMS error | peak ratio | free-motion RMS (m) | "
          "tangential RMS (m) | torque TV (N·m/s) | diverged |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        for side in ("ucm", "ucm_no_ft_noise", "mujoco"):
            mm = r[side]
            print(f"| {r['robot']} | {r['task']} | {side} | " +
                  " | ".join(fmt(mm[k]) for k in KEYS) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
