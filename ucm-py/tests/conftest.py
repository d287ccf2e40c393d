"""Shared fixtures: the repository's robots and the `ucm` command to compare with."""

import json
import os
import shutil
import subprocess

import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(REPO, "ucm-robots", "models")

#: The repository's robots: (file, base, tip, a configuration).
ROBOTS = [
    ("panda.urdf", "panda_link0", "panda_link8", [0.1, -0.6, 0.2, -2.4, 0.3, 1.8, 0.785]),
    ("ur5.urdf", "base_link", "tool0", [0.1, -1.9, 1.9, -1.571, -1.571, 0.2]),
    ("planar2.urdf", "base", "tool", [-0.6, 1.6]),
]

#: A Cartesian point mass: three prismatic joints x, y, z, 0.5 kg per link (J = I,
#: A = diag(1.5, 1.0, 0.5) kg, gravity 4.905 N on joint z).
POINT_MASS_URDF = """<robot name="point_mass">
  <link name="world"/>
  <link name="lx"><inertial><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="ly"><inertial><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="lz"><inertial><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="jx" type="prismatic"><parent link="world"/><child link="lx"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
  <joint name="jy" type="prismatic"><parent link="lx"/><child link="ly"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
  <joint name="jz" type="prismatic"><parent link="ly"/><child link="lz"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
</robot>
"""


def ucm_cli() -> str:
    """The `ucm` binary: $UCM_CLI, or target/{release,debug}/ucm of this repository."""
    env = os.environ.get("UCM_CLI")
    if env:
        return env
    for profile in ("release", "debug"):
        p = os.path.join(REPO, "target", profile, "ucm")
        if os.path.isfile(p):
            return p
    found = shutil.which("ucm")
    if found:
        return found
    pytest.fail("the `ucm` command is needed for the comparison: cargo build -p ucm-cli "
                "(or set UCM_CLI)")


def run_cli(*args: str) -> dict:
    out = subprocess.run([ucm_cli(), *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@pytest.fixture
def point_mass_urdf(tmp_path):
    p = tmp_path / "point_mass.urdf"
    p.write_text(POINT_MASS_URDF)
    return str(p)


#: The UR5 on `ucm simulate table` (the repository's UR5, its usual start).
UR5_TABLE = ["--urdf", os.path.join(MODELS, "ur5.urdf"), "--base", "base_link", "--tip", "tool0",
             "--q0", "0,-1.9,1.9,-1.571,-1.571,0", "--force", "5"]


@pytest.fixture(scope="session")
def cli_table_ur5(tmp_path_factory):
    """`ucm simulate table` on the UR5, run once: its --json object and the CSV of --out."""
    import glob
    out = tmp_path_factory.mktemp("cli_table")
    obj = run_cli("simulate", "table", *UR5_TABLE, "--json", "--out", str(out))
    files = glob.glob(str(out / "*.csv"))
    assert len(files) == 1, files
    return obj, files[0]
