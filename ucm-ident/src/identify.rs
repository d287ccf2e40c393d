//! Least-squares identification from a logged run.
//!
//! Two models, both linear in their parameters, $\tau = W(q, \dot q, \ddot q)\,\theta$:
//!
//! * **per joint** (any robot, no URDF): for each joint $i$ independently
//!   $\tau_i = J_i \ddot q_i + B_i \dot q_i + C_i \operatorname{sgn}(\dot q_i) + o_i$, with
//!   $J_i$ the constant (diagonal) inertia, kg·m² or kg, $B_i$ viscous friction, N·m·s/rad,
//!   $C_i$ Coulomb friction, N·m, and $o_i$ an offset, N·m;
//! * **chain** (a URDF serial chain): the 10 inertial parameters of every body
//!   ([`crate::chain`]), plus per joint an armature (rotor inertia reflected through the
//!   gear, adds $I_{a,i}\ddot q_i$), viscous and Coulomb friction and an offset, reduced to
//!   the base set of [`crate::base`]. Then $A(q)$, $g(q)$ and $b(q, \dot q)$ come from
//!   the data.
//!
//! $\operatorname{sgn}(v) = 0$ for $|v| \le$ [`IdentOptions::coulomb_threshold`], else
//! $\pm 1$. The states come from [`crate::filter`]. With [`Weighting::PerJoint`] (default)
//! the chain fit is done twice: ordinary least squares, then each joint's equations are
//! divided by that joint's residual RMS (joints with very different torque ranges count
//! alike), and the standard deviations are those of the weighted fit.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use crate::base::{BaseOptions, BaseStructure};
use crate::chain::{ChainGeometry, ChainRegressor};
use crate::error::IdentError;
use crate::excitation::JointRange;
use crate::filter::{self, FilterOptions};
use crate::log::ExcitationLog;
use crate::lsq::{self, Regressor};
use crate::model::{
    BaseParameter, ChainModel, Estimate, FitReport, IdentifiedModel, JointParameters, ModelKind,
};
use crate::rng::SplitMix64;

/// A URDF serial chain: the file and the base and tip links.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct UrdfChainSpec {
    /// Path of the URDF file.
    pub urdf: PathBuf,
    /// Base link name.
    pub base: String,
    /// Tip link name.
    pub tip: String,
}

/// How the equations of different joints are weighted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum Weighting {
    /// Ordinary least squares.
    None,
    /// Two-step: OLS, then each joint's rows divided by its residual RMS. Default.
    #[default]
    PerJoint,
}

/// Options of the identification.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdentOptions {
    /// The zero-phase filter. Default [`FilterOptions::default`] (10 Hz).
    pub filter: FilterOptions,
    /// Minimum number of samples (after trimming). Default 200.
    pub min_samples: usize,
    /// A joint whose position range is below this never moved, rad or m. Default `1e-3`.
    pub min_motion: f64,
    /// Tolerated relative deviation of a sampling interval from the mean. Default 0.05.
    pub max_jitter: f64,
    /// Samples dropped at each end after filtering (end effects). Default 50.
    pub edge_trim: usize,
    /// Keep every `decimate`-th sample after filtering (≥ 1). Default 1.
    pub decimate: usize,
    /// Velocity below which `sgn(q̇) = 0` in the Coulomb term, rad/s or m/s. Default `1e-3`.
    pub coulomb_threshold: f64,
    /// Identify a torque offset per joint. Default `true`.
    pub offset: bool,
    /// Per-joint model only: also identify the constant off-diagonal inertia `A_ij`
    /// (`τ_i` gets the columns `q̈_j`, `j ≠ i`; the two estimates of `A_ij` are averaged).
    /// For coupled mechanisms such as the pantograph. Default `false` (diagonal).
    pub coupled_inertia: bool,
    /// Identify an armature (reflected rotor inertia) per joint (chain model only).
    /// Default `true`.
    pub armature: bool,
    /// Gravity in the chain's base axes, m/s² (chain model only). Default `[0, 0, −9.81]`.
    pub gravity: [f64; 3],
    /// The base-parameter reduction (chain model only).
    pub base: BaseOptions,
    /// Row weighting (chain model only). Default [`Weighting::PerJoint`].
    pub weighting: Weighting,
}

impl Default for IdentOptions {
    fn default() -> Self {
        Self {
            filter: FilterOptions::default(),
            min_samples: 200,
            min_motion: 1e-3,
            max_jitter: 0.05,
            edge_trim: 50,
            decimate: 1,
            coulomb_threshold: 1e-3,
            offset: true,
            coupled_inertia: false,
            armature: true,
            gravity: [0.0, 0.0, -9.81],
            base: BaseOptions::default(),
            weighting: Weighting::PerJoint,
        }
    }
}

