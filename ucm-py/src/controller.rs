//! `ucm.Controller`: the universal motion controller on a robot's task.

use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ucm_core::{AxisMode, ForceSource, TickInput, TickOutput, Umc, UmcParams, UmcState};
use ucm_kinematics::{Axis, ChainDynamics, ModelInertia, ModelTorque, Pose6, Position3, for_chain};
use ucm_robots::table::default_q0 as default_q0_of;

use crate::args::{Inf, f64_array, read_broadcast, read_into, read_scalar, write_f64_vector};
use crate::robot::Robot;

/// Default bandwidth of the reaction force observer, rad/s (gain × period = 2 at 1 kHz;
/// measured with it: `docs/python.md`, "RFOB", and `ucm-py/tests/test_controller.py`).
pub const DEFAULT_RFOB_BANDWIDTH: f64 = 2000.0;
/// Default fraction `β` of `A_n q̈` the reaction force observer removes
/// (`UmcParams::rfob_inertia_fraction`): 1, the exact RFOB, because the controller's nominal
/// model is the URDF's own `A_n(q)`. ucm_core's default 0.8 (issue 12, a guard against an
/// over-estimated inertia) feeds `(1 − β) A_n q̈` back as contact force; measured with the
/// derived gains (`docs/python.md`, "RFOB"; `examples/rfob_beta.py`), that loop breaks on the
/// Panda in MuJoCo at β = 0.8 (force error 8.5, peak 171 × the reference at 2000 rad/s),
/// and with the rule's earlier, higher gains also at β = 0.9 and on the point mass of
/// `tests/test_controller.py`, while β = 1 holds the Panda's force error to 1.0e-3.
pub const DEFAULT_RFOB_INERTIA_FRACTION: f64 = 1.0;
/// Default `F⁺_ref` on linear task axes, N (`F⁻_ref` is its negative).
pub const DEFAULT_FORCE: f64 = 10.0;
/// Default `F⁺_ref` on angular task axes, N·m.
pub const DEFAULT_TORQUE: f64 = 5.0;

/// The task axes of the two tasks, in the order of the task coordinates.
const POSITION_AXES: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
/// The six axes of the pose task.
const POSE_AXES: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

/// The controller's default gains for a chain, **derived as `ucm simulate table` derives
/// them**: the URDF gain rule `ucm_kinematics::for_chain` (ucm-kinematics/src/gains.rs: the
/// bandwidths from the control rate, the torque limits from the URDF's effort limits, `K`
/// capped by the task-space inertia at `q0`, `ρ D_en = 1`), the function
/// `ucm-cli/src/table.rs` calls, on the task's axes (x, y, z; or all six for "pose") at `q0`.
/// `q0` is the given one or, as the CLI does without `--q0`,
/// `ucm_robots::table::default_q0` (IK to a point in front of the base).
///
/// Returns the gains and the rule's warnings (missing effort limits, capped gains), or the
/// `ValueError` of a rule that refuses (a task singular at `q0`, a pose task on fewer than 6
/// joints).
pub fn derived_params(
    robot: &Robot,
    axes: &[Axis],
    q0: Option<&[f64]>,
    dt: f64,
) -> PyResult<(UmcParams, Vec<String>)> {
    let default_q0;
    let q0 = match q0 {
        Some(q) => q,
        None => {
            default_q0 = default_q0_of(&robot.chain).map_err(|e| {
                PyValueError::new_err(format!(
                    "gain rule: no q0 given and the default q0 (IK) failed: {e}; give q0"
                ))
            })?;
            &default_q0
        }
    };
    let g = for_chain(robot.dynamics()?, &robot.chain, q0, dt, axes)
        .map_err(|e| PyValueError::new_err(format!("gain rule at q0: {e}")))?;
    Ok((g.params, g.warnings.iter().map(|w| w.to_string()).collect()))
}

type Model = (ModelInertia, ModelTorque);

type PositionUmc = Umc<Position3, ModelInertia, ModelTorque>;
type PoseUmc = Umc<Pose6, ModelInertia, ModelTorque>;

/// The two task kinds, as concrete types (no trait objects in the tick): the immutable
/// controller and the state it advances.
#[allow(clippy::large_enum_variant)]
enum Inner {
    Position(PositionUmc, UmcState<Position3, ModelInertia, ModelTorque>),
    Pose(PoseUmc, UmcState<Pose6, ModelInertia, ModelTorque>),
}

