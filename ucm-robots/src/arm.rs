//! URDF arms in simulation: the planar 2-link arm, the Franka Panda and the UR5, each with an
//! example task, controlled by the same `ucm_core::Umc` as the pantograph.
//!
//! Plant ([`ArmPlant`]): the rigid-body dynamics of the URDF (`ucm_kinematics::ChainDynamics`:
//! RNEA + CRBA from the URDF inertials, gravity −9.81 m/s² along base z, the URDF
//! `<dynamics>` friction), integrated by RK4 substeps in the same loop as the pantograph
//! ([`crate::sim::run_loop`]); the contact force at the tool point enters through `J_vᵀ`. Sensors: joint encoders (quantised), a filtered-difference velocity
//! estimate, and a 6-axis F/T sensor model at the tool ([`crate::sensors::ForceSensor`]).
//!
//! The controller: a `Umc` on a URDF task ([`ucm_kinematics::Axes`] for the planar arm,
//! [`ucm_kinematics::Pose6`] for the 6- and 7-axis arms), the nominal inertia `A_n(q)` from
//! the same URDF (CRBA every tick), gravity and Coriolis from the URDF as its torque model
//! (which seeds the DOB), and the null-space posture task on the redundant Panda.

use std::sync::Arc;

use ucm_core::nalgebra::DMatrix;
use ucm_core::{
    ForceSource, Kinematics, NominalInertia, SafetyLimits, Umc, UmcParams, VelocitySource,
};
use ucm_kinematics::{
    Axes, Axis, ChainDynamics, ChainGains, ChainIkError, DynamicsData, Frame, GainError,
    ModelInertia, ModelTorque, Pose6, Position3, SerialChain, TaskScratch, UrdfModel, for_chain,
};

use crate::environment::{ContactParams, Obstacle, Shape};
use crate::record::RunRecord;
use crate::sensors::{Encoder, ForceSensor, ForceSensorParams, JointSensors};
use crate::sim::{
    Bounds, ForceFeed, Guarded, LoopConfig, LoopSensors, Plant, PlantFault, RefSample,
    ReferenceSource, Sensed, StepInfo, Supervision, TaskController, default_safety_limits,
    run_loop,
};

/// The planar 2-link arm shipped in `ucm-robots/models/planar2.urdf`.
pub const PLANAR2_URDF: &str = include_str!("../models/planar2.urdf");
/// The Franka Panda shipped in `ucm-robots/models/panda.urdf`.
pub const PANDA_URDF: &str = include_str!("../models/panda.urdf");
/// The UR5 shipped in `ucm-robots/models/ur5.urdf`.
pub const UR5_URDF: &str = include_str!("../models/ur5.urdf");

/// Errors of an arm run, and of building an [`ArmScenario`] ([`ArmScenarioBuilder::build`]).
/// Each names what was wrong and where: the field the user set, the joint, the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArmError {
    /// The URDF or chain was rejected.
    #[error("robot model: {0}")]
    Model(#[from] ucm_kinematics::ModelError),
    /// The controller parameters were rejected.
    #[error("controller parameters: {0}")]
    Params(#[from] ucm_core::ParamError),
    /// A run option (or the scenario's duration, period or `q0`) is out of range
    /// ([`ArmOptions::validate`]).
    #[error("{0}")]
    RunOption(#[from] crate::validate::ArmOptionError),
    /// A vector has the wrong length for the robot.
    #[error("`{what}` has {got} entries, the robot {expected} joints")]
    Length {
        /// Which vector.
        what: &'static str,
        /// Joints of the robot.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// The task kinematics cannot be evaluated at the scenario's initial configuration.
    #[error("the task kinematics failed at the initial configuration q0")]
    Kinematics,
    /// An option is out of range.
    #[error("option `{field}` out of range")]
    Option {
        /// The option.
        field: &'static str,
    },
    /// The URDF file could not be read.
    #[error("cannot read the URDF '{path}': {message}")]
    Io {
        /// The path given.
        path: std::path::PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// A value set on the builder (or a scenario field) is out of range.
    #[error("`{field}` = {value}: {expected}")]
    Field {
        /// The builder method / scenario field (`press`, `table_below`, `duration`, ...).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// `q0[index]` is outside the joint's limits.
    #[error("`q0[{index}]` = {value} is outside the limits [{lower}, {upper}] of joint '{joint}'")]
    JointLimit {
        /// Index into `q0`.
        index: usize,
        /// The joint's name.
        joint: String,
        /// The value given, rad (m).
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The URDF gain rule refused ([`ucm_kinematics::for_chain`]).
    #[error("gain rule: {0}")]
    Gains(#[from] GainError),
    /// No `q0` was given and the default (IK, [`crate::table::default_q0`]) failed.
    #[error("default q0 (IK): {0}")]
    DefaultQ0(#[from] ChainIkError),
}

/// Which task the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmTask {
    /// Tool position in the base x-y plane (m = 2).
    PlanarXY,
    /// Tool position x, y, z in the base frame (m = 3, [`ucm_kinematics::Position3`]); the
    /// orientation is free and, on a chain with more than 3 joints, the null-space posture task
    /// holds the joints near `q0`.
    Position,
    /// Tool pose (m = 6): position and SO(3) orientation.
    Pose,
}

/// The short name of the prelude: `Task::Position`.
pub type Task = ArmTask;

const POSE_AXES: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

impl ArmTask {
    /// The task rows: `[X, Y]`, `[X, Y, Z]` or all six.
    pub fn axes(self) -> &'static [Axis] {
        match self {
            ArmTask::PlanarXY => &POSE_AXES[..2],
            ArmTask::Position => &POSE_AXES[..3],
            ArmTask::Pose => &POSE_AXES,
        }
    }

    /// Cartesian force axes of the task (2 for the planar task, 3 otherwise).
    pub fn force_axes(self) -> usize {
        match self {
            ArmTask::PlanarXY => 2,
            ArmTask::Position | ArmTask::Pose => 3,
        }
    }

    /// `planar`, `position`, `pose`.
    pub fn name(self) -> &'static str {
        match self {
            ArmTask::PlanarXY => "planar",
            ArmTask::Position => "position",
            ArmTask::Pose => "pose",
        }
    }
}

/// References at one instant, in the task's coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmReference {
    /// Task coordinates (2 for planar, 3 for position; position + quaternion `[x, y, z, qx, qy,
    /// qz, qw]` for pose).
    pub x: Vec<f64>,
    /// Task velocity (m).
    pub xd: Vec<f64>,
    /// Task acceleration (m).
    pub xdd: Vec<f64>,
    /// `F⁺_ref` per task axis, N (N·m).
    pub f_pos: Vec<f64>,
    /// `F⁻_ref` per task axis, N (N·m).
    pub f_neg: Vec<f64>,
}

/// A reference generator: time (s) and the initial task coordinates → references, written into
/// a sample sized for the task (allocation-free: it runs every tick). `RefSample::position` is
/// the tool position the reference stands for (its first three coordinates). Any closure
/// `Fn(f64, &[f64], &mut RefSample) + Send + Sync` converts with [`Arc::new`].
pub type ReferenceFn = Arc<dyn Fn(f64, &[f64], &mut RefSample) + Send + Sync>;

/// An obstacle generator: the initial tool position (m, base frame) → the obstacle (called once
/// at set-up).
pub type ObstacleFn = Arc<dyn Fn([f64; 3]) -> Obstacle + Send + Sync>;

impl ArmReference {
    /// The reference as an owned value (convenient; the loop uses [`ReferenceFn`] in place).
    pub fn at(f: &ReferenceFn, t: f64, x0: &[f64], m: usize) -> Self {
        let mut r = RefSample::new(x0.len(), m);
        f(t, x0, &mut r);
        Self {
            x: r.x,
            xd: r.xd,
            xdd: r.xdd,
            f_pos: r.f_pos,
            f_neg: r.f_neg,
        }
    }
}

/// Where an arm's controller gains come from.
// Set-up data, held once per scenario: the size of the inline parameters does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ArmGains {
    /// The URDF rule, [`ucm_kinematics::for_chain`] at the scenario's `q0`, period `dt` and
    /// task axes (nothing tuned per robot). The default of [`ArmScenario::builder`].
    Rule,
    /// These parameters (sized for the robot and the task; `dt` must be the scenario's).
    Params(UmcParams),
}

/// An application on a URDF arm: the robot, the start, the task, the obstacle and the
/// references. The shipped ones are [`ArmScenario::planar2_wall`], [`ArmScenario::panda_table`]
/// and [`ArmScenario::ur5_wall`]; any other is made with [`ArmScenario::builder`] (which checks
/// every field). All data is owned.
#[derive(Clone)]
pub struct ArmScenario {
    /// Name (`planar2_wall`, `panda_table`, `ur5_wall`, `table`, ...).
    pub name: String,
    /// URDF text.
    pub urdf: String,
    /// Base link.
    pub base: String,
    /// Tip link.
    pub tip: String,
    /// Tool point along the tip link's z axis, m (the contact point).
    pub tool_z: f64,
    /// Initial configuration, rad (m for prismatic joints). The robot starts at rest there.
    pub q0: Vec<f64>,
    /// The task.
    pub task: ArmTask,
    /// The obstacle, placed relative to the initial tool position (m).
    pub obstacle: ObstacleFn,
    /// References.
    pub reference: ReferenceFn,
    /// Duration, s.
    pub duration: f64,
    /// Control period, s.
    pub dt: f64,
    /// Controller gains.
    pub gains: ArmGains,
    /// Per-joint torque-rate limit of the controller's output stage, N·m/s, applied on top of
    /// the gains (`None`: the gains' own `torque_rate_limit`). libfranka's `limitRate` uses
    /// 1000 N·m/s.
    pub torque_rate_limit: Option<f64>,
    /// The task axis whose force is regulated (for metrics and plots): 0 = x, 1 = y, 2 = z.
    pub force_axis: usize,
}

impl std::fmt::Debug for ArmScenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmScenario")
            .field("name", &self.name)
            .field("urdf", &format_args!("<{} bytes>", self.urdf.len()))
            .field("base", &self.base)
            .field("tip", &self.tip)
            .field("tool_z", &self.tool_z)
            .field("q0", &self.q0)
            .field("task", &self.task)
            .field("duration", &self.duration)
            .field("dt", &self.dt)
            .field("gains", &self.gains)
            .field("torque_rate_limit", &self.torque_rate_limit)
            .field("force_axis", &self.force_axis)
            .finish_non_exhaustive()
    }
}

fn arm_params(dof: usize, task: usize) -> UmcParams {
    // 1 kHz, the rate of the Franka and UR real-time interfaces. Gains scaled from Table 1 so
    // that every gain × period product stays well inside its stability limit.
    let mut p = UmcParams::new(dof, task);
    p.dt = 1e-3;
    p.c = vec![20.0; task];
    p.k = vec![400.0; task];
    p.dob_bandwidth = vec![600.0; dof];
    p.sigma_bandwidth = vec![600.0; task];
    // ρ small for a stiff table (paper §II-C); ρ D_en = 1 so that α = 1 in both modes.
    p.rho = vec![0.01; task];
    p.d_en = vec![100.0; task];
    p.anti_windup.governor_bandwidth = 200.0;
    p
}

fn planar_params(dof: usize, task: usize) -> UmcParams {
    let mut p = arm_params(dof, task);
    p.rho = vec![0.02; task];
    p.d_en = vec![50.0; task];
    p.torque_limit = vec![20.0; dof];
    p
}

fn panda_params(dof: usize, task: usize) -> UmcParams {
    let mut p = arm_params(dof, task);
    p.torque_limit = vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    p
}

fn ur5_params(dof: usize, task: usize) -> UmcParams {
    let mut p = arm_params(dof, task);
    p.torque_limit = vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0];
    p
}