impl IdentOptions {
    fn validate(&self) -> Result<(), IdentError> {
        let bad =
            |field: &'static str, reason: String| Err(IdentError::InvalidOption { field, reason });
        if !(self.min_motion >= 0.0 && self.min_motion.is_finite()) {
            return bad(
                "min_motion",
                format!("{} must be finite and ≥ 0", self.min_motion),
            );
        }
        if !(self.max_jitter > 0.0 && self.max_jitter < 1.0) {
            return bad(
                "max_jitter",
                format!("{} must lie in (0, 1)", self.max_jitter),
            );
        }
        if self.decimate == 0 {
            return bad("decimate", "must be at least 1".into());
        }
        if !(self.coulomb_threshold >= 0.0 && self.coulomb_threshold.is_finite()) {
            return bad(
                "coulomb_threshold",
                format!("{} must be finite and ≥ 0", self.coulomb_threshold),
            );
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return bad("gravity", "must be finite".into());
        }
        if self.base.samples_per_parameter == 0 {
            return bad("base.samples_per_parameter", "must be at least 1".into());
        }
        Ok(())
    }
}

/// `sgn(v)` with a dead band: 0 for `|v| ≤ threshold`.
#[inline]
pub fn coulomb_sign(v: f64, threshold: f64) -> f64 {
    if v > threshold {
        1.0
    } else if v < -threshold {
        -1.0
    } else {
        0.0
    }
}

/// States (and optionally torques) at a set of samples, stored sample-major
/// (`q[k * n + i]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Samples {
    /// Number of joints.
    pub n: usize,
    /// Positions, rad or m.
    pub q: Vec<f64>,
    /// Velocities, rad/s or m/s.
    pub qd: Vec<f64>,
    /// Accelerations, rad/s² or m/s².
    pub qdd: Vec<f64>,
    /// Torques, N·m or N (empty when there are none).
    pub tau: Vec<f64>,
    /// The Coulomb regressor column `sgn(q̇)` per sample and joint, passed through the same
    /// zero-phase filter as the torque (empty: computed from `qd` with
    /// [`coulomb_sign`]). See [`prepare`].
    pub sgn: Vec<f64>,
    /// Sample rate of the data the samples were estimated from, Hz (0 if unknown).
    pub sample_rate_hz: f64,
}

impl Samples {
    /// Empty, room for `count` samples of `n` joints.
    pub fn with_capacity(n: usize, count: usize) -> Self {
        Self {
            n,
            q: Vec::with_capacity(n * count),
            qd: Vec::with_capacity(n * count),
            qdd: Vec::with_capacity(n * count),
            tau: Vec::new(),
            sgn: Vec::new(),
            sample_rate_hz: 0.0,
        }
    }

