#!/usr/bin/env python3
"""Cross-check `ucm kinematics` against Pinocchio on third-party URDFs.

Usage (from anywhere):

    python3 -m pip install -r scripts/requirements.txt      # pin, example-robot-data
    python3 scripts/crosscheck_pinocchio.py --ucm target/release/ucm
    python3 scripts/crosscheck_pinocchio.py --pinocchio-only   # test this script's
                                                                # Pinocchio half alone

For the Panda and the UR5 URDFs shipped (as data) by the PyPI package
`example-robot-data`, it draws 10 seeded random configurations each (q uniform
within the chain joints' position limits, qd uniform in +-velocity limit), runs

    ucm kinematics URDF --base B --tip T --q=v1,...,vn --qd=v1,...,vn --json

(the `--q=`/`--qd=` spelling keeps a leading minus sign from being read as a
flag), computes the same quantities with Pinocchio and prints the maximum
absolute difference per quantity. It exits 1 if any difference exceeds
--tol (default 1e-9), 2 if ucm fails or prints something unusable.

`ucm kinematics --json` must print one JSON object with (at least) the keys
joints, position, rotation, jacobian, mass_matrix, gravity, bias, with the
layouts of ucm-kinematics/tests/fixtures/*.json: rotation row-major 3x3,
jacobian 6 x n (linear velocity of the tip origin, then angular velocity, in
base-frame axes), mass_matrix n x n, gravity g(q) and bias RNEA(q, qd, 0) of
length n.

Meshes: example-robot-data's URDFs reference their meshes as
`package://example-robot-data/robots/<robot>_description/meshes/...` inside
<visual>/<collision>. pinocchio.buildModelFromUrdf builds only the kinematic
tree and inertias and never resolves those URIs, so no mesh (and no ROS
package path) is needed; ucm must likewise ignore <visual>/<collision>.

Robots and chains:
    panda  robots/panda_description/urdf/panda.urdf  panda_link0 -> panda_link8
           (the file also has a hand with two prismatic finger joints beyond the
           tip: they are not chain joints and are locked at q = 0)
    ur5    robots/ur_description/urdf/ur5_robot.urdf base_link -> tool0
           (the URDF root is a `world` link fixed to base_link with an identity
           origin; results are expressed relative to base_link anyway)

Dynamics convention for bodies that are not on the base -> tip path (the Panda
hand, 0.73 kg, and its fingers): --distal include (default) counts them as rigid
bodies attached at their locked value (what pinocchio.buildReducedModel gives,
and what ucm-kinematics/tests/fixtures/panda_sub.json uses); --distal exclude
drops them (only links on the base -> tip path, as a KDL-style chain does). The
other convention is always computed too and reported for information.

Gravity: 9.81 m/s^2 along -z of the URDF root frame (identical to the base frame
for both robots here).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])
KEYS = ["position", "rotation", "jacobian", "mass_matrix", "gravity", "bias"]

ROBOTS = [
    # name, path inside example-robot-data's share dir, base, tip, seed
    ("panda", "robots/panda_description/urdf/panda.urdf", "panda_link0", "panda_link8", 2001),
    ("ur5", "robots/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", 2002),
]


# --------------------------------------------------------------------------
# Locating example-robot-data
# --------------------------------------------------------------------------

def find_erd_share(override: str | None) -> Path:
    """Directory that contains example-robot-data's `robots/` folder."""
    if override:
        p = Path(override)
        if not (p / "robots").is_dir():
            sys.exit(f"--erd-dir {p}: no robots/ folder there")
        return p
    # The wheel installs data under <site-packages>/cmeel.prefix/share/example-robot-data.
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        sys.exit("example-robot-data is not installed: pip install -r scripts/requirements.txt")
    marker = "robots/panda_description/urdf/panda.urdf"
    for f in dist.files or []:
        s = str(f).replace("\\", "/")
        if s.endswith(marker):
            full = Path(dist.locate_file(f)).resolve()
            return full.parents[3]  # .../example-robot-data
    sys.exit("example-robot-data is installed but its panda.urdf was not found; use --erd-dir")


# --------------------------------------------------------------------------
# Pinocchio side
# --------------------------------------------------------------------------