#[allow(clippy::too_many_arguments)]
fn hold_pose(x0: &[f64], p: [f64; 3], v: [f64; 3], a: [f64; 3], f: [f64; 6], r: &mut RefSample) {
    r.x.copy_from_slice(x0);
    r.x[..3].copy_from_slice(&p);
    r.xd.fill(0.0);
    r.xd[..3].copy_from_slice(&v);
    r.xdd.fill(0.0);
    r.xdd[..3].copy_from_slice(&a);
    for i in 0..6 {
        r.f_pos[i] = f[i];
        r.f_neg[i] = -f[i];
    }
    r.position = p;
}

/// Smooth 0 → 1 step over `[t0, t0 + d]` (quintic), with its first and second derivative.
fn blend(t: f64, t0: f64, d: f64) -> (f64, f64, f64) {
    let s = ((t - t0) / d).clamp(0.0, 1.0);
    if s <= 0.0 || s >= 1.0 {
        return (s, 0.0, 0.0);
    }
    let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let dp = 30.0 * s * s * (1.0 - s) * (1.0 - s) / d;
    let ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (d * d);
    (p, dp, ddp)
}

/// Panda reference: down onto the table (2 cm below its surface, so the z axis saturates and
/// presses 10 N), a 5 cm circle at 0.5 Hz pressing, up 3 cm above the table, the circle in the
/// air, back down pressing.
fn panda_reference(t: f64, x0: &[f64], out: &mut RefSample) {
    let table = x0[2] - 0.03;
    let down = table - 0.02;
    let up = table + 0.03;
    // z profile: x0 → down (0-1 s), hold, → up (3-3.5 s), hold, → down (5-5.5 s).
    let (b1, d1, a1) = blend(t, 0.0, 1.0);
    let (b2, d2, a2) = blend(t, 3.0, 0.5);
    let (b3, d3, a3) = blend(t, 5.0, 0.5);
    let z0 = x0[2];
    let z = z0 + (down - z0) * b1 + (up - down) * b2 + (down - up) * b3;
    let zd = (down - z0) * d1 + (up - down) * d2 + (down - up) * d3;
    let zdd = (down - z0) * a1 + (up - down) * a2 + (down - up) * a3;
    // Circle of radius 5 cm starting at t = 1 s, faded in and out.
    let (r, rd, rdd) = blend(t, 1.0, 0.5);
    let w = std::f64::consts::PI;
    let th = w * (t - 1.0).max(0.0);
    let rad = 0.05;
    let (c, s) = (th.cos(), th.sin());
    let (tc, ts) = if t > 1.0 { (w, w) } else { (0.0, 0.0) };
    // x = x0 + r(t) rad (c − 1)... keep the centre fixed: x = x0 + r rad (1 − c)·0 + r rad s.
    let x = x0[0] + r * rad * s;
    let y = x0[1] + r * rad * (1.0 - c);
    let xd = rd * rad * s + r * rad * c * tc;
    let yd = rd * rad * (1.0 - c) + r * rad * s * ts;
    let xdd = rdd * rad * s + 2.0 * rd * rad * c * tc - r * rad * s * tc * tc;
    let ydd = rdd * rad * (1.0 - c) + 2.0 * rd * rad * s * ts + r * rad * c * ts * ts;
    hold_pose(
        x0,
        [x, y, z],
        [xd, yd, zd],
        [xdd, ydd, zdd],
        [10.0, 10.0, 10.0, 5.0, 5.0, 5.0],
        out,
    );
}

/// UR5 reference: towards a vertical wall 3 cm ahead (+x), 2 cm behind it, pressing with
/// `F⁺_x = 8 + 4 sin(π t)` N, back out after 4 s.
fn ur5_reference(t: f64, x0: &[f64], r: &mut RefSample) {
    let (b1, d1, a1) = blend(t, 0.0, 1.0);
    let (b2, d2, a2) = blend(t, 4.0, 1.0);
    let depth = 0.05;
    let x = x0[0] + depth * (b1 - b2);
    let xd = depth * (d1 - d2);
    let xdd = depth * (a1 - a2);
    let fx = 8.0 + 4.0 * (std::f64::consts::PI * t).sin();
    hold_pose(
        x0,
        [x, x0[1], x0[2]],
        [xd, 0.0, 0.0],
        [xdd, 0.0, 0.0],
        [fx, 10.0, 10.0, 5.0, 5.0, 5.0],
        r,
    );
}