    /// Appends one sample (`tau` must be given for all samples or none).
    pub fn push(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: Option<&[f64]>) {
        self.q.extend_from_slice(q);
        self.qd.extend_from_slice(qd);
        self.qdd.extend_from_slice(qdd);
        if let Some(t) = tau {
            self.tau.extend_from_slice(t);
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len().checked_div(self.n).unwrap_or(0)
    }

    /// `true` if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(q, q̇, q̈)` of sample `k`.
    pub fn state(&self, k: usize) -> (&[f64], &[f64], &[f64]) {
        let r = k * self.n..(k + 1) * self.n;
        (&self.q[r.clone()], &self.qd[r.clone()], &self.qdd[r])
    }

    /// Torques of sample `k`.
    pub fn torque(&self, k: usize) -> &[f64] {
        &self.tau[k * self.n..(k + 1) * self.n]
    }

    /// The Coulomb column of joint `i` at sample `k` (from [`sgn`](Self::sgn) if present).
    pub fn coulomb(&self, k: usize, i: usize, threshold: f64) -> f64 {
        if self.sgn.len() == self.qd.len() {
            self.sgn[k * self.n + i]
        } else {
            coulomb_sign(self.qd[k * self.n + i], threshold)
        }
    }
}

/// Filters and differentiates a log into samples of `(q, q̇, q̈, τ)` (see [`crate::filter`]),
/// after checking it: finite values, increasing and uniform time, enough samples, every
/// joint moving.
pub fn prepare(log: &ExcitationLog, options: &IdentOptions) -> Result<Samples, IdentError> {
    options.validate()?;
    log.validate()?;
    let n = log.dof();
    let len = log.len();
    let need = options.min_samples.max(4) + 2 * options.edge_trim;
    if len < need {
        return Err(IdentError::TooFewSamples {
            got: len,
            need,
            why: "min_samples plus edge_trim at each end",
        });
    }
    let dt = (log.t[len - 1] - log.t[0]) / (len - 1) as f64;
    for k in 1..len {
        let d = log.t[k] - log.t[k - 1];
        if (d - dt).abs() > options.max_jitter * dt {
            return Err(IdentError::NonUniformSampling {
                index: k,
                dt: d,
                mean: dt,
                max_jitter: options.max_jitter,
            });
        }
    }
    for (i, q) in log.q.iter().enumerate() {
        let (lo, hi) = q
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        if hi - lo < options.min_motion || hi - lo == 0.0 {
            return Err(IdentError::JointNeverMoves {
                joint: i,
                name: format!("q{i}"),
                range: hi - lo,
                min: options.min_motion,
            });
        }
    }
    let fs = 1.0 / dt;
    let bq = filter::Biquad::butterworth_lowpass(options.filter.cutoff_hz, fs)?;
    let pad = filter::pad_len(options.filter.cutoff_hz, fs);
    let mut states = Vec::with_capacity(n);
    let mut taus = Vec::with_capacity(n);
    let mut sgns = Vec::with_capacity(n);
    for i in 0..n {
        let qd = log.qd.as_ref().map(|v| v[i].as_slice());
        let st = filter::estimate_states(&log.q[i], qd, dt, &options.filter)?;
        let sgn: Vec<f64> = st
            .qd
            .iter()
            .map(|&v| coulomb_sign(v, options.coulomb_threshold))
            .collect();
        if options.filter.filter_torque {
            taus.push(bq.filtfilt(&log.tau[i], pad));
            sgns.push(bq.filtfilt(&sgn, pad));
        } else {
            taus.push(log.tau[i].clone());
            sgns.push(sgn);
        }
        states.push(st);
    }
    let keep: Vec<usize> = (options.edge_trim..len - options.edge_trim)
        .step_by(options.decimate)
        .collect();
    let mut s = Samples::with_capacity(n, keep.len());
    s.sample_rate_hz = fs;
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for &k in &keep {
        for i in 0..n {
            q[i] = states[i].q[k];
            qd[i] = states[i].qd[k];
            qdd[i] = states[i].qdd[k];
            tau[i] = taus[i][k];
            s.sgn.push(sgns[i][k]);
        }
        s.push(&q, &qd, &qdd, Some(&tau));
    }
    if s.len() < options.min_samples {
        return Err(IdentError::TooFewSamples {
            got: s.len(),
            need: options.min_samples,
            why: "samples left after trimming and decimation",
        });
    }
    Ok(s)
}

/// A chain set up for identification: the regressor evaluator, the candidate columns and
/// their base structure.
#[derive(Clone, Debug)]
pub struct ChainSetup {
    regressor: ChainRegressor,
    /// The URDF's parameters in the full layout (inertial, armature 0, URDF damping and
    /// friction, offset 0).
    pi_urdf: Vec<f64>,
    /// Full-layout indices of the candidate columns.
    candidates: Vec<usize>,
    names: Vec<String>,
    base: BaseStructure,
    limits: Vec<JointRange>,
    coulomb_threshold: f64,
    y: DMatrix<f64>,
    urdf: Option<UrdfChainSpec>,
}

/// Full parameter layout of a chain with `nb` bodies and `n` joints:
/// `[inertial 10·nb | armature n | viscous n | Coulomb n | offset n]`.
fn full_len(nb: usize, n: usize) -> usize {
    10 * nb + 4 * n
}

impl ChainSetup {
    /// Sets up the chain `base → tip` of `model`: geometry, URDF parameters, candidate
    /// columns (per `options.armature`, `options.offset`) and the base structure.
    pub fn new(
        model: &ucm_kinematics::UrdfModel,
        base: &str,
        tip: &str,
        options: &IdentOptions,
    ) -> Result<Self, IdentError> {
        options.validate()?;
        let (geometry, pi_inertial) = ChainGeometry::from_urdf(model, base, tip, options.gravity)?;
        let chain = ucm_kinematics::SerialChain::new(model, base, tip)?;
        let n = geometry.dof();
        let nb = geometry.elements.len();
        let mut pi_urdf = vec![0.0; full_len(nb, n)];
        pi_urdf[..10 * nb].copy_from_slice(&pi_inertial);
        for (i, name) in geometry.joint_names.iter().enumerate() {
            if let Some(j) = model.joint_index(name) {
                let d = model.joints()[j].dynamics;
                pi_urdf[10 * nb + n + i] = d.damping;
                pi_urdf[10 * nb + 2 * n + i] = d.friction;
            }
        }
        let limits = chain
            .limits()
            .iter()
            .map(|l| JointRange {
                lower: l.lower,
                upper: l.upper,
                max_velocity: if l.velocity.is_finite() && l.velocity > 0.0 {
                    l.velocity
                } else {
                    1.0
                },
                max_acceleration: 10.0,
            })
            .collect();
        let regressor = ChainRegressor::new(geometry)?;
        let mut candidates: Vec<usize> = (0..10 * nb).collect();
        if options.armature {
            candidates.extend(10 * nb..10 * nb + n);
        }
        candidates.extend(10 * nb + n..10 * nb + 3 * n);
        if options.offset {
            candidates.extend(10 * nb + 3 * n..10 * nb + 4 * n);
        }
        let mut setup = Self {
            y: DMatrix::zeros(n, 10 * nb),
            regressor,
            pi_urdf,
            names: Vec::new(),
            candidates,
            base: BaseStructure {
                independent: Vec::new(),
                dependent: Vec::new(),
                k: Vec::new(),
                r_diagonal: Vec::new(),
                tolerance: options.base.tolerance,
            },
            limits,
            coulomb_threshold: options.coulomb_threshold,
            urdf: None,
        };
        setup.names = setup
            .candidates
            .iter()
            .map(|&c| setup.full_name(c))
            .collect();
        // Random states for the structure.
        let mut rng = SplitMix64::new(options.base.seed);
        let count = (options.base.samples_per_parameter * setup.candidates.len())
            .div_ceil(n)
            .max(10);
        let mut rs = Samples::with_capacity(n, count);
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for _ in 0..count {
            for i in 0..n {
                let l = &setup.limits[i];
                let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() {
                    (l.lower, l.upper)
                } else {
                    (-core::f64::consts::PI, core::f64::consts::PI)
                };
                q[i] = rng.uniform(lo, hi);
                qd[i] = rng.uniform(-1.0, 1.0);
                qdd[i] = rng.uniform(-1.0, 1.0);
            }
            rs.push(&q, &qd, &qdd, None);
        }
        let all: Vec<usize> = (0..setup.candidates.len()).collect();
        let w = setup.regressor_cols(&rs, &all);
        setup.base = BaseStructure::from_regressor(&w, options.base.tolerance)?;
        Ok(setup)
    }

