"""Type stubs of ucm (the Rust extension ``ucm._ucm``). Units: SI (m, rad, s, N, N·m)."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]
Mode = Literal["position", "force+", "force-"]

class UrdfError(ValueError):
    """A URDF file, string or chain that cannot be used; the message is the ``ucm`` command's
    (``FILE: what is wrong and where``)."""

class Robot:
    """A serial chain loaded from a URDF, from ``base`` to ``tip`` (plus a tool offset)."""

    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        base: Optional[str] = None,
        tip: Optional[str] = None,
        *,
        tool_offset: Optional[ArrayLike] = None,
    ) -> "Robot":
        """Load a URDF file. ``base`` defaults to the root, ``tip`` to the only leaf below
        ``base``; ``tool_offset`` (m, 3 values) moves the end point along the tip link's axes.
        Raises :class:`UrdfError`."""
    @staticmethod
    def from_urdf_string(
        text: str,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        *,
        tool_offset: Optional[ArrayLike] = None,
    ) -> "Robot":
        """Like :meth:`from_urdf`, from the URDF text."""
    @property
    def dof(self) -> int:
        """Number of joints n (fixed joints excluded)."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names in chain order (the order of q)."""
    @property
    def warnings(self) -> list[str]:
        """What the loader accepted but changed or ignored, one sentence each."""
    @property
    def base(self) -> str: ...
    @property
    def tip(self) -> str: ...
    @property
    def tool_offset(self) -> npt.NDArray[np.float64]:
        """Tool offset in the tip frame, m, (3,)."""
    def limits_dict(self) -> dict[str, npt.NDArray[np.float64]]:
        """``lower``, ``upper`` (rad or m), ``effort`` (N·m or N), ``velocity`` (rad/s or m/s),
        each (n,); ±inf where the URDF gives none."""
    def kinematics(
        self, q: ArrayLike, qd: Optional[ArrayLike] = None, *, dynamics: bool = True
    ) -> dict[str, Any]:
        """The conventions of ``ucm kinematics --json``: ``joints`` (list), ``position`` (3,) m,
        ``rotation`` (3, 3), ``jacobian`` (6, n) linear rows then angular rows in base axes,
        ``mass_matrix`` (n, n), ``gravity`` (n,) N·m with g = -9.81 m/s² along base z,
        ``bias`` (n,) N·m = b(q, qd) + g(q). ``qd`` defaults to zeros (rad/s)."""
    def position(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """Tip (tool) position, m, (3,)."""
    def task_coordinates(
        self, q: ArrayLike, task: Literal["position", "pose"] = "position"
    ) -> npt.NDArray[np.float64]:
        """Task coordinates at q: (3,) position, or (7,) position and quaternion x, y, z, w
        (w >= 0); the layout of ``Controller.step``'s ``x_ref``."""
    def default_q0(self) -> npt.NDArray[np.float64]:
        """The start configuration ``ucm simulate table`` uses without ``--q0``, rad, (n,)
        (IK to (0.5 r, 0, 0.4 r), r the chain's reach). Raises ``ValueError`` if the IK
        fails."""
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
    ) -> npt.NDArray[np.float64]:
        """A(q) qdd + b(q, qd) + g(q), N·m (N), (n,)."""

