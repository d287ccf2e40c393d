"""MuJoCo model of a URDF robot with a tool sphere and a table, for cross-checking ucm.

Needs ``pip install mujoco``. Units: SI. Contact mapping (why and how): docs/python.md,
"MuJoCo contact".

MuJoCo's contact is a soft constraint, not a spring-damper. For a frictionless contact
(condim 1) with constant impedance ``d`` (solimp ``[d, d, ...]``) and solref in MuJoCo's
direct form ``(-k, -b)``, MuJoCo's reference acceleration is ``a_ref = -(b/d) ṙ - (k/d) r``
and its regulariser ``R = (1 - d)/d · Â``, where ``Â`` is MuJoCo's *approximation* of the
inverse effective mass (``body_invweight0`` of the tool's body, computed at ``qpos0``), not
the exact ``A = J_n M⁻¹ J_nᵀ``. The contact force ``f = (a_ref - a0)/(A + R)`` (``a0``: the
acceleration without the contact, ``r`` the penetration) is then

    f = -(k r + b ṙ)/W - d a0/W,    W = d A + (1 - d) Â,

so with ``b = D W`` the damping is ``D``, and the part ``d a0 / W`` is ``d`` times (about) the
force a rigid contact would take (the default ``d = 0.01`` keeps it at about 1 %). At rest
``a1 = a0 + A f = 0`` gives ``k r = F (W - d A)``, so ``k = K (W - d A) = K (1 - d) Â`` makes
the static stiffness ``K`` exactly. ``A`` is evaluated at the
configuration where the model is built (the tool 1 cm from the table); it changes with the
configuration (``W`` by ``d`` times that change only). :func:`table_model` records the values,
``tests/test_mujoco.py`` presses known forces and checks the depth and the damping.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

try:  # MuJoCo is optional for the package, required for this module.
    import mujoco
except ImportError as e:  # pragma: no cover - exercised only without mujoco
    raise ImportError("ucm.mj needs MuJoCo: pip install mujoco") from e

#: Default contact impedance d of solimp (dimensionless, in (0, 1)).
DEFAULT_IMPEDANCE = 0.01


def urdf_for_mujoco(text: str, base_dir: str) -> tuple[str, list[str]]:
    """The URDF text with what MuJoCo cannot load removed, and a list saying what was removed.

    Removed: ``<visual>`` and ``<collision>`` elements whose ``<mesh>`` file is missing
    (relative paths are resolved against ``base_dir``; ``package://`` URIs count as missing),
    and ``<transmission>`` and ``<gazebo>`` elements. Nothing else is changed.
    """
    root = ET.fromstring(text)
    dropped: list[str] = []
    for link in root.findall("link"):
        for kind in ("visual", "collision"):
            for el in link.findall(kind):
                mesh = el.find("geometry/mesh")
                if mesh is None:
                    continue
                fn = mesh.get("filename", "")
                path = fn if os.path.isabs(fn) else os.path.join(base_dir, fn)
                if fn.startswith("package://") or not os.path.isfile(path):
                    link.remove(el)
                    dropped.append(f"link '{link.get('name')}': {kind} mesh '{fn}' (file missing)")
    for tag in ("transmission", "gazebo"):
        for el in root.findall(tag):
            root.remove(el)
            dropped.append(f"<{tag}> element")
    return ET.tostring(root, encoding="unicode"), dropped


def contact_solref(stiffness: float, damping: float, inv_mass: float, inv_mass_approx: float,
                   impedance: float = DEFAULT_IMPEDANCE) -> tuple[list[float], list[float]]:
    """solref and solimp for a contact of ``stiffness`` N/m and ``damping`` N·s/m at a point
    whose inverse effective mass along the normal is ``inv_mass`` 1/kg and MuJoCo's
    approximation of it ``inv_mass_approx`` 1/kg (see the module doc).

    Returns ``([-k, -b], [d, d, width, 0.5, 2])`` (MuJoCo's direct stiffness/damping form,
    constant impedance ``d``).
    """
    if not (stiffness > 0 and damping >= 0 and inv_mass > 0 and inv_mass_approx > 0
            and 0 < impedance < 1):
        raise ValueError(
            f"need stiffness > 0, damping >= 0, inv_mass > 0, 0 < impedance < 1; got "
            f"{stiffness}, {damping}, {inv_mass}, {impedance}")
    d = impedance
    w = d * inv_mass + (1 - d) * inv_mass_approx
    k = (1 - d) * inv_mass_approx * stiffness
    b = w * damping
    return [-k, -b], [d, d, 0.001, 0.5, 2.0]


@dataclass
class TableModel:
    """A compiled MuJoCo model of a robot with a tool sphere and a table, and its bookkeeping."""

    model: "mujoco.MjModel"
    data: "mujoco.MjData"
    #: qpos addresses of the chain's joints, in the order of ``ucm.Robot.joint_names``.
    qpos: np.ndarray
    #: dof (qvel, qfrc) addresses, same order.
    dof: np.ndarray
    #: The tool sphere's geom id.
    tool_geom: int
    #: The tool site's id (the sphere's centre, the ucm chain's end point).
    tool_site: int
    #: The table plane's geom id.
    table_geom: int
    #: A point of the table surface, world axes, m.
    point: np.ndarray
    #: The table's outward unit normal, world axes.
    normal: np.ndarray
    #: Tool sphere radius, m.
    radius: float
    #: Contact stiffness N/m and damping N·s/m the solref was computed for.
    stiffness: float
    damping: float
    #: Inverse effective mass along the normal at the build configuration, 1/kg.
    inv_mass: float
    #: MuJoCo's approximation of it (body_invweight0), 1/kg.
    inv_mass_approx: float
    solref: list[float]
    solimp: list[float]
    #: What was removed from the URDF or locked (joints not on the chain).
    dropped: list[str] = field(default_factory=list)

    def set_state(self, q: Sequence[float], qd: Optional[Sequence[float]] = None) -> None:
        """Sets the chain's joint positions (rad) and velocities (rad/s) and runs forward."""
        self.data.qpos[self.qpos] = q
        self.data.qvel[self.dof] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """Joint positions in chain order, rad."""
        return self.data.qpos[self.qpos].copy()

    def qd(self) -> np.ndarray:
        """Joint velocities in chain order, rad/s."""
        return self.data.qvel[self.dof].copy()

    def tool_position(self) -> np.ndarray:
        """World position of the tool point (the sphere's centre), m."""
        return self.data.site_xpos[self.tool_site].copy()

    def contact_force(self) -> np.ndarray:
        """Force the robot exerts on the table at the tool, world axes, N (3,).

        The sum over the tool sphere's contacts of MuJoCo's contact force (``mj_contactForce``),
        with the sign of the ucm convention (pressing down gives a negative z).
        """
        f = np.zeros(3)
        buf = np.zeros(6)
        d = self.data
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom[0], c.geom[1]
            if self.tool_geom not in (g1, g2):
                continue
            mujoco.mj_contactForce(self.model, d, i, buf)
            frame = np.asarray(c.frame).reshape(3, 3)
            on_g2 = frame.T @ buf[:3]  # the force geom1 exerts on geom2, world axes
            on_tool = on_g2 if g2 == self.tool_geom else -on_g2
            f -= on_tool
        return f

    def penetration(self) -> float:
        """How far the tool sphere is inside the table, m (0 when not touching)."""
        gap = float(self.normal @ (self.tool_position() - self.point)) - self.radius
        return max(0.0, -gap)


def table_model(urdf_path: str, robot, q0: Sequence[float], *, stiffness: float = 10_000.0,
                damping: float = 100.0, gap: float = 0.01, radius: float = 0.01,
                timestep: float = 1e-4, impedance: float = DEFAULT_IMPEDANCE,
                normal: Sequence[float] = (0.0, 0.0, 1.0)) -> TableModel:
    """The URDF in MuJoCo with a tool sphere and a table plane below it.

    - ``robot``: the ``ucm.Robot`` of the same URDF; its chain's joints are kept, every other
      joint is removed (the bodies become rigidly attached, as ucm's dynamics treats them),
      and listed in ``dropped``.
    - A sphere of ``radius`` m (massless: inertias come from the URDF only) centred on the
      tool point (the tip link plus ``robot.tool_offset``), colliding only with the table.
    - The table: a plane with outward ``normal`` (world axes, default +z: a table) whose
      surface is ``gap`` m (default 1 cm) from the sphere at ``q0``.
    - Contact: frictionless (condim 1), solref/solimp from ``stiffness`` N/m (default 10 000)
      and ``damping`` N·s/m (default 100) by :func:`contact_solref` at ``q0``.
    - ``timestep`` s (default 1e-4: ten MuJoCo steps per 1 kHz control period), gravity
      −9.81 m/s² along world z, semi-implicit Euler.
    """
    with open(urdf_path, encoding="utf-8") as fh:
        text, dropped = urdf_for_mujoco(fh.read(), os.path.dirname(os.path.abspath(urdf_path)))
    spec = mujoco.MjSpec.from_string(text)
    spec.compiler.fusestatic = True  # massless frames (tool0) join their moving parent
    spec.compiler.discardvisual = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -9.81]
    chain = set(robot.joint_names)
    for j in list(spec.joints):
        if j.name not in chain:
            dropped.append(f"joint '{j.name}' (not on the chain {robot.base} -> {robot.tip}): locked")
            spec.delete(j)
    for g in spec.geoms:  # the URDF's own collision shapes touch nothing
        g.contype = 0
        g.conaffinity = 0
    tip = spec.body(robot.tip)
    if tip is None:
        raise ValueError(f"{urdf_path}: MuJoCo has no body '{robot.tip}'")
    off = [float(v) for v in robot.tool_offset]
    sphere = tip.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], pos=off,
                          contype=1, conaffinity=0, condim=1, name="ucm_tool")
    site = tip.add_site(pos=off, name="ucm_tool_site")
    plane = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.01],
                                    pos=[0, 0, -10.0], contype=0, conaffinity=1, condim=1,
                                    name="ucm_table")
    del site
    model = spec.compile()
    data = mujoco.MjData(model)
    qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in robot.joint_names])
    dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in robot.joint_names])
    tool_geom = model.geom("ucm_tool").id
    tool_site = model.site("ucm_tool_site").id
    table_geom = model.geom("ucm_table").id
    data.qpos[qpos] = q0
    mujoco.mj_forward(model, data)
    p = data.site_xpos[tool_site].copy()
    nrm = np.asarray(normal, dtype=float)
    nrm = nrm / np.linalg.norm(nrm)
    point = p - (radius + gap) * nrm
    # Inverse effective mass along the normal at the tool, MuJoCo's own M(q0).
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, tool_site)
    jn = nrm @ jacp
    minv_jn = np.zeros(model.nv)
    mujoco.mj_solveM(model, data, minv_jn.reshape(1, -1), jn.reshape(1, -1))
    inv_mass = float(jn @ minv_jn)
    inv_mass_approx = float(model.body_invweight0[model.site_bodyid[tool_site], 0])
    solref, solimp = contact_solref(stiffness, damping, inv_mass, inv_mass_approx, impedance)
    # World geoms' frames are fixed at compile time: place the table in the spec, recompile.
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, nrm)
    plane.pos = point
    plane.quat = quat
    for g in (sphere, plane):
        g.solref = solref
        g.solimp = solimp
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[qpos] = q0
    mujoco.mj_forward(model, data)
    return TableModel(model=model, data=data, qpos=qpos, dof=dof, tool_geom=tool_geom,
                      tool_site=tool_site, table_geom=table_geom, point=point, normal=nrm,
                      radius=radius,
                      stiffness=stiffness, damping=damping, inv_mass=inv_mass,
                      inv_mass_approx=inv_mass_approx, solref=solref,
                      solimp=solimp, dropped=dropped)


