//! URDF arms in simulation: the planar 2-link arm, the Franka Panda and the UR5, each with an
//! example task, controlled by the same `ucm_core::Umc` as the pantograph.
//!
//! Plant: the rigid-body dynamics of the URDF (`ucm_kinematics::ChainDynamics`: RNEA + CRBA
//! from the URDF inertials, gravity −9.81 m/s² along base z, the URDF `<dynamics>` friction),
//! integrated with semi-implicit Euler substeps; the contact force at the tool point enters
//! through `J_vᵀ`. Sensors: joint encoders (quantised), a filtered-difference velocity
//! estimate, and a 6-axis F/T sensor model at the tool ([`crate::sensors::ForceSensor`]).
//!
//! The controller: a `Umc` on a URDF task ([`ucm_kinematics::Axes`] for the planar arm,
//! [`ucm_kinematics::Pose6`] for the 6- and 7-axis arms), the nominal inertia `A_n(q)` from
//! the same URDF (CRBA every tick), gravity and Coriolis from the URDF as its torque model
//! (which seeds the DOB), and the null-space posture task on the redundant Panda.

use ucm_core::nalgebra::DMatrix;
use ucm_core::{Kinematics, Umc, UmcParams};
use ucm_kinematics::{
    Axes, Axis, ChainDynamics, Frame, ModelInertia, ModelTorque, Pose6, SerialChain, TaskScratch,
    UrdfModel,
};

use crate::environment::{ContactParams, Obstacle, Shape};
use crate::record::RunRecord;
use crate::sensors::{Encoder, ForceSensor, ForceSensorParams};

/// The planar 2-link arm shipped in `ucm-robots/models/planar2.urdf`.
pub const PLANAR2_URDF: &str = include_str!("../models/planar2.urdf");
/// The Franka Panda shipped in `ucm-robots/models/panda.urdf`.
pub const PANDA_URDF: &str = include_str!("../models/panda.urdf");
/// The UR5 shipped in `ucm-robots/models/ur5.urdf`.
pub const UR5_URDF: &str = include_str!("../models/ur5.urdf");