/// Planar reference: +x into a wall 4 cm ahead (reference 2 cm behind it), along the wall
/// (+y, 10 cm), back out.
fn planar_reference(t: f64, x0: &[f64], r: &mut RefSample) {
    let (b1, d1, a1) = blend(t, 0.0, 1.0);
    let (b2, d2, a2) = blend(t, 1.5, 1.5);
    let (b3, d3, a3) = blend(t, 3.5, 1.0);
    let depth = 0.06;
    let along = 0.10;
    r.x.copy_from_slice(&[x0[0] + depth * (b1 - b3), x0[1] + along * b2]);
    r.xd.copy_from_slice(&[depth * (d1 - d3), along * d2]);
    r.xdd.copy_from_slice(&[depth * (a1 - a3), along * a2]);
    r.f_pos.copy_from_slice(&[5.0, 5.0]);
    r.f_neg.copy_from_slice(&[-5.0, -5.0]);
    // The tool's z stays where it is (the loop's reference source fills it in).
    r.position[0] = r.x[0];
    r.position[1] = r.x[1];
}

impl ArmScenario {
    /// Planar 2-link arm: trace a path that runs into a wall and along it.
    pub fn planar2_wall() -> Self {
        shipped(
            Self::builder(UrdfSource::Text(PLANAR2_URDF.into()), "base", "tool")
                .name("planar2_wall")
                .q0(vec![-0.6, 1.6])
                .task(ArmTask::PlanarXY)
                .obstacle(|p| {
                    Obstacle::new(
                        Shape::Wall {
                            point: [p[0] + 0.04, 0.0],
                            normal: [-1.0, 0.0],
                        },
                        ContactParams::paper(),
                    )
                })
                .reference(planar_reference)
                .duration(5.0)
                .gains(ArmGains::Params(planar_params(2, 2)))
                .force_axis(0),
        )
    }

    /// Franka Panda: track a circle on a table while pressing 10 N, leave the table and come
    /// back; posture task in the null space.
    pub fn panda_table() -> Self {
        shipped(
            Self::builder(
                UrdfSource::Text(PANDA_URDF.into()),
                "panda_link0",
                "panda_link8",
            )
            .name("panda_table")
            .tool_z(0.1)
            .q0(vec![0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785])
            .task(ArmTask::Pose)
            .obstacle(|p| {
                Obstacle::new(
                    Shape::Plane {
                        point: [0.0, 0.0, p[2] - 0.03],
                        normal: [0.0, 0.0, 1.0],
                    },
                    ContactParams {
                        stiffness: 10_000.0,
                        damping: 100.0,
                        ..ContactParams::paper()
                    },
                )
            })
            .reference(panda_reference)
            .duration(7.0)
            .gains(ArmGains::Params(panda_params(7, 6)))
            .force_axis(2),
        )
    }

    /// UR5: push against a vertical wall with a force profile.
    pub fn ur5_wall() -> Self {
        shipped(
            Self::builder(UrdfSource::Text(UR5_URDF.into()), "base_link", "tool0")
                .name("ur5_wall")
                .tool_z(0.05)
                .q0(vec![0.0, -1.9, 1.9, -1.571, -1.571, 0.0])
                .task(ArmTask::Pose)
                .obstacle(|p| {
                    Obstacle::new(
                        Shape::Plane {
                            point: [p[0] + 0.03, 0.0, 0.0],
                            normal: [-1.0, 0.0, 0.0],
                        },
                        ContactParams {
                            stiffness: 10_000.0,
                            damping: 100.0,
                            ..ContactParams::paper()
                        },
                    )
                })
                .reference(ur5_reference)
                .duration(6.0)
                .gains(ArmGains::Params(ur5_params(6, 6)))
                .force_axis(0),
        )
    }

    /// All three.
    pub fn all() -> Vec<Self> {
        vec![Self::planar2_wall(), Self::panda_table(), Self::ur5_wall()]
    }

    /// By name.
    pub fn by_name(name: &str) -> Option<Self> {
        Self::all().into_iter().find(|s| s.name == name)
    }
}

/// A shipped scenario, through the builder. Its data are constants of this file, checked by
/// the unit test `shipped_scenarios_build`; a failure here is a bug of this crate.
#[track_caller]
fn shipped(b: ArmScenarioBuilder) -> ArmScenario {
    match b.build() {
        Ok(s) => s,
        Err(e) => unreachable!("a shipped arm scenario is invalid: {e}"),
    }
}

/// The robot of [`ArmScenario::builder`]: URDF text, or a file to read.
#[derive(Clone, Debug, PartialEq)]
pub enum UrdfSource {
    /// URDF text (e.g. [`PANDA_URDF`]).
    Text(String),
    /// A URDF file, read by [`ArmScenarioBuilder::build`].
    File(std::path::PathBuf),
}

impl From<&std::path::Path> for UrdfSource {
    fn from(p: &std::path::Path) -> Self {
        UrdfSource::File(p.to_path_buf())
    }
}

impl From<std::path::PathBuf> for UrdfSource {
    fn from(p: std::path::PathBuf) -> Self {
        UrdfSource::File(p)
    }
}

/// Builds an [`ArmScenario`]; made by [`ArmScenario::builder`]. Every setter documents its
/// unit and default; [`ArmScenarioBuilder::build`] checks them all and names the one that is
/// wrong. Without any setter it is the table task of `ucm simulate table`
/// ([`crate::table`]): start at rest at [`crate::table::default_q0`], a table 1 cm below the
/// tool (10 kN/m, 100 N·s/m), press 5 N, pose task, the URDF gain rule, 1 kHz, 5 s.
#[must_use = "a builder does nothing until .build()"]
#[derive(Clone)]
pub struct ArmScenarioBuilder {
    source: UrdfSource,
    base: String,
    tip: String,
    name: String,
    tool_z: f64,
    q0: Option<Vec<f64>>,
    task: ArmTask,
    below: f64,
    stiffness: f64,
    damping: f64,
    press: f64,
    obstacle: Option<ObstacleFn>,
    reference: Option<ReferenceFn>,
    duration: f64,
    dt: f64,
    gains: ArmGains,
    torque_rate_limit: Option<f64>,
    force_axis: usize,
}

impl ArmScenario {
    /// A builder for the robot `urdf` (text: `UrdfSource::Text`, or a path:
    /// `Path::new("arm.urdf")`) from link `base` to link `tip`. See [`ArmScenarioBuilder`].
    ///
    /// ```
    /// use ucm_robots::arm::{ArmScenario, ArmTask, UrdfSource, PANDA_URDF};
    /// let s = ArmScenario::builder(UrdfSource::Text(PANDA_URDF.into()), "panda_link0", "panda_link8")
    ///     .q0(vec![0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785])
    ///     .table_below(0.01)
    ///     .press(5.0)
    ///     .task(ArmTask::Position)
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(s.task, ArmTask::Position);
    /// ```
    pub fn builder(
        urdf: impl Into<UrdfSource>,
        base: impl Into<String>,
        tip: impl Into<String>,
    ) -> ArmScenarioBuilder {
        ArmScenarioBuilder {
            source: urdf.into(),
            base: base.into(),
            tip: tip.into(),
            name: "table".into(),
            tool_z: 0.0,
            q0: None,
            task: ArmTask::Pose,
            below: crate::table::TABLE_BELOW,
            stiffness: crate::table::TABLE_STIFFNESS,
            damping: crate::table::TABLE_DAMPING,
            press: crate::table::TABLE_FORCE,
            obstacle: None,
            reference: None,
            duration: crate::table::TABLE_DURATION,
            dt: 1e-3,
            gains: ArmGains::Rule,
            torque_rate_limit: None,
            force_axis: 2,
        }
    }
}

