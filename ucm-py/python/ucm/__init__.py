"""ucm: the universal motion controller (unified position/force control of robots).

Python bindings of the Rust workspace ucm. SI units everywhere (m, rad, s, N, N·m); arrays
are numpy float64. Sign convention: forces are those the robot exerts on the environment,
positive when it presses in the positive axis direction (paper (1), (8)).

- :class:`Robot`: a URDF serial chain, kinematics and dynamics (``ucm kinematics --json``).
- :class:`Controller`: the UMC on a robot's position or pose task, ``step`` per period.
- :func:`simulate`: the scenarios of ``ucm simulate``, returning its ``--json`` object.
- :class:`UrdfError`: a URDF that cannot be used (a ``ValueError``).
- :mod:`ucm.mj`: the MuJoCo model of a URDF robot with a tool sphere and a table (needs
  ``pip install mujoco``).
"""

from ._ucm import Controller, Robot, UrdfError, __version__, simulate

__all__ = ["Controller", "Robot", "UrdfError", "simulate", "__version__"]
