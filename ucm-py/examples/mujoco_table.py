#!/usr/bin/env python3
"""The table task of ``ucm simulate table`` in MuJoCo, with the ucm Controller in the loop at
1 kHz.

    python ucm-py/examples/mujoco_table.py --urdf ucm-robots/models/panda.urdf \\
        --base panda_link0 --tip panda_link8 --q0 0,-0.6,0,-2.4,0,1.8,0.785 --force 5 \\
        [--force-source sensor|rfob] [--json] [--out DIR]

The flags are those of ``ucm simulate table`` (``--q0`` defaults to its default start
configuration, ``Robot.default_q0``); extras: ``--tool-offset X,Y,Z`` (m, in the tip frame;
``ucm simulate table`` has none, so leave it out for a comparison), ``--stiffness``,
``--damping`` (of the table, default 10 000 N/m and 100 N·s/m as ``ucm simulate table``),
``--duration``.

The URDF is loaded into MuJoCo (meshes whose files are missing are dropped), a sphere of
1 cm radius goes at the tool point, a frictionless table plane 1 cm below it (the sphere's
surface; ``ucm simulate table``'s table is 1 cm below the tool point, which is a point), with
the stiffness and damping mapped to solref/solimp (docs/python.md, "MuJoCo contact"). The
controller runs the 6-D pose task with ``ucm.Controller``'s default gains (those
``ucm simulate table`` derives, ``ucm_kinematics::for_chain`` at q0) and the reference of
``ucm simulate table`` (the Rust function, :func:`ucm.table_reference`). The F/T sensor is
MuJoCo's contact force at the tool, exact; with ``--force-source rfob`` only MuJoCo's joint
states are used (exact ``qpos``, ``qvel``).

Prints the metrics (``--json``: the object ``ucm simulate table --json`` prints, computed by
the same Rust function, :func:`ucm.metrics`); ``--out DIR`` writes
``DIR/<scenario>_<source>.{csv,json,png}`` (plots need matplotlib).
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
    p.add_argument("--urdf", required=True, help="URDF file")
    p.add_argument("--base", help="base link (default: the URDF root)")
    p.add_argument("--tip", help="tip link (default: the only leaf below the base)")
    p.add_argument("--q0", help="initial joint positions, rad, comma-separated "
                   "(default: the default q0 of ucm simulate table)")
    p.add_argument("--force", type=float, default=ucm.TABLE["force"],
                   help="force to press, N (default 5)")
    p.add_argument("--force-source", default="sensor", choices=["sensor", "rfob"])
    p.add_argument("--tool-offset", default=None, help="tool point in the tip frame, m (x,y,z)")
    p.add_argument("--stiffness", type=float, default=ucm.TABLE["stiffness"],
                   help="contact stiffness, N/m (default 10000)")
    p.add_argument("--damping", type=float, default=ucm.TABLE["damping"],
                   help="contact damping, N·s/m (default 100)")
    p.add_argument("--duration", type=float, default=ucm.TABLE["duration"],
                   help="simulated time, s (default 5, the table task)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--out", help="write CSV, metrics JSON and plots into this directory")
    return p.parse_args(argv)


def run(a: argparse.Namespace) -> dict:
    if not (math.isfinite(a.force) and a.force > 0):
        raise SystemExit(f"mujoco_table: error: --force must be finite and > 0 N, got {a.force}")
    for name in ("stiffness", "damping"):
        v = getattr(a, name)
        if not (math.isfinite(v) and v > 0):
            raise SystemExit(f"mujoco_table: error: --{name} must be finite and > 0, got {v}")
    if not (0 < a.duration <= 600):
        raise SystemExit(f"mujoco_table: error: --duration must be in (0, 600] s, got {a.duration}")
    tool = floats(a.tool_offset, "tool-offset") if a.tool_offset is not None else None
    try:
        robot = ucm.Robot.from_urdf(a.urdf, a.base, a.tip, tool_offset=tool)
    except ucm.UrdfError as e:
        raise SystemExit(f"mujoco_table: error: {e}")
    for w in robot.warnings:
        print(f"mujoco_table: warning: {a.urdf}: {w}", file=sys.stderr)
    if a.q0:
        q0 = floats(a.q0, "q0")
        if len(q0) != robot.dof:
            raise SystemExit(f"mujoco_table: error: --q0 has {len(q0)} values, the chain "
                             f"{robot.base} → {robot.tip} has {robot.dof} joints")
        lim = robot.limits_dict()
        for i, x in enumerate(q0):
            if not (lim["lower"][i] <= x <= lim["upper"][i]):
                raise SystemExit(
                    f"mujoco_table: error: --q0: value {i + 1} ({x}) is outside the limits "
                    f"[{lim['lower'][i]}, {lim['upper'][i]}] of joint '{robot.joint_names[i]}'")
    else:
        try:
            q0 = [float(v) for v in robot.default_q0()]
        except ValueError as e:
            raise SystemExit(f"mujoco_table: error: {e}")
    tm = mj.table_model(a.urdf, robot, q0, stiffness=a.stiffness, damping=a.damping,
                        gap=ucm.TABLE["below"])
    for w in tm.dropped:
        print(f"mujoco_table: dropped: {w}", file=sys.stderr)
    try:
        ctrl = ucm.Controller(robot, task="pose", dt=1e-3, q0=q0, force_source=a.force_source)
    except ValueError as e:
        raise SystemExit(f"mujoco_table: error: {e}")
    for w in ctrl.gain_warnings:
        print(f"mujoco_table: warning: {w}", file=sys.stderr)
    rec = mj.run_task(tm, robot, ctrl, tasks.table(a.force), a.duration, q0, name="table")
    rec["q0"] = q0
    rec["contact_model"] = {"stiffness": tm.stiffness, "damping": tm.damping,
                            "inv_mass": tm.inv_mass, "inv_mass_approx": tm.inv_mass_approx,
                            "solref": tm.solref, "solimp": tm.solimp}
    return rec


def public(rec: dict) -> dict:
    """The object of ``ucm simulate table --json`` (the MuJoCo loop runs no supervisor:
    ``supervised`` is false, ``supervisor_faults`` empty)."""
    return {"scenario": rec["scenario"], "controller": rec["controller"],
            "force_source": rec["force_source"], "metrics": rec["metrics"],
            "supervised": False, "supervisor_faults": []}


def write(rec: dict, out: str, stem: str | None = None) -> list[str]:
    os.makedirs(out, exist_ok=True)
    stem = os.path.join(out, stem or f"mujoco_{rec['scenario']}_{rec['force_source']}")
    cols = rec["columns"]
    names = list(cols)
    data = np.column_stack([rec["time"], *[cols[k] for k in names]])
    np.savetxt(stem + ".csv", data, delimiter=",", header=",".join(["time", *names]),
               comments="")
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
    ax[1].plot(t, cols["fz_ref_neg"], "k--", lw=0.8, label="F⁻ z")
    ax[1].plot(t, cols["fz_used"], ":", lw=0.8, label="fz used by the controller")
    ax[1].set_ylabel("force the robot exerts, N")
    ax[1].legend(fontsize=7)
    ax[2].plot(t, cols["mode_z"], label="mode z")
    ax[2].plot(t, cols["contact"], label="contact")
    ax[2].set_ylabel("mode / contact")
    ax[2].legend(fontsize=7)
    n = sum(1 for k in cols if k.startswith("tau"))
    ax[3].plot(t, np.column_stack([cols[f"tau{i + 1}"] for i in range(n)]))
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
            print(f"{k:34s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