def path_frames(model, base: str, tip: str):
    """Frame ids on the tree path tip -> ... -> base (inclusive), via parentFrame."""
    base_fid = model.getFrameId(base)
    tip_fid = model.getFrameId(tip)
    if base_fid >= len(model.frames) or tip_fid >= len(model.frames):
        raise ValueError(f"unknown frame {base!r} or {tip!r}")
    ids = [tip_fid]
    f = tip_fid
    while f != base_fid:
        parent = model.frames[f].parentFrame
        if parent == f:
            raise ValueError(f"{base!r} is not an ancestor of {tip!r}")
        f = parent
        ids.append(f)
    return ids


def chain_joint_ids(model, base: str, tip: str):
    """Ids of the movable joints between base and tip, root to tip order."""
    base_joint = model.frames[model.getFrameId(base)].parentJoint
    j = model.frames[model.getFrameId(tip)].parentJoint
    out = []
    while j != base_joint:
        if j == 0:
            raise ValueError(f"{base!r} is not an ancestor of {tip!r}")
        out.append(j)
        j = model.parents[j]
    return out[::-1]


def dyn_params(inertia) -> np.ndarray:
    return np.asarray(inertia.toDynamicParameters(), dtype=float).copy()


def build_chain_model(urdf: Path, base: str, tip: str, distal: str):
    """Reduced model with only the chain joints; `distal` = include | exclude."""
    model = pin.buildModelFromUrdf(str(urdf))
    chain = chain_joint_ids(model, base, tip)
    chain_set = set(chain)
    locked = [j for j in range(1, model.njoints) if j not in chain_set]
    if distal == "exclude":
        on_path = set(path_frames(model, base, tip))
        # Movable joints off the chain (e.g. fingers) carry only off-path bodies.
        for j in locked:
            model.inertias[j] = pin.Inertia.Zero()
        # Links merged through fixed joints into a chain joint's body but lying off
        # the base->tip path: Pinocchio keeps each one's inertia on its fixed-joint
        # frame (in that frame's coordinates); subtract it from the joint's inertia.
        for fid, fr in enumerate(model.frames):
            if fid in on_path or fr.parentJoint not in chain_set:
                continue
            if fr.inertia.mass == 0.0 and not np.any(fr.inertia.inertia):
                continue
            j = fr.parentJoint
            p = dyn_params(model.inertias[j]) - dyn_params(fr.placement.act(fr.inertia))
            model.inertias[j] = pin.Inertia.FromDynamicParameters(p)
    elif distal != "include":
        raise ValueError(distal)
    q_ref = pin.neutral(model)
    reduced = pin.buildReducedModel(model, locked, q_ref) if locked else model
    reduced.gravity.linear = GRAVITY_WORLD.copy()
    if reduced.nq != reduced.nv or reduced.nq != reduced.njoints - 1:
        raise ValueError("only 1-DoF joints are supported on the chain")
    return reduced


def pinocchio_quantities(model, data, base: str, tip: str, q, qd):
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    bf, tf = model.getFrameId(base), model.getFrameId(tip)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    o_m_b = data.oMf[bf]
    b_m_t = o_m_b.actInv(data.oMf[tf])
    r = o_m_b.rotation
    # reshape: for a 1-DOF model the binding returns a flat array of 6
    jw = np.asarray(pin.computeFrameJacobian(model, data, q, tf, pin.LOCAL_WORLD_ALIGNED)).reshape(6, model.nv)
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    b = pin.rnea(model, data, q, qd, np.zeros(model.nv)).copy()
    return {
        "joints": [model.names[i] for i in range(1, model.njoints)],
        "position": b_m_t.translation.copy(),
        "rotation": b_m_t.rotation.copy(),
        "jacobian": np.vstack([r.T @ jw[:3], r.T @ jw[3:]]),
        "mass_matrix": m,
        "gravity": g,
        "bias": b,
    }


def random_configs(model, seed: int, n: int):
    rng = np.random.default_rng(seed)
    lo = np.asarray(model.lowerPositionLimit, dtype=float)
    hi = np.asarray(model.upperPositionLimit, dtype=float)
    vmax = np.asarray(model.velocityLimit, dtype=float)
    return [(rng.uniform(lo, hi), rng.uniform(-vmax, vmax)) for _ in range(n)]


# --------------------------------------------------------------------------
# ucm side
# --------------------------------------------------------------------------

def csv(v) -> str:
    return ",".join(repr(float(x)) for x in v)