impl ArmScenarioBuilder {
    /// Name of the scenario (in the record and the output file names). Default `table`.
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }
    /// Initial configuration, rad (m), one value per joint of the chain, within the joint
    /// limits. Default: [`crate::table::default_q0`] (IK to a point in front of the base).
    pub fn q0(mut self, q0: impl Into<Vec<f64>>) -> Self {
        self.q0 = Some(q0.into());
        self
    }
    /// Tool point along the tip link's z axis, m. Default 0.
    pub fn tool_z(mut self, z: f64) -> Self {
        self.tool_z = z;
        self
    }
    /// The task. Default [`ArmTask::Pose`].
    pub fn task(mut self, task: ArmTask) -> Self {
        self.task = task;
        self
    }
    /// The table (normal +z of the base frame) this far below the start tool point, m, ≥ 0.
    /// Default 0.01. Ignored when [`ArmScenarioBuilder::obstacle`] is set.
    pub fn table_below(mut self, below: f64) -> Self {
        self.below = below;
        self
    }
    /// Contact stiffness of the table, N/m, > 0. Default 10 000.
    pub fn stiffness(mut self, k: f64) -> Self {
        self.stiffness = k;
        self
    }
    /// Contact damping of the table, N·s/m, ≥ 0. Default 100.
    pub fn damping(mut self, d: f64) -> Self {
        self.damping = d;
        self
    }
    /// Pressing force `F⁺_z` of the table reference ([`crate::table::table_reference`]), N, > 0.
    /// Default 5. Ignored when [`ArmScenarioBuilder::reference`] is set.
    pub fn press(mut self, force: f64) -> Self {
        self.press = force;
        self
    }
    /// Any obstacle, from the initial tool position (m). Default: the table.
    pub fn obstacle(mut self, f: impl Fn([f64; 3]) -> Obstacle + Send + Sync + 'static) -> Self {
        self.obstacle = Some(Arc::new(f));
        self
    }
    /// Any reference (see [`ReferenceFn`]; it must not allocate). Default: the table task.
    pub fn reference(
        mut self,
        f: impl Fn(f64, &[f64], &mut RefSample) + Send + Sync + 'static,
    ) -> Self {
        self.reference = Some(Arc::new(f));
        self
    }
    /// Duration, s. Default 5 (the table task).
    pub fn duration(mut self, d: f64) -> Self {
        self.duration = d;
        self
    }
    /// Control period, s. Default 1e-3 (1 kHz, the Franka and UR real-time rate).
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }
    /// Controller gains. Default [`ArmGains::Rule`].
    pub fn gains(mut self, g: ArmGains) -> Self {
        self.gains = g;
        self
    }
    /// Per-joint torque-rate limit, N·m/s, > 0 (libfranka: 1000). Default: none.
    pub fn torque_rate_limit(mut self, r: f64) -> Self {
        self.torque_rate_limit = Some(r);
        self
    }
    /// The task axis whose force is regulated (metrics, plots): 0 = x, 1 = y, 2 = z.
    /// Default 2.
    pub fn force_axis(mut self, axis: usize) -> Self {
        self.force_axis = axis;
        self
    }

    /// Reads and checks everything: the URDF (file and chain), `q0` (length, finite, within
    /// the joint limits; or the default by IK), every number set, the timing
    /// ([`crate::validate::check_timing`]), and the gains (the rule at `q0`, or the given
    /// parameters against the robot and the task).
    ///
    /// # Errors
    /// [`ArmError::Io`], [`ArmError::Model`] for the robot; [`ArmError::Length`],
    /// [`ArmError::Field`] (`q0`), [`ArmError::JointLimit`], [`ArmError::DefaultQ0`] for the
    /// start; [`ArmError::Field`] naming the setter for a number out of range;
    /// [`ArmError::Gains`] / [`ArmError::Params`] for the gains.
    pub fn build(self) -> Result<ArmScenario, ArmError> {
        let urdf = match self.source {
            UrdfSource::Text(t) => t,
            UrdfSource::File(path) => std::fs::read_to_string(&path).map_err(|e| ArmError::Io {
                message: e.to_string(),
                path,
            })?,
        };
        let field = |field, value: f64, ok: bool, expected| {
            if ok {
                Ok(())
            } else {
                Err(ArmError::Field {
                    field,
                    value,
                    expected,
                })
            }
        };
        let (b, k, d, f) = (self.below, self.stiffness, self.damping, self.press);
        field(
            "tool_z",
            self.tool_z,
            self.tool_z.is_finite(),
            "must be finite, m",
        )?;
        field(
            "table_below",
            b,
            b.is_finite() && b >= 0.0,
            "must be finite and >= 0 m",
        )?;
        field(
            "stiffness",
            k,
            k.is_finite() && k > 0.0,
            "must be finite and > 0 N/m",
        )?;
        field(
            "damping",
            d,
            d.is_finite() && d >= 0.0,
            "must be finite and >= 0 N·s/m",
        )?;
        field(
            "press",
            f,
            f.is_finite() && f > 0.0,
            "must be finite and > 0 N",
        )?;
        if let Some(r) = self.torque_rate_limit {
            field("torque_rate_limit", r, r > 0.0, "must be > 0 N·m/s")?;
        }
        crate::validate::check_timing(self.duration, self.dt, 1).map_err(|(name, value)| {
            ArmError::Field {
                field: if name == "dt" { "dt" } else { "duration" },
                value,
                expected: "must be finite and positive, within the limits of ucm_robots::validate",
            }
        })?;
        let axes = self.task.force_axes();
        field(
            "force_axis",
            self.force_axis as f64,
            self.force_axis < axes,
            "must name a Cartesian axis of the task (0 = x, 1 = y, 2 = z for position and pose)",
        )?;
        let model = UrdfModel::from_str(&urdf)?;
        let mut chain = SerialChain::new(&model, &self.base, &self.tip)?;
        chain.set_tool(tool_frame(self.tool_z));
        let q0 = match self.q0 {
            Some(q) => {
                check_q0(&chain, &q)?;
                q
            }
            None => crate::table::default_q0(&chain)?,
        };
        let reference = self.reference.unwrap_or_else(|| {
            let force = f;
            Arc::new(move |t, x0: &[f64], r: &mut RefSample| {
                crate::table::table_reference(t, x0, force, r)
            })
        });
        let obstacle = self
            .obstacle
            .unwrap_or_else(|| Arc::new(move |p| crate::table::table_obstacle(p, b, k, d)));
        let s = ArmScenario {
            name: self.name,
            urdf,
            base: self.base,
            tip: self.tip,
            tool_z: self.tool_z,
            q0,
            task: self.task,
            obstacle,
            reference,
            duration: self.duration,
            dt: self.dt,
            gains: self.gains,
            torque_rate_limit: self.torque_rate_limit,
            force_axis: self.force_axis,
        };
        // The gains against this robot and task (the rule refuses a singular q0).
        let robot = ArmRobot { model, chain };
        let p = s.controller_params(&robot)?;
        let kin = task_kinematics(&s, &robot.chain)?;
        p.validate(kin.dims())?;
        Ok(s)
    }
}

/// `q0` against the chain: one finite value per joint, within `[lower, upper]`.
fn check_q0(chain: &SerialChain, q0: &[f64]) -> Result<(), ArmError> {
    let n = chain.dof();
    if q0.len() != n {
        return Err(ArmError::Length {
            what: "q0",
            expected: n,
            got: q0.len(),
        });
    }
    for (i, (&v, l)) in q0.iter().zip(chain.limits()).enumerate() {
        if !v.is_finite() {
            return Err(ArmError::Field {
                field: "q0",
                value: v,
                expected: "every entry must be finite, rad (m)",
            });
        }
        if v < l.lower || v > l.upper {
            return Err(ArmError::JointLimit {
                index: i,
                joint: chain.joint_names()[i].clone(),
                value: v,
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    Ok(())
}
/// Options of an arm run.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmOptions {
    /// Seed of the sensor noise.
    pub seed: u64,
    /// F/T sensor model.
    pub sensor: ForceSensorParams,
    /// Encoder counts per revolution at the joint. Default 2²⁰ (a 20-bit absolute encoder).
    pub encoder_counts: f64,
    /// Velocity-estimate bandwidth, rad/s. Default 500 (10 × the rule's DOB bandwidth at 1 kHz,
    /// `ucm_kinematics::gains`). The controller is told the velocity is this estimate
    /// (`VelocitySource::FilteredDifference`), so its lag does not destabilise the DOB; lowered
    /// from 2000 to cut the encoder quantization that reaches the torque (issue 13, item 8,
    /// docs/bring-your-own-robot.md "Torque rate").
    pub velocity_bandwidth: f64,
    /// RK4 substeps per control period. Default 10 (100 µs at the 1 ms period).
    pub substeps: usize,
    /// Keep every `decimate`-th tick in the record. Default 1.
    pub decimate: usize,
    /// The supervisor around the UMC of [`run_arm_scenario`]. Default
    /// [`Supervision::ScenarioDefault`] ([`ArmScenario::safety_limits`]).
    pub supervisor: Supervision,
    /// Where the controller's contact force comes from. Default [`ForceFeed::Sensor`] (the F/T
    /// sensor at the tool); [`ForceFeed::Rfob`]: the UMC's reaction force observer, no sensor,
    /// as the gain rule's RFOB route sets it ([`ucm_kinematics::rfob_route`]: second order at
    /// `0.2/Δt`, the exogenous inertial force removed, a wider band on rotation axes) unless the scenario's parameters
    /// already name a `ForceSource::ReactionObserver`, which is then used as given; [`ForceFeed::Ideal`]:
    /// the exact contact force.
    pub force_source: ForceFeed,
    /// Nominal inertia of the UMC, as a multiple of the URDF's: `A_n(q) = S · A(q)`,
    /// dimensionless, > 0. Default 1. The torque model (gravity, Coriolis, friction) stays the
    /// URDF's.
    pub inertia_scale: f64,
}

impl Default for ArmOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            sensor: ForceSensorParams::default(),
            encoder_counts: 1_048_576.0,
            velocity_bandwidth: 500.0,
            substeps: 10,
            decimate: 1,
            supervisor: Supervision::ScenarioDefault,
            force_source: ForceFeed::Sensor,
            inertia_scale: 1.0,
        }
    }
}