/// Errors of an arm run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArmError {
    /// The URDF or chain was rejected.
    #[error("robot model: {0}")]
    Model(#[from] ucm_kinematics::ModelError),
    /// The controller parameters were rejected.
    #[error("controller parameters: {0}")]
    Params(#[from] ucm_core::ParamError),
    /// A run option (or the scenario's duration, period or `q0`) is out of range.
    #[error("{0}")]
    Option(#[from] crate::validate::ArmOptionError),
}

/// Which task the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmTask {
    /// Tool position in the base x-y plane (m = 2).
    PlanarXY,
    /// Tool pose (m = 6): position and SO(3) orientation.
    Pose,
}

/// References at one instant, in the task's coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmReference {
    /// Task coordinates (2 for planar; position + quaternion `[x, y, z, qx, qy, qz, qw]` for
    /// pose).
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

/// A reference generator: time (s) and the initial task coordinates → references.
pub type ReferenceFn = fn(f64, &[f64]) -> ArmReference;

/// An example application on a URDF arm.
#[derive(Clone, Debug)]
pub struct ArmScenario {
    /// Name (`planar2_wall`, `panda_table`, `ur5_wall`).
    pub name: &'static str,
    /// URDF text.
    pub urdf: &'static str,
    /// Base link.
    pub base: &'static str,
    /// Tip link.
    pub tip: &'static str,
    /// Tool point along the tip link's z axis, m (the contact point).
    pub tool_z: f64,
    /// Initial configuration, rad.
    pub q0: Vec<f64>,
    /// The task.
    pub task: ArmTask,
    /// The obstacle, placed relative to the initial tool position (m).
    pub obstacle: fn([f64; 3]) -> Obstacle,
    /// References.
    pub reference: ReferenceFn,
    /// Duration, s.
    pub duration: f64,
    /// Control period, s.
    pub dt: f64,
    /// Controller parameters (sized for the task).
    pub params: fn(usize, usize) -> UmcParams,
    /// The task axis whose force is regulated (for metrics and plots): 0 = x, 1 = y, 2 = z.
    pub force_axis: usize,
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

fn hold_pose(x0: &[f64], p: [f64; 3], v: [f64; 3], a: [f64; 3], f: [f64; 6]) -> ArmReference {
    let mut x = x0.to_vec();
    x[..3].copy_from_slice(&p);
    ArmReference {
        x,
        xd: vec![v[0], v[1], v[2], 0.0, 0.0, 0.0],
        xdd: vec![a[0], a[1], a[2], 0.0, 0.0, 0.0],
        f_pos: f.to_vec(),
        f_neg: f.iter().map(|v| -v).collect(),
    }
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
fn panda_reference(t: f64, x0: &[f64]) -> ArmReference {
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
    )
}

/// UR5 reference: towards a vertical wall 3 cm ahead (+x), 2 cm behind it, pressing with
/// `F⁺_x = 8 + 4 sin(π t)` N, back out after 4 s.
fn ur5_reference(t: f64, x0: &[f64]) -> ArmReference {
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
    )
}

/// Planar reference: +x into a wall 4 cm ahead (reference 2 cm behind it), along the wall
/// (+y, 10 cm), back out.
fn planar_reference(t: f64, x0: &[f64]) -> ArmReference {
    let (b1, d1, a1) = blend(t, 0.0, 1.0);
    let (b2, d2, a2) = blend(t, 1.5, 1.5);
    let (b3, d3, a3) = blend(t, 3.5, 1.0);
    let depth = 0.06;
    let along = 0.10;
    ArmReference {
        x: vec![x0[0] + depth * (b1 - b3), x0[1] + along * b2],
        xd: vec![depth * (d1 - d3), along * d2],
        xdd: vec![depth * (a1 - a3), along * a2],
        f_pos: vec![5.0, 5.0],
        f_neg: vec![-5.0, -5.0],
    }
}

impl ArmScenario {
    /// Planar 2-link arm: trace a path that runs into a wall and along it.
    pub fn planar2_wall() -> Self {
        Self {
            name: "planar2_wall",
            urdf: PLANAR2_URDF,
            base: "base",
            tip: "tool",
            tool_z: 0.0,
            q0: vec![-0.6, 1.6],
            task: ArmTask::PlanarXY,
            obstacle: |p| {
                Obstacle::new(
                    Shape::Wall {
                        point: [p[0] + 0.04, 0.0],
                        normal: [-1.0, 0.0],
                    },
                    ContactParams::paper(),
                )
            },
            reference: planar_reference,
            duration: 5.0,
            dt: 1e-3,
            params: planar_params,
            force_axis: 0,
        }
    }

    /// Franka Panda: track a circle on a table while pressing 10 N, leave the table and come
    /// back; posture task in the null space.
    pub fn panda_table() -> Self {
        Self {
            name: "panda_table",
            urdf: PANDA_URDF,
            base: "panda_link0",
            tip: "panda_link8",
            tool_z: 0.1,
            q0: vec![0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785],
            task: ArmTask::Pose,
            obstacle: |p| {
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
            },
            reference: panda_reference,
            duration: 7.0,
            dt: 1e-3,
            params: panda_params,
            force_axis: 2,
        }
    }

    /// UR5: push against a vertical wall with a force profile.
    pub fn ur5_wall() -> Self {
        Self {
            name: "ur5_wall",
            urdf: UR5_URDF,
            base: "base_link",
            tip: "tool0",
            tool_z: 0.05,
            q0: vec![0.0, -1.9, 1.9, -1.571, -1.571, 0.0],
            task: ArmTask::Pose,
            obstacle: |p| {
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
            },
            reference: ur5_reference,
            duration: 6.0,
            dt: 1e-3,
            params: ur5_params,
            force_axis: 0,
        }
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

/// Options of an arm run.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmOptions {
    /// Seed of the sensor noise.
    pub seed: u64,
    /// F/T sensor model.
    pub sensor: ForceSensorParams,
    /// Encoder counts per revolution at the joint. Default 2²⁰ (a 20-bit absolute encoder).
    pub encoder_counts: f64,
    /// Velocity-estimate bandwidth, rad/s. Default 2000: it must stay well above the DOB
    /// bandwidth (600), or the lag of the estimate destabilises the loop (at 300 rad/s all
    /// three arms chatter and the UR5 diverges).
    pub velocity_bandwidth: f64,
    /// Plant substeps per control period. Default 10.
    pub substeps: usize,
    /// Keep every `decimate`-th tick in the record. Default 1.
    pub decimate: usize,
}

impl Default for ArmOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            sensor: ForceSensorParams::default(),
            encoder_counts: 1_048_576.0,
            velocity_bandwidth: 2000.0,
            substeps: 10,
            decimate: 1,
        }
    }
}

