//! The paper's three experiments as scenarios (umc-notes §4) and [`run_scenario`].
//!
//! Reference path (all scenarios): $x_{ref} = 0.03 \sin(\pi t)$,
//! $y_{ref} = 0.29 - 0.04\cos(\pi t)$ (m), so the end effector oscillates between
//! $y = 0.25$ and $0.33$ with period 2 s and meets the obstacle once per period.
//!
//! Controller parameters: `UmcParams::paper_table1()` with these deviations ([`tuned_params`]),
//! each measured (numbers in `docs/simulation.md`):
//!
//! * `torque_limit` = the drive's output torque limit ([`TorqueLimit`], default peak);
//! * `C = (150, 150)` 1/s (Table 1: 40). When the reference leaves the obstacle the robot
//!   starts from rest behind it, and `σ = ė + Ce → 0` lets the error decay only at the rate
//!   `C`: with 40 the release transient alone gives a free-motion RMS error of 0.36 mm on
//!   Exp-1 (the bound is 0.1 mm); with 150 it is 0.03 mm;
//! * `K = (500, 500)` 1/s (Table 1: 8000, 5000) and `g_d = g_σ = 500` rad/s (Table 1:
//!   2500). With Table 1's gains the loop falls into a limit cycle between the torque limits
//!   (total variation ≈ 6 700 N·m/s, force error 6.4 % on Exp-1 with the F/T sensor model):
//!   the 500 Hz anti-alias filter of the sensor and the velocity estimate lag the force and
//!   velocity signals, and `K g_σ` must stay below about the square of the slowest of those
//!   bandwidths (the rule measured in `ucm-core/tests/closed_loop.rs`). `K` also passes the
//!   sensor noise (σ = 0.05 N) into the force: K = 2000 gives 2.0 %, 1000 gives 1.4 %,
//!   500 gives 1.2 % on Exp-1;
//! * `ρ_x = 0.02` with `D_en,x = 50` (Table 1: 0.06 and 17; `ρ D_en = 1` either way). On
//!   the wedge's 45° faces the contact force has an x component as large as the y force. The
//!   x axis, in position mode, is then the admittance `ė_x + C e_x = −ρ F_x`: with 0.06 the
//!   face pushes it 1.6 mm off its reference and flips it by 3.2 mm at the apex, which costs
//!   the y force 9.6 % RMS on Exp-3; with 0.02, 3.9 %. Exp-1 and Exp-2 are unchanged;
//! * with the RFOB, its bandwidth is 6000 rad/s (Table 1 gives none): the tuning rule of
//!   `ucm-core/tests/closed_loop.rs` needs `K g_σ < g_r²`, i.e. `g_r > 1000` here.
//!
//! Pass `ScenarioOptions::params = Some(UmcParams::paper_table1())` to run Table 1 as is.

use thiserror::Error;
use ucm_core::{ForceSource, ParamError, UmcParams, VelocitySource};

use crate::environment::{ContactParams, Obstacle, Shape};
use crate::metrics;
use crate::pantograph::{PantographPlant, PlantParams, PlantState};
use crate::record::{RunRecord, columns as col};
use crate::sensors::{
    DEFAULT_VELOCITY_BANDWIDTH, Encoder, ForceSensor, ForceSensorParams, JointSensors, Pcg32,
    saturate,
};
use crate::sim::{Observation, PlantSim, TaskController, UmcController};

/// Extra record columns this simulation fills besides [`crate::record::columns`].
pub mod extra_columns {
    /// Joint angle 1 (true), rad.
    pub const Q1: &str = "q1";
    /// Joint angle 2 (true), rad.
    pub const Q2: &str = "q2";
    /// Penetration depth, m.
    pub const DEPTH: &str = "depth";
    /// `1` on ticks where the controller reported a fault.
    pub const FAULT: &str = "fault";
}