    /// Like [`new`](Self::new), reading the URDF file of `spec`.
    pub fn from_spec(spec: &UrdfChainSpec, options: &IdentOptions) -> Result<Self, IdentError> {
        let model = ucm_kinematics::UrdfModel::from_file(&spec.urdf)?;
        let mut s = Self::new(&model, &spec.base, &spec.tip, options)?;
        s.urdf = Some(spec.clone());
        Ok(s)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.regressor.dof()
    }

    /// The base structure (indices refer to [`candidate_names`](Self::candidate_names)).
    pub fn base(&self) -> &BaseStructure {
        &self.base
    }

    /// Names of the candidate parameters.
    pub fn candidate_names(&self) -> &[String] {
        &self.names
    }

    /// The joint limits from the URDF (acceleration limit 10 rad/s², velocity limit 1 rad/s
    /// where the URDF gives none), for [`crate::excitation::design_excitation`].
    pub fn limits(&self) -> &[JointRange] {
        &self.limits
    }

    /// The URDF's value of every base parameter (`β_urdf = π₁ + K π₂`).
    pub fn urdf_base_values(&self) -> Vec<f64> {
        let cand: Vec<f64> = self.candidates.iter().map(|&c| self.pi_urdf[c]).collect();
        self.base.base_of(&cand)
    }

