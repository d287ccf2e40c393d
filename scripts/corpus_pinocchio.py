#!/usr/bin/env python3
"""ucm against Pinocchio on every URDF of example-robot-data.

Usage (from anywhere; about a minute):

    python3 -m pip install -r scripts/requirements.txt      # pin, example-robot-data
    cargo build --release -p ucm-cli
    python3 scripts/corpus_pinocchio.py --ucm target/release/ucm

For each of the package's URDFs (69 in example-robot-data 6.0.0):

1. Pinocchio loads it (`pinocchio.buildModelFromUrdf`) or not; `ucm inspect FILE` loads it
   or not. Every file Pinocchio loads must load in ucm (exit status 1 otherwise).
2. One serial chain per robot is checked numerically: from the URDF root link to the leaf
   link with the most moving joints on its path (an arm or a leg), among paths whose moving
   joints are all revolute or prismatic without <mimic> (Pinocchio parametrises a
   continuous joint by (cos, sin), and ignores mimics). If ucm refuses that chain's
   dynamics (an on-chain link with an impossible inertia, which Pinocchio accepts), the
   next-longest path is tried and the refusal is printed. On 5 seeded random
   configurations (q uniform within the limits clamped to +-3 rad or m, qd uniform within
   +-min(velocity limit, 5)), `ucm kinematics --json` and Pinocchio's reduced model (the
   other joints locked at 0, bodies off the path included, as ucm does by default) must
   agree on FK, Jacobian, mass matrix, gravity and bias to --tol (default 1e-9, absolute);
   exit status 1 otherwise.

Helpers (reduced model, quantities, running ucm) come from crosscheck_pinocchio.py.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from crosscheck_pinocchio import (  # noqa: E402
    KEYS,
    build_chain_model,
    find_erd_share,
    max_abs_diff,
    pinocchio_quantities,
    run_ucm,
)


def candidate_chains(urdf: Path):
    """(root, leaf, moving joints) for every leaf whose path has only revolute/prismatic
    joints without mimic, longest first."""
    root_el = ET.parse(urdf).getroot()
    links = [l.get("name") for l in root_el.findall("link")]
    joints = {}
    parent_of = {}
    children = {l: [] for l in links}
    for j in root_el.findall("joint"):
        p = j.find("parent").get("link")
        c = j.find("child").get("link")
        joints[c] = (j.get("name"), j.get("type"), j.find("mimic") is not None)
        parent_of[c] = p
        children.setdefault(p, []).append(c)
    roots = [l for l in links if l not in parent_of]
    if len(roots) != 1:
        return None, []
    root = roots[0]
    out = []
    for leaf in links:
        if children.get(leaf) or leaf == root:
            continue
        path, ok, l = [], True, leaf
        while l != root:
            name, kind, mimic = joints[l]
            if kind in ("revolute", "prismatic"):
                if mimic:
                    ok = False
                path.append(name)
            elif kind != "fixed":
                ok = False
            l = parent_of[l]
        if ok and path:
            out.append((root, leaf, path[::-1]))
    out.sort(key=lambda c: -len(c[2]))
    return root, out


def configs(model, seed: int, n: int):
    rng = np.random.default_rng(seed)
    lo = np.maximum(np.asarray(model.lowerPositionLimit, dtype=float), -3.0)
    hi = np.minimum(np.asarray(model.upperPositionLimit, dtype=float), 3.0)
    bad = ~(lo < hi)
    lo[bad], hi[bad] = -1.0, 1.0
    v = np.asarray(model.velocityLimit, dtype=float)
    v = np.where((v > 0) & np.isfinite(v), np.minimum(v, 5.0), 1.0)
    return [(rng.uniform(lo, hi), rng.uniform(-v, v)) for _ in range(n)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ucm", required=True, help="path to the ucm binary")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--samples", type=int, default=5)
    ap.add_argument("--erd-dir", help="example-robot-data share dir (contains robots/)")
    args = ap.parse_args(argv)
    share = find_erd_share(args.erd_dir)
    files = sorted((share / "robots").rglob("*.urdf"))
    print(f"pinocchio {pin.__version__}; {len(files)} URDFs under {share / 'robots'}")
    n_pin = n_ucm = n_both = n_chk = n_skip = 0
    failed = False
    for seed, urdf in enumerate(files):
        rel = urdf.relative_to(share / "robots")
        try:
            pin.buildModelFromUrdf(str(urdf))
            p_ok = True
        except Exception as e:  # noqa: BLE001  (Pinocchio raises plain exceptions)
            p_ok, p_err = False, str(e).splitlines()[0][:100]
        res = subprocess.run([args.ucm, "inspect", str(urdf)], capture_output=True, text=True)
        u_ok = res.returncode == 0
        n_pin += p_ok
        n_ucm += u_ok
        n_both += p_ok and u_ok
        line = f"{str(rel):60s} pinocchio {'ok' if p_ok else 'no'}  ucm {'ok' if u_ok else 'no'}"
        if p_ok and not u_ok:
            failed = True
            print(f"{line}  FAIL: {res.stderr.strip()[:200]}")
            continue
        if not p_ok:
            print(f"{line}  (pinocchio: {p_err}; ucm: {res.stderr.strip()[-80:] or 'loads'})")
            continue
        _, chains = candidate_chains(urdf)
        if not chains:
            print(f"{line}  no serial revolute/prismatic chain to check")
            continue
        done = pin_refused = False
        for root, leaf, path in chains[:4]:
            try:
                model = build_chain_model(urdf, root, leaf, "include")
            except Exception as e:  # noqa: BLE001
                print(f"{line}  chain {root} -> {leaf}: pinocchio cannot reduce: {str(e)[:100]}")
                pin_refused = True
                continue
            data = model.createData()
            worst = {k: 0.0 for k in KEYS}
            try:
                for q, qd in configs(model, 1000 + seed, args.samples):
                    ref = pinocchio_quantities(model, data, root, leaf, q, qd)
                    got = run_ucm(args.ucm, urdf, root, leaf, q, qd, 60.0)
                    if list(got["joints"]) != ref["joints"]:
                        raise RuntimeError(f"joint order {got['joints']} != {ref['joints']}")
                    for k in KEYS:
                        worst[k] = max(worst[k], max_abs_diff(got[k], ref[k]))
            except RuntimeError as e:
                print(f"{line}  chain {root} -> {leaf} refused: {str(e).splitlines()[-1][:160]}")
                continue
            w = max(worst.values())
            status = "ok" if w <= args.tol else "FAIL"
            failed |= w > args.tol
            n_chk += 1
            print(f"{line}  {status} {root} -> {leaf} ({len(path)} DOF) max diff {w:.1e} "
                  + " ".join(f"{k}={worst[k]:.0e}" for k in KEYS))
            done = True
            break
        if not done and pin_refused:
            n_skip += 1
            print(f"{line}  SKIP: Pinocchio could not build a reduced model of any chain")
        elif not done:
            failed = True
            print(f"{line}  FAIL: no chain could be checked")
    print(f"\nPinocchio loads {n_pin}/{len(files)}, ucm loads {n_ucm}/{len(files)}, "
          f"both {n_both}; chains checked against Pinocchio: {n_chk} (tol {args.tol:g}); "
          f"skipped (Pinocchio cannot reduce): {n_skip}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