type ArmKinematics = Box<dyn Kinematics<Scratch = TaskScratch>>;
type ArmUmc = Umc<ArmKinematics, ModelInertia, ModelTorque>;

fn tool_frame(z: f64) -> Frame {
    let mut f = Frame::identity();
    f.translation.vector.z = z;
    f
}

/// The task kinematics of a scenario on its chain.
fn task_kinematics(s: &ArmScenario, chain: &SerialChain) -> Result<ArmKinematics, ArmError> {
    Ok(match s.task {
        ArmTask::PlanarXY => Box::new(Axes::new(chain.clone(), &[Axis::X, Axis::Y])?),
        ArmTask::Pose => Box::new(Pose6::new(chain.clone())),
    })
}

/// The UMC on a URDF arm as a [`crate::sim::TaskController`]: the scenario's task, `A_n(q)`
/// from the URDF (CRBA every tick), the URDF's gravity, Coriolis and friction as its torque
/// model, the posture task at the scenario's initial configuration.
pub struct ArmUmcController {
    umc: ArmUmc,
    state: ucm_core::UmcState<ArmKinematics, ModelInertia, ModelTorque>,
    out: ucm_core::TickOutput,
}

impl ArmUmcController {
    /// Builds it for `s` with the scenario's parameters.
    pub fn new(s: &ArmScenario) -> Result<Self, ArmError> {
        let model = UrdfModel::from_str(s.urdf)?;
        let mut chain = SerialChain::new(&model, s.base, s.tip)?;
        chain.set_tool(tool_frame(s.tool_z));
        let n = chain.dof();
        let nominal = ModelInertia(ChainDynamics::new(&model, &chain)?);
        let torque_model = ModelTorque::new(ChainDynamics::new(&model, &chain)?);
        let kin = task_kinematics(s, &chain)?;
        let m = kin.dims().task;
        let mut params = (s.params)(n, m);
        params.null_space.posture = Some(s.q0.clone());
        let umc = Umc::with_model(kin, nominal, torque_model, params)?;
        let out = umc.new_output();
        let state = umc.new_state();
        Ok(Self { umc, state, out })
    }

    /// The last tick's full diagnostics.
    pub fn output(&self) -> &ucm_core::TickOutput {
        &self.out
    }
}

impl crate::sim::TaskController for ArmUmcController {
    fn name(&self) -> &str {
        "umc"
    }

    fn step(
        &mut self,
        obs: &crate::sim::Observation<'_>,
        torque: &mut [f64],
    ) -> crate::sim::StepInfo {
        crate::sim::umc_step(&self.umc, &mut self.state, &mut self.out, obs, torque)
    }
}