    /// The URDF's own model (its inertials and `<dynamics>` friction) in the identified
    /// model's form and file format: the base parameters set to `β_urdf`, standard
    /// deviations 0, an empty fit (`samples = 0`). A baseline to compare an identified
    /// model with, or to use where no data exist yet.
    pub fn urdf_model(&self) -> IdentifiedModel {
        let beta = self.urdf_base_values();
        let base_parameters = self
            .base
            .independent
            .iter()
            .enumerate()
            .map(|(r, &c)| BaseParameter {
                name: self.names[c].clone(),
                column: self.candidates[c],
                value: beta[r],
                std: 0.0,
                urdf_value: beta[r],
                combination: self.base.k[r]
                    .iter()
                    .zip(&self.base.dependent)
                    .filter(|(k, _)| **k != 0.0)
                    .map(|(k, &d)| (self.names[d].clone(), *k))
                    .collect(),
            })
            .collect();
        let geometry = self.regressor.geometry().clone();
        let n = geometry.dof();
        let joint_names = geometry.joint_names.clone();
        let fit = FitReport {
            samples: 0,
            rows: 0,
            parameters: self.base.rank(),
            condition_number: 0.0,
            raw_condition_number: 0.0,
            joint_condition_numbers: Vec::new(),
            residual_rms: vec![0.0; n],
            torque_rms: vec![0.0; n],
            sample_rate_hz: 0.0,
            options: IdentOptions {
                coulomb_threshold: self.coulomb_threshold,
                ..IdentOptions::default()
            },
            min_inertia_eigenvalue: 0.0,
        };
        IdentifiedModel::new(
            joint_names,
            self.coulomb_threshold,
            ModelKind::Chain(ChainModel {
                geometry,
                base_parameters,
                urdf: self.urdf.clone(),
                rank_tolerance: self.base.tolerance,
                candidates: self.candidates.len(),
            }),
            fit,
        )
    }

    fn full_name(&self, c: usize) -> String {
        let g = self.regressor.geometry();
        let (n, nb) = (g.dof(), g.elements.len());
        if c < 10 * nb {
            return g.inertial_name(c);
        }
        let r = c - 10 * nb;
        let what = ["armature", "viscous", "coulomb", "offset"][r / n];
        format!("{}.{what}", g.joint_names[r % n])
    }

    /// Full-layout rows `n × P` of one sample into `out`.
    fn full_rows(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        sgn: impl Fn(usize) -> f64,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.dof();
        let ni = self.regressor.inertial_len();
        self.regressor.regressor(q, qd, qdd, true, &mut self.y);
        out.fill(0.0);
        out.view_mut((0, 0), (n, ni)).copy_from(&self.y);
        for i in 0..n {
            out[(i, ni + i)] = qdd[i];
            out[(i, ni + n + i)] = qd[i];
            out[(i, ni + 2 * n + i)] = sgn(i);
            out[(i, ni + 3 * n + i)] = 1.0;
        }
    }

    /// The regressor of `samples` restricted to the candidate columns `cols` (indices into
    /// the candidate list); row `k·n + i` is joint `i` of sample `k`.
    fn regressor_cols(&mut self, samples: &Samples, cols: &[usize]) -> Regressor {
        let n = self.dof();
        let nb = self.regressor.geometry().elements.len();
        let mut rows = DMatrix::zeros(n, full_len(nb, n));
        let mut w = Regressor::zeros(samples.len() * n, cols.len());
        for k in 0..samples.len() {
            let (q, qd, qdd) = samples.state(k);
            let th = self.coulomb_threshold;
            self.full_rows(q, qd, qdd, |i| samples.coulomb(k, i, th), &mut rows);
            for (c, &cand) in cols.iter().enumerate() {
                let full = self.candidates[cand];
                for i in 0..n {
                    *w.at(k * n + i, c) = rows[(i, full)];
                }
            }
        }
        w
    }

    /// The base regressor `W₁` of `samples`.
    pub fn base_regressor(&mut self, samples: &Samples) -> Regressor {
        let cols = self.base.independent.clone();
        self.regressor_cols(samples, &cols)
    }
}

/// The model whose regressor an excitation is judged by.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum RegressorModel {
    /// The per-joint model of `n` joints (inertia, viscous, Coulomb, offset).
    PerJoint {
        /// Number of joints.
        n: usize,
        /// Coulomb dead band, rad/s.
        coulomb_threshold: f64,
    },
    /// A chain's base regressor.
    Chain(Box<ChainSetup>),
}

impl RegressorModel {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Self::PerJoint { n, .. } => *n,
            Self::Chain(c) => c.dof(),
        }
    }

    /// The (block-diagonal for the per-joint model) regressor of `samples`.
    pub fn regressor(&mut self, samples: &Samples) -> Regressor {
        match self {
            Self::PerJoint {
                n,
                coulomb_threshold,
            } => {
                let n = *n;
                let mut w = Regressor::zeros(samples.len() * n, 4 * n);
                for k in 0..samples.len() {
                    let (_, qd, qdd) = samples.state(k);
                    for i in 0..n {
                        let r = k * n + i;
                        *w.at(r, 4 * i) = qdd[i];
                        *w.at(r, 4 * i + 1) = qd[i];
                        *w.at(r, 4 * i + 2) = samples.coulomb(k, i, *coulomb_threshold);
                        *w.at(r, 4 * i + 3) = 1.0;
                    }
                }
                w
            }
            Self::Chain(c) => c.base_regressor(samples),
        }
    }
}