/// Where the force fed to the controller comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceFeed {
    /// The exact contact force.
    Ideal,
    /// The F/T sensor model ([`ForceSensorParams`]).
    Sensor,
    /// None: the controller's reaction force observer (`ForceSource::ReactionObserver`).
    Rfob,
}

impl ForceFeed {
    /// `ideal`, `sensor`, `rfob`.
    pub fn name(self) -> &'static str {
        match self {
            ForceFeed::Ideal => "ideal",
            ForceFeed::Sensor => "sensor",
            ForceFeed::Rfob => "rfob",
        }
    }
}

/// Which drive torque limit is fed to the plant and the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueLimit {
    /// `η N T_peak` (default; the drive's current limit, for short periods).
    Peak,
    /// `η N T_cont` (thermal, continuous).
    Continuous,
}

/// Options of one run. Defaults: [`ScenarioOptions::default`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioOptions {
    /// Force fed to the controller. Default [`ForceFeed::Sensor`].
    pub force_source: ForceFeed,
    /// Start at reference + `(dx, dy)` (m) instead of on the reference. Default `None`.
    pub initial_offset: Option<[f64; 2]>,
    /// Seed of every random stream. Default 1.
    pub seed: u64,
    /// Duration, s. Default: the scenario's (4 s, two contact episodes).
    pub duration: Option<f64>,
    /// Control period, s. Default 200 µs (paper).
    pub dt: f64,
    /// RK4 substeps per control period. Default 2 (100 µs; Exp-1..3 metrics agree with
    /// 10 substeps of 20 µs to three significant digits, and the fastest mode, a 50 kN/m
    /// contact at ω ≈ 500 rad/s, has ω h = 0.05).
    pub substeps: usize,
    /// Nominal inertia scale `S`: `A_n = S · M(q)`. Default 1.
    pub inertia_scale: f64,
    /// Environment stiffness `K_e`, N/m. Default 5000.
    pub stiffness: f64,
    /// Environment damping `D_e`, N·s/m. Default 17.
    pub damping: f64,
    /// Coulomb friction coefficient of the obstacle surface. Default 0.
    pub surface_friction: f64,
    /// Measurement delay of the encoder and the force signal, control periods. Default 0.
    pub delay_ticks: usize,
    /// Probability that a controller tick is dropped (the drive holds the last torque for
    /// another period; the next tick sees the longer period). Default 0.
    pub drop_rate: f64,
    /// The joint encoders. Default [`Encoder::default`] (the paper's 0.000473°).
    pub encoder: Encoder,
    /// Period jitter: each period is `dt (1 + jitter · u)`, `u` uniform in `[−1, 1]`.
    /// Default 0.
    pub jitter: f64,
    /// Velocity-estimate bandwidth, rad/s. Default [`DEFAULT_VELOCITY_BANDWIDTH`].
    pub velocity_bandwidth: f64,
    /// Feed the controller the exact joint velocity instead of the estimate. Default false.
    pub exact_velocity: bool,
    /// F/T sensor model. Default [`ForceSensorParams::default`].
    pub sensor: ForceSensorParams,
    /// RFOB bandwidth, rad/s. Default 6000 (module docs).
    pub rfob_bandwidth: f64,
    /// Torque limit. Default [`TorqueLimit::Peak`].
    pub torque_limit: TorqueLimit,
    /// Controller parameters; `None` (default): [`tuned_params`], Table 1 with the deviations
    /// of the module docs. When given, `force_source` and `torque_limit` are still overwritten to match
    /// the run.
    pub params: Option<UmcParams>,
    /// Nominal environment stiffness `K_en`, N/m, for the stiffness rule of
    /// [`crate::tuning`]: when given, the controller's `K` is scaled by
    /// [`crate::tuning::apply_stiffness_rule`] (contacts harder than the 5000 N/m the gains
    /// were tuned at get a proportionally smaller `K`). Default `None`: the gains as they are.
    pub nominal_stiffness: Option<f64>,
    /// Record every n-th tick. Default 1.
    pub record_every: usize,
}