type ArmKinematics = Box<dyn Kinematics<Scratch = TaskScratch>>;
type ArmUmc = Guarded<ArmKinematics, ArmInertia, ModelTorque>;

/// The UMC's nominal inertia on an arm: the URDF's `A(q)` (CRBA) times
/// [`ArmOptions::inertia_scale`].
#[derive(Clone, Debug)]
pub struct ArmInertia {
    model: ModelInertia,
    scale: f64,
}

impl ArmInertia {
    /// `A_n(q) = scale · A(q)` of `dynamics`.
    pub fn new(dynamics: ChainDynamics, scale: f64) -> Self {
        Self {
            model: ModelInertia(dynamics),
            scale,
        }
    }
}

impl NominalInertia for ArmInertia {
    type Scratch = DynamicsData;

    fn new_scratch(&self) -> DynamicsData {
        self.model.new_scratch()
    }

    fn inertia(&self, data: &mut DynamicsData, q: &[f64], a_n: &mut DMatrix<f64>) {
        self.model.inertia(data, q, a_n);
        if self.scale != 1.0 {
            a_n.scale_mut(self.scale);
        }
    }
}

fn tool_frame(z: f64) -> Frame {
    let mut f = Frame::identity();
    f.translation.vector.z = z;
    f
}

/// A scenario's robot, loaded once: the URDF model and the compiled chain with its tool point.
/// The controller ([`ArmUmcController::from_robot`]) and the plant ([`ArmPlant::new`]) are
/// built from the same one.
#[derive(Clone, Debug)]
pub struct ArmRobot {
    /// The parsed URDF.
    pub model: UrdfModel,
    /// The chain from the scenario's base to its tip, with the tool frame set.
    pub chain: SerialChain,
}

impl ArmRobot {
    /// Parses the scenario's URDF and compiles its chain (the only URDF parse of a run).
    pub fn load(s: &ArmScenario) -> Result<Self, ArmError> {
        let model = UrdfModel::from_str(&s.urdf)?;
        let mut chain = SerialChain::new(&model, &s.base, &s.tip)?;
        chain.set_tool(tool_frame(s.tool_z));
        Ok(Self { model, chain })
    }

    /// A fresh rigid-body dynamics of the chain. Each user (plant, nominal inertia, torque
    /// model) holds its own because `ChainDynamics` keeps its buffers inside (`&mut self`).
    pub fn dynamics(&self) -> Result<ChainDynamics, ArmError> {
        Ok(ChainDynamics::new(&self.model, &self.chain)?)
    }
}

/// The task kinematics of a scenario on its chain.
fn task_kinematics(s: &ArmScenario, chain: &SerialChain) -> Result<ArmKinematics, ArmError> {
    Ok(match s.task {
        ArmTask::PlanarXY => Box::new(Axes::new(chain.clone(), &[Axis::X, Axis::Y])?),
        ArmTask::Position => Box::new(Position3::new(chain.clone())),
        ArmTask::Pose => Box::new(Pose6::new(chain.clone())),
    })
}

impl ArmScenario {
    /// The task kinematics of this scenario on `robot`'s chain (for baselines and tools).
    ///
    /// # Errors
    /// [`ArmError::Model`] if the task cannot be built on the chain.
    pub fn task_kinematics(
        &self,
        robot: &ArmRobot,
    ) -> Result<Box<dyn Kinematics<Scratch = TaskScratch>>, ArmError> {
        task_kinematics(self, &robot.chain)
    }

    /// The URDF gain rule for this scenario ([`ucm_kinematics::for_chain`] at `q0`, `dt`, on the
    /// task's axes), with its warnings (missing effort limits, capped gains).
    ///
    /// # Errors
    /// [`ArmError::Gains`] if the rule refuses (singular `q0`), [`ArmError::Model`] if the
    /// dynamics cannot be built.
    pub fn rule_gains(&self, robot: &ArmRobot) -> Result<ChainGains, ArmError> {
        Ok(for_chain(
            &robot.dynamics()?,
            &robot.chain,
            &self.q0,
            self.dt,
            self.task.axes(),
        )?)
    }

    /// The controller parameters of this scenario: [`ArmScenario::gains`] resolved (the rule at
    /// `q0`, or the given parameters), then [`ArmScenario::torque_rate_limit`] on every joint.
    /// The force and velocity sources are set by the run ([`ArmUmcController::from_robot`]).
    ///
    /// # Errors
    /// As [`ArmScenario::rule_gains`]; [`ArmError::Field`] (`gains.dt`) if given parameters
    /// have another period than the scenario.
    pub fn controller_params(&self, robot: &ArmRobot) -> Result<UmcParams, ArmError> {
        let mut p = match &self.gains {
            ArmGains::Rule => self.rule_gains(robot)?.params,
            ArmGains::Params(p) => {
                if p.dt != self.dt {
                    return Err(ArmError::Field {
                        field: "gains.dt",
                        value: p.dt,
                        expected: "must equal the scenario's control period dt",
                    });
                }
                p.clone()
            }
        };
        if let Some(r) = self.torque_rate_limit {
            p.torque_rate_limit = vec![r; robot.chain.dof()];
        }
        Ok(p)
    }
}

impl ArmScenario {
    /// The supervisor's default limits for this scenario ([`default_safety_limits`]): from the
    /// largest Cartesian force reference and the fastest tool reference speed over the run
    /// (sampled every control period): contact-force fault at 50 N (planar arm, 5 N
    /// references), 100 N (Panda, 10 N) and 120 N (UR5, up to 12 N); speed fault at 10 × the
    /// fastest tool reference speed (at least 1 m/s).
    pub fn safety_limits(&self, x0: &[f64], m: usize) -> SafetyLimits {
        let mut r = RefSample::new(x0.len(), m);
        let (mut f_max, mut v_max): (f64, f64) = (0.0, 0.0);
        let steps = (self.duration / self.dt).round() as usize;
        let axes = m.min(3);
        for k in 0..=steps {
            (self.reference)(k as f64 * self.dt, x0, &mut r);
            for i in 0..axes {
                f_max = f_max.max(r.f_pos[i].abs()).max(r.f_neg[i].abs());
            }
            let v2: f64 = r.xd[..axes].iter().map(|v| v * v).sum();
            v_max = v_max.max(v2.sqrt());
        }
        default_safety_limits(f_max, v_max)
    }
}

/// The UMC on a URDF arm as a [`crate::sim::TaskController`]: the scenario's task, `A_n(q)`
/// from the URDF (CRBA every tick), the URDF's gravity, Coriolis and friction as its torque
/// model, the posture task at the scenario's initial configuration; under the supervisor unless
/// built with `None` limits.
pub struct ArmUmcController {
    umc: ArmUmc,
    out: ucm_core::TickOutput,
}

impl ArmUmcController {
    /// Builds it for `s` with the scenario's parameters and the default [`ArmOptions`], bare
    /// (no supervisor).
    pub fn new(s: &ArmScenario) -> Result<Self, ArmError> {
        Self::from_robot(s, &ArmRobot::load(s)?, &ArmOptions::default(), None)
    }