/// Factor by which least-squares standard deviations are inflated when the torque was
/// low-passed: filtered noise is correlated over about `f_s / (2 B)` samples, where
/// `B = 0.833 f_c` is the equivalent noise bandwidth of the forward-backward second-order
/// Butterworth (`∫|H|⁴ df = (3π / (8√2)) f_c`). The factor is `√(f_s' / (2B))` with `f_s'`
/// the rate after decimation, at least 1. An approximation: it assumes white torque noise.
pub fn std_inflation(options: &IdentOptions, sample_rate_hz: f64) -> f64 {
    if !options.filter.filter_torque || sample_rate_hz.is_nan() || sample_rate_hz <= 0.0 {
        return 1.0;
    }
    let enbw =
        3.0 * core::f64::consts::PI / (8.0 * core::f64::consts::SQRT_2) * options.filter.cutoff_hz;
    (sample_rate_hz / options.decimate as f64 / (2.0 * enbw))
        .max(1.0)
        .sqrt()
}

fn check_tau(samples: &Samples) -> Result<(), IdentError> {
    if samples.tau.len() != samples.q.len() {
        return Err(IdentError::MissingColumn {
            name: "tau0".into(),
        });
    }
    Ok(())
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, c) = v.fold((0.0, 0usize), |(s, c), x| (s + x * x, c + 1));
    if c == 0 { 0.0 } else { (s / c as f64).sqrt() }
}

/// Identifies the per-joint model from prepared samples. `names` are the joint names
/// (`None`: `q0`, `q1`, ...).
pub fn identify_per_joint(
    samples: &Samples,
    names: Option<&[String]>,
    options: &IdentOptions,
) -> Result<IdentifiedModel, IdentError> {
    options.validate()?;
    check_tau(samples)?;
    let n = samples.n;
    let len = samples.len();
    let joint_names: Vec<String> = match names {
        Some(v) => v.to_vec(),
        None => (0..n).map(|i| format!("q{i}")).collect(),
    };
    let p = if options.offset { 4 } else { 3 };
    let mut joints = Vec::with_capacity(n);
    let (mut cond, mut raw, mut res_rms, mut tau_rms) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let others = |i: usize| (0..n).filter(move |&j| j != i);
    let extra = if options.coupled_inertia { n - 1 } else { 0 };
    let mut coupling = vec![vec![0.0; n]; n];
    for i in 0..n {
        let mut w = Regressor::zeros(len, p + extra);
        let mut y = vec![0.0; len];
        for k in 0..len {
            let (_, qd, qdd) = samples.state(k);
            *w.at(k, 0) = qdd[i];
            *w.at(k, 1) = qd[i];
            *w.at(k, 2) = samples.coulomb(k, i, options.coulomb_threshold);
            if p == 4 {
                *w.at(k, 3) = 1.0;
            }
            if extra > 0 {
                for (c, j) in others(i).enumerate() {
                    *w.at(k, p + c) = qdd[j];
                }
            }
            y[k] = samples.torque(k)[i];
        }
        let mut pn: Vec<String> = ["inertia", "viscous", "coulomb", "offset"][..p]
            .iter()
            .map(|s| format!("{}.{s}", joint_names[i]))
            .collect();
        if extra > 0 {
            pn.extend(others(i).map(|j| format!("{}.inertia_{j}", joint_names[i])));
        }
        let sol = lsq::solve(&w, &y, &pn)?;
        if extra > 0 {
            for (c, j) in others(i).enumerate() {
                coupling[i][j] = sol.x[p + c];
            }
        }
        let infl = std_inflation(options, samples.sample_rate_hz);
        let est = |k: usize| {
            if k < p {
                Estimate {
                    value: sol.x[k],
                    std: infl * sol.std[k],
                }
            } else {
                Estimate {
                    value: 0.0,
                    std: 0.0,
                }
            }
        };
        joints.push(JointParameters {
            inertia: est(0),
            viscous: est(1),
            coulomb: est(2),
            offset: est(3),
        });
        cond.push(sol.condition_number);
        raw.push(sol.raw_condition_number);
        res_rms.push(rms(sol.residual.iter().copied()));
        tau_rms.push(rms(y.iter().copied()));
    }
    for (i, j) in joints.iter().enumerate() {
        if j.inertia.value.is_nan() || j.inertia.value <= 0.0 {
            return Err(IdentError::InvalidModel(format!(
                "joint {i} ({}): identified inertia {} is not positive; excite its acceleration more",
                joint_names[i], j.inertia.value
            )));
        }
    }
    let inertia_matrix: Option<Vec<Vec<f64>>> = options.coupled_inertia.then(|| {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if i == j {
                            joints[i].inertia.value
                        } else {
                            0.5 * (coupling[i][j] + coupling[j][i])
                        }
                    })
                    .collect()
            })
            .collect()
    });
    // The smallest eigenvalue of A_n: of the full matrix when coupled (its diagonal can be
    // positive while the matrix is indefinite), else the smallest diagonal entry.
    let min_eig = match &inertia_matrix {
        Some(m) => {
            let a = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]);
            let e = a.clone().symmetric_eigenvalues().min();
            // Cholesky too: what `IdentifiedModel::load` checks (a tiny positive eigenvalue
            // can still fail it).
            if e.is_nan() || e <= 0.0 || a.cholesky().is_none() {
                return Err(IdentError::InvalidModel(format!(
                    "the identified coupled inertia matrix is not positive definite (smallest eigenvalue {e:.3e}); excite the joints' accelerations more independently, or identify without --coupled"
                )));
            }
            e
        }
        None => joints
            .iter()
            .map(|j| j.inertia.value)
            .fold(f64::MAX, f64::min),
    };
    let fit = FitReport {
        samples: len,
        rows: len * n,
        parameters: (p + extra) * n,
        condition_number: cond.iter().copied().fold(0.0, f64::max),
        raw_condition_number: raw.iter().copied().fold(0.0, f64::max),
        joint_condition_numbers: cond,
        residual_rms: res_rms,
        torque_rms: tau_rms,
        sample_rate_hz: samples.sample_rate_hz,
        options: *options,
        min_inertia_eigenvalue: min_eig,
    };
    let model = IdentifiedModel::new(
        joint_names,
        options.coulomb_threshold,
        ModelKind::PerJoint {
            inertia_matrix,
            joints,
        },
        fit,
    );
    // Never return a model that `IdentifiedModel::load` would refuse.
    model.validate()?;
    Ok(model)
}

