"""Bad input raises the documented errors, naming the argument."""

import os

import numpy as np
import pytest

import ucm
from conftest import MODELS, POINT_MASS_URDF

PANDA = os.path.join(MODELS, "panda.urdf")


@pytest.fixture(scope="module")
def panda():
    return ucm.Robot.from_urdf(PANDA, "panda_link0", "panda_link8")


def test_urdf_error_is_a_value_error_with_the_cli_message(tmp_path):
    assert issubclass(ucm.UrdfError, ValueError)
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ucm.UrdfError, match=r"nope\.urdf: cannot read"):
        ucm.Robot.from_urdf(str(missing))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='revolute'>"
                   "<parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(ucm.UrdfError, match=r"bad\.urdf: "):
        ucm.Robot.from_urdf(str(bad))
    with pytest.raises(ucm.UrdfError, match=r"panda\.urdf: .*'no_such_link'"):
        ucm.Robot.from_urdf(PANDA, "panda_link0", "no_such_link")
    with pytest.raises(ValueError):
        ucm.Robot.from_urdf_string("not xml")


def test_cli_prints_the_same_message(tmp_path):
    import subprocess
    from conftest import ucm_cli
    missing = str(tmp_path / "nope.urdf")
    out = subprocess.run([ucm_cli(), "kinematics", missing, "--q", "0"], capture_output=True,
                         text=True)
    assert out.returncode == 1
    with pytest.raises(ucm.UrdfError) as e:
        ucm.Robot.from_urdf(missing)
    assert out.stderr.strip() == f"ucm: error: {e.value}"


@pytest.mark.parametrize("q,match", [
    (np.zeros(6), r"q has 6 values, expected 7"),
    (np.zeros(8), r"q has 8 values, expected 7"),
    ([0, 0, 0, np.nan, 0, 0, 0], r"q\[3\] is not finite"),
    ([0, 0, 0, 0, 0, np.inf, 0], r"q\[5\] is not finite"),
    (np.zeros((7, 1)), r"q must be 1-D"),
])
def test_kinematics_bad_q(panda, q, match):
    with pytest.raises(ValueError, match=match):
        panda.kinematics(q)


def test_kinematics_bad_qd(panda):
    with pytest.raises(ValueError, match=r"qd has 2 values, expected 7"):
        panda.kinematics(np.zeros(7), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"qd\[0\] is not finite"):
        panda.kinematics(np.zeros(7), [np.nan] + [0.0] * 6)
    with pytest.raises(TypeError, match=r"q must be a 1-D sequence of numbers"):
        panda.kinematics("abc")


Q_GOOD = [0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785]


def make(panda, **kw):
    return ucm.Controller(panda, task="pose", q0=Q_GOOD, **kw)


def good_args(panda):
    q = np.array([0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785])
    return dict(q=q, qd=np.zeros(7), x_ref=panda.task_coordinates(q, "pose"),
                force=np.zeros(6))


@pytest.mark.parametrize("name,bad,match", [
    ("q", np.zeros(3), r"q has 3 values, expected 7"),
    ("qd", np.zeros(8), r"qd has 8 values, expected 7"),
    ("x_ref", np.zeros(3), r"x_ref has 3 values, expected 7"),
    ("xd_ref", np.zeros(7), r"xd_ref has 7 values, expected 6"),
    ("xdd_ref", np.zeros(2), r"xdd_ref has 2 values, expected 6"),
    ("f_pos", np.ones(5), r"f_pos has 5 values, expected 6"),
    ("f_neg", -np.ones(7), r"f_neg has 7 values, expected 6"),
    ("force", np.zeros(3), r"force has 3 values, expected 6"),
    ("q", np.array([0, 0, np.nan, 0, 0, 0, 0.0]), r"q\[2\] is not finite"),
    ("qd", np.array([0, 0, 0, 0, 0, 0, np.inf]), r"qd\[6\] is not finite"),
    ("x_ref", np.array([np.nan, 0, 0, 0, 0, 0, 1.0]), r"x_ref\[0\] is not finite"),
    ("xd_ref", np.array([0, 0, 0, 0, 0, np.nan]), r"xd_ref\[5\] is not finite"),
    ("xdd_ref", np.array([0, -np.inf, 0, 0, 0, 0]), r"xdd_ref\[1\] is not finite"),
    ("f_pos", np.array([1, 1, np.nan, 1, 1, 1.0]), r"f_pos\[2\] is not finite"),
    ("f_neg", -np.array([1, 1, 1, 1, np.inf, 1.0]), r"f_neg\[4\] is not finite"),
    ("force", np.array([0, 0, 0, np.nan, 0, 0]), r"force\[3\] is not finite"),
    ("f_pos", np.array([1, 1, -1, 1, 1, 1.0]), r"f_pos\[2\] must be > 0"),
    ("f_neg", np.array([-1, 1, -1, -1, -1, -1.0]), r"f_neg\[1\] must be < 0"),
])
def test_step_bad_argument(panda, name, bad, match):
    ctrl = make(panda)
    args = good_args(panda)
    args[name] = bad
    with pytest.raises(ValueError, match=match):
        ctrl.step(**args)
    # the controller is still usable and its output finite
    tau = ctrl.step(**good_args(panda))
    assert tau.shape == (7,) and np.all(np.isfinite(tau)) and ctrl.fault is None


