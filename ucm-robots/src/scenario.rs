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

use ucm_core::SafetyLimits;

use crate::environment::{ContactParams, Obstacle, Shape};
use crate::pantograph::{PantographPlant, PlantParams, PlantState};
use crate::record::RunRecord;
use crate::sensors::{
    DEFAULT_VELOCITY_BANDWIDTH, Encoder, ForceSensor, ForceSensorParams, JointSensors,
};
use crate::sim::{
    Bounds, LoopConfig, LoopSensors, PlantSim, RefSample, ReferenceSource, Supervision,
    TaskController, UmcController, default_safety_limits, run_loop,
};

/// Extra record columns this simulation fills besides the shared ones (the same names as
/// [`crate::record::columns`]; kept for callers of the former layout).
pub mod extra_columns {
    /// Joint angle 1 (true), rad.
    pub const Q1: &str = "q1";
    /// Joint angle 2 (true), rad.
    pub const Q2: &str = "q2";
    /// Penetration depth, m.
    pub const DEPTH: &str = crate::record::columns::DEPTH;
    /// `1` on ticks where the controller reported a fault.
    pub const FAULT: &str = crate::record::columns::FAULT;
}

pub use crate::sim::ForceFeed;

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
    /// RK4 substeps per control period. Default 2 (100 µs; the fastest mode, a 50 kN/m
    /// contact at ω ≈ 500 rad/s, has ω h = 0.05). Against 10 substeps of 20 µs the metrics of
    /// Exp-1..3 differ by up to 2.1 % with the F/T sensor and up to 3.3 % with the RFOB (one
    /// peak torque by 11.7 %), of the order of the spread (up to 2 %) that a last-bit change
    /// of the plant alone causes in these closed loops (`cargo run --release -p ucm-robots
    /// --example substeps`, `docs/performance.md`).
    pub substeps: usize,
    /// Nominal inertia scale `S`: `A_n = S · M(q)`. Default 1.
    pub inertia_scale: f64,
    /// Scale of the controller's nominal friction model (used by the RFOB) against the
    /// plant's: 0 = no friction model, 2 = twice the true friction. Default 1.
    pub friction_scale: f64,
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
    /// The supervisor around the UMC of [`run_scenario`]. Default
    /// [`Supervision::ScenarioDefault`] ([`Scenario::safety_limits`]);
    /// [`Supervision::Off`] runs the bare controller (`ucm simulate --no-supervisor`).
    pub supervisor: Supervision,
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
            friction_scale: 1.0,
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
            supervisor: Supervision::ScenarioDefault,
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

    /// The supervisor's default limits for this scenario ([`default_safety_limits`]): the largest
    /// force reference is `x_force_scale ×` the largest `F⁺` of the profile, the fastest
    /// reference speed that of the path, 0.04 π m/s ≈ 0.126 m/s. Contact-force fault at
    /// 26 N (Exp-1), 20 N (Exp-2), 100 N (Exp-3's ±10 N x limits); speed fault at 1.26 m/s.
    pub fn safety_limits(&self) -> SafetyLimits {
        let f_max = match self.force {
            ForceProfile::Constant(f) => f.abs(),
            ForceProfile::Sinusoid { mean, amplitude } => (mean * (1.0 + amplitude.abs())).abs(),
        } * self.x_force_scale.max(1.0);
        default_safety_limits(f_max, 0.04 * core::f64::consts::PI)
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
        if opts.force_source == ForceFeed::Rfob {
            // Measured (docs/robustness.md): with the RFOB the stiffness scheduling costs more
            // than it gives (Exp-1 nominal 0.089 against 0.030, 50 kN/m 0.23 against 0.058),
            // because the RFOB estimate's inertial part enters the stiffness estimate.
            p.stiffness.enabled = false;
        }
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
/// `g_d = g_σ = 500 rad/s`, the contact-stiffness scheduling (geometric-mean regression, virtual
/// damping on the encoder difference at 2.5 ×, release at 30 rad/s; docs/robustness.md) and the
/// RFOB friction adaptation.
pub fn tuned_params() -> UmcParams {
    let mut p = UmcParams::paper_table1();
    p.rho = vec![0.02, 0.06];
    p.d_en = vec![50.0, 17.0];
    p.c = vec![150.0, 150.0];
    p.k = vec![500.0, 500.0];
    p.dob_bandwidth = vec![500.0, 500.0];
    p.sigma_bandwidth = vec![500.0, 500.0];
    p.stiffness.enabled = true;
    // The geometric-mean stiffness regression and the virtual damping on the encoder
    // difference, 2.5 × D_en (K̂_e/K_en − 1): docs/robustness.md, "Stiff contact without being
    // told".
    p.stiffness.regression = ucm_core::StiffnessRegression::Geometric;
    p.stiffness.damping_velocity_bandwidth = Some(f64::INFINITY);
    p.stiffness.damping_scale = 2.5;
    p.stiffness.release_bandwidth = 30.0;
    p.rfob_friction.enabled = true;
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

/// Smallest and largest nominal inertia scale a run accepts: outside, `A_n` is not a model of
/// the robot (at `1e-300` the controller faults on every tick).
pub const MIN_INERTIA_SCALE: f64 = 0.01;
/// See [`MIN_INERTIA_SCALE`].
pub const MAX_INERTIA_SCALE: f64 = 100.0;
/// Largest encoder resolution a run accepts, lines per motor revolution (beyond, the quantum
/// is below 1e-12 rad, far under the f64 resolution of an angle).
pub const MAX_ENCODER_LINES: f64 = 1e9;
/// Largest F/T sensor noise a run accepts, N (σ; 50 × the largest force reference).
pub const MAX_FT_NOISE: f64 = 100.0;
/// Largest measurement delay a run accepts, control periods ([`ScenarioOptions::delay_ticks`]
/// and the F/T sensor's own `delay_ticks`, each): 1 000 periods are 0.2 s at 5 kHz, far beyond
/// any loop that still closes; the delay line is allocated at set-up, so a value from the
/// command line must not size it unchecked.
pub const MAX_DELAY_TICKS: usize = 1000;

/// Sane bounds: beyond them a run is `diverged` (see `docs/metrics.md`).
pub mod bounds {
    /// Joint speed, rad/s (× 19 ≈ 9 000 rpm at the motor, beyond its rated speed).
    pub const MAX_JOINT_SPEED: f64 = 50.0;
    /// Contact force, N.
    pub const MAX_FORCE: f64 = 1000.0;
    /// Penetration depth, m.
    pub const MAX_DEPTH: f64 = 0.05;
}

/// Runs `scenario` with the UMC, under `ucm_core::Supervisor` unless
/// `opts.supervisor` is [`Supervision::Off`], and fills a [`RunRecord`] with columns, metrics
/// and the supervisor's faults.
pub fn run_scenario(scenario: &Scenario, opts: &ScenarioOptions) -> Result<RunRecord, SimError> {
    let (mut ctrl, torque_limit) = scenario_controller(scenario, opts)?;
    run_with(scenario, opts, &mut ctrl, &torque_limit)
}

/// The controller [`run_scenario`] runs `scenario` with, and the drive's torque limit per
/// joint, N·m: the UMC with the scenario's parameters for `opts` (nominal inertia and friction
/// scaled by `opts.inertia_scale`, `opts.friction_scale`), under `ucm_core::Supervisor` unless
/// `opts.supervisor` is [`Supervision::Off`].
pub fn scenario_controller(
    scenario: &Scenario,
    opts: &ScenarioOptions,
) -> Result<(UmcController, Vec<f64>), SimError> {
    let plant = PantographPlant::new(scenario.plant);
    let params = scenario.controller_params(opts, &plant);
    let limits = opts.supervisor.limits(scenario.safety_limits());
    let torque_limit = params.torque_limit.clone();
    let ctrl =
        UmcController::with_friction_scale(plant, opts.inertia_scale, opts.friction_scale, params)?
            .supervised(limits)?;
    Ok((ctrl, torque_limit))
}

/// Runs `scenario` with any controller; `torque_limit` (N·m per joint) saturates the drive.
/// The loop is [`crate::sim::run_loop`], the same as the arms'.
pub fn run_with<C: TaskController + ?Sized>(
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
            (1.0..=MAX_ENCODER_LINES).contains(&opts.encoder.lines_per_rev),
        ),
        (
            "sensor.noise_sigma",
            opts.sensor.noise_sigma,
            (0.0..=MAX_FT_NOISE).contains(&opts.sensor.noise_sigma),
        ),
        (
            "inertia_scale",
            opts.inertia_scale,
            (MIN_INERTIA_SCALE..=MAX_INERTIA_SCALE).contains(&opts.inertia_scale),
        ),
        (
            "friction_scale",
            opts.friction_scale,
            (0.0..=100.0).contains(&opts.friction_scale),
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
        (
            "delay_ticks",
            opts.delay_ticks as f64,
            opts.delay_ticks <= MAX_DELAY_TICKS,
        ),
        (
            "sensor.delay_ticks",
            opts.sensor.delay_ticks as f64,
            opts.sensor.delay_ticks <= MAX_DELAY_TICKS,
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
    let mut sim = PlantSim::new(
        plant,
        vec![Obstacle::new(scenario.shape.clone(), contact)],
        true,
        PlantState {
            q: q0,
            qd: [0.0; 2],
        },
    );
    let mut sensor_params = opts.sensor;
    sensor_params.delay_ticks += opts.delay_ticks;
    let mut sensors = LoopSensors {
        joints: JointSensors::new(2, opts.encoder, opts.velocity_bandwidth, opts.delay_ticks),
        force: ForceSensor::new(2, sensor_params, opts.seed),
    };
    let duration = opts.duration.unwrap_or(scenario.duration);
    let cfg = LoopConfig {
        dt: opts.dt,
        substeps: opts.substeps,
        ticks: (duration / opts.dt).round() as usize,
        jitter: opts.jitter,
        drop_rate: opts.drop_rate,
        seed: opts.seed,
        record_every: opts.record_every,
        force_feed: opts.force_source,
        exact_velocity: opts.exact_velocity,
        torque_limit: torque_limit.to_vec(),
        position_axes: 2,
        force_axes: 2,
        bounds: Bounds {
            max_joint_speed: bounds::MAX_JOINT_SPEED,
            max_joint_angle: f64::INFINITY,
            max_force: bounds::MAX_FORCE,
            max_depth: bounds::MAX_DEPTH,
        },
    };
    let header = RunRecord {
        scenario: scenario.name.clone(),
        controller: ctrl.name().to_string(),
        force_source: opts.force_source.name().to_string(),
        obstacle: vec![scenario.shape.outline(0.1)],
        ..RunRecord::default()
    };
    Ok(run_loop(
        &mut sim,
        ctrl,
        scenario,
        &mut sensors,
        &cfg,
        header,
    ))
}

impl ReferenceSource for Scenario {
    fn sample(&self) -> RefSample {
        RefSample::new(2, 2)
    }

    fn at(&self, t: f64, r: &mut RefSample) {
        let s = self.reference(t);
        r.x.copy_from_slice(&s.x);
        r.xd.copy_from_slice(&s.xd);
        r.xdd.copy_from_slice(&s.xdd);
        r.f_pos.copy_from_slice(&s.f_pos);
        r.f_neg.copy_from_slice(&s.f_neg);
        r.position = [s.x[0], s.x[1], 0.0];
    }
}