/// Runs an arm scenario with the UMC ([`ArmUmcController`]). Columns: `x, y, z` (tool
/// position, m), `x_ref, y_ref, z_ref`, `fx, fy, fz` (true contact force the robot exerts,
/// N), `f_used` (force fed to the controller on the force axis), `fx_ref`/`fy_ref`/`fz_ref`
/// on the force axis (its reference in the direction it pushes: `F⁻` in mode −1, `F⁺` in
/// mode +1, NaN in position mode), `mode` (force axis mode), `contact`, `position_error`
/// (norm of the position part of `x(q_meas) ⊖ x_ref`), `tau1..n`.
pub fn run_arm_scenario(s: &ArmScenario, opts: &ArmOptions) -> Result<RunRecord, ArmError> {
    let mut ctrl = ArmUmcController::new(s)?;
    run_arm_with(s, opts, &mut ctrl)
}

/// Runs an arm scenario with any [`crate::sim::TaskController`] (the UMC of
/// [`run_arm_scenario`], the baselines of [`crate::baselines`]): the plant, sensors,
/// references, record columns and metrics. `f_used` and `mode` are what the controller
/// reports on the force axis.
pub fn run_arm_with(
    s: &ArmScenario,
    opts: &ArmOptions,
    ctrl: &mut dyn crate::sim::TaskController,
) -> Result<RunRecord, ArmError> {
    opts.validate(s)?;
    let model = UrdfModel::from_str(s.urdf)?;
    let mut chain = SerialChain::new(&model, s.base, s.tip)?;
    chain.set_tool(tool_frame(s.tool_z));
    let n = chain.dof();
    let mut plant = ChainDynamics::new(&model, &chain)?;
    let probe = task_kinematics(s, &chain)?;
    let mut probe_scratch = probe.new_scratch();
    let dims = probe.dims();
    let m = dims.task;
    let params = (s.params)(n, m);
    let (dt, torque_limit) = (params.dt, params.torque_limit);
    let mut x0 = vec![0.0; dims.coords];
    let mut jac_task = DMatrix::zeros(m, n);
    let _ = probe.forward(&mut probe_scratch, &s.q0, &mut x0, &mut jac_task);
    let mut jac6 = DMatrix::zeros(6, n);
    let p0 = chain.forward(&s.q0, &mut jac6).translation.vector;
    let obstacle = (s.obstacle)([p0.x, p0.y, p0.z]);
    let encoder = Encoder {
        lines_per_rev: opts.encoder_counts / 4.0,
        counts_per_line: 4.0,
        gear_ratio: 1.0,
    };
    let mut velocity = ucm_core::VelocityEstimator::new(n, opts.velocity_bandwidth);
    let mut sensor = ForceSensor::new(3, opts.sensor, opts.seed);
    let mut q = s.q0.clone();
    let mut qd = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    let mut q_meas = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut friction = vec![0.0; n];
    let mut applied = vec![0.0; n];
    let mut jv = DMatrix::zeros(3, n);
    let mut f_true = [0.0; 3];
    let mut f_meas = [0.0; 3];
    let mut f_task = vec![0.0; m];
    let mut x_meas = vec![0.0; dims.coords];
    let mut e = vec![0.0; m];
    let mut rec = RunRecord {
        scenario: s.name.to_string(),
        controller: ctrl.name().to_string(),
        force_source: "sensor".into(),
        ..RunRecord::default()
    };
    let steps = (s.duration / dt).round() as usize;
    let h = dt / opts.substeps as f64;
    let mut diverged = false;
    for k in 0..steps {
        let t = k as f64 * dt;
        for i in 0..n {
            q_meas[i] = encoder.read(q[i]);
        }
        let qd_est = velocity.update(&q_meas, dt).to_vec();
        sensor.read(&f_true, dt, &mut f_meas);
        for (i, f) in f_task.iter_mut().enumerate() {
            *f = if i < 3 && (s.task == ArmTask::Pose || i < 2) {
                f_meas[i]
            } else {
                0.0
            };
        }
        let r = (s.reference)(t, &x0);
        let obs = crate::sim::Observation {
            t,
            dt,
            q: &q_meas,
            qd: if k == 0 { &qd } else { &qd_est },
            force: if ctrl.wants_force() {
                Some(&f_task)
            } else {
                None
            },
            x_ref: &r.x,
            xd_ref: &r.xd,
            xdd_ref: &r.xdd,
            f_pos: &r.f_pos,
            f_neg: &r.f_neg,
        };
        let info = ctrl.step(&obs, &mut tau);
        crate::sensors::saturate(&mut tau, &torque_limit);
        if probe
            .forward(&mut probe_scratch, &q_meas, &mut x_meas, &mut jac_task)
            .is_ok()
        {
            probe.task_error(&x_meas, &r.x, &mut e);
        }
        let mut touching = false;
        for _ in 0..opts.substeps {
            let pose = chain.forward(&q, &mut jac6);
            for r in 0..3 {
                for c in 0..n {
                    jv[(r, c)] = jac6[(r, c)];
                }
            }
            let p = pose.translation.vector;
            let mut v = [0.0; 3];
            for r in 0..3 {
                v[r] = (0..n).map(|c| jv[(r, c)] * qd[c]).sum();
            }
            let c = obstacle.force(t, [p.x, p.y, p.z], v);
            touching |= c.touching;
            f_true = [-c.on_robot[0], -c.on_robot[1], -c.on_robot[2]];
            plant.friction_torque(&qd, &mut friction);
            for (a, (t, f)) in applied.iter_mut().zip(tau.iter().zip(&friction)) {
                *a = t - f;
            }
            if plant
                .forward_dynamics_with_contact(&q, &qd, &applied, &jv, &f_true, &mut qdd)
                .is_err()
            {
                diverged = true;
                break;
            }
            for i in 0..n {
                qd[i] += h * qdd[i];
                q[i] += h * qd[i];
            }
        }
        if q.iter().chain(&qd).any(|v| !v.is_finite() || v.abs() > 1e3) {
            diverged = true;
        }
        if k % opts.decimate == 0 {
            let p = chain.pose(&q).translation.vector;
            rec.time.push(t);
            for (name, v) in [
                ("x", p.x),
                ("y", p.y),
                ("z", p.z),
                ("x_ref", r.x[0]),
                ("y_ref", r.x[1]),
                ("z_ref", if r.x.len() > 2 { r.x[2] } else { p0.z }),
                ("fx", f_true[0]),
                ("fy", f_true[1]),
                ("fz", f_true[2]),
                ("f_used", info.force_used[s.force_axis]),
                ("contact", if touching { 1.0 } else { 0.0 }),
            ] {
                rec.push(name, v);
            }
            let mode = f64::from(info.mode[s.force_axis]);
            rec.push("mode", mode);
            let f_ref = if mode < 0.0 {
                r.f_neg[s.force_axis]
            } else if mode > 0.0 {
                r.f_pos[s.force_axis]
            } else {
                f64::NAN
            };
            rec.push(&format!("{}_ref", ["fx", "fy", "fz"][s.force_axis]), f_ref);
            let err: f64 = (0..3.min(m)).map(|i| e[i] * e[i]).sum::<f64>().sqrt();
            rec.push("position_error", err);
            for (i, t) in tau.iter().enumerate() {
                rec.push(&format!("tau{}", i + 1), *t);
            }
        }
        if diverged {
            break;
        }
    }
    rec.flags.insert("diverged".into(), diverged);
    fill_arm_metrics(&mut rec, s.force_axis);
    Ok(rec)
}