impl Default for ScenarioOptions {
    fn default() -> Self {
        Self {
            force_source: ForceFeed::Sensor,
            initial_offset: None,
            seed: 1,
            duration: None,
            dt: 200e-6,
            substeps: 2,
            inertia_scale: 1.0,
            stiffness: 5000.0,
            damping: 17.0,
            surface_friction: 0.0,
            delay_ticks: 0,
            jitter: 0.0,
            drop_rate: 0.0,
            encoder: Encoder::default(),
            velocity_bandwidth: DEFAULT_VELOCITY_BANDWIDTH,
            exact_velocity: false,
            sensor: ForceSensorParams::default(),
            rfob_bandwidth: 6000.0,
            torque_limit: TorqueLimit::Peak,
            params: None,
            nominal_stiffness: None,
            record_every: 1,
        }
    }
}

/// Reference of a scenario at time `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// `x_ref`, m.
    pub x: [f64; 2],
    /// `ẋ_ref`, m/s.
    pub xd: [f64; 2],
    /// `ẍ_ref`, m/s².
    pub xdd: [f64; 2],
    /// `F⁺_ref`, N.
    pub f_pos: [f64; 2],
    /// `F⁻_ref`, N.
    pub f_neg: [f64; 2],
}

/// Force reference profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceProfile {
    /// `F⁺ = f` on both axes.
    Constant(f64),
    /// `F⁺ = f (1 + a sin 2πt)` on both axes (Exp-1: `f = 2`, `a = 0.3`).
    Sinusoid {
        /// Mean, N.
        mean: f64,
        /// Relative amplitude.
        amplitude: f64,
    },
}

/// One of the paper's experiments.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name (`exp1`, …).
    pub name: String,
    /// Obstacle geometry.
    pub shape: Shape,
    /// `F⁺_ref` profile (`F⁻ = −F⁺`) of the y axis.
    pub force: ForceProfile,
    /// The x axis' force limits as a multiple of the y axis' (1: "x limits the same").
    pub x_force_scale: f64,
    /// Default duration, s.
    pub duration: f64,
    /// The plant.
    pub plant: PlantParams,
}

impl Scenario {
    /// Exp-1: flat wall `y ≥ 0.27`, `F⁺ = 2 (1 + 0.3 sin 2πt)`.
    pub fn exp1() -> Self {
        Self {
            name: "exp1".into(),
            shape: Shape::exp1_wall(),
            force: ForceProfile::Sinusoid {
                mean: 2.0,
                amplitude: 0.3,
            },
            x_force_scale: 1.0,
            duration: 4.0,
            plant: PlantParams::paper(),
        }
    }

    /// Exp-2: disk of radius 0.05 centred at (0, 0.32), `F⁺ = 2`.
    pub fn exp2() -> Self {
        Self {
            name: "exp2".into(),
            shape: Shape::exp2_disk(),
            force: ForceProfile::Constant(2.0),
            x_force_scale: 1.0,
            duration: 4.0,
            plant: PlantParams::paper(),
        }
    }

    /// Exp-3: wedge with apex (0, 0.275), faces at ±45°, `F⁺_y = 4`, x limits ±10 N.
    ///
    /// On a ±45° face a y force of 4 N comes with an x force of 4 N. With x limits equal to
    /// y's the x axis saturates too, both axes regulate force, nothing holds the position
    /// along the face and the end effector slides along it away from its reference (force
    /// error 0.35 on x). The paper's Exp-3 (C) shows x still tracking its reference in
    /// contact, so x gets limits the face's force does not reach: ±10 N.
    pub fn exp3() -> Self {
        Self {
            name: "exp3".into(),
            shape: Shape::exp3_wedge(),
            force: ForceProfile::Constant(4.0),
            x_force_scale: 2.5,
            duration: 4.0,
            plant: PlantParams::paper(),
        }
    }