impl Inner {
    fn step(
        &mut self,
        input: &TickInput<'_>,
        out: &mut TickOutput,
    ) -> Result<(), ucm_core::TickError> {
        match self {
            Self::Position(u, st) => u.step(st, input, out),
            Self::Pose(u, st) => u.step(st, input, out),
        }
    }
    fn reset(&mut self) {
        match self {
            Self::Position(_, st) => st.reset(),
            Self::Pose(_, st) => st.reset(),
        }
    }
    fn params(&self) -> &UmcParams {
        match self {
            Self::Position(u, _) => u.params(),
            Self::Pose(u, _) => u.params(),
        }
    }
    fn new_output(&self) -> TickOutput {
        match self {
            Self::Position(u, _) => u.new_output(),
            Self::Pose(u, _) => u.new_output(),
        }
    }
}

/// Where the contact force comes from.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Source {
    Sensor,
    Rfob,
}

/// The universal motion controller (paper (3)-(29)) on a robot's task.
///
/// Build once (all buffers are allocated here), then call `step` every control period.
#[pyclass(module = "ucm", name = "Controller")]
pub struct Controller {
    inner: Inner,
    out: TickOutput,
    source: Source,
    task: &'static str,
    n: usize,
    m: usize,
    coords: usize,
    dt: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    x_ref: Vec<f64>,
    xd_ref: Vec<f64>,
    xdd_ref: Vec<f64>,
    f_pos: Vec<f64>,
    f_neg: Vec<f64>,
    force: Vec<f64>,
    default_f_pos: Vec<f64>,
    default_f_neg: Vec<f64>,
    fault: Option<String>,
    gain_warnings: Vec<String>,
}

/// Names accepted as keyword overrides, for the error message.
const OVERRIDES: &str = "c, k, rho, d_en, dob_bandwidth, sigma_bandwidth, rfob_bandwidth, \
    rfob_inertia_fraction, \
    torque_limit, torque_rate_limit, saturated_speed_limit, governor_bandwidth, \
    soft_start_speed, soft_start_bandwidth, null_space_stiffness, null_space_damping, \
    singularity_damping, safe_damping, f_pos, f_neg";

fn models(robot: &Robot) -> PyResult<Model> {
    let d: &ChainDynamics = robot.dynamics()?;
    Ok((ModelInertia(d.clone()), ModelTorque::new(d.clone())))
}