/// The metrics of `docs/metrics.md` for an arm run, on its force axis.
fn fill_arm_metrics(rec: &mut RunRecord, axis: usize) {
    let fname = ["fx", "fy", "fz"][axis];
    let (Some(f), Some(mode), Some(f_ref), Some(contact), Some(err)) = (
        rec.column(fname).map(<[f64]>::to_vec),
        rec.column("mode").map(<[f64]>::to_vec),
        rec.column(&format!("{fname}_ref")).map(<[f64]>::to_vec),
        rec.column("contact").map(<[f64]>::to_vec),
        rec.column("position_error").map(<[f64]>::to_vec),
    ) else {
        return;
    };
    let t = rec.time.clone();
    let dt = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    // Free motion: the force axis in position mode and no contact, after 0.5 s.
    let free: Vec<f64> = (0..t.len())
        .filter(|&k| t[k] >= 0.5 && mode[k] == 0.0 && contact[k] == 0.0)
        .map(|k| err[k])
        .collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let mut in_force = 0.0;
    let (mut e2, mut r2, mut nf) = (0.0, 0.0, 0usize);
    for k in 0..t.len() {
        if mode[k] != 0.0 {
            in_force += dt;
        } else {
            in_force = 0.0;
        }
        if in_force >= 0.05 && f_ref[k].is_finite() {
            e2 += (f[k] - f_ref[k]).powi(2);
            r2 += f_ref[k].powi(2);
            nf += 1;
        }
    }
    let peak = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let peak_ref = f_ref
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let mut tv = 0.0;
    let mut max_tau = 0.0f64;
    let mut i = 1;
    while let Some(tau) = rec.column(&format!("tau{i}")) {
        tv += tau.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
        max_tau = tau.iter().fold(max_tau, |a, v| a.max(v.abs()));
        i += 1;
    }
    let duration = t.last().copied().unwrap_or(0.0).max(dt);
    let metrics = [
        (
            "free_rms_position_error_m",
            if free.is_empty() {
                f64::NAN
            } else {
                rms(&free)
            },
        ),
        (
            "force_rms_error_rel",
            if nf == 0 { f64::NAN } else { (e2 / r2).sqrt() },
        ),
        ("peak_force_ratio", peak / peak_ref),
        ("chatter_tv_per_s", tv / duration),
        ("max_abs_torque_nm", max_tau),
    ];
    for (k, v) in metrics {
        rec.metrics.insert(k.to_string(), v);
    }
}

