#!/usr/bin/env python3
"""The cross-check of docs/results.md: the table task of ``ucm simulate table`` on three arms,
in ucm's own simulation (the ``ucm`` command) and in MuJoCo (``mujoco_table.py``), with the
same URDF, base, tip, q0 and force, and one table of metrics.

    python ucm-py/examples/cross_check.py [--ucm PATH] [--erd-urdf UR10.urdf] [--json] [--out DIR]

Cases: the Panda and the UR5 of ``ucm-robots/models``, and the UR10 of example-robot-data
(``pip install example-robot-data``; found in the site-packages, user site included, under
``cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur10_robot.urdf``, or
given with ``--erd-urdf``). ucm's side is ``ucm simulate table --urdf F --base B --tip T
--q0 Q --force 5 --json`` (``--ucm``, ``$UCM_CLI``, or ``target/{release,debug}/ucm``); its
F/T sensor and encoders are modelled (``ucm_robots::arm::ArmOptions::default()``: 0.05 N
noise, 2^20-count encoders, filtered-difference velocity). MuJoCo's side feeds the
controller exact joint states and MuJoCo's exact contact force ("sensor"), or runs the RFOB
on the joint states alone ("rfob"). Both sides' metrics are computed by the same Rust
function (``ucm_robots::metrics::compute``; in Python :func:`ucm.metrics`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import site
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_table  # noqa: E402

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(REPO, "ucm-robots", "models")

#: Metric keys of the table, in column order.
KEYS = ["force_rms_error_rel", "peak_force_ratio", "free_rms_position_error_m",
        "contact_rms_tangential_error_m", "diverged"]
UR_Q0 = "0,-1.9,1.9,-1.571,-1.571,0"


def erd_ur10() -> str | None:
    """The UR10 URDF of example-robot-data, if installed."""
    dirs = list(site.getsitepackages()) + [site.getusersitepackages()] + sys.path
    for d in dirs:
        p = os.path.join(d, "cmeel.prefix", "share", "example-robot-data", "robots",
                         "ur_description", "urdf", "ur10_robot.urdf")
        if os.path.isfile(p):
            return p
    return None


def ucm_command(given: str | None) -> str:
    if given:
        return given
    if os.environ.get("UCM_CLI"):
        return os.environ["UCM_CLI"]
    for profile in ("release", "debug"):
        p = os.path.join(REPO, "target", profile, "ucm")
        if os.path.isfile(p):
            return p
    raise SystemExit("cross_check: error: no `ucm` command: cargo build -p ucm-cli, or --ucm PATH")


def case_args(urdf: str, base: str, tip: str, q0: str, force: float) -> list[str]:
    return ["--urdf", urdf, "--base", base, "--tip", tip, "--q0", q0, "--force", str(force)]


def ucm_side(cmd: str, args: list[str], source: str) -> dict | None:
    """`ucm simulate table ... --json`; None (with the CLI's message) if it refuses."""
    out = subprocess.run([cmd, "simulate", "table", *args, "--force-source", source, "--json"],
                         capture_output=True, text=True)
    if out.returncode != 0:
        print(f"cross_check: ucm simulate table ({source}): {out.stderr.strip()}",
              file=sys.stderr)
        return None
    return json.loads(out.stdout)["metrics"]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ucm", default=None, help="the ucm command")
    p.add_argument("--erd-urdf", default=None, help="the example-robot-data UR10 URDF")
    p.add_argument("--force", type=float, default=5.0, help="force to press, N (default 5)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default=None, help="write the MuJoCo records and plots here")
    a = p.parse_args()
    cmd = ucm_command(a.ucm)
    cases = [("Panda", os.path.join(MODELS, "panda.urdf"), "panda_link0", "panda_link8",
              "0,-0.6,0,-2.4,0,1.8,0.785"),
             ("UR5", os.path.join(MODELS, "ur5.urdf"), "base_link", "tool0", UR_Q0)]
    ur10 = a.erd_urdf or erd_ur10()
    if ur10:
        cases.append(("UR10 (example-robot-data)", ur10, "base_link", "tool0", UR_Q0))
    else:
        print("cross_check: example-robot-data not found: no UR10 row", file=sys.stderr)
    rows = []
    for name, urdf, base, tip, q0 in cases:
        args = case_args(urdf, base, tip, q0, a.force)
        for source in ("sensor", "rfob"):
            ucm_m = ucm_side(cmd, args, source)
            rec = mujoco_table.run(mujoco_table.parse([*args, "--force-source", source]))
            if a.out:
                stem = f"mujoco_table_{name.split()[0].lower()}_{source}"
                mujoco_table.write(rec, a.out, stem)
            rows.append({"robot": name, "urdf": urdf, "base": base, "tip": tip, "q0": q0,
                         "force_source": source, "ucm": ucm_m, "mujoco": rec["metrics"],
                         "contact_model": rec["contact_model"]})
    if a.json:
        print(json.dumps(rows))
        return 0

    def fmt(v):
        if isinstance(v, bool) or v is None or isinstance(v, str):
            return "n/a" if v is None else str(v).lower()
        return f"{v:.3g}" if math.isfinite(v) else "n/a"

    print("| robot | force source | simulation | force RMS error | peak ratio | "
          "free-motion RMS (m) | tangential RMS in contact (m) | diverged |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        for side in ("ucm", "mujoco"):
            mm = r[side]
            if mm is None:
                print(f"| {r['robot']} | {r['force_source']} | {side} | "
                      "not supported by `ucm simulate table` | | | | |")
                continue
            print(f"| {r['robot']} | {r['force_source']} | {side} | " +
                  " | ".join(fmt(mm.get(k)) for k in KEYS) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
