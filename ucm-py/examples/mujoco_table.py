#!/usr/bin/env python3
"""The table task in MuJoCo with the ucm Controller in the loop at 1 kHz.

    python ucm-py/examples/mujoco_table.py --urdf ucm-robots/models/panda.urdf \
        --base panda_link0 --tip panda_link8 --tool-offset 0,0,0.1 \
        --q0 0,-0.6,0,-2.4,0,1.8,0.785 --force 5 [--force-source sensor|rfob] [--json] [--out DIR]

The URDF is loaded into MuJoCo (meshes whose files are missing are dropped), a sphere of
1 cm radius goes at the tool point, a frictionless table plane 1 cm below it, with contact
stiffness 10 000 N/m and damping 100 N·s/m mapped to solref/solimp (docs/python.md,
"MuJoCo contact"). The controller runs the 6-D pose task with the gains of
``ucm.Controller``'s defaults. The F/T sensor is MuJoCo's contact force at the tool; with the
RFOB only MuJoCo's joint states are used.

``--scenario panda_table`` or ``ur5_wall`` instead runs the reference, obstacle and contact
of that ``ucm simulate`` scenario (its URDF, chain, tool, q0 and torque limits unless given),
for the cross-check of docs/results.md.

Prints the metrics (``--json``: the object of ``ucm simulate --json``); ``--out DIR`` writes
``DIR/<name>_<source>.{csv,json,png}`` (plots need matplotlib).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

import ucm
from ucm import mj, tasks

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(REPO, "ucm-robots", "models")

#: The ucm simulate arm scenarios (ucm-robots/src/arm.rs): URDF, chain, tool, q0, obstacle.
SCENARIOS = {
    "panda_table": dict(urdf=os.path.join(MODELS, "panda.urdf"), base="panda_link0",
                        tip="panda_link8", tool=[0.0, 0.0, 0.1],
                        q0=[0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785], normal=[0, 0, 1],
                        gap=0.03, reference=tasks.panda_table, duration=7.0, axis=2,
                        torque_limit=[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]),
    "ur5_wall": dict(urdf=os.path.join(MODELS, "ur5.urdf"), base="base_link", tip="tool0",
                     tool=[0.0, 0.0, 0.05], q0=[0.0, -1.9, 1.9, -1.571, -1.571, 0.0],
                     normal=[-1, 0, 0], gap=0.03, reference=tasks.ur5_wall, duration=6.0,
                     axis=0, torque_limit=[150.0, 150.0, 150.0, 28.0, 28.0, 28.0]),
}


def floats(text: str, what: str) -> list[float]:
    try:
        v = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise SystemExit(f"mujoco_table: error: --{what} must be comma-separated numbers, got {text!r}")
    if not all(math.isfinite(x) for x in v):
        raise SystemExit(f"mujoco_table: error: --{what} must be finite, got {text!r}")
    return v


def parse(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="table", choices=["table", *SCENARIOS],
                   help="table (default), or a ucm simulate arm scenario")
    p.add_argument("--urdf", help="URDF file")
    p.add_argument("--base", help="base link (default: the URDF root)")
    p.add_argument("--tip", help="tip link (default: the only leaf below the base)")
    p.add_argument("--tool-offset", default=None, help="tool point in the tip frame, m (x,y,z)")
    p.add_argument("--q0", help="initial joint positions, rad, comma-separated")
    p.add_argument("--force", type=float, default=5.0, help="force to press, N (default 5)")
    p.add_argument("--force-source", default="sensor", choices=["sensor", "rfob"])
    p.add_argument("--stiffness", type=float, default=10_000.0, help="contact stiffness, N/m")
    p.add_argument("--damping", type=float, default=100.0, help="contact damping, N·s/m")
    p.add_argument("--duration", type=float, default=None, help="simulated time, s")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--out", help="write CSV, metrics JSON and plots into this directory")
    return p.parse_args(argv)


def run(a: argparse.Namespace) -> dict:
    if a.scenario == "table":
        if not (a.urdf and a.q0):
            raise SystemExit("mujoco_table: error: --urdf and --q0 are required for the table task")
        s = dict(urdf=a.urdf, base=a.base, tip=a.tip, tool=[0.0, 0.0, 0.0], normal=[0, 0, 1],
                 gap=0.01, reference=tasks.table(a.force), duration=6.0, axis=2)
        s["q0"] = floats(a.q0, "q0")
    else:
        s = dict(SCENARIOS[a.scenario])
        for key in ("urdf", "base", "tip"):
            if getattr(a, key):
                s[key] = getattr(a, key)
        if a.q0:
            s["q0"] = floats(a.q0, "q0")
    if a.tool_offset is not None:
        s["tool"] = floats(a.tool_offset, "tool-offset")
    if a.duration is not None:
        if not (0 < a.duration <= 600):
            raise SystemExit(f"mujoco_table: error: --duration must be in (0, 600] s, got {a.duration}")
        s["duration"] = a.duration
    try:
        robot = ucm.Robot.from_urdf(s["urdf"], s["base"], s["tip"], tool_offset=s["tool"])
    except ucm.UrdfError as e:
        raise SystemExit(f"mujoco_table: error: {e}")
    for w in robot.warnings:
        print(f"mujoco_table: warning: {w}", file=sys.stderr)
    if len(s["q0"]) != robot.dof:
        raise SystemExit(f"mujoco_table: error: --q0 has {len(s['q0'])} values, the chain has "
                         f"{robot.dof} joints ({', '.join(robot.joint_names)})")
    tm = mj.table_model(s["urdf"], robot, s["q0"], stiffness=a.stiffness, damping=a.damping,
                        gap=s["gap"], normal=s["normal"])
    for w in tm.dropped:
        print(f"mujoco_table: dropped: {w}", file=sys.stderr)
    extra = {"torque_limit": s["torque_limit"]} if "torque_limit" in s else {}
    ctrl = ucm.Controller(robot, task="pose", dt=1e-3, q0=s["q0"], force_source=a.force_source,
                          **extra)
    stem = os.path.splitext(os.path.basename(s["urdf"]))[0]
    rec = mj.run_task(tm, robot, ctrl, s["reference"], s["duration"], s["q0"],
                      force_axis=s["axis"], name=f"mujoco_{a.scenario}_{stem}")
    rec["contact_model"] = {"stiffness": tm.stiffness, "damping": tm.damping,
                            "inv_mass": tm.inv_mass, "solref": tm.solref, "solimp": tm.solimp}
    return rec


def public(rec: dict) -> dict:
    """The object of ``ucm simulate --json`` (non-finite metrics as null)."""
    metrics = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
               for k, v in rec["metrics"].items()}
    return {"scenario": rec["scenario"], "controller": rec["controller"],
            "force_source": rec["force_source"], "metrics": metrics}


def write(rec: dict, out: str) -> list[str]:
    os.makedirs(out, exist_ok=True)
    stem = os.path.join(out, f"{rec['scenario']}_{rec['force_source']}")
    cols = rec["columns"]
    names = [k for k in cols if k != "tau"]
    tau = cols["tau"]
    header = ["time", *names, *[f"tau{i + 1}" for i in range(tau.shape[1])]]
    data = np.column_stack([rec["time"], *[cols[k] for k in names], tau])
    np.savetxt(stem + ".csv", data, delimiter=",", header=",".join(header), comments="")
    with open(stem + ".json", "w", encoding="utf-8") as fh:
        json.dump(public(rec), fh, indent=2)
        fh.write("\n")
    files = [stem + ".csv", stem + ".json"]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("mujoco_table: no plots (pip install matplotlib)", file=sys.stderr)
        return files
    t = rec["time"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for k, c in zip("xyz", "rgb"):
        ax[0].plot(t, cols[k], c, label=k)
        ax[0].plot(t, cols[k + "_ref"], c + "--", lw=0.8, label=k + " ref")
    ax[0].set_ylabel("tool position, m")
    ax[0].legend(ncol=6, fontsize=7)
    for k in ("fx", "fy", "fz"):
        ax[1].plot(t, cols[k], label=f"{k} (MuJoCo contact)")
    ax[1].plot(t, cols["f_ref"], "k--", lw=0.8, label="reference (force mode)")
    ax[1].plot(t, cols["f_used"], ":", lw=0.8, label="force used by the controller")
    ax[1].set_ylabel("force the robot exerts, N")
    ax[1].legend(fontsize=7)
    ax[2].plot(t, cols["mode"], label="mode of the force axis")
    ax[2].plot(t, cols["contact"], label="contact")
    ax[2].set_ylabel("mode / contact")
    ax[2].legend(fontsize=7)
    ax[3].plot(t, tau)
    ax[3].set_ylabel("torque, N·m")
    ax[3].set_xlabel("time, s")
    fig.suptitle(f"{rec['scenario']} ({rec['force_source']}) in MuJoCo")
    fig.tight_layout()
    fig.savefig(stem + ".png", dpi=110)
    plt.close(fig)
    return files + [stem + ".png"]


def main(argv=None) -> int:
    a = parse(argv)
    rec = run(a)
    if a.out:
        for f in write(rec, a.out):
            print(f"wrote {f}", file=sys.stderr)
    if a.json:
        print(json.dumps(public(rec)))
    else:
        for k, v in public(rec)["metrics"].items():
            print(f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