    /// The reference at time `t` (s).
    pub fn reference(&self, t: f64) -> Reference {
        use core::f64::consts::PI;
        let (s, c) = (PI * t).sin_cos();
        let fp = match self.force {
            ForceProfile::Constant(f) => f,
            ForceProfile::Sinusoid { mean, amplitude } => {
                mean * (1.0 + amplitude * (2.0 * PI * t).sin())
            }
        };
        Reference {
            x: [0.03 * s, 0.29 - 0.04 * c],
            xd: [0.03 * PI * c, 0.04 * PI * s],
            xdd: [-0.03 * PI * PI * s, 0.04 * PI * PI * c],
            f_pos: [self.x_force_scale * fp, fp],
            f_neg: [-self.x_force_scale * fp, -fp],
        }
    }

    /// The controller parameters for a run: Table 1 plus the deviations of the module docs.
    pub fn controller_params(&self, opts: &ScenarioOptions, plant: &PantographPlant) -> UmcParams {
        let mut p = opts.params.clone().unwrap_or_else(tuned_params);
        if let Some(k_en) = opts.nominal_stiffness {
            crate::tuning::apply_stiffness_rule(&mut p, k_en);
        }
        p.dt = opts.dt;
        let m = &plant.params.motor;
        let lim = match opts.torque_limit {
            TorqueLimit::Peak => m.peak_output_torque(),
            TorqueLimit::Continuous => m.continuous_output_torque(),
        };
        p.torque_limit = vec![lim; 2];
        p.force_source = match opts.force_source {
            ForceFeed::Rfob => ForceSource::ReactionObserver {
                bandwidth: opts.rfob_bandwidth,
            },
            _ => ForceSource::Measured,
        };
        p.velocity_source = if opts.exact_velocity {
            VelocitySource::Exact
        } else {
            VelocitySource::FilteredDifference {
                bandwidth: opts.velocity_bandwidth,
            }
        };
        p
    }
}

/// Table 1 with the deviations of the module docs (before the per-run torque limit and force
/// source): `ρ = (0.02, 0.06)` with `D_en = (50, 17)`, `C = (150, 150)`, `K = (500, 500)`,
/// `g_d = g_σ = 500 rad/s`.
pub fn tuned_params() -> UmcParams {
    let mut p = UmcParams::paper_table1();
    p.rho = vec![0.02, 0.06];
    p.d_en = vec![50.0, 17.0];
    p.c = vec![150.0, 150.0];
    p.k = vec![500.0, 500.0];
    p.dob_bandwidth = vec![500.0, 500.0];
    p.sigma_bandwidth = vec![500.0, 500.0];
    p
}

