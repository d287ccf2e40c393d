"""The table task of ``ucm simulate table`` for simulators outside ucm (MuJoCo).

The reference is the Rust one (``ucm_robots::table::table_reference``, through
:func:`ucm.table_reference`), not a port: the MuJoCo run and ``ucm simulate table`` follow
the same trajectory and force references. The metrics of a run are :func:`ucm.metrics`, the
Rust metrics function of every ``ucm simulate`` run, on the run's columns.

A reference is a function ``(t, x0) -> dict`` with ``x`` (3 or 7: position m, and quaternion
x, y, z, w), ``xd``, ``xdd`` (3 or 6: m/s, rad/s and m/s², rad/s²), ``f_pos``, ``f_neg``
(3 or 6: N, N·m) and ``position`` (3, m).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ._ucm import TABLE, table_reference

Reference = Callable[[float, np.ndarray], dict]


def table(force: float = TABLE["force"]) -> Reference:
    """The reference of ``ucm simulate table --force FORCE`` (``TABLE["duration"]`` = 5 s; the
    table ``TABLE["below"]`` = 1 cm below the start tool point):

    - 0-1 s: down 3 cm (the last 2 cm inside the table: the z axis saturates and presses
      ``force`` N, F⁻ side);
    - 1-3 s: one turn of a 2 cm circle in x-y, pressing;
    - 3-4 s: up 3 cm, leaving the table; 4-5 s: hold, in the air.

    Orientation held (pose task); F⁺ = ``force`` N and F⁻ = −``force`` N on x, y, z, ±5 N·m on
    the rotation axes.
    """
    if not (isinstance(force, (int, float)) and math.isfinite(force) and force > 0):
        raise ValueError(f"force must be a positive number of N, got {force!r}")

    def reference(t: float, x0: np.ndarray) -> dict:
        return table_reference(t, x0, force)

    return reference