class Controller:
    """The universal motion controller (paper (3)-(29)) on a robot's task.

    ``task``: "position" (3 axes) or "pose" (6 axes); ``dt``: period, s (default 1e-3);
    ``q0``: the configuration the default gains are derived at and the null-space posture,
    rad (default: the gains at :meth:`Robot.default_q0`, the posture q at the first step);
    ``force_source``: "sensor" (pass ``force`` to ``step``) or "rfob" (reaction force
    observer). Default gains: those ``ucm simulate table`` derives
    (``ucm_kinematics::for_chain`` at q0); a rule that refuses (task singular at q0) raises
    ``ValueError``.
    ``overrides``: gains, a number (broadcast) or one value per axis/joint: ``c`` 1/s,
    ``k`` 1/s, ``rho`` (m/s)/N, ``d_en`` N·s/m, ``dob_bandwidth`` rad/s,
    ``sigma_bandwidth`` rad/s, ``rfob_bandwidth`` rad/s (default 2000),
    ``rfob_inertia_fraction`` (β in (0, 1], default 1), ``torque_limit`` N·m,
    ``torque_rate_limit`` N·m/s, ``saturated_speed_limit`` m/s, ``governor_bandwidth`` rad/s,
    ``soft_start_speed`` m/s, ``soft_start_bandwidth`` rad/s, ``null_space_stiffness`` 1/s²,
    ``null_space_damping`` 1/s, ``singularity_damping``, ``safe_damping`` 1/s, and the
    default force references ``f_pos`` N (> 0; default 10 N, 5 N·m on angular axes),
    ``f_neg`` N (< 0; default -f_pos). An unknown keyword raises ``TypeError``.
    """

    def __init__(
        self,
        robot: Robot,
        task: Literal["position", "pose"] = "position",
        dt: float = 1e-3,
        q0: Optional[ArrayLike] = None,
        force_source: Literal["sensor", "rfob"] = "sensor",
        **overrides: Union[float, ArrayLike],
    ) -> None: ...
    def step(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        x_ref: ArrayLike,
        xd_ref: Optional[ArrayLike] = None,
        xdd_ref: Optional[ArrayLike] = None,
        f_pos: Optional[ArrayLike] = None,
        f_neg: Optional[ArrayLike] = None,
        force: Optional[ArrayLike] = None,
        out: Optional[npt.NDArray[np.float64]] = None,
    ) -> npt.NDArray[np.float64]:
        """One period: joint torque T of (4), N·m, (n,), written into ``out`` (a writeable
        float64 array of n values, returned) when given. ``q`` rad, ``qd`` rad/s (n);
        ``x_ref`` (3 or 7), ``xd_ref`` m/s, ``xdd_ref`` m/s² (m; default zeros); ``f_pos`` > 0,
        ``f_neg`` < 0 N (m; default the controller's); ``force`` N (m), the force the robot
        exerts: required with "sensor", None with "rfob". Raises ``ValueError`` naming the
        argument on a wrong length or a non-finite value."""
    def reset(self) -> None:
        """Forget the observers' state."""
    @property
    def mode(self) -> list[Mode]:
        """Per task axis, the branch of (27) of the last step."""
    @property
    def force(self) -> npt.NDArray[np.float64]:
        """The contact force the last step used in (28), N (N·m), (m,)."""
    @property
    def fault(self) -> Optional[str]:
        """Why the last step returned the safe torque, or None."""
    @property
    def dof(self) -> int: ...
    @property
    def task_axes(self) -> int: ...
    @property
    def task_coords(self) -> int: ...
    @property
    def task(self) -> str: ...
    @property
    def force_source(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def gain_warnings(self) -> list[str]:
        """What the gain rule reported (joints without effort limits, K capped)."""
    def params(self) -> dict[str, Any]:
        """The gains in use."""
    def diagnostics(self) -> dict[str, Any]:
        """The last step's x, e, xd, s, eta, sigma_x, sigma_q, alpha, t_dis_hat, qdd_des,
        torque, force (numpy) and torque_saturated, speed_limited (bool)."""

def simulate(scenario: str, **options: Any) -> dict[str, Any]:
    """Run a scenario of ``ucm simulate`` (exp1, exp2, exp3, planar2_wall, panda_table,
    ur5_wall) and return its ``--json`` object: ``scenario``, ``controller``,
    ``force_source``, ``metrics`` (None where undefined, "never" for a settle time never reached). Options: the CLI's, ``_`` for ``-``
    (force_source, initial_offset, inertia_scale, stiffness, nominal_stiffness, damping,
    delay_ticks, jitter, drop_rate, encoder_lines, ft_noise, torque_limit, duration, seed,
    table1; the arm scenarios take seed and ft_noise only). Extras: another robot on an arm
    task (``urdf`` path, ``base``, ``tip``, ``q0`` rad, ``tool_z`` m) and ``record=True``
    (adds ``record``: ``time`` and every column of the run, numpy arrays)."""

def metrics(
    time: ArrayLike,
    columns: dict[str, ArrayLike],
    *,
    diverged: bool = False,
    table: bool = False,
) -> dict[str, Any]:
    """ucm's own metrics (``ucm_robots::metrics::compute``, docs/metrics.md) of a run recorded
    elsewhere: ``columns`` named as ``ucm simulate``'s records (x, y, z, x_ref, fx, fx_used,
    fx_ref_pos, fx_ref_neg, mode_x, ..., q1, qd1, tau1, ..., contact, depth, fault), each as
    long as ``time`` (s). ``table=True`` adds the metrics of ``ucm simulate table``
    (contact_rms_tangential_error_m, torque_rate_max_nm_s, torque_rate_p99_nm_s). Returns
    the ``metrics`` object of ``ucm simulate --json``. Raises ``ValueError`` naming a
    column that is unknown, of the wrong length or not finite."""

def table_reference(t: float, x0: ArrayLike, force: float = 5.0) -> dict[str, Any]:
    """The reference of ``ucm simulate table`` at ``t`` s from the start task coordinates
    ``x0`` (3 or 7), pressing ``force`` N: ``x``, ``xd``, ``xdd``, ``f_pos``, ``f_neg``,
    ``position`` (numpy)."""

#: Constants of ``ucm simulate table``: duration s, below m, stiffness N/m, damping N·s/m,
#: force N, torque_reference N·m, stroke m, circle_radius m, tangential_after s.
TABLE: dict[str, float]
