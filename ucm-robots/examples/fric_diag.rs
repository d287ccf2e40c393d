//! Diagnosis of the RFOB on arms with joint Coulomb friction (issue 13: the Unitree Z1 and the
//! xArm7): the table task with the RFOB route, the controller's torque model unchanged except
//! for its Coulomb term, which is replaced as a diagnosis (`--fric MODE`):
//! - `est` (default, what the library does): `f_c sign(q̂̇)` on the velocity estimate;
//! - `true`: `f_c sign(q̇)` on the plant's true velocity at the tick (diagnosis only);
//! - `none`: no Coulomb term;
//! - `dead:V`: `f_c sign(q̂̇)` where `|q̂̇| > V` rad/s, 0 below;
//! - `oracle`: the friction torque the plant applied over the last period (`ArmPlant::
//!   friction_mean`, viscous included), through the velocity estimate's first-order filter
//!   like `T_ref`: what a perfect friction model would report (diagnosis only);
//! - `cmd:V`: where `|q̂̇| < V`, the direction of the commanded joint velocity
//!   `J⁺ ẋ_ref` instead of the estimate's.
//!
//! Prints the metrics of the table task, the RMS of the estimate's normal-force error
//! `F̂_z − F_z` in contact (1–3.5 s), and per joint the RMS of the model's friction error
//! against the oracle over the same window, with its share of time below 0.01 rad/s.
//!
//! `cargo run --release -p ucm-robots --example fric_diag -- ERD_DIR --arms z1,xarm7
//! [--position] [--scales 1,0.8] [--fric MODE] [--sensor] [--no-friction] [--adapt]
//! [--rfob-bw G]` (`--rfob-bw`: the route's RFOB bandwidth replaced by `G` rad/s, order 2 kept;
//! `--adapt`: `UmcParams::rfob_friction` on; `--sensor`: the F/T sensor instead of the RFOB;
//! `--no-friction`: every URDF `friction` 0, plant and rule alike).
use std::cell::RefCell;
use std::rc::Rc;

use ucm_core::nalgebra::DMatrix;
use ucm_core::{ForceSource, Kinematics, TorqueModel, Umc, VelocitySource};
use ucm_kinematics::{ChainDynamics, DynamicsData};
use ucm_robots::arm::{
    ArmInertia, ArmOptions, ArmPlant, ArmReferenceSource, ArmRobot, ArmScenario, ArmTask,
};
use ucm_robots::record::RunRecord;
use ucm_robots::sensors::{Encoder, ForceSensor, JointSensors};
use ucm_robots::sim::{
    Bounds, ForceFeed, Guarded, LoopConfig, LoopSensors, Observation, Plant, PlantFault, Sensed,
    StepInfo, TaskController, run_loop, umc_step,
};
use ucm_robots::table::table_metrics;

#[derive(Clone, Copy, Debug)]
enum Mode {
    Est,
    True,
    None,
    Dead(f64),
    Oracle,
    Cmd(f64),
}

#[derive(Default)]
struct Truth {
    t: f64,
    qd: Vec<f64>,
    fric_filt: Vec<f64>,
    qd_cmd: Vec<f64>,
    armed: bool,
    err2: Vec<f64>,
    slow: Vec<f64>,
    count: f64,
    c_max: Vec<f64>,
    c_first: Option<f64>,
}

