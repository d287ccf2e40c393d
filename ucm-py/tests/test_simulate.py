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