#[pymethods]
impl Controller {
    /// `Controller(robot, task="position", dt=1e-3, q0=None, force_source="sensor",
    /// **overrides)`.
    ///
    /// - `task`: "position" (tool position, 3 axes: x, y, z) or "pose" (position and
    ///   orientation, 6 axes; `x_ref` is x, y, z, then a unit quaternion x, y, z, w).
    /// - `dt`: control period, s (default 1e-3, 1 kHz).
    /// - `q0`: the configuration the default gains are derived at and the posture of the
    ///   null-space task, rad (default: the gains at `ucm simulate table`'s default q0, the
    ///   posture q at the first step).
    /// - `force_source`: "sensor" (pass `force` to every `step`) or "rfob" (the controller's
    ///   reaction force observer; `force` must be None).
    /// - `overrides`: any of the gains (a number, broadcast, or one value per axis/joint):
    ///   `c` 1/s, `k` 1/s, `rho` (m/s)/N, `d_en` N·s/m, `dob_bandwidth` rad/s,
    ///   `sigma_bandwidth` rad/s, `rfob_bandwidth` rad/s (default 2000),
    ///   `rfob_inertia_fraction` (β in (0, 1], default 1: the URDF model is exact; lower it
    ///   only for an over-estimated inertia, see `DEFAULT_RFOB_INERTIA_FRACTION`),
    ///   `torque_limit` N·m,
    ///   `torque_rate_limit` N·m/s, `saturated_speed_limit` m/s, `governor_bandwidth` rad/s,
    ///   `soft_start_speed` m/s, `soft_start_bandwidth` rad/s, `null_space_stiffness` 1/s²,
    ///   `null_space_damping` 1/s, `singularity_damping`, `safe_damping` 1/s; and the default
    ///   force references of `step`: `f_pos` N (> 0, default 10 N, 5 N·m on angular axes),
    ///   `f_neg` N (< 0, default −f_pos).
    ///
    /// Defaults: `derived_params`, the gains `ucm simulate table` derives
    /// (`ucm_kinematics::for_chain` at `q0`); the overrides are applied on top and the result
    /// validated (`ValueError("controller parameters: ...")`).
    #[new]
    #[pyo3(signature = (robot, task="position", dt=1e-3, q0=None, force_source="sensor", **overrides))]
    fn new(
        robot: PyRef<'_, Robot>,
        task: &str,
        dt: f64,
        q0: Option<&Bound<'_, PyAny>>,
        force_source: &str,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let n = robot.chain.dof();
        let (task, m, coords, axes): (_, _, _, &[Axis]) = match task {
            "position" => ("position", 3, 3, &POSITION_AXES),
            "pose" => ("pose", 6, 7, &POSE_AXES),
            other => {
                return Err(PyValueError::new_err(format!(
                    "task must be \"position\" or \"pose\", got {other:?}"
                )));
            }
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt must be a positive finite period in s, got {dt}"
            )));
        }
        let source = match force_source {
            "sensor" => Source::Sensor,
            "rfob" => Source::Rfob,
            other => {
                return Err(PyValueError::new_err(format!(
                    "force_source must be \"sensor\" or \"rfob\", got {other:?}"
                )));
            }
        };
        let posture = match q0 {
            Some(q0) => {
                let mut v = vec![0.0; n];
                read_into("q0", q0, &mut v)?;
                Some(v)
            }
            None => None,
        };
        let (mut p, gain_warnings) = derived_params(&robot, axes, posture.as_deref(), dt)?;
        p.rfob_inertia_fraction = DEFAULT_RFOB_INERTIA_FRACTION;
        p.null_space.posture = posture;
        let mut rfob_bandwidth = DEFAULT_RFOB_BANDWIDTH;
        let lin = m.min(3);
        let mut f_pos: Vec<f64> = (0..m)
            .map(|i| {
                if i < lin {
                    DEFAULT_FORCE
                } else {
                    DEFAULT_TORQUE
                }
            })
            .collect();
        let mut f_neg: Option<Vec<f64>> = None;
        if let Some(kw) = overrides {
            for (key, value) in kw.iter() {
                let key: String = key.extract()?;
                let v = &value;
                let k = key.as_str();
                match k {
                    "c" => p.c = read_broadcast(k, v, m, Inf::Allowed)?,
                    "k" => p.k = read_broadcast(k, v, m, Inf::Allowed)?,
                    "rho" => p.rho = read_broadcast(k, v, m, Inf::Allowed)?,
                    "d_en" => p.d_en = read_broadcast(k, v, m, Inf::Allowed)?,
                    "dob_bandwidth" => p.dob_bandwidth = read_broadcast(k, v, n, Inf::Allowed)?,
                    "sigma_bandwidth" => p.sigma_bandwidth = read_broadcast(k, v, m, Inf::Allowed)?,
                    "rfob_bandwidth" => rfob_bandwidth = read_scalar(k, v, Inf::Allowed)?,
                    "rfob_inertia_fraction" => {
                        p.rfob_inertia_fraction = read_scalar(k, v, Inf::Refused)?
                    }
                    "torque_limit" => p.torque_limit = read_broadcast(k, v, n, Inf::Allowed)?,
                    "torque_rate_limit" => {
                        p.torque_rate_limit = read_broadcast(k, v, n, Inf::Allowed)?
                    }
                    "saturated_speed_limit" => {
                        p.anti_windup.saturated_speed_limit = read_broadcast(k, v, m, Inf::Allowed)?
                    }
                    "governor_bandwidth" => {
                        p.anti_windup.governor_bandwidth = read_scalar(k, v, Inf::Allowed)?
                    }
                    "soft_start_speed" => {
                        p.soft_start_speed = read_broadcast(k, v, m, Inf::Allowed)?
                    }
                    "soft_start_bandwidth" => {
                        p.soft_start_bandwidth = read_scalar(k, v, Inf::Allowed)?
                    }
                    "null_space_stiffness" => {
                        p.null_space.stiffness = read_scalar(k, v, Inf::Allowed)?
                    }
                    "null_space_damping" => p.null_space.damping = read_scalar(k, v, Inf::Allowed)?,
                    "singularity_damping" => {
                        p.singularity_damping = read_scalar(k, v, Inf::Allowed)?
                    }
                    "safe_damping" => p.safe_damping = read_scalar(k, v, Inf::Allowed)?,
                    "f_pos" => f_pos = read_broadcast(k, v, m, Inf::Allowed)?,
                    "f_neg" => f_neg = Some(read_broadcast(k, v, m, Inf::Allowed)?),
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "Controller() got an unexpected keyword argument '{k}' (gains: {OVERRIDES})"
                        )));
                    }
                }
            }
        }
        let f_neg = f_neg.unwrap_or_else(|| f_pos.iter().map(|f| -f).collect());
        check_forces(&f_pos, &f_neg)?;
        p.force_source = match source {
            Source::Sensor => ForceSource::Measured,
            Source::Rfob => ForceSource::ReactionObserver {
                bandwidth: rfob_bandwidth,
            },
        };
        let (inertia, torque) = models(&robot)?;
        let chain = robot.chain.clone();
        let perr =
            |e: ucm_core::ParamError| PyValueError::new_err(format!("controller parameters: {e}"));
        let inner = match task {
            "position" => {
                let u = Umc::with_model(Position3::new(chain), inertia, torque, p).map_err(perr)?;
                let st = u.new_state();
                Inner::Position(u, st)
            }
            _ => {
                let u = Umc::with_model(Pose6::new(chain), inertia, torque, p).map_err(perr)?;
                let st = u.new_state();
                Inner::Pose(u, st)
            }
        };
        let out = inner.new_output();
        Ok(Self {
            inner,
            out,
            source,
            task,
            n,
            m,
            coords,
            dt,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            x_ref: vec![0.0; coords],
            xd_ref: vec![0.0; m],
            xdd_ref: vec![0.0; m],
            f_pos: f_pos.clone(),
            f_neg: f_neg.clone(),
            force: vec![0.0; m],
            default_f_pos: f_pos,
            default_f_neg: f_neg,
            fault: None,
            gain_warnings,
        })
    }

    /// One control period: the joint torque command T of (4), N·m (N), numpy (n,).
    ///
    /// - `q` rad (m), `qd` rad/s (m/s): joint state, length n.
    /// - `x_ref`: task reference (3 for "position", 7 for "pose"), m (and quaternion x, y, z, w).
    /// - `xd_ref`, `xdd_ref`: reference velocity m/s (rad/s) and acceleration m/s² (rad/s²),
    ///   length m (3 or 6); default zeros.
    /// - `f_pos` (> 0), `f_neg` (< 0): F⁺_ref and F⁻_ref per task axis, N (N·m); default the
    ///   controller's.
    /// - `force`: the contact force the robot exerts, per task axis, N (N·m) (positive when it
    ///   presses in the positive direction); required with force_source "sensor", must be None
    ///   with "rfob".
    ///
    /// - `out`: optional writeable float64 array of n values; the torque is written into it
    ///   and it is returned (no new array per call).
    ///
    /// Raises `ValueError` naming the argument on a wrong length or a non-finite value. If the
    /// controller itself faults (it never should on valid input), the returned torque is its
    /// finite safe torque and `fault` says why.
    #[pyo3(signature = (q, qd, x_ref, xd_ref=None, xdd_ref=None, f_pos=None, f_neg=None, force=None, out=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        x_ref: &Bound<'py, PyAny>,
        xd_ref: Option<&Bound<'py, PyAny>>,
        xdd_ref: Option<&Bound<'py, PyAny>>,
        f_pos: Option<&Bound<'py, PyAny>>,
        f_neg: Option<&Bound<'py, PyAny>>,
        force: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // Check `out` before the tick, so that a bad `out` leaves the controller's state as
        // it was.
        if let Some(o) = out {
            check_out(o, self.n)?;
        }
        read_into("q", q, &mut self.q)?;
        read_into("qd", qd, &mut self.qd)?;
        read_into("x_ref", x_ref, &mut self.x_ref)?;
        opt_into("xd_ref", xd_ref, &mut self.xd_ref, None)?;
        opt_into("xdd_ref", xdd_ref, &mut self.xdd_ref, None)?;
        opt_into("f_pos", f_pos, &mut self.f_pos, Some(&self.default_f_pos))?;
        opt_into("f_neg", f_neg, &mut self.f_neg, Some(&self.default_f_neg))?;
        if f_pos.is_some() || f_neg.is_some() {
            check_forces(&self.f_pos, &self.f_neg)?;
        }
        match (self.source, force) {
            (Source::Sensor, Some(f)) => read_into("force", f, &mut self.force)?,
            (Source::Sensor, None) => {
                return Err(PyValueError::new_err(
                    "force is required with force_source=\"sensor\" (the measured contact force per task axis, N)",
                ));
            }
            (Source::Rfob, Some(_)) => {
                return Err(PyValueError::new_err(
                    "force must be None with force_source=\"rfob\" (the controller estimates it)",
                ));
            }
            (Source::Rfob, None) => {}
        }
        let input = TickInput {
            q: &self.q,
            qd: &self.qd,
            x_ref: &self.x_ref,
            xd_ref: &self.xd_ref,
            xdd_ref: &self.xdd_ref,
            f_pos: &self.f_pos,
            f_neg: &self.f_neg,
            force: match self.source {
                Source::Sensor => Some(&self.force),
                Source::Rfob => None,
            },
            dt: self.dt,
        };
        self.fault = self
            .inner
            .step(&input, &mut self.out)
            .err()
            .map(|e| e.to_string());
        match out {
            Some(o) => {
                if !write_f64_vector(o, &self.out.torque) {
                    check_out(o, self.n)?; // unreachable after the check above; says why
                }
                Ok(o.clone())
            }
            None => Ok(PyArray1::from_slice(py, &self.out.torque).into_any()),
        }
    }

    /// For the benchmark (`bench/step_bench.py`): runs the controller's Rust tick `count`
    /// times on the inputs of the last `step` (held in the controller's buffers), with no
    /// Python argument handling, so that the bindings' own cost per call is the difference.
    /// Returns the number of ticks that faulted (0 on valid input).
    fn _repeat_last_step(&mut self, count: usize) -> usize {
        let input = TickInput {
            q: &self.q,
            qd: &self.qd,
            x_ref: &self.x_ref,
            xd_ref: &self.xd_ref,
            xdd_ref: &self.xdd_ref,
            f_pos: &self.f_pos,
            f_neg: &self.f_neg,
            force: match self.source {
                Source::Sensor => Some(&self.force),
                Source::Rfob => None,
            },
            dt: self.dt,
        };
        (0..count)
            .filter(|_| self.inner.step(&input, &mut self.out).is_err())
            .count()
    }

    /// Forgets the observers' state; the next `step` starts like the first one.
    fn reset(&mut self) {
        self.inner.reset();
        self.fault = None;
    }

    /// Per task axis, the branch of (27) the last step took: "position", "force+" (pressing
    /// in the positive direction, regulating F⁺_ref) or "force-".
    #[getter]
    fn mode(&self) -> Vec<&'static str> {
        self.out
            .mode
            .iter()
            .map(|m| match m {
                AxisMode::Position => "position",
                AxisMode::ForcePositive => "force+",
                AxisMode::ForceNegative => "force-",
            })
            .collect()
    }

    /// The contact force the last step used in (28), measured or estimated by the RFOB, per
    /// task axis, N (N·m), numpy (m,).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.out.force)
    }

    /// What the gain rule (`ucm_kinematics::for_chain`) reported when the default gains were
    /// derived: joints without an effort limit, `K` lowered by the effort limits (the
    /// warnings `ucm simulate table` prints).
    #[getter]
    fn gain_warnings(&self) -> Vec<String> {
        self.gain_warnings.clone()
    }

    /// Why the last step fell back to the safe torque, or None.
    #[getter]
    fn fault(&self) -> Option<String> {
        self.fault.clone()
    }

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.n
    }

    /// Number of task axes m (3 or 6).
    #[getter]
    fn task_axes(&self) -> usize {
        self.m
    }

    /// Length of `x_ref` (3 or 7).
    #[getter]
    fn task_coords(&self) -> usize {
        self.coords
    }

    /// "position" or "pose".
    #[getter]
    fn task(&self) -> &'static str {
        self.task
    }

    /// "sensor" or "rfob".
    #[getter]
    fn force_source(&self) -> &'static str {
        match self.source {
            Source::Sensor => "sensor",
            Source::Rfob => "rfob",
        }
    }

    /// Control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The gains in use, dict (units as in the constructor's overrides).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.params();
        let d = PyDict::new(py);
        d.set_item("dt", p.dt)?;
        d.set_item("c", p.c.clone())?;
        d.set_item("k", p.k.clone())?;
        d.set_item("rho", p.rho.clone())?;
        d.set_item("d_en", p.d_en.clone())?;
        d.set_item("dob_bandwidth", p.dob_bandwidth.clone())?;
        d.set_item("sigma_bandwidth", p.sigma_bandwidth.clone())?;
        if let ForceSource::ReactionObserver { bandwidth } = p.force_source {
            d.set_item("rfob_bandwidth", bandwidth)?;
            d.set_item("rfob_inertia_fraction", p.rfob_inertia_fraction)?;
        }
        d.set_item("torque_limit", p.torque_limit.clone())?;
        d.set_item("torque_rate_limit", p.torque_rate_limit.clone())?;
        d.set_item(
            "saturated_speed_limit",
            p.anti_windup.saturated_speed_limit.clone(),
        )?;
        d.set_item("governor_bandwidth", p.anti_windup.governor_bandwidth)?;
        d.set_item("soft_start_speed", p.soft_start_speed.clone())?;
        d.set_item("soft_start_bandwidth", p.soft_start_bandwidth)?;
        d.set_item("null_space_stiffness", p.null_space.stiffness)?;
        d.set_item("null_space_damping", p.null_space.damping)?;
        d.set_item("singularity_damping", p.singularity_damping)?;
        d.set_item("safe_damping", p.safe_damping)?;
        d.set_item("f_pos", self.default_f_pos.clone())?;
        d.set_item("f_neg", self.default_f_neg.clone())?;
        Ok(d)
    }

    /// The last step's diagnostics, dict of numpy arrays: `x` (task coordinates), `e`
    /// (task error of (26)), `xd`, `s`, `eta` (27), `sigma_x` (28), `sigma_q` (29), `alpha`
    /// (15), `t_dis_hat` (3), `qdd_des` (22), `torque`, `force`; and the flags
    /// `torque_saturated`, `speed_limited`.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.out;
        let d = PyDict::new(py);
        for (k, v) in [
            ("x", &o.x),
            ("e", &o.e),
            ("xd", &o.xd),
            ("s", &o.s),
            ("eta", &o.eta),
            ("sigma_x", &o.sigma_x),
            ("sigma_q", &o.sigma_q),
            ("alpha", &o.alpha),
            ("t_dis_hat", &o.t_dis_hat),
            ("qdd_des", &o.qdd_des),
            ("torque", &o.torque),
            ("force", &o.force),
        ] {
            d.set_item(k, PyArray1::from_slice(py, v))?;
        }
        d.set_item("torque_saturated", o.torque_saturated)?;
        d.set_item("speed_limited", o.speed_limited)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(task={:?}, dof={}, dt={}, force_source={:?})",
            self.task,
            self.n,
            self.dt,
            self.force_source()
        )
    }
}