/// Identifies the base parameters of `setup`'s chain from prepared samples.
pub fn identify_chain(
    samples: &Samples,
    setup: &mut ChainSetup,
    options: &IdentOptions,
) -> Result<IdentifiedModel, IdentError> {
    options.validate()?;
    check_tau(samples)?;
    let n = setup.dof();
    if samples.n != n {
        let g = setup.regressor.geometry();
        return Err(IdentError::DofMismatch {
            log: samples.n,
            chain: n,
            base: g
                .elements
                .first()
                .map(|e| e.joint.clone())
                .unwrap_or_default(),
            tip: g
                .elements
                .last()
                .map(|e| e.link.clone())
                .unwrap_or_default(),
        });
    }
    setup.coulomb_threshold = options.coulomb_threshold;
    let len = samples.len();
    let mut w = setup.base_regressor(samples);
    let mut y = samples.tau.clone();
    let names: Vec<String> = setup
        .base
        .independent
        .iter()
        .map(|&c| setup.names[c].clone())
        .collect();
    let mut sol = lsq::solve(&w, &y, &names)?;
    let joint_rms = |res: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| rms((0..len).map(|k| res[k * n + i])))
            .collect()
    };
    let mut res_rms = joint_rms(&sol.residual);
    if options.weighting == Weighting::PerJoint {
        let wts: Vec<f64> = res_rms
            .iter()
            .map(|&s| if s > 0.0 { 1.0 / s } else { 1.0 })
            .collect();
        for c in 0..w.ncols {
            for k in 0..len {
                for i in 0..n {
                    *w.at(k * n + i, c) *= wts[i];
                }
            }
        }
        for k in 0..len {
            for i in 0..n {
                y[k * n + i] *= wts[i];
            }
        }
        sol = lsq::solve(&w, &y, &names)?;
        let unweighted: Vec<f64> = sol
            .residual
            .iter()
            .enumerate()
            .map(|(r, v)| v / wts[r % n])
            .collect();
        res_rms = joint_rms(&unweighted);
    }
    let tau_rms: Vec<f64> = (0..n)
        .map(|i| rms((0..len).map(|k| samples.tau[k * n + i])))
        .collect();
    let urdf_base = setup.urdf_base_values();
    let infl = std_inflation(options, samples.sample_rate_hz);
    let base_parameters: Vec<BaseParameter> = setup
        .base
        .independent
        .iter()
        .enumerate()
        .map(|(r, &c)| BaseParameter {
            name: setup.names[c].clone(),
            column: setup.candidates[c],
            value: sol.x[r],
            std: infl * sol.std[r],
            urdf_value: urdf_base[r],
            combination: setup.base.k[r]
                .iter()
                .zip(&setup.base.dependent)
                .filter(|(k, _)| **k != 0.0)
                .map(|(k, &d)| (setup.names[d].clone(), *k))
                .collect(),
        })
        .collect();
    let chain = ChainModel {
        geometry: setup.regressor.geometry().clone(),
        base_parameters,
        urdf: setup.urdf.clone(),
        rank_tolerance: setup.base.tolerance,
        candidates: setup.candidates.len(),
    };
    let joint_names = chain.geometry.joint_names.clone();
    let fit = FitReport {
        samples: len,
        rows: len * n,
        parameters: w.ncols,
        condition_number: sol.condition_number,
        raw_condition_number: sol.raw_condition_number,
        joint_condition_numbers: Vec::new(),
        residual_rms: res_rms,
        torque_rms: tau_rms,
        sample_rate_hz: samples.sample_rate_hz,
        options: *options,
        // Set below, from the identified model's A(q) (a finite placeholder until then, so
        // that `dynamics()` accepts the model).
        min_inertia_eigenvalue: 0.0,
    };
    let mut model = IdentifiedModel::new(
        joint_names,
        options.coulomb_threshold,
        ModelKind::Chain(chain),
        fit,
    );
    // Smallest eigenvalue of the identified A(q) over (a subset of) the samples.
    let dynm = model.dynamics()?;
    let mut scratch = ucm_core::NominalInertia::new_scratch(&dynm);
    let mut a = DMatrix::zeros(n, n);
    let mut min_eig = f64::MAX;
    let step = (len / 200).max(1);
    for k in (0..len).step_by(step) {
        let (q, _, _) = samples.state(k);
        ucm_core::NominalInertia::inertia(&dynm, &mut scratch, q, &mut a);
        let e = a.clone().symmetric_eigenvalues().min();
        min_eig = min_eig.min(e);
    }
    model.fit.min_inertia_eigenvalue = min_eig;
    // Never return a model that `IdentifiedModel::load` would refuse.
    model.validate()?;
    Ok(model)
}