/// A run could not be set up.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The initial position is outside the pantograph's workspace.
    #[error("initial position ({x:.4}, {y:.4}) m is not reachable")]
    Unreachable {
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
    /// The controller rejected its parameters.
    #[error("controller parameters: {0}")]
    Params(#[from] ParamError),
    /// An option is out of range.
    #[error("option `{field}` out of range: {value}")]
    Option {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Sane bounds: beyond them a run is `diverged` (see `docs/metrics.md`).
pub mod bounds {
    /// Joint speed, rad/s (× 19 ≈ 9 000 rpm at the motor, beyond its rated speed).
    pub const MAX_JOINT_SPEED: f64 = 50.0;
    /// Contact force, N.
    pub const MAX_FORCE: f64 = 1000.0;
    /// Penetration depth, m.
    pub const MAX_DEPTH: f64 = 0.05;
}

/// Runs `scenario` with the UMC and fills a [`RunRecord`] with columns and metrics.
pub fn run_scenario(scenario: &Scenario, opts: &ScenarioOptions) -> Result<RunRecord, SimError> {
    let plant = PantographPlant::new(scenario.plant);
    let params = scenario.controller_params(opts, &plant);
    let mut ctrl = UmcController::new(plant, opts.inertia_scale, params.clone())?;
    run_with(scenario, opts, &mut ctrl, &params.torque_limit)
}

/// Runs `scenario` with any controller; `torque_limit` (N·m per joint) saturates the drive.
pub fn run_with<C: TaskController>(
    scenario: &Scenario,
    opts: &ScenarioOptions,
    ctrl: &mut C,
    torque_limit: &[f64],
) -> Result<RunRecord, SimError> {
    opts.validate(scenario.duration)?;
    for (field, value, ok) in [
        ("dt", opts.dt, opts.dt > 0.0 && opts.dt.is_finite()),
        ("substeps", opts.substeps as f64, opts.substeps > 0),
        ("jitter", opts.jitter, (0.0..0.9).contains(&opts.jitter)),
        (
            "drop_rate",
            opts.drop_rate,
            (0.0..0.9).contains(&opts.drop_rate),
        ),
        (
            "encoder.lines_per_rev",
            opts.encoder.lines_per_rev,
            opts.encoder.lines_per_rev >= 1.0 && opts.encoder.quantum().is_finite(),
        ),
        (
            "inertia_scale",
            opts.inertia_scale,
            opts.inertia_scale > 0.0,
        ),
        (
            "stiffness",
            opts.stiffness,
            opts.stiffness >= 0.0 && opts.stiffness.is_finite(),
        ),
        (
            "damping",
            opts.damping,
            opts.damping >= 0.0 && opts.damping.is_finite(),
        ),
        (
            "nominal_stiffness",
            opts.nominal_stiffness.unwrap_or(1.0),
            opts.nominal_stiffness
                .is_none_or(|k| k > 0.0 && k.is_finite()),
        ),
        (
            "record_every",
            opts.record_every as f64,
            opts.record_every > 0,
        ),
    ] {
        if !ok {
            return Err(SimError::Option { field, value });
        }
    }
    let plant = PantographPlant::new(scenario.plant);
    let contact = ContactParams {
        stiffness: opts.stiffness,
        damping: opts.damping,
        friction: opts.surface_friction,
        ..ContactParams::paper()
    };
    let r0 = scenario.reference(0.0);
    let off = opts.initial_offset.unwrap_or([0.0; 2]);
    let p0 = [r0.x[0] + off[0], r0.x[1] + off[1]];
    let q0 = plant
        .inverse(p0)
        .ok_or(SimError::Unreachable { x: p0[0], y: p0[1] })?;
    let mut sim = PlantSim {
        plant,
        obstacles: vec![Obstacle::new(scenario.shape.clone(), contact)],
        friction: true,
        state: PlantState {
            q: q0,
            qd: [0.0; 2],
        },
    };
    let mut joints = JointSensors::new(2, opts.encoder, opts.velocity_bandwidth, opts.delay_ticks);
    let mut sensor_params = opts.sensor;
    sensor_params.delay_ticks += opts.delay_ticks;
    let mut ft = ForceSensor::new(2, sensor_params, opts.seed);
    let mut jitter_rng = Pcg32::new(opts.seed, 0x7177E5);
    let mut drop_rng = Pcg32::new(opts.seed, 0xD409);
    let mut info = crate::sim::StepInfo::default();

    let duration = opts.duration.unwrap_or(scenario.duration);
    let n_ticks = (duration / opts.dt).round() as usize;
    let mut rec = RunRecord {
        scenario: scenario.name.clone(),
        controller: ctrl.name().to_string(),
        force_source: opts.force_source.name().to_string(),
        obstacle: vec![scenario.shape.outline(0.1)],
        ..RunRecord::default()
    };
    let names = [
        col::X,
        col::Y,
        col::X_REF,
        col::Y_REF,
        col::FX,
        col::FY,
        col::FX_USED,
        col::FY_USED,
        col::FX_REF_POS,
        col::FX_REF_NEG,
        col::FY_REF_POS,
        col::FY_REF_NEG,
        col::MODE_X,
        col::MODE_Y,
        col::TAU1,
        col::TAU2,
        col::CONTACT,
        extra_columns::Q1,
        extra_columns::Q2,
        extra_columns::DEPTH,
        extra_columns::FAULT,
    ];
    let cap = n_ticks / opts.record_every + 1;
    rec.time.reserve(cap);
    // Filled by index in the loop (a map lookup per column per tick cost 10 % of the run),
    // moved into the record at the end.
    let mut cols: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(cap)).collect();

    let mut t = 0.0;
    let mut dt_prev = opts.dt;
    let mut q_meas = [0.0; 2];
    let mut f_meas = [0.0; 2];
    let mut tau = [0.0; 2];
    let mut diverged = false;
    let mut max_depth: f64 = 0.0;
    for k in 0..n_ticks {
        let s = sim.state;
        let Ok(c) = sim.contact(t, &s) else {
            diverged = true;
            break;
        };
        let Ok(g) = plant.geometry(s.q) else {
            diverged = true;
            break;
        };
        max_depth = max_depth.max(c.depth);
        let dropped = opts.drop_rate > 0.0 && k > 0 && drop_rng.next_f64() < opts.drop_rate;
        let r = scenario.reference(t);
        if !dropped {
            let qd_est = {
                let v = joints.read(&s.q, dt_prev, &mut q_meas);
                if opts.exact_velocity {
                    s.qd
                } else {
                    [v[0], v[1]]
                }
            };
            let force: Option<&[f64]> = if !ctrl.wants_force() {
                None
            } else {
                match opts.force_source {
                    ForceFeed::Ideal => {
                        f_meas = c.f_e;
                        Some(&f_meas)
                    }
                    ForceFeed::Sensor | ForceFeed::Rfob => {
                        ft.read(&c.f_e, dt_prev, &mut f_meas);
                        Some(&f_meas)
                    }
                }
            };
            let obs = Observation {
                t,
                dt: dt_prev,
                q: &q_meas,
                qd: &qd_est,
                force,
                x_ref: &r.x,
                xd_ref: &r.xd,
                xdd_ref: &r.xdd,
                f_pos: &r.f_pos,
                f_neg: &r.f_neg,
            };
            info = ctrl.step(&obs, &mut tau);
            saturate(&mut tau, torque_limit);
            dt_prev = 0.0;
        }

        if k % opts.record_every == 0 {
            rec.time.push(t);
            let vals = [
                g.p[0],
                g.p[1],
                r.x[0],
                r.x[1],
                c.f_e[0],
                c.f_e[1],
                info.force_used[0],
                info.force_used[1],
                r.f_pos[0],
                r.f_neg[0],
                r.f_pos[1],
                r.f_neg[1],
                info.mode[0] as f64,
                info.mode[1] as f64,
                tau[0],
                tau[1],
                if c.touching { 1.0 } else { 0.0 },
                s.q[0],
                s.q[1],
                c.depth,
                if info.fault { 1.0 } else { 0.0 },
            ];
            for (column, v) in cols.iter_mut().zip(vals) {
                column.push(v);
            }
        }

        let dt_k = if opts.jitter > 0.0 {
            opts.dt * (1.0 + opts.jitter * (2.0 * jitter_rng.next_f64() - 1.0))
        } else {
            opts.dt
        };
        if sim.advance(t, dt_k, opts.substeps, tau).is_err() {
            diverged = true;
            break;
        }
        t += dt_k;
        // The period the next controller tick sees: all the time since the last one.
        dt_prev += dt_k;
        let s = sim.state;
        let sane = s.q.iter().chain(&s.qd).all(|v| v.is_finite())
            && s.qd.iter().all(|v| v.abs() < bounds::MAX_JOINT_SPEED)
            && c.f_e.iter().all(|f| f.abs() < bounds::MAX_FORCE)
            && c.depth < bounds::MAX_DEPTH;
        if !sane {
            diverged = true;
            break;
        }
    }
    for (n, column) in names.iter().zip(cols) {
        rec.columns.insert(n.to_string(), column);
    }
    rec.metrics.insert("max_depth_m".into(), max_depth);
    metrics::fill(&mut rec, diverged);
    Ok(rec)
}
