#!/usr/bin/env python3
"""Copy a few URDFs of example-robot-data into ucm-kinematics/tests/real/, meshes stripped.

Usage:
    python3 -m pip install -r scripts/requirements.txt
    python3 scripts/make_real_fixtures.py

Only robots whose description is under Apache-2.0 are copied (licence and upstream in
ucm-kinematics/tests/real/LICENSES.md, the licence text beside them). Every <visual> and
<collision> element is removed (they only reference meshes, which ucm never reads); the
kinematic tree, inertials, limits and mimics are kept byte for byte otherwise.
"""
import pathlib
import re
import sys

FILES = {
    # file in the package: what it exercises in the loading policy
    "tiago_description/robots/tiago_no_hand.urdf": "off-chain links with an indefinite inertia",
    "talos_data/robots/talos_left_arm.urdf": "mimics on fixed joints, point masses",
    "so_arm_description/urdf/so101.urdf": "a 1e-9 kg point mass",
}


def robots_dir():
    for p in sys.path:
        d = pathlib.Path(p) / "cmeel.prefix/share/example-robot-data/robots"
        if d.is_dir():
            return d
    raise SystemExit("example-robot-data not found (pip install example-robot-data)")


def main():
    src = robots_dir()
    out = pathlib.Path(__file__).resolve().parent.parent / "ucm-kinematics/tests/real"
    out.mkdir(parents=True, exist_ok=True)
    for rel in FILES:
        text = (src / rel).read_text()
        text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
        text = re.sub(r"\n\s*\n+", "\n", text)
        (out / pathlib.Path(rel).name).write_text(text)
        print(f"{rel} -> {out / pathlib.Path(rel).name}")


if __name__ == "__main__":
    main()