    /// Builds it on an already loaded robot, under the supervisor with `limits` (`None`: bare).
    /// From `opts`: the force source ([`ArmOptions::force_source`]), the nominal inertia scale,
    /// and the velocity it is told it gets: the plant's filtered-difference estimate at
    /// [`ArmOptions::velocity_bandwidth`] (`VelocitySource::FilteredDifference`), which is what
    /// the simulation feeds it.
    pub fn from_robot(
        s: &ArmScenario,
        robot: &ArmRobot,
        opts: &ArmOptions,
        limits: Option<SafetyLimits>,
    ) -> Result<Self, ArmError> {
        let nominal = ArmInertia::new(robot.dynamics()?, opts.inertia_scale);
        let torque_model = ModelTorque::new(robot.dynamics()?);
        let kin = task_kinematics(s, &robot.chain)?;
        let mut params = s.controller_params(robot)?;
        params.null_space.posture = Some(s.q0.clone());
        params.velocity_source = VelocitySource::FilteredDifference {
            bandwidth: opts.velocity_bandwidth,
        };
        match (opts.force_source, params.force_source) {
            // Parameters that already name an RFOB are used as given.
            (ForceFeed::Rfob, ForceSource::ReactionObserver { .. }) => {}
            (ForceFeed::Rfob, ForceSource::Measured) => {
                ucm_kinematics::rfob_route(&mut params, s.task.axes())
            }
            (ForceFeed::Ideal | ForceFeed::Sensor, _) => {
                params.force_source = ForceSource::Measured
            }
        }
        let rate_limited = params.torque_rate_limit.iter().any(|r| r.is_finite());
        let umc = Umc::with_model(kin, nominal, torque_model, params)?;
        let out = umc.new_output();
        let mut umc = Guarded::new(umc, limits)?;
        if rate_limited {
            // The arm starts at rest at q0, so at t = 0⁻ it is held by its gravity torque
            // g(q0) (a Franka holds itself: the robot adds gravity and libfranka's limitRate
            // limits the user's torque from its last value, 0). The limiter's reference is
            // that holding torque, not 0, or it ramps the torque up from 0 while the arm sags.
            // Only under a finite limit: elsewhere the previous torque is read only as the
            // start of the DOB's filtered torque, which is left as it was.
            let d = robot.dynamics()?;
            let mut data = d.new_data();
            let mut hold = vec![0.0; robot.chain.dof()];
            d.gravity_torque(&mut data, &s.q0, &mut hold);
            umc.set_previous_torque(&hold);
        }
        Ok(Self { umc, out })
    }

    /// The last tick's full diagnostics.
    pub fn output(&self) -> &ucm_core::TickOutput {
        &self.out
    }
}

impl TaskController for ArmUmcController {
    fn name(&self) -> &str {
        "umc"
    }

    fn wants_force(&self) -> bool {
        matches!(self.umc.umc().params().force_source, ForceSource::Measured)
    }

    fn step(&mut self, obs: &crate::sim::Observation<'_>, torque: &mut [f64]) -> StepInfo {
        crate::sim::umc_step(&mut self.umc, &mut self.out, obs, torque)
    }

    fn supervised(&self) -> bool {
        matches!(self.umc, Guarded::Supervised(..))
    }

    fn resume(&mut self) -> Option<ucm_core::Fault> {
        self.umc.resume()
    }
}

/// Scratch of one evaluation of the arm's equation of motion (sized once).
#[derive(Clone, Debug)]
struct ArmScratch {
    jac6: DMatrix<f64>,
    jv: DMatrix<f64>,
    friction: Vec<f64>,
    applied: Vec<f64>,
    /// The buffers of the plant's RNEA and CRBA.
    dynamics: DynamicsData,
}

/// A URDF arm as a [`Plant`]: the rigid-body dynamics of the URDF (`ChainDynamics`: RNEA +
/// CRBA from the URDF inertials, gravity −9.81 m/s² along base z, the URDF `<dynamics>`
/// friction), the contact force at the tool point entering through `J_vᵀ`, integrated by
/// classic RK4 substeps with the contact evaluated in every stage (the pantograph's scheme).
#[derive(Clone, Debug)]
pub struct ArmPlant {
    dynamics: ChainDynamics,
    chain: SerialChain,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Joint friction of the URDF `<dynamics>` on (default) or off.
    pub friction: bool,
    q: Vec<f64>,
    qd: Vec<f64>,
    scratch: ArmScratch,
    // RK4 stage buffers: stage state, stage velocities and accelerations.
    q_s: Vec<f64>,
    qd_s: Vec<f64>,
    v: [Vec<f64>; 4],
    a: [Vec<f64>; 4],
    /// Mean joint friction torque over the last `advance` (RK4-weighted over its stages).
    friction_mean: Vec<f64>,
}

impl ArmPlant {
    /// The plant of `robot` at rest at `q0`, with `obstacles`; friction on.
    ///
    /// # Errors
    /// [`ArmError::Model`] if the dynamics cannot be built, [`ArmError::Length`] if `q0` is not
    /// one angle per joint.
    pub fn new(robot: &ArmRobot, q0: &[f64], obstacles: Vec<Obstacle>) -> Result<Self, ArmError> {
        let n = robot.chain.dof();
        if q0.len() != n {
            return Err(ArmError::Length {
                what: "q0",
                expected: n,
                got: q0.len(),
            });
        }
        let z = || vec![0.0; n];
        let dynamics = robot.dynamics()?;
        Ok(Self {
            scratch: ArmScratch {
                jac6: DMatrix::zeros(6, n),
                jv: DMatrix::zeros(3, n),
                friction: z(),
                applied: z(),
                dynamics: dynamics.new_data(),
            },
            dynamics,
            chain: robot.chain.clone(),
            obstacles,
            friction: true,
            q: q0.to_vec(),
            qd: z(),
            q_s: z(),
            qd_s: z(),
            v: [z(), z(), z(), z()],
            a: [z(), z(), z(), z()],
            friction_mean: z(),
        })
    }

    /// The mean joint friction torque (`damping q̇ + friction sign(q̇)`) the plant applied over
    /// its last [`Plant::advance`], N·m: the RK4 weights (1, 2, 2, 1)/6 of each substep's
    /// stages, averaged over the substeps (zero before the first advance or with friction
    /// off). A diagnosis aid: what a perfect friction model would have to report, which near
    /// zero velocity is the sticking torque, not `±friction`.
    pub fn friction_mean(&self) -> &[f64] {
        &self.friction_mean
    }

    /// Sets the joint velocities, rad/s.
    ///
    /// # Panics
    /// If `qd` is not one velocity per joint.
    #[track_caller]
    pub fn set_velocity(&mut self, qd: &[f64]) {
        self.qd.copy_from_slice(qd);
    }

    /// Sets the gravity vector of the plant, m/s², base frame (default `(0, 0, −9.81)`).
    pub fn set_gravity(&mut self, g: [f64; 3]) {
        self.dynamics
            .set_gravity(ucm_core::nalgebra::Vector3::new(g[0], g[1], g[2]));
    }

    /// Total mechanical energy `½ q̇ᵀ A(q) q̇ − m_total g·c(q)`, J (kinetic plus the potential of
    /// the moving bodies' centre of mass `c` in the gravity field `g`). Allocates (a test aid).
    pub fn energy(&mut self) -> f64 {
        let n = self.q.len();
        let mut a = DMatrix::zeros(n, n);
        self.dynamics
            .mass_matrix(&mut self.scratch.dynamics, &self.q, &mut a);
        let mut kin = 0.0;
        for r in 0..n {
            for c in 0..n {
                kin += 0.5 * self.qd[r] * a[(r, c)] * self.qd[c];
            }
        }
        let com = self
            .dynamics
            .center_of_mass(&mut self.scratch.dynamics, &self.q);
        kin - self.dynamics.moving_mass() * self.dynamics.gravity().dot(&com)
    }