/// Runs `scenario` with default options, writes `<out>/<name>.{csv,json,png,svg}` and prints
/// the metrics: the body of the per-robot example programs. `args`: `--out DIR` (default
/// `out`).
pub fn example_main(
    scenario: ArmScenario,
    args: &[String],
) -> Result<RunRecord, Box<dyn std::error::Error>> {
    let mut out = std::path::PathBuf::from("out");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().ok_or("--out needs a directory")?.into(),
            other => return Err(format!("unknown argument `{other}` (expected --out DIR)").into()),
        }
    }
    std::fs::create_dir_all(&out)?;
    let start = std::time::Instant::now();
    eprintln!(
        "running {} ({} s simulated)...",
        scenario.name, scenario.duration
    );
    let rec = run_arm_scenario(&scenario, &ArmOptions::default())?;
    let stem = out.join(scenario.name);
    crate::output::write_csv(&rec, &stem.with_extension("csv"))?;
    crate::output::write_metrics_json(&rec, &stem.with_extension("json"))?;
    let fname = ["fx", "fy", "fz"][scenario.force_axis];
    let axis = ["x", "y", "z"][scenario.force_axis];
    let files = crate::plot::plot_timeseries(&rec, &["x", "y", "z", fname, "mode", "tau1"], &stem)?;
    let _ = axis;
    eprintln!("done in {:.2} s", start.elapsed().as_secs_f64());
    println!("{}", crate::output::summary_table(&[&rec]));
    for f in files {
        println!("wrote {}", f.display());
    }
    println!("wrote {}.csv and {}.json", stem.display(), stem.display());
    Ok(rec)
}
