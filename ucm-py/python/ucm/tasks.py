"""Reference trajectories and metrics of the arm tasks, for simulators outside ucm (MuJoCo).

The references of the ``ucm simulate`` arm scenarios (``panda_table``, ``ur5_wall``) are
ports of ``ucm-robots/src/arm.rs`` (``panda_reference``, ``ur5_reference``); :func:`table`
is the generic table task of ``examples/mujoco_table.py``. A reference is a function
``(t, x0) -> dict`` with ``x`` (7: position m and quaternion x, y, z, w), ``xd``, ``xdd``
(6: m/s, rad/s and m/s², rad/s²), ``f_pos``, ``f_neg`` (6: N, N·m).

:func:`arm_metrics` is a port of ``fill_arm_metrics`` (docs/metrics.md) plus the tangential
error; tests check it against the Rust one on a ucm run.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

Reference = Callable[[float, np.ndarray], dict]


def blend(t: float, t0: float, d: float) -> tuple[float, float, float]:
    """Smooth 0 → 1 step over [t0, t0 + d] (quintic), with its first and second derivative."""
    s = min(max((t - t0) / d, 0.0), 1.0)
    if s <= 0.0 or s >= 1.0:
        return s, 0.0, 0.0
    p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    dp = 30.0 * s * s * (1.0 - s) * (1.0 - s) / d
    ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (d * d)
    return p, dp, ddp


def hold_pose(x0, p, v, a, f) -> dict:
    x = np.array(x0, dtype=float)
    x[:3] = p
    f = np.asarray(f, dtype=float)
    return {
        "x": x,
        "xd": np.array([v[0], v[1], v[2], 0.0, 0.0, 0.0]),
        "xdd": np.array([a[0], a[1], a[2], 0.0, 0.0, 0.0]),
        "f_pos": f,
        "f_neg": -f,
    }


def panda_table(t: float, x0: np.ndarray) -> dict:
    """The ``panda_table`` reference: the table 3 cm below the start, down to 2 cm below its
    surface pressing 10 N, a 5 cm circle at 0.5 Hz pressing, up 3 cm above the table, the
    circle in the air, back down pressing (7 s)."""
    table = x0[2] - 0.03
    down = table - 0.02
    up = table + 0.03
    b1, d1, a1 = blend(t, 0.0, 1.0)
    b2, d2, a2 = blend(t, 3.0, 0.5)
    b3, d3, a3 = blend(t, 5.0, 0.5)
    z0 = x0[2]
    z = z0 + (down - z0) * b1 + (up - down) * b2 + (down - up) * b3
    zd = (down - z0) * d1 + (up - down) * d2 + (down - up) * d3
    zdd = (down - z0) * a1 + (up - down) * a2 + (down - up) * a3
    r, rd, rdd = blend(t, 1.0, 0.5)
    w = math.pi
    th = w * max(t - 1.0, 0.0)
    rad = 0.05
    c, s = math.cos(th), math.sin(th)
    tc, ts = (w, w) if t > 1.0 else (0.0, 0.0)
    x = x0[0] + r * rad * s
    y = x0[1] + r * rad * (1.0 - c)
    xd = rd * rad * s + r * rad * c * tc
    yd = rd * rad * (1.0 - c) + r * rad * s * ts
    xdd = rdd * rad * s + 2.0 * rd * rad * c * tc - r * rad * s * tc * tc
    ydd = rdd * rad * (1.0 - c) + 2.0 * rd * rad * s * ts + r * rad * c * ts * ts
    return hold_pose(x0, [x, y, z], [xd, yd, zd], [xdd, ydd, zdd],
                     [10.0, 10.0, 10.0, 5.0, 5.0, 5.0])


def ur5_wall(t: float, x0: np.ndarray) -> dict:
    """The ``ur5_wall`` reference: towards a wall 3 cm ahead (+x), 2 cm behind it, pressing
    with F⁺_x = 8 + 4 sin(π t) N, back out after 4 s (6 s)."""
    b1, d1, a1 = blend(t, 0.0, 1.0)
    b2, d2, a2 = blend(t, 4.0, 1.0)
    depth = 0.05
    x = x0[0] + depth * (b1 - b2)
    xd = depth * (d1 - d2)
    xdd = depth * (a1 - a2)
    fx = 8.0 + 4.0 * math.sin(math.pi * t)
    return hold_pose(x0, [x, x0[1], x0[2]], [xd, 0.0, 0.0], [xdd, 0.0, 0.0],
                     [fx, 10.0, 10.0, 5.0, 5.0, 5.0])


def table(force: float, gap: float = 0.01, depth: float = 0.01,
          stroke: float = 0.05) -> Reference:
    """The table task (6 s; the table ``gap`` m below the tool at t = 0, pressing ``force`` N):

    - 0-1 s: down to ``depth`` m below the table surface (the z axis saturates into force
      control and presses ``force`` N);
    - 1-3 s: along +x by ``stroke`` m, pressing; 3-4 s: hold, pressing;
    - 4-4.5 s: up to ``gap`` m above the table (free motion); 4.5-6 s: back along x in the air.

    Orientation is held; F⁺ = ``force`` N on z, 10 N on x, y, 5 N·m on the rotations.
    """
    if not (force > 0 and math.isfinite(force)):
        raise ValueError(f"force must be a positive number of N, got {force}")

    def reference(t: float, x0: np.ndarray) -> dict:
        surface = x0[2] - gap
        down = surface - depth
        up = surface + gap
        b1, d1, a1 = blend(t, 0.0, 1.0)
        b2, d2, a2 = blend(t, 4.0, 0.5)
        z = x0[2] + (down - x0[2]) * b1 + (up - down) * b2
        zd = (down - x0[2]) * d1 + (up - down) * d2
        zdd = (down - x0[2]) * a1 + (up - down) * a2
        c1, e1, g1 = blend(t, 1.0, 2.0)
        c2, e2, g2 = blend(t, 4.5, 1.5)
        x = x0[0] + stroke * (c1 - c2)
        xd = stroke * (e1 - e2)
        xdd = stroke * (g1 - g2)
        return hold_pose(x0, [x, x0[1], z], [xd, 0.0, zd], [xdd, 0.0, zdd],
                         [10.0, 10.0, force, 5.0, 5.0, 5.0])

    return reference


def arm_metrics(t: Sequence[float], cols: dict, force_axis: int) -> dict:
    """The arm metrics of docs/metrics.md from a record (a port of ``fill_arm_metrics``).

    ``cols``: ``fx``, ``fy``, ``fz`` (force the robot exerts, N), ``f_ref`` (the reference in
    the direction the force axis pushes, NaN in position mode), ``mode`` (−1, 0, 1 on the force
    axis), ``contact`` (0/1), ``position_error`` (m, norm of the position error), ``tangential_error``
    (m, norm of the position error across the force axis), ``tau`` (steps × n, N·m).

    - ``force_rms_error_rel``: RMS of (f − f_ref) over RMS of f_ref, over ticks 50 ms or more
      into a force-mode interval;
    - ``peak_force_ratio``: max |f| over max |f_ref|;
    - ``free_rms_position_error_m``: RMS position error with the force axis in position mode
      and no contact, after 0.5 s;
    - ``tangential_rms_error_m``: RMS of the position error across the force axis, over the
      same ticks as the force error (ucm's Rust metrics do not have it yet);
    - ``chatter_tv_per_s``: total variation of the torques per second;
    - ``max_abs_torque_nm``.
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(cols[["fx", "fy", "fz"][force_axis]], dtype=float)
    mode = np.asarray(cols["mode"], dtype=float)
    f_ref = np.asarray(cols["f_ref"], dtype=float)
    contact = np.asarray(cols["contact"], dtype=float)
    err = np.asarray(cols["position_error"], dtype=float)
    tan = np.asarray(cols["tangential_error"], dtype=float)
    tau = np.asarray(cols["tau"], dtype=float)
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    free = err[(t >= 0.5) & (mode == 0.0) & (contact == 0.0)]
    in_force = 0.0
    sel = np.zeros(len(t), dtype=bool)
    for k in range(len(t)):
        in_force = in_force + dt if mode[k] != 0.0 else 0.0
        sel[k] = in_force >= 0.05 and math.isfinite(f_ref[k])
    nan = float("nan")
    e2 = float(np.sum((f[sel] - f_ref[sel]) ** 2))
    r2 = float(np.sum(f_ref[sel] ** 2))
    finite_ref = f_ref[np.isfinite(f_ref)]
    peak_ref = float(np.max(np.abs(finite_ref))) if finite_ref.size else 0.0
    peak = float(np.max(np.abs(f))) if f.size else 0.0
    duration = max(float(t[-1]) if len(t) else 0.0, dt)
    tv = float(np.sum(np.abs(np.diff(tau, axis=0)))) if len(tau) > 1 else 0.0

    def rms(v):
        return float(np.sqrt(np.mean(v * v))) if v.size else nan

    return {
        "free_rms_position_error_m": rms(free),
        "force_rms_error_rel": math.sqrt(e2 / r2) if sel.any() else nan,
        "tangential_rms_error_m": rms(tan[sel]),
        "peak_force_ratio": peak / peak_ref if peak_ref > 0 else nan,
        "chatter_tv_per_s": tv / duration,
        "max_abs_torque_nm": float(np.max(np.abs(tau))) if tau.size else 0.0,
    }