    /// The contact at `(q, q̇)`: fills the tool Jacobian's linear rows into `scratch.jv` and
    /// returns the tool position and the contact.
    fn contact(
        chain: &SerialChain,
        obstacles: &[Obstacle],
        sc: &mut ArmScratch,
        t: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Sensed {
        let n = q.len();
        let pose = chain.forward(q, &mut sc.jac6);
        for r in 0..3 {
            for c in 0..n {
                sc.jv[(r, c)] = sc.jac6[(r, c)];
            }
        }
        let p = pose.translation.vector;
        let mut v = [0.0; 3];
        for r in 0..3 {
            v[r] = (0..n).map(|c| sc.jv[(r, c)] * qd[c]).sum();
        }
        let mut out = Sensed {
            p: [p.x, p.y, p.z],
            ..Sensed::default()
        };
        for ob in obstacles {
            let f = ob.force(t, out.p, v);
            if f.touching {
                out.touching = true;
                out.depth = out.depth.max(f.depth);
                for i in 0..3 {
                    out.f_e[i] -= f.on_robot[i];
                }
            }
        }
        out
    }

    /// `q̈` at `(t, q, q̇)` under `tau` into `qdd`.
    #[allow(clippy::too_many_arguments)]
    fn acceleration(
        dynamics: &mut ChainDynamics,
        chain: &SerialChain,
        obstacles: &[Obstacle],
        friction: bool,
        sc: &mut ArmScratch,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), PlantFault> {
        let c = Self::contact(chain, obstacles, sc, t, q, qd);
        if friction {
            dynamics.friction_torque(qd, &mut sc.friction);
        } else {
            sc.friction.fill(0.0);
        }
        for (a, (t, f)) in sc.applied.iter_mut().zip(tau.iter().zip(&sc.friction)) {
            *a = t - f;
        }
        dynamics
            .forward_dynamics_with_contact(
                &mut sc.dynamics,
                q,
                qd,
                &sc.applied,
                &sc.jv,
                &c.f_e,
                qdd,
            )
            .map_err(|_| PlantFault)
    }
}

impl Plant for ArmPlant {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn q(&self) -> &[f64] {
        &self.q
    }
    fn qd(&self) -> &[f64] {
        &self.qd
    }
    fn sense(&mut self, t: f64) -> Result<Sensed, PlantFault> {
        Ok(Self::contact(
            &self.chain,
            &self.obstacles,
            &mut self.scratch,
            t,
            &self.q,
            &self.qd,
        ))
    }