def run_task(tm: TableModel, robot, ctrl, reference, duration: float, q0: Sequence[float],
             name: str = "table", table_metrics: bool = True) -> dict:
    """Runs ``ctrl`` (a ``ucm.Controller``) in MuJoCo at its period ``ctrl.dt``.

    ``reference(t, x0)`` returns the dict of :func:`ucm.table_reference` (``x``, ``xd``,
    ``xdd``, ``f_pos``, ``f_neg``, ``position``) for the start task coordinates ``x0``.

    Each period, as ``ucm simulate``'s loop (``ucm_robots::sim::run_loop``) does: the state
    at ``t`` (exact ``qpos``, ``qvel``; the tool point, MuJoCo's contact force
    :meth:`TableModel.contact_force` and the contact flag at ``t``), the reference at ``t``, one
    ``step`` (fed the contact force with force_source "sensor", nothing with "rfob"), the row
    recorded, then the torque held over ``ctrl.dt / timestep`` MuJoCo steps
    (``qfrc_applied``).

    Returns ``scenario``, ``controller``, ``force_source``, ``time`` and ``columns`` in the
    vocabulary of ``ucm simulate``'s records (``ucm_robots::record::columns``: ``x, y, z``,
    ``x_ref, ...``, ``fx, fy, fz`` the force the robot exerts on the table, per force axis
    ``fx_used``, ``fx_ref_pos``, ``fx_ref_neg``, ``mode_x`` and with the sensor ``fx_meas``,
    ``tau1, q1, qd1, ...``, ``contact``, ``depth``, ``fault``), ``diverged`` (a joint
    position or speed beyond 1e3, or not finite: the run stops there), and ``metrics``:
    :func:`ucm.metrics` on those columns, the Rust metrics of ``ucm simulate table``.
    """
    from . import metrics as ucm_metrics

    m, d = tm.model, tm.data
    dt = ctrl.dt
    sub = max(1, int(round(dt / m.opt.timestep)))
    tm.set_state(q0)
    x0 = robot.task_coordinates(q0, ctrl.task)
    steps = int(round(duration / dt))
    n = robot.dof
    nf = 3  # force axes: x, y, z (the first three task axes of both tasks)
    sensor = ctrl.force_source == "sensor"
    names = []
    for a in "xyz":
        names += [a, f"{a}_ref", f"f{a}"]
    for a in "xyz"[:nf]:
        names += [f"f{a}_used", f"f{a}_ref_pos", f"f{a}_ref_neg", f"mode_{a}"]
        if sensor:
            names.append(f"f{a}_meas")
    for i in range(n):
        names += [f"tau{i + 1}", f"q{i + 1}", f"qd{i + 1}"]
    names += ["contact", "depth", "fault"]
    cols = {k: np.zeros(steps) for k in names}
    time = np.arange(steps) * dt
    force = np.zeros(ctrl.task_axes)
    tau = np.zeros(n)
    mode_value = {"position": 0.0, "force+": 1.0, "force-": -1.0}

    def touching() -> bool:
        return any(tm.tool_geom in (d.contact[i].geom[0], d.contact[i].geom[1])
                   for i in range(d.ncon))

    diverged = False
    kept = steps
    for k in range(steps):
        t = k * dt
        q = d.qpos[tm.qpos]
        qd = d.qvel[tm.dof]
        p = tm.tool_position()
        f_world = tm.contact_force()
        r = reference(t, x0)
        if sensor:
            force[:3] = f_world
        ctrl.step(q, qd, r["x"], r["xd"], r["xdd"], r["f_pos"], r["f_neg"],
                  force if sensor else None, out=tau)
        mode = ctrl.mode
        used = ctrl.force
        row = {"contact": 1.0 if touching() else 0.0, "depth": tm.penetration(),
               "fault": 0.0 if ctrl.fault is None else 1.0}
        for j, a in enumerate("xyz"):
            row[a] = p[j]
            row[f"{a}_ref"] = r["position"][j]
            row[f"f{a}"] = f_world[j]
        for j, a in enumerate("xyz"[:nf]):
            row[f"f{a}_used"] = used[j]
            row[f"f{a}_ref_pos"] = r["f_pos"][j]
            row[f"f{a}_ref_neg"] = r["f_neg"][j]
            row[f"mode_{a}"] = mode_value[mode[j]]
            if sensor:
                row[f"f{a}_meas"] = force[j]
        for i in range(n):
            row[f"tau{i + 1}"] = tau[i]
            row[f"q{i + 1}"] = q[i]
            row[f"qd{i + 1}"] = qd[i]
        for key, v in row.items():
            cols[key][k] = v
        d.qfrc_applied[tm.dof] = tau
        for _ in range(sub):
            mujoco.mj_step(m, d)
        qn, qdn = d.qpos[tm.qpos], d.qvel[tm.dof]
        if not (np.all(np.isfinite(qn)) and np.all(np.isfinite(qdn))
                and np.max(np.abs(qn)) <= 1e3 and np.max(np.abs(qdn)) <= 1e3):
            diverged = True
            kept = k + 1
            break
    cols = {key: v[:kept] for key, v in cols.items()}
    time = time[:kept]
    metrics = ucm_metrics(time, cols, diverged=diverged, table=table_metrics)
    return {"scenario": name, "controller": "umc", "force_source": ctrl.force_source,
            "time": time, "columns": cols, "diverged": diverged, "metrics": metrics}