def test_force_source_rules(panda):
    args = good_args(panda)
    ctrl = make(panda)
    with pytest.raises(ValueError, match=r"force is required"):
        ctrl.step(args["q"], args["qd"], args["x_ref"])
    rfob = make(panda, force_source="rfob")
    with pytest.raises(ValueError, match=r"force must be None"):
        rfob.step(**args)
    del args["force"]
    assert np.all(np.isfinite(rfob.step(**args)))


def test_constructor_errors(panda):
    with pytest.raises(ValueError, match=r"task must be"):
        ucm.Controller(panda, task="joint")
    with pytest.raises(ValueError, match=r"force_source must be"):
        ucm.Controller(panda, force_source="ideal")
    with pytest.raises(ValueError, match=r"dt must be"):
        ucm.Controller(panda, dt=float("nan"))
    with pytest.raises(ValueError, match=r"q0 has 2 values, expected 7"):
        ucm.Controller(panda, q0=[0.0, 0.0])
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'kp'"):
        ucm.Controller(panda, kp=3.0)
    with pytest.raises(ValueError, match=r"k has 2 values, expected 3"):
        ucm.Controller(panda, k=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"rho is not finite"):
        ucm.Controller(panda, rho=float("nan"))
    with pytest.raises(ValueError, match=r"controller parameters"):
        ucm.Controller(panda, k=5000.0)  # K dt = 5 > 2
    with pytest.raises(ValueError, match=r"controller parameters: .*rfob_inertia_fraction"):
        ucm.Controller(panda, force_source="rfob", rfob_inertia_fraction=1.5)
    with pytest.raises(ValueError, match=r"gain rule at q0: the task is singular"):
        ucm.Controller(panda, task="pose", q0=np.zeros(7))  # the arm straight up


def test_simulate_errors():
    with pytest.raises(ValueError, match=r"unknown scenario `exp9`"):
        ucm.simulate("exp9")
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'stifness'"):
        ucm.simulate("exp1", stifness=1.0)
    with pytest.raises(ValueError, match=r"force_source must be sensor, rfob or ideal"):
        ucm.simulate("exp1", force_source="camera")
    with pytest.raises(ValueError, match=r"stiffness is not finite"):
        ucm.simulate("exp1", stiffness=float("inf"))
    with pytest.raises(ValueError, match=r"not supported for the arm scenario"):
        ucm.simulate("panda_table", stiffness=1e4)


def test_point_mass_without_dynamics_error():
    robot = ucm.Robot.from_urdf_string(POINT_MASS_URDF.replace('<mass value="0.5"/>', '<mass value="0"/>')
                                       .replace('ixx="1e-4" iyy="1e-4" izz="1e-4"', 'ixx="0" iyy="0" izz="0"'))
    assert robot.kinematics(np.zeros(3), dynamics=False)["jacobian"].shape == (6, 3)
    with pytest.raises(ucm.UrdfError, match="dynamics=False"):
        robot.kinematics(np.zeros(3))
    with pytest.raises(ucm.UrdfError):
        ucm.Controller(robot)


def test_metrics_errors():
    t = np.arange(4) * 1e-3
    good = {"x": np.zeros(4), "x_ref": np.zeros(4), "contact": np.zeros(4)}
    assert "free_rms_position_error_all_m" in ucm.metrics(t, good)
    with pytest.raises(ValueError, match=r"unknown column 'position_error'"):
        ucm.metrics(t, {**good, "position_error": np.zeros(4)})
    with pytest.raises(ValueError, match=r"columns\['x'\] has 3 values, time has 4"):
        ucm.metrics(t, {**good, "x": np.zeros(3)})
    with pytest.raises(ValueError, match=r"columns\['tau1'\]\[2\] is not finite"):
        ucm.metrics(t, {**good, "tau1": np.array([0, 0, np.nan, 0])})
    with pytest.raises(ValueError, match=r"time must be non-decreasing"):
        ucm.metrics(t[::-1], good)
    with pytest.raises(ValueError, match=r"time\[1\] is not finite"):
        ucm.metrics(np.array([0, np.inf, 2, 3.0]), good)


def test_table_reference_errors():
    with pytest.raises(ValueError, match=r"x0 has 4 values, expected 3"):
        ucm.table_reference(0.0, np.zeros(4))
    with pytest.raises(ValueError, match=r"force must be finite and > 0"):
        ucm.table_reference(0.0, np.zeros(3), -1.0)
    with pytest.raises(ValueError, match=r"t is not finite"):
        ucm.table_reference(float("nan"), np.zeros(3))


def test_step_out_argument(panda):
    ctrl = make(panda)
    out = np.zeros(7)
    tau = ctrl.step(**good_args(panda), out=out)
    assert tau is out and np.all(np.isfinite(out)) and np.any(out != 0)
    ctrl2 = make(panda)
    np.testing.assert_array_equal(ctrl2.step(**good_args(panda)), out)
    with pytest.raises(ValueError, match=r"out has 6 values, expected 7"):
        ctrl.step(**good_args(panda), out=np.zeros(6))
    with pytest.raises(TypeError, match=r"out must be a 1-D float64 numpy array"):
        ctrl.step(**good_args(panda), out=[0.0] * 7)
    ro = np.zeros(7)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"out must be a writeable, contiguous array"):
        ctrl.step(**good_args(panda), out=ro)
    with pytest.raises(ValueError, match=r"out must be a writeable, contiguous array"):
        ctrl.step(**good_args(panda), out=np.zeros(14)[::2])
