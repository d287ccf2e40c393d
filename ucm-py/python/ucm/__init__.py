"""ucm: the universal motion controller (unified position/force control of robots).

Python bindings of the Rust workspace ucm. SI units everywhere (m, rad, s, N, N·m); arrays
are numpy float64. Sign convention: forces are those the robot exerts on the environment,
positive when it presses in the positive axis direction (paper (1), (8)).

- :class:`Robot`: a URDF serial chain, kinematics and dynamics (``ucm kinematics --json``).
- :class:`Controller`: the UMC on a robot's position or pose task, ``step`` per period.
- :func:`simulate`: the scenarios of ``ucm simulate``, returning its ``--json`` object.
- :func:`metrics`: ucm's own metrics (the Rust function of every ``ucm simulate`` run) of a
  run recorded elsewhere (MuJoCo), from its columns.
- :func:`table_reference`, :data:`TABLE`: the reference and constants of
  ``ucm simulate table``.
- :class:`UrdfError`: a URDF that cannot be used (a ``ValueError``).
- :mod:`ucm.mj`: the MuJoCo model of a URDF robot with a tool sphere and a table (needs
  ``pip install mujoco``).
"""

from ._ucm import (TABLE, Controller, Robot, UrdfError, __version__, metrics, simulate,
                   table_reference)

__all__ = ["Controller", "Robot", "UrdfError", "simulate", "metrics", "table_reference",
           "TABLE", "__version__"]