/// Identifies a model from a CSV log (format in [`crate::log`]): the per-joint model when
/// `chain` is `None`, else the base parameters of the URDF chain.
///
/// This is what `ucm identify` calls:
///
/// ```no_run
/// use ucm_ident::{IdentOptions, UrdfChainSpec, identify_from_csv};
/// let spec = UrdfChainSpec {
///     urdf: "ucm-robots/models/panda.urdf".into(),
///     base: "panda_link0".into(),
///     tip: "panda_link8".into(),
/// };
/// let model = identify_from_csv("run.csv", Some(&spec), &IdentOptions::default())?;
/// model.save("panda-identified.json")?;
/// # Ok::<(), ucm_ident::IdentError>(())
/// ```
pub fn identify_from_csv(
    path: impl AsRef<Path>,
    chain: Option<&UrdfChainSpec>,
    options: &IdentOptions,
) -> Result<IdentifiedModel, IdentError> {
    let log = ExcitationLog::from_csv_path(path)?;
    identify_log(&log, chain, options)
}

/// [`identify_from_csv`] for a log already in memory.
pub fn identify_log(
    log: &ExcitationLog,
    chain: Option<&UrdfChainSpec>,
    options: &IdentOptions,
) -> Result<IdentifiedModel, IdentError> {
    match chain {
        None => {
            let samples = prepare(log, options)?;
            identify_per_joint(&samples, None, options)
        }
        Some(spec) => {
            let mut setup = ChainSetup::from_spec(spec, options)?;
            if log.dof() != setup.dof() {
                return Err(IdentError::DofMismatch {
                    log: log.dof(),
                    chain: setup.dof(),
                    base: spec.base.clone(),
                    tip: spec.tip.clone(),
                });
            }
            let samples = prepare(log, options).map_err(|e| match e {
                IdentError::JointNeverMoves {
                    joint, range, min, ..
                } => IdentError::JointNeverMoves {
                    joint,
                    name: setup.regressor.geometry().joint_names[joint].clone(),
                    range,
                    min,
                },
                e => e,
            })?;
            identify_chain(&samples, &mut setup, options)
        }
    }
}