    /// Classic RK4 on `(q, q̇)` with `substeps` steps of `dt / substeps`.
    fn advance(&mut self, t: f64, dt: f64, substeps: usize, tau: &[f64]) -> Result<(), PlantFault> {
        let n = self.q.len();
        let h = dt / substeps as f64;
        let Self {
            dynamics,
            chain,
            obstacles,
            friction,
            q,
            qd,
            scratch,
            q_s,
            qd_s,
            v,
            a,
            friction_mean,
        } = self;
        friction_mean.fill(0.0);
        let weight = [1.0, 2.0, 2.0, 1.0].map(|w| w / (6.0 * substeps as f64));
        for sub in 0..substeps {
            let t0 = t + sub as f64 * h;
            for (stage, (f, dts)) in [(0.0, 0.0), (0.5, 0.5), (0.5, 0.5), (1.0, 1.0)]
                .into_iter()
                .enumerate()
            {
                // Stage state: (q, q̇) + f h (v, a) of the previous stage.
                for i in 0..n {
                    let (dv, da) = if stage == 0 {
                        (0.0, 0.0)
                    } else {
                        (v[stage - 1][i], a[stage - 1][i])
                    };
                    q_s[i] = q[i] + f * h * dv;
                    qd_s[i] = qd[i] + f * h * da;
                }
                v[stage].copy_from_slice(qd_s);
                Self::acceleration(
                    dynamics,
                    chain,
                    obstacles,
                    *friction,
                    scratch,
                    t0 + dts * h,
                    q_s,
                    qd_s,
                    tau,
                    &mut a[stage],
                )?;
                for (m, f) in friction_mean.iter_mut().zip(&scratch.friction) {
                    *m += weight[stage] * f;
                }
            }
            for i in 0..n {
                q[i] += h / 6.0 * (v[0][i] + 2.0 * v[1][i] + 2.0 * v[2][i] + v[3][i]);
                qd[i] += h / 6.0 * (a[0][i] + 2.0 * a[1][i] + 2.0 * a[2][i] + a[3][i]);
            }
        }
        Ok(())
    }
}

/// The reference source of an arm run: the scenario's [`ReferenceFn`] at its initial task
/// coordinates; the tool's z reference of the planar task is its initial z.
pub struct ArmReferenceSource {
    f: ReferenceFn,
    x0: Vec<f64>,
    m: usize,
    z0: f64,
}

impl ArmReferenceSource {
    /// The reference `f` from the initial task coordinates `x0` (m, rad) for `m` task axes,
    /// with the tool's initial height `z0` (m).
    pub fn new(f: ReferenceFn, x0: Vec<f64>, m: usize, z0: f64) -> Self {
        Self { f, x0, m, z0 }
    }
}

impl ReferenceSource for ArmReferenceSource {
    fn sample(&self) -> RefSample {
        RefSample::new(self.x0.len(), self.m)
    }
    fn at(&self, t: f64, r: &mut RefSample) {
        r.position[2] = self.z0;
        (self.f)(t, &self.x0, r);
    }
}

/// Runs an arm scenario with the UMC ([`ArmUmcController`], under the supervisor unless
/// `opts.supervisor` is [`Supervision::Off`]). The URDF is parsed once, for the controller
/// and the plant. Columns: those of [`crate::record::columns`] with x, y, z positions and
/// forces, the task's force axes (x, y for the planar arm; x, y, z for the pose tasks) and one
/// `q`/`qd`/`tau` per joint.
pub fn run_arm_scenario(s: &ArmScenario, opts: &ArmOptions) -> Result<RunRecord, ArmError> {
    opts.validate(s)?;
    let robot = ArmRobot::load(s)?;
    let (x0, m) = initial_task(s, &robot)?;
    let limits = opts.supervisor.limits(s.safety_limits(&x0, m));
    let mut ctrl = ArmUmcController::from_robot(s, &robot, opts, limits)?;
    run_arm_on(s, &robot, opts, &mut ctrl)
}

/// The initial task coordinates and the task dimension of a scenario.
fn initial_task(s: &ArmScenario, robot: &ArmRobot) -> Result<(Vec<f64>, usize), ArmError> {
    let probe = task_kinematics(s, &robot.chain)?;
    let mut probe_scratch = probe.new_scratch();
    let dims = probe.dims();
    let mut x0 = vec![0.0; dims.coords];
    let mut jac_task = DMatrix::zeros(dims.task, dims.dof);
    probe
        .forward(&mut probe_scratch, &s.q0, &mut x0, &mut jac_task)
        .map_err(|_| ArmError::Kinematics)?;
    Ok((x0, dims.task))
}

/// Runs an arm scenario with any [`TaskController`] (the UMC of [`run_arm_scenario`], the
/// baselines of [`crate::baselines`]) in the one simulation loop ([`crate::sim::run_loop`]):
/// the plant, sensors, references, record columns and metrics.
pub fn run_arm_with(
    s: &ArmScenario,
    opts: &ArmOptions,
    ctrl: &mut dyn TaskController,
) -> Result<RunRecord, ArmError> {
    opts.validate(s)?;
    run_arm_on(s, &ArmRobot::load(s)?, opts, ctrl)
}

fn run_arm_on(
    s: &ArmScenario,
    robot: &ArmRobot,
    opts: &ArmOptions,
    ctrl: &mut dyn TaskController,
) -> Result<RunRecord, ArmError> {
    for (field, ok) in [
        ("substeps", opts.substeps > 0),
        ("decimate", opts.decimate > 0),
        (
            "velocity_bandwidth",
            opts.velocity_bandwidth > 0.0 && opts.velocity_bandwidth.is_finite(),
        ),
        (
            "encoder_counts",
            opts.encoder_counts >= 4.0 && opts.encoder_counts.is_finite(),
        ),
    ] {
        if !ok {
            return Err(ArmError::Option { field });
        }
    }
    let n = robot.chain.dof();
    let (x0, m) = initial_task(s, robot)?;
    let params = s.controller_params(robot)?;
    let p0 = robot.chain.pose(&s.q0).translation.vector;
    let obstacle = (s.obstacle)([p0.x, p0.y, p0.z]);
    let mut plant = ArmPlant::new(robot, &s.q0, vec![obstacle])?;
    let encoder = Encoder {
        lines_per_rev: opts.encoder_counts / 4.0,
        counts_per_line: 4.0,
        gear_ratio: 1.0,
    };
    let force_axes = s.task.force_axes();
    let mut sensors = LoopSensors {
        joints: JointSensors::new(n, encoder, opts.velocity_bandwidth, 0),
        force: ForceSensor::new(force_axes, opts.sensor, opts.seed),
    };
    let cfg = LoopConfig {
        dt: params.dt,
        substeps: opts.substeps,
        ticks: (s.duration / params.dt).round() as usize,
        jitter: 0.0,
        drop_rate: 0.0,
        seed: opts.seed,
        record_every: opts.decimate,
        force_feed: opts.force_source,
        exact_velocity: false,
        torque_limit: params.torque_limit.clone(),
        position_axes: 3,
        force_axes,
        bounds: Bounds {
            max_joint_speed: 1e3,
            max_joint_angle: 1e3,
            max_force: f64::INFINITY,
            max_depth: f64::INFINITY,
        },
    };
    let reference = ArmReferenceSource {
        f: s.reference.clone(),
        x0,
        m,
        z0: p0.z,
    };
    let header = RunRecord {
        scenario: s.name.clone(),
        controller: ctrl.name().to_string(),
        force_source: opts.force_source.name().into(),
        ..RunRecord::default()
    };
    Ok(run_loop(
        &mut plant,
        ctrl,
        &reference,
        &mut sensors,
        &cfg,
        header,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panda() -> ArmScenarioBuilder {
        ArmScenario::builder(
            UrdfSource::Text(PANDA_URDF.into()),
            "panda_link0",
            "panda_link8",
        )
    }

    /// `ArmPlant::friction_mean`: `damping q̇ + friction sign(q̇)` on a sliding joint, and on a
    /// joint held by its Coulomb friction the holding torque (not `±friction`), which is why a
    /// friction model on the velocity cannot know it (docs/bring-your-own-robot.md).
    #[test]
    fn the_plant_reports_the_friction_it_applied() {
        let urdf = PLANAR2_URDF.replace(
            "velocity=\"3.0\"/>\n  </joint>",
            "velocity=\"3.0\"/>\n    <dynamics damping=\"0.5\" friction=\"0.3\"/>\n  </joint>",
        );
        assert_eq!(urdf.matches("<dynamics").count(), 2);
        let s = ArmScenario::builder(UrdfSource::Text(urdf), "base", "tool")
            .q0(vec![-0.6, 1.6])
            .task(ArmTask::PlanarXY)
            .force_axis(0)
            .build()
            .unwrap();
        let robot = ArmRobot::load(&s).unwrap();
        // Sliding: one short substep from (1, −2) rad/s, no torque (the arm is horizontal).
        let mut plant = ArmPlant::new(&robot, &s.q0, vec![]).unwrap();
        assert_eq!(plant.friction_mean(), &[0.0, 0.0]);
        plant.set_velocity(&[1.0, -2.0]);
        plant.advance(0.0, 1e-6, 1, &[0.0, 0.0]).unwrap();
        let f = plant.friction_mean();
        assert!((f[0] - 0.8).abs() < 1e-3, "{f:?}");
        assert!((f[1] + 1.3).abs() < 1e-3, "{f:?}");
        // Held: from rest, 0.1 N·m on the shoulder (below its 0.3 N·m) for 0.2 s of 1 ms
        // periods with 10 substeps; the joints stay and the mean friction is the 0.1 N·m.
        let mut plant = ArmPlant::new(&robot, &s.q0, vec![]).unwrap();
        let (mut sum, periods) = ([0.0; 2], 200);
        for k in 0..periods {
            plant
                .advance(k as f64 * 1e-3, 1e-3, 10, &[0.1, 0.0])
                .unwrap();
            for (a, f) in sum.iter_mut().zip(plant.friction_mean()) {
                *a += f / periods as f64;
            }
        }
        assert!((sum[0] - 0.1).abs() < 0.01, "{sum:?}");
        assert!(sum[1].abs() < 0.01, "{sum:?}");
        assert!((plant.q()[0] + 0.6).abs() < 1e-3, "{:?}", plant.q());
        let mut off = ArmPlant::new(&robot, &s.q0, vec![]).unwrap();
        off.friction = false;
        off.set_velocity(&[1.0, -2.0]);
        off.advance(0.0, 1e-3, 10, &[0.0, 0.0]).unwrap();
        assert_eq!(off.friction_mean(), &[0.0, 0.0]);
    }

    #[test]
    fn shipped_scenarios_build() {
        let names: Vec<String> = ArmScenario::all().into_iter().map(|s| s.name).collect();
        assert_eq!(names, ["planar2_wall", "panda_table", "ur5_wall"]);
    }

    #[test]
    fn the_builder_names_the_field_that_is_wrong() {
        match panda().q0(vec![0.0; 5]).build() {
            Err(ArmError::Length {
                what: "q0",
                expected: 7,
                got: 5,
            }) => {}
            other => panic!("{other:?}"),
        }
        // Joint 4 of the Panda has the range [-3.0718, -0.0698].
        match panda().q0(vec![0.0; 7]).build() {
            Err(ArmError::JointLimit {
                index: 3, joint, ..
            }) => {
                assert_eq!(joint, "panda_joint4")
            }
            other => panic!("{other:?}"),
        }
        let mut q = vec![0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785];
        q[2] = f64::NAN;
        assert!(matches!(
            panda().q0(q).build(),
            Err(ArmError::Field { field: "q0", .. })
        ));
        for (b, name) in [
            (panda().press(-1.0), "press"),
            (panda().press(f64::NAN), "press"),
            (panda().table_below(-0.1), "table_below"),
            (panda().stiffness(0.0), "stiffness"),
            (panda().damping(f64::INFINITY), "damping"),
            (panda().torque_rate_limit(0.0), "torque_rate_limit"),
            (panda().duration(-1.0), "duration"),
            (panda().dt(1e-300), "dt"),
            (panda().force_axis(3), "force_axis"),
            (panda().tool_z(f64::NAN), "tool_z"),
        ] {
            match b.build() {
                Err(ArmError::Field { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let missing = std::path::Path::new("/nonexistent/arm.urdf");
        match ArmScenario::builder(missing, "a", "b").build() {
            Err(e @ ArmError::Io { .. }) => {
                assert!(e.to_string().contains("/nonexistent/arm.urdf"))
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            ArmScenario::builder(UrdfSource::Text(PANDA_URDF.into()), "panda_link0", "nope")
                .build(),
            Err(ArmError::Model(_))
        ));
        let wrong_dt = ArmGains::Params(UmcParams::new(7, 6));
        assert!(matches!(
            panda().gains(wrong_dt).build(),
            Err(ArmError::Field {
                field: "gains.dt",
                ..
            })
        ));
    }

    #[test]
    fn the_builder_takes_closures_and_defaults_to_the_table_task() {
        let depth = 0.02;
        let s = panda()
            .q0(vec![0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785])
            .obstacle(move |p| crate::table::table_obstacle(p, depth, 1e4, 100.0))
            .build()
            .unwrap();
        assert_eq!(s.task, ArmTask::Pose);
        assert_eq!(s.gains, ArmGains::Rule);
        match (s.obstacle)([0.0, 0.0, 0.5]).shape {
            Shape::Plane { point, .. } => assert!((point[2] - 0.48).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        // The default q0 is within the limits and the default reference presses 5 N.
        let robot = ArmRobot::load(&s).unwrap();
        check_q0(&robot.chain, &s.q0).unwrap();
        let r = ArmReference::at(&s.reference, 2.0, &[0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0], 6);
        assert_eq!(r.f_pos[2], 5.0);
        assert_eq!(r.f_neg[2], -5.0);
    }
    /// Under a torque-rate limit the controller starts from the holding torque `g(q0)` of the
    /// arm at rest (not from 0, which the limiter would ramp up from while the arm sags): the
    /// first tick's torque is within one limit step `R Δt` of `g(q0)` on every joint.
    #[test]
    fn the_rate_limit_starts_from_the_holding_torque() {
        let rate = 1000.0;
        let s = panda()
            .duration(0.01)
            .torque_rate_limit(rate)
            .build()
            .unwrap();
        let robot = ArmRobot::load(&s).unwrap();
        let d = robot.dynamics().unwrap();
        let mut g = vec![0.0; 7];
        d.gravity_torque(&mut d.new_data(), &s.q0, &mut g);
        assert!(g.iter().any(|t| t.abs() > 10.0 * rate * s.dt), "{g:?}");
        for feed in [ForceFeed::Sensor, ForceFeed::Rfob] {
            let o = ArmOptions {
                force_source: feed,
                ..ArmOptions::default()
            };
            let rec = run_arm_scenario(&s, &o).unwrap();
            for (i, gi) in g.iter().enumerate() {
                let t0 = rec.column(&crate::record::columns::tau(i)).unwrap()[0];
                assert!(
                    (t0 - gi).abs() <= rate * s.dt * (1.0 + 1e-9),
                    "{feed:?} joint {i}: {t0} vs g {gi}"
                );
            }
        }
    }
}