/// `Ok` if `out` is a writeable, contiguous 1-D float64 numpy array of `n` values, else the
/// `TypeError` / `ValueError` saying what it is not.
fn check_out(out: &Bound<'_, PyAny>, n: usize) -> PyResult<()> {
    use numpy::PyUntypedArrayMethods;
    if f64_array(out, true).is_some_and(|(_, len)| len == n) {
        return Ok(());
    }
    let a = out.cast::<PyArray1<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "out must be a 1-D float64 numpy array of {n} values (e.g. numpy.zeros({n}))"
        ))
    })?;
    if a.len() != n {
        return Err(PyValueError::new_err(format!(
            "out has {} values, expected {n}",
            a.len()
        )));
    }
    Err(PyValueError::new_err(
        "out must be a writeable, contiguous array",
    ))
}

fn opt_into(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    buf: &mut [f64],
    default: Option<&[f64]>,
) -> PyResult<()> {
    match (obj, default) {
        (Some(o), _) => read_into(name, o, buf),
        (None, Some(d)) => {
            buf.copy_from_slice(d);
            Ok(())
        }
        (None, None) => {
            buf.fill(0.0);
            Ok(())
        }
    }
}

fn check_forces(f_pos: &[f64], f_neg: &[f64]) -> PyResult<()> {
    if let Some(i) = f_pos.iter().position(|f| *f <= 0.0) {
        return Err(PyValueError::new_err(format!(
            "f_pos[{i}] must be > 0 N, got {}",
            f_pos[i]
        )));
    }
    if let Some(i) = f_neg.iter().position(|f| *f >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "f_neg[{i}] must be < 0 N, got {}",
            f_neg[i]
        )));
    }
    Ok(())
}