struct DiagModel {
    dynamics: ChainDynamics,
    mode: Mode,
    truth: Rc<RefCell<Truth>>,
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl TorqueModel for DiagModel {
    type Scratch = (DynamicsData, Vec<f64>);
    fn new_scratch(&self) -> Self::Scratch {
        (self.dynamics.new_data(), vec![0.0; self.dynamics.dof()])
    }
    fn model_torque(
        &self,
        (data, fr): &mut Self::Scratch,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool {
        self.dynamics.model_torque(data, q, qd, out);
        self.dynamics.friction_torque(qd, fr);
        let mut tr = self.truth.borrow_mut();
        let jd = self.dynamics.joint_dynamics();
        let count = tr.armed && (1.0..3.5).contains(&tr.t);
        tr.armed = false;
        for i in 0..out.len() {
            let (b, c) = (jd[i].damping, jd[i].friction);
            let f = match self.mode {
                Mode::Est => fr[i],
                Mode::True => b * qd[i] + c * sign(tr.qd[i]),
                Mode::None => b * qd[i],
                Mode::Dead(v) => {
                    b * qd[i]
                        + if qd[i].abs() > v {
                            c * sign(qd[i])
                        } else {
                            0.0
                        }
                }
                Mode::Oracle => tr.fric_filt[i],
                Mode::Cmd(v) => {
                    let dir = if qd[i].abs() >= v {
                        qd[i]
                    } else {
                        tr.qd_cmd[i]
                    };
                    b * qd[i] + c * sign(dir)
                }
            };
            out[i] += f - fr[i];
            if count {
                // The model's friction against the oracle's.
                let e = f - tr.fric_filt[i];
                tr.err2[i] += e * e;
                if tr.qd[i].abs() < 0.01 {
                    tr.slow[i] += 1.0;
                }
            }
        }
        if count {
            tr.count += 1.0;
        }
        true
    }
}

type Kin = Box<dyn Kinematics<Scratch = ucm_kinematics::task::TaskScratch>>;

struct Ctrl {
    umc: Guarded<Kin, ArmInertia, DiagModel>,
    out: ucm_core::TickOutput,
    truth: Rc<RefCell<Truth>>,
    kin: Kin,
    kin_scratch: ucm_kinematics::task::TaskScratch,
    x: Vec<f64>,
    jac: DMatrix<f64>,
}

impl TaskController for Ctrl {
    fn name(&self) -> &str {
        "umc"
    }
    fn wants_force(&self) -> bool {
        matches!(self.umc.umc().params().force_source, ForceSource::Measured)
    }
    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        // q̇_cmd = J⁺ ẋ_ref (damped least squares).
        if self
            .kin
            .forward(&mut self.kin_scratch, obs.q, &mut self.x, &mut self.jac)
            .is_ok()
        {
            let j = &self.jac;
            let m = j.nrows();
            let jjt = j * j.transpose() + DMatrix::identity(m, m) * 1e-6;
            let xd = ucm_core::nalgebra::DVector::from_column_slice(obs.xd_ref);
            if let Some(y) = jjt.lu().solve(&xd) {
                let qd = j.transpose() * y;
                self.truth
                    .borrow_mut()
                    .qd_cmd
                    .copy_from_slice(qd.as_slice());
            }
        }
        {
            let mut tr = self.truth.borrow_mut();
            tr.t = obs.t;
            tr.armed = true;
        }
        let info = umc_step(&mut self.umc, &mut self.out, obs, torque);
        let mut tr = self.truth.borrow_mut();
        tr.armed = false;
        if let Guarded::Supervised(_, st) = &self.umc {
            let c = st.controller_state().rfob_friction_amplitude();
            for (m, v) in tr.c_max.iter_mut().zip(c) {
                *m = m.max(v.abs());
            }
            if tr.c_first.is_none() && c.iter().any(|v| *v != 0.0) {
                tr.c_first = Some(obs.t);
            }
        }
        drop(tr);
        info
    }
    fn supervised(&self) -> bool {
        matches!(self.umc, Guarded::Supervised(..))
    }
}

struct DiagPlant {
    inner: ArmPlant,
    truth: Rc<RefCell<Truth>>,
    a_vel: f64,
}

impl Plant for DiagPlant {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn q(&self) -> &[f64] {
        self.inner.q()
    }
    fn qd(&self) -> &[f64] {
        self.inner.qd()
    }
    fn sense(&mut self, t: f64) -> Result<Sensed, PlantFault> {
        self.inner.sense(t)
    }
    fn advance(&mut self, t: f64, dt: f64, substeps: usize, tau: &[f64]) -> Result<(), PlantFault> {
        self.inner.advance(t, dt, substeps, tau)?;
        let mut tr = self.truth.borrow_mut();
        tr.qd.copy_from_slice(self.inner.qd());
        let a = self.a_vel;
        for (f, m) in tr.fric_filt.iter_mut().zip(self.inner.friction_mean()) {
            *f = a * *f + (1.0 - a) * m;
        }
        Ok(())
    }
}

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn run(
    s: &ArmScenario,
    scale: f64,
    mode: Mode,
    rfob: bool,
    adapt: bool,
    first: bool,
    rfob_bw: Option<f64>,
) -> Result<(RunRecord, Truth), Box<dyn std::error::Error>> {
    let robot = ArmRobot::load(s)?;
    let n = robot.chain.dof();
    let opts = ArmOptions {
        inertia_scale: scale,
        ..ArmOptions::default()
    };
    let truth = Rc::new(RefCell::new(Truth {
        qd: vec![0.0; n],
        fric_filt: vec![0.0; n],
        qd_cmd: vec![0.0; n],
        err2: vec![0.0; n],
        slow: vec![0.0; n],
        c_max: vec![0.0; n],
        ..Truth::default()
    }));
    let kin = s.task_kinematics(&robot)?;
    let dims = kin.dims();
    let mut x0 = vec![0.0; dims.coords];
    let mut jac = DMatrix::zeros(dims.task, n);
    let mut ks = kin.new_scratch();
    kin.forward(&mut ks, &s.q0, &mut x0, &mut jac)
        .map_err(|_| "kinematics")?;
    let mut params = s.controller_params(&robot)?;
    params.null_space.posture = Some(s.q0.clone());
    params.velocity_source = VelocitySource::FilteredDifference {
        bandwidth: opts.velocity_bandwidth,
    };
    if rfob {
        ucm_kinematics::rfob_route(&mut params, s.task.axes());
    }
    params.rfob_friction.enabled = adapt;
    if let Some(g) = rfob_bw {
        params.force_source = ForceSource::ReactionObserver { bandwidth: g };
    }
    if first {
        // How much tool force a Coulomb-sized error at each joint makes: row z of
        // (J Jᵀ)⁻¹ J at q0, times f_c.
        let jjt = &jac * jac.transpose();
        if let Some(inv) = jjt.try_inverse() {
            let map = inv * &jac;
            let jd = robot.dynamics()?;
            let row: Vec<String> = (0..n)
                .map(|i| {
                    format!(
                        "{:.2}",
                        (map[(2, i)] * jd.joint_dynamics()[i].friction).abs()
                    )
                })
                .collect();
            println!(
                "# {}: |F_z| per joint from an error f_c at that joint, N (q0): {}",
                s.name,
                row.join(" ")
            );
        }
    }
    let dt = params.dt;
    let model = DiagModel {
        dynamics: robot.dynamics()?,
        mode,
        truth: truth.clone(),
    };
    let umc = Umc::with_model(
        s.task_kinematics(&robot)?,
        ArmInertia::new(robot.dynamics()?, scale),
        model,
        params.clone(),
    )?;
    let limits = opts.supervisor.limits(s.safety_limits(&x0, dims.task));
    let out = umc.new_output();
    let mut ctrl = Ctrl {
        umc: Guarded::new(umc, limits)?,
        out,
        truth: truth.clone(),
        kin,
        kin_scratch: ks,
        x: x0.clone(),
        jac,
    };
    let p0 = robot.chain.pose(&s.q0).translation.vector;
    let obstacle = (s.obstacle)([p0.x, p0.y, p0.z]);
    let mut plant = DiagPlant {
        inner: ArmPlant::new(&robot, &s.q0, vec![obstacle])?,
        truth: truth.clone(),
        a_vel: (-opts.velocity_bandwidth * dt).exp(),
    };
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
        dt,
        substeps: opts.substeps,
        ticks: (s.duration / dt).round() as usize,
        jitter: 0.0,
        drop_rate: 0.0,
        seed: opts.seed,
        record_every: 1,
        force_feed: if rfob {
            ForceFeed::Rfob
        } else {
            ForceFeed::Sensor
        },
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
    let reference = ArmReferenceSource::new(s.reference.clone(), x0, dims.task, p0.z);
    let mut rec = run_loop(
        &mut plant,
        &mut ctrl,
        &reference,
        &mut sensors,
        &cfg,
        RunRecord::default(),
    );
    table_metrics(&mut rec);
    drop(ctrl);
    drop(plant);
    let t = Rc::try_unwrap(truth).map_err(|_| "shared")?.into_inner();
    Ok((rec, t))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::path::PathBuf::from(&args[0]);
    let all = [
        ("z1", "z1_description/urdf/z1.urdf", "link00", "link06"),
        (
            "xarm7",
            "xarm_description/urdf/xarm7.urdf",
            "link_base",
            "link7",
        ),
        (
            "jaco2",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_base",
            "j2s6s200_end_effector",
        ),
        (
            "ur3",
            "ur_description/urdf/ur3_robot.urdf",
            "base_link",
            "tool0",
        ),
    ];
    let pick = arg(&args, "--arms").unwrap_or("z1,xarm7".into());
    let scales: Vec<f64> = arg(&args, "--scales")
        .unwrap_or("1,0.8".into())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let mode = match arg(&args, "--fric").as_deref().unwrap_or("est") {
        "est" => Mode::Est,
        "true" => Mode::True,
        "none" => Mode::None,
        "oracle" => Mode::Oracle,
        m if m.starts_with("dead:") => Mode::Dead(m[5..].parse()?),
        m if m.starts_with("cmd:") => Mode::Cmd(m[4..].parse()?),
        m => return Err(format!("unknown --fric {m}").into()),
    };
    let task = if args.iter().any(|a| a == "--position") {
        ArmTask::Position
    } else {
        ArmTask::Pose
    };
    let rfob = !args.iter().any(|a| a == "--sensor");
    for (name, path, base, tip) in all {
        if !pick.split(',').any(|p| p == name) {
            continue;
        }
        let text = std::fs::read_to_string(dir.join(path))?;
        let text = if args.iter().any(|a| a == "--no-friction") {
            text.replace("friction=\"1.0\"", "friction=\"0\"")
                .replace("friction=\"2.0\"", "friction=\"0\"")
                .replace("friction=\"1\"", "friction=\"0\"")
        } else {
            text
        };
        let s = ArmScenario::builder(ucm_robots::arm::UrdfSource::Text(text), base, tip)
            .name(name)
            .task(task)
            .build()?;
        let adapt = args.iter().any(|a| a == "--adapt");
        for (k, &sc) in scales.iter().enumerate() {
            let bw = arg(&args, "--rfob-bw").map(|v| v.parse()).transpose()?;
            let (rec, tr) = run(&s, sc, mode, rfob, adapt, k == 0, bw)?;
            let m = |k: &str| rec.metrics.get(k).copied().unwrap_or(f64::NAN);
            let t = &rec.time;
            let (fz, fu, c) = (
                &rec.columns["fz"],
                &rec.columns["fz_used"],
                &rec.columns["contact"],
            );
            let (mut e2, mut k, mut lost) = (0.0, 0.0, 0.0);
            for i in 0..t.len() {
                if (1.0..3.5).contains(&t[i]) {
                    e2 += (fu[i] - fz[i]).powi(2);
                    k += 1.0;
                    if c[i] == 0.0 {
                        lost += 1.0;
                    }
                }
            }
            // Sign changes of each joint's true velocity over 1–3.5 s.
            let flips: Vec<String> = (1..=tr.err2.len())
                .map(|j| {
                    let v = &rec.columns[&format!("qd{j}")];
                    let mut c = 0;
                    for i in 1..t.len() {
                        if (1.0..3.5).contains(&t[i]) && v[i] * v[i - 1] < 0.0 {
                            c += 1;
                        }
                    }
                    c.to_string()
                })
                .collect();
            println!(
                "# {name} x{sc}: sign changes of q̇ per joint, 1–3.5 s: {}",
                flips.join(" ")
            );
            let per: Vec<String> = (0..tr.err2.len())
                .map(|i| {
                    format!(
                        "{:.2}({:.0}%)",
                        (tr.err2[i] / tr.count.max(1.0)).sqrt(),
                        100.0 * tr.slow[i] / tr.count.max(1.0)
                    )
                })
                .collect();
            println!(
                "{name} x{sc} {mode:?}: force {:.2} % (x y z {:.1} {:.1} {:.1}) peak {:.2} free {:.3} mm tang {:.3} mm | F̂z−Fz RMS {:.3} N, no contact {:.0} % of 1–3.5 s | friction err RMS N·m (time |q̇|<0.01) {}{}{}",
                m("force_rms_error_rel") * 100.0,
                m("force_rms_error_rel_x") * 100.0,
                m("force_rms_error_rel_y") * 100.0,
                m("force_rms_error_rel_z") * 100.0,
                m("peak_force_ratio"),
                m("free_rms_position_error_m") * 1e3,
                m("contact_rms_tangential_error_m") * 1e3,
                (e2 / k).sqrt(),
                100.0 * lost / k,
                per.join(" "),
                if adapt {
                    format!(
                        " | ĉ first ≠ 0 at {:?} s, max |ĉ| {:?}",
                        tr.c_first,
                        tr.c_max
                            .iter()
                            .map(|v| (v * 1000.0).round() / 1000.0)
                            .collect::<Vec<_>>()
                    )
                } else {
                    String::new()
                },
                if rec.flags["diverged"] {
                    " DIVERGED"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}