def run_ucm(ucm: str, urdf: Path, base: str, tip: str, q, qd, timeout: float):
    cmd = [ucm, "kinematics", str(urdf), "--base", base, "--tip", tip,
           f"--q={csv(q)}", f"--qd={csv(qd)}", "--json"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise RuntimeError(f"could not run {' '.join(cmd)}: {e}") from e
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {res.returncode}:\n{res.stderr.strip()}")
    try:
        out = json.loads(res.stdout)
    except json.JSONDecodeError as e:
        raise RuntimeError(f"ucm printed no valid JSON ({e}):\n{res.stdout[:2000]}") from e
    missing = [k for k in ["joints"] + KEYS if k not in out]
    if missing:
        raise RuntimeError(f"ucm JSON lacks keys {missing}")
    return out


def max_abs_diff(a, b) -> float:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return float("inf")
    if not np.all(np.isfinite(a)):
        return float("inf")
    return float(np.max(np.abs(a - b))) if a.size else 0.0


# --------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Cross-check `ucm kinematics` against Pinocchio.")
    ap.add_argument("--ucm", help="path to the ucm binary")
    ap.add_argument("--pinocchio-only", action="store_true",
                    help="no ucm: only compute and sanity-check the Pinocchio side")
    ap.add_argument("--samples", type=int, default=10, help="configurations per robot")
    ap.add_argument("--tol", type=float, default=1e-9, help="max allowed abs difference")
    ap.add_argument("--distal", choices=["include", "exclude"], default="include",
                    help="dynamics of bodies beyond the tip / off the chain (see docstring)")
    ap.add_argument("--erd-dir", help="example-robot-data share dir (contains robots/)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per ucm run")
    args = ap.parse_args(argv)
    if not args.ucm and not args.pinocchio_only:
        ap.error("--ucm PATH is required (or --pinocchio-only)")

    share = find_erd_share(args.erd_dir)
    other = "exclude" if args.distal == "include" else "include"
    print(f"pinocchio {pin.__version__}; example-robot-data at {share}")
    print(f"tolerance {args.tol:g}; distal bodies: {args.distal} (also reporting {other})")
    failed = False
    for name, rel, base, tip, seed in ROBOTS:
        urdf = share / rel
        models = {}
        for mode in ("include", "exclude"):
            m = build_chain_model(urdf, base, tip, mode)
            models[mode] = (m, m.createData())
        sel_model = models[args.distal][0]
        configs = random_configs(sel_model, seed, args.samples)
        worst = {mode: {k: 0.0 for k in KEYS} for mode in models}
        joints_ok = True
        mass_gap = 0.0
        for q, qd in configs:
            ref = {mode: pinocchio_quantities(m, d, base, tip, q, qd)
                   for mode, (m, d) in models.items()}
            mass_gap = max(mass_gap, max_abs_diff(ref["include"]["mass_matrix"],
                                                  ref["exclude"]["mass_matrix"]))
            if args.pinocchio_only:
                r = ref[args.distal]
                m_ = r["mass_matrix"]
                assert np.allclose(m_, m_.T, atol=0) and np.all(np.linalg.eigvalsh(m_) > 0)
                rot = r["rotation"]
                assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-12)
                continue
            try:
                got = run_ucm(args.ucm, urdf, base, tip, q, qd, args.timeout)
            except RuntimeError as e:
                print(f"[{name}] ERROR: {e}")
                return 2
            if list(got["joints"]) != ref[args.distal]["joints"]:
                joints_ok = False
            for mode in models:
                for k in KEYS:
                    worst[mode][k] = max(worst[mode][k], max_abs_diff(got[k], ref[mode][k]))

        joints = ref[args.distal]["joints"]
        print(f"\n[{name}] {rel}  {base} -> {tip}  ({len(joints)} joints: {', '.join(joints)})")
        print(f"  include-vs-exclude mass-matrix gap in Pinocchio: {mass_gap:.3e}")
        if args.pinocchio_only:
            print(f"  Pinocchio side ok on {len(configs)} configurations (SPD mass matrix, "
                  "orthonormal rotation)")
            continue
        if not joints_ok:
            print(f"  FAIL joints: ucm order differs from {joints}")
            failed = True
        for k in KEYS:
            d = worst[args.distal][k]
            status = "ok  " if d <= args.tol else "FAIL"
            failed |= d > args.tol
            print(f"  {status} {k:12s} max|ucm - pinocchio| = {d:.3e}   "
                  f"({other}: {worst[other][k]:.3e})")
        if any(worst[args.distal][k] > args.tol for k in KEYS) and \
                all(worst[other][k] <= args.tol for k in KEYS):
            print(f"  note: ucm matches the '--distal {other}' convention")

    if args.pinocchio_only:
        return 0
    print("\nFAILED" if failed else "\nall quantities within tolerance")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
