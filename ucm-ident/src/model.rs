//! The identified model, its file format, and its use as the controller's nominal model.
//!
//! ## File format
//!
//! JSON (serde), written by [`IdentifiedModel::save`], read by [`IdentifiedModel::load`]:
//!
//! ```json
//! {
//!   "format": "ucm-ident",
//!   "version": 1,
//!   "joint_names": ["q0", "q1"],
//!   "coulomb_threshold": 0.001,
//!   "kind": { "PerJoint": { "joints": [ { "inertia": {"value": 0.02, "std": 1e-5},
//!       "viscous": {...}, "coulomb": {...}, "offset": {...} }, ... ] } },
//!   "fit": { "samples": ..., "condition_number": ..., "residual_rms": [...], ... }
//! }
//! ```
//!
//! or `"kind": { "Chain": { "geometry": {...}, "base_parameters": [ {"name":
//! "panda_link7.Izz", "column": 69, "value": ..., "std": ..., "urdf_value": ...,
//! "combination": [["panda_link7.m", 0.0]]}, ... ] } }`. The chain geometry (joint
//! origins and axes) is stored in the file, so a model loads without its URDF. Units: SI
//! (kg, m, s, rad, N·m), as documented on each field.
//!
//! ## As the controller's model
//!
//! [`IdentifiedModel::dynamics`] gives an [`IdentifiedDynamics`], which implements
//! [`ucm_core::NominalInertia`] (`A_n`: constant diagonal for the per-joint model,
//! configuration-dependent `A(q)` from the base parameters for a chain) and
//! [`ucm_core::TorqueModel`] (friction and offset; plus gravity, Coriolis and centrifugal
//! torques for a chain). Clone it to give one to the controller and one to the observer.

use std::path::Path;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use ucm_core::{NominalInertia, TorqueModel};

use crate::chain::{ChainGeometry, ChainRegressor};
use crate::error::IdentError;
use crate::identify::{IdentOptions, UrdfChainSpec, coulomb_sign};

/// Format name in the file.
pub const FORMAT_NAME: &str = "ucm-ident";
/// Format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// An estimate and its standard deviation (same unit).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Estimated value.
    pub value: f64,
    /// Standard deviation from the least-squares covariance; `+∞` (saved as the JSON
    /// string `"inf"`) when the covariance overflows, i.e. the parameter is not identifiable
    /// from the log.
    #[serde(with = "condition_serde")]
    pub std: f64,
}

/// The per-joint model of one joint:
/// `τ = inertia · q̈ + viscous · q̇ + coulomb · sgn(q̇) + offset`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointParameters {
    /// Constant inertia, kg·m² (revolute) or kg (prismatic).
    pub inertia: Estimate,
    /// Viscous friction, N·m·s/rad or N·s/m.
    pub viscous: Estimate,
    /// Coulomb friction, N·m or N.
    pub coulomb: Estimate,
    /// Torque offset, N·m or N (0 when not identified).
    pub offset: Estimate,
}

/// One base parameter `β_r = π_r + Σ_j K_rj π_j`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaseParameter {
    /// Name of its independent parameter (`"<link>.m"`, `"<link>.Ixx"`,
    /// `"<joint>.viscous"`, ...).
    pub name: String,
    /// Index of the independent parameter in the full layout
    /// `[inertial 10·bodies | armature n | viscous n | coulomb n | offset n]`.
    pub column: usize,
    /// Identified value (unit of the independent parameter: kg, kg·m, kg·m², N·m·s/rad, N·m).
    pub value: f64,
    /// Standard deviation; `+∞` (saved as `"inf"`) as for [`Estimate::std`].
    #[serde(with = "condition_serde")]
    pub std: f64,
    /// The value the URDF (and its `<dynamics>`) gives this combination.
    pub urdf_value: f64,
    /// The dependent parameters folded in, with their coefficients `K_rj`.
    pub combination: Vec<(String, f64)>,
}

/// An identified URDF chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainModel {
    /// The kinematic structure.
    pub geometry: ChainGeometry,
    /// The base parameters.
    pub base_parameters: Vec<BaseParameter>,
    /// The URDF and chain the model came from, if from a file.
    pub urdf: Option<UrdfChainSpec>,
    /// Rank tolerance of the base reduction.
    pub rank_tolerance: f64,
    /// Number of candidate parameters before the reduction.
    pub candidates: usize,
}

/// What was identified.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ModelKind {
    /// Per-joint constant inertia and friction.
    PerJoint {
        /// One entry per joint.
        joints: Vec<JointParameters>,
        /// The full constant inertia matrix (kg·m²), row-major, when identified with
        /// `IdentOptions::coupled_inertia`; its diagonal equals the joints' inertias.
        #[serde(default)]
        inertia_matrix: Option<Vec<Vec<f64>>>,
    },
    /// Base parameters of a chain.
    Chain(ChainModel),
}

/// Quality of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Samples used.
    pub samples: usize,
    /// Equations (`samples · n`).
    pub rows: usize,
    /// Parameters estimated.
    pub parameters: usize,
    /// Condition number of the column-scaled regressor (per-joint model: the worst joint).
    /// `+∞` (saved as the JSON string `"inf"`) when a singular value underflows to zero.
    #[serde(with = "condition_serde")]
    pub condition_number: f64,
    /// Condition number of the unscaled regressor (unit-dependent); `+∞` as above.
    #[serde(with = "condition_serde")]
    pub raw_condition_number: f64,
    /// Per-joint condition numbers (per-joint model only); `+∞` as above.
    #[serde(with = "condition_vec_serde")]
    pub joint_condition_numbers: Vec<f64>,
    /// RMS of the residual torque per joint, N·m or N.
    pub residual_rms: Vec<f64>,
    /// RMS of the (filtered) measured torque per joint, N·m or N.
    pub torque_rms: Vec<f64>,
    /// Sample rate of the log, Hz.
    pub sample_rate_hz: f64,
    /// The options used.
    pub options: IdentOptions,
    /// Smallest eigenvalue of the identified `A_n(q)` over the samples, kg·m² (per-joint:
    /// the smallest inertia). Must be positive for use as a nominal inertia.
    pub min_inertia_eigenvalue: f64,
}

/// An identified model: parameters, provenance, fit quality.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdentifiedModel {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// Joint names in the order of `q`.
    pub joint_names: Vec<String>,
    /// Coulomb dead band used in `sgn(q̇)`, rad/s or m/s.
    pub coulomb_threshold: f64,
    /// The parameters.
    pub kind: ModelKind,
    /// Fit quality.
    pub fit: FitReport,
}

impl IdentifiedModel {
    pub(crate) fn new(
        joint_names: Vec<String>,
        coulomb_threshold: f64,
        kind: ModelKind,
        fit: FitReport,
    ) -> Self {
        Self {
            format: FORMAT_NAME.into(),
            version: FORMAT_VERSION,
            joint_names,
            coulomb_threshold,
            kind,
            fit,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Checks sizes and finiteness (done by [`load`](Self::load) and
    /// [`dynamics`](Self::dynamics)).
    pub fn validate(&self) -> Result<(), IdentError> {
        let bad = |s: String| Err(IdentError::InvalidModel(s));
        if self.format != FORMAT_NAME {
            return bad(format!(
                "format is `{}`, expected `{FORMAT_NAME}`",
                self.format
            ));
        }
        if self.version != FORMAT_VERSION {
            return Err(IdentError::FormatVersion {
                found: self.version,
                supported: FORMAT_VERSION,
            });
        }
        let n = self.dof();
        if n == 0 {
            return bad("no joints".into());
        }
        if !(self.coulomb_threshold >= 0.0 && self.coulomb_threshold.is_finite()) {
            return bad(format!(
                "coulomb_threshold {} must be finite and ≥ 0",
                self.coulomb_threshold
            ));
        }
        match &self.kind {
            ModelKind::PerJoint {
                joints,
                inertia_matrix,
            } => {
                if let Some(m) = inertia_matrix {
                    let ok = m.len() == n
                        && m.iter()
                            .all(|r| r.len() == n && r.iter().all(|v| v.is_finite()));
                    if !ok {
                        return bad(format!("inertia_matrix must be {n} × {n} and finite"));
                    }
                    let a = DMatrix::from_fn(n, n, |i, j| m[i][j]);
                    if (&a - a.transpose()).amax() > 1e-12 * a.amax() || a.cholesky().is_none() {
                        return bad("inertia_matrix is not symmetric positive definite".into());
                    }
                }
                if joints.len() != n {
                    return bad(format!(
                        "{} joint entries for {n} joint names",
                        joints.len()
                    ));
                }
                for (i, j) in joints.iter().enumerate() {
                    let vals = [
                        j.inertia.value,
                        j.viscous.value,
                        j.coulomb.value,
                        j.offset.value,
                    ];
                    if !vals.iter().all(|v| v.is_finite()) {
                        return bad(format!("joint {i}: non-finite parameter"));
                    }
                    for (what, e) in [
                        ("inertia", j.inertia),
                        ("viscous", j.viscous),
                        ("coulomb", j.coulomb),
                        ("offset", j.offset),
                    ] {
                        check_std(&format!("joint {i} {what}"), e.std)?;
                    }
                    if j.inertia.value.is_nan() || j.inertia.value <= 0.0 {
                        return bad(format!(
                            "joint {i}: inertia {} must be positive",
                            j.inertia.value
                        ));
                    }
                }
            }
            ModelKind::Chain(c) => {
                c.geometry.validate()?;
                if c.geometry.dof() != n {
                    return bad(format!(
                        "geometry has {} joints, names {n}",
                        c.geometry.dof()
                    ));
                }
                let full = c.geometry.inertial_len() + 4 * n;
                for b in &c.base_parameters {
                    if b.column >= full {
                        return bad(format!(
                            "base parameter {}: column {} ≥ {full}",
                            b.name, b.column
                        ));
                    }
                    if !b.value.is_finite() {
                        return bad(format!("base parameter {}: non-finite value", b.name));
                    }
                    if !b.urdf_value.is_finite()
                        || !b.combination.iter().all(|(_, k)| k.is_finite())
                    {
                        return bad(format!(
                            "base parameter {}: non-finite URDF value or combination",
                            b.name
                        ));
                    }
                    check_std(&format!("base parameter {}", b.name), b.std)?;
                }
            }
        }
        self.fit.validate()
    }

    /// A human-readable summary: fit quality per joint and every parameter with its
    /// standard deviation (what `ucm identify` prints).
    pub fn report(&self) -> String {
        use std::fmt::Write;
        let f = &self.fit;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} samples at {:.1} Hz, {} equations, {} parameters; condition number {:.3} (unscaled {:.3e}); smallest eigenvalue of A_n {:.3e}",
            f.samples,
            f.sample_rate_hz,
            f.rows,
            f.parameters,
            f.condition_number,
            f.raw_condition_number,
            f.min_inertia_eigenvalue
        );
        for (i, name) in self.joint_names.iter().enumerate() {
            let (r, t) = (
                f.residual_rms.get(i).copied().unwrap_or(0.0),
                f.torque_rms.get(i).copied().unwrap_or(0.0),
            );
            let rel = if t > 0.0 { 100.0 * r / t } else { 0.0 };
            let _ = writeln!(
                s,
                "  {name}: residual RMS {r:.4e} of torque RMS {t:.4e} ({rel:.2} %)"
            );
        }
        match &self.kind {
            ModelKind::PerJoint {
                joints,
                inertia_matrix,
            } => {
                for (name, j) in self.joint_names.iter().zip(joints) {
                    let _ = writeln!(
                        s,
                        "  {name}: inertia {:.5e} ± {:.1e} kg·m², viscous {:.5e} ± {:.1e} N·m·s/rad, Coulomb {:.5e} ± {:.1e} N·m, offset {:.3e} ± {:.1e} N·m",
                        j.inertia.value,
                        j.inertia.std,
                        j.viscous.value,
                        j.viscous.std,
                        j.coulomb.value,
                        j.coulomb.std,
                        j.offset.value,
                        j.offset.std
                    );
                }
                if let Some(m) = inertia_matrix {
                    let _ = writeln!(s, "  inertia matrix (kg·m²): {m:?}");
                }
            }
            ModelKind::Chain(c) => {
                let _ = writeln!(
                    s,
                    "  {} base parameters of {} candidates (rank tolerance {:.0e}):",
                    c.base_parameters.len(),
                    c.candidates,
                    c.rank_tolerance
                );
                for b in &c.base_parameters {
                    let _ = write!(
                        s,
                        "    {:<28} {:>13.6e} ± {:.1e}   (URDF {:>13.6e})",
                        b.name, b.value, b.std, b.urdf_value
                    );
                    if !b.combination.is_empty() {
                        let parts: Vec<String> = b
                            .combination
                            .iter()
                            .map(|(n, k)| format!("{k:+.4} {n}"))
                            .collect();
                        let _ = write!(s, "  + [{}]", parts.join(", "));
                    }
                    s.push('\n');
                }
            }
        }
        s
    }

    /// The model as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the model serialises")
    }

    /// Parses and validates a model from JSON text.
    pub fn from_json(text: &str) -> Result<Self, IdentError> {
        let m: Self = serde_json::from_str(text).map_err(|source| IdentError::Json {
            path: "<string>".into(),
            source,
        })?;
        m.validate()?;
        Ok(m)
    }

    /// Writes the model to `path` as JSON, after checking that [`load`](Self::load) will
    /// accept it ([`validate`](Self::validate): a model that cannot be loaded is never
    /// saved), atomically (a temporary file renamed into place: a failed write leaves
    /// nothing, and an existing file is replaced only by a complete one).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), IdentError> {
        let path = path.as_ref();
        self.validate()?;
        ucm_kinematics::atomic::write_atomic(path, self.to_json().as_bytes()).map_err(|source| {
            IdentError::Io {
                path: path.to_owned(),
                source,
            }
        })
    }

    /// Reads and validates a model from a JSON file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, IdentError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| IdentError::Io {
            path: path.to_owned(),
            source,
        })?;
        let m: Self = serde_json::from_str(&text).map_err(|source| IdentError::Json {
            path: path.to_owned(),
            source,
        })?;
        m.validate()?;
        Ok(m)
    }

    /// The model ready for the controller: implements [`NominalInertia`] and
    /// [`TorqueModel`]. Sizes every buffer once; evaluating it allocates nothing.
    pub fn dynamics(&self) -> Result<IdentifiedDynamics, IdentError> {
        self.validate()?;
        let n = self.dof();
        let mut friction = Friction {
            viscous: vec![0.0; n],
            coulomb: vec![0.0; n],
            offset: vec![0.0; n],
            threshold: self.coulomb_threshold,
            smoothing: 0.0,
        };
        let kind = match &self.kind {
            ModelKind::PerJoint {
                joints,
                inertia_matrix,
            } => {
                for (i, j) in joints.iter().enumerate() {
                    friction.viscous[i] = j.viscous.value;
                    friction.coulomb[i] = j.coulomb.value;
                    friction.offset[i] = j.offset.value;
                }
                Runtime::Constant {
                    matrix: match inertia_matrix {
                        Some(m) => DMatrix::from_fn(n, n, |i, j| m[i][j]),
                        None => DMatrix::from_fn(n, n, |i, j| {
                            if i == j { joints[i].inertia.value } else { 0.0 }
                        }),
                    },
                }
            }
            ModelKind::Chain(c) => {
                let ni = c.geometry.inertial_len();
                let mut pi = vec![0.0; ni];
                let mut armature = vec![0.0; n];
                for b in &c.base_parameters {
                    let col = b.column;
                    if col < ni {
                        pi[col] = b.value;
                    } else {
                        let r = col - ni;
                        let (block, i) = (r / n, r % n);
                        match block {
                            0 => armature[i] = b.value,
                            1 => friction.viscous[i] = b.value,
                            2 => friction.coulomb[i] = b.value,
                            _ => friction.offset[i] = b.value,
                        }
                    }
                }
                Runtime::Chain {
                    regressor: Box::new(ChainRegressor::new(c.geometry.clone())?),
                    pi,
                    armature,
                    zero: vec![0.0; n],
                    buf: vec![0.0; n],
                }
            }
        };
        Ok(IdentifiedDynamics { n, kind, friction })
    }
}

#[derive(Clone, Debug)]
struct Friction {
    viscous: Vec<f64>,
    coulomb: Vec<f64>,
    offset: Vec<f64>,
    threshold: f64,
    /// `> 0`: Coulomb term `C tanh(q̇ / smoothing)` instead of the dead-band sign.
    smoothing: f64,
}

#[derive(Clone, Debug)]
enum Runtime {
    Constant {
        matrix: DMatrix<f64>,
    },
    Chain {
        regressor: Box<ChainRegressor>,
        /// Equivalent inertial parameters: base values at the independent columns, 0 at the
        /// dependent ones (so `Y π = W₁ β`).
        pi: Vec<f64>,
        armature: Vec<f64>,
        /// Always zero (`q̈ = 0`).
        zero: Vec<f64>,
        /// Scratch torque.
        buf: Vec<f64>,
    },
}

/// The identified model ready for evaluation (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct IdentifiedDynamics {
    n: usize,
    kind: Runtime,
    friction: Friction,
}

impl IdentifiedDynamics {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Uses `C tanh(q̇ / v_s)` for the Coulomb term instead of the dead-band sign of the
    /// identification, with `v_s = smoothing` (rad/s or m/s; `0`, the default, keeps the
    /// sign). For the reaction force observer, whose velocity is an encoder estimate, a
    /// smoothing a few times the velocity noise keeps that noise from flipping the friction
    /// torque (the pantograph simulation uses 0.05 rad/s). Non-finite or negative values are
    /// treated as 0.
    #[must_use]
    pub fn with_coulomb_smoothing(mut self, smoothing: f64) -> Self {
        self.friction.smoothing = if smoothing.is_finite() && smoothing > 0.0 {
            smoothing
        } else {
            0.0
        };
        self
    }

    /// Friction and offset `B q̇ + C sgn(q̇) + o` into `out` (N·m or N).
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn friction_torque(&self, qd: &[f64], out: &mut [f64]) {
        assert_eq!(qd.len(), self.n, "qd has the wrong length");
        assert_eq!(out.len(), self.n, "out has the wrong length");
        let f = &self.friction;
        for i in 0..self.n {
            let sgn = if f.smoothing > 0.0 {
                (qd[i] / f.smoothing).tanh()
            } else {
                coulomb_sign(qd[i], f.threshold)
            };
            out[i] = f.viscous[i] * qd[i] + f.coulomb[i] * sgn + f.offset[i];
        }
    }

    /// The model's full torque `τ = A(q) q̈ + b(q, q̇) + g(q) + friction + offset` (N·m or
    /// N); for the per-joint model `A = diag(inertia)`, `b = g = 0`. Allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        assert_eq!(q.len(), self.n, "q has the wrong length");
        assert_eq!(qdd.len(), self.n, "qdd has the wrong length");
        self.friction_torque(qd, tau);
        match &mut self.kind {
            Runtime::Constant { matrix } => {
                for i in 0..self.n {
                    for j in 0..self.n {
                        tau[i] += matrix[(i, j)] * qdd[j];
                    }
                }
            }
            Runtime::Chain {
                regressor,
                pi,
                armature,
                buf,
                ..
            } => {
                regressor.torque(pi, q, qd, qdd, true, buf);
                for i in 0..self.n {
                    tau[i] += buf[i] + armature[i] * qdd[i];
                }
            }
        }
    }
}

impl IdentifiedDynamics {
    /// `A_n(q)`, evaluated in the model's own buffers.
    fn eval_inertia(&mut self, q: &[f64], a_n: &mut DMatrix<f64>) {
        match &mut self.kind {
            Runtime::Constant { matrix } => a_n.copy_from(matrix),
            Runtime::Chain {
                regressor,
                pi,
                armature,
                ..
            } => {
                regressor.mass_matrix(pi, q, a_n);
                for (i, v) in armature.iter().enumerate() {
                    a_n[(i, i)] += v;
                }
            }
        }
    }

    /// Friction and offset; for a chain also `b(q, q̇) + g(q)` (the model at `q̈ = 0`).
    fn eval_model_torque(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.friction_torque(qd, out);
        if let Runtime::Chain {
            regressor,
            pi,
            zero,
            buf,
            ..
        } = &mut self.kind
        {
            regressor.torque(pi, q, qd, zero, true, buf);
            for (o, b) in out.iter_mut().zip(buf.iter()) {
                *o += b;
            }
        }
    }
}

impl NominalInertia for IdentifiedDynamics {
    /// The regressor and its buffers the (mutating) evaluation runs on: a copy made at set-up.
    type Scratch = IdentifiedDynamics;

    fn new_scratch(&self) -> IdentifiedDynamics {
        self.clone()
    }

    fn inertia(&self, scratch: &mut IdentifiedDynamics, q: &[f64], a_n: &mut DMatrix<f64>) {
        scratch.eval_inertia(q, a_n);
    }

    fn is_constant(&self) -> bool {
        matches!(self.kind, Runtime::Constant { .. })
    }
}

impl TorqueModel for IdentifiedDynamics {
    /// As for [`NominalInertia`]: a copy made at set-up.
    type Scratch = IdentifiedDynamics;

    fn new_scratch(&self) -> IdentifiedDynamics {
        self.clone()
    }

    /// Friction and offset; for a chain also `b(q, q̇) + g(q)` (the model at `q̈ = 0`).
    fn model_torque(
        &self,
        scratch: &mut IdentifiedDynamics,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool {
        scratch.eval_model_torque(q, qd, out);
        true
    }
}

/// A standard deviation must be ≥ 0 or `+∞` (never NaN or negative).
fn check_std(what: &str, std: f64) -> Result<(), IdentError> {
    if std >= 0.0 {
        Ok(())
    } else {
        Err(IdentError::InvalidModel(format!(
            "{what}: standard deviation {std} must be ≥ 0 (or +∞)"
        )))
    }
}

impl FitReport {
    /// Every number of the report that JSON must carry as a number is finite (the
    /// condition numbers may be `+∞`, never NaN).
    fn validate(&self) -> Result<(), IdentError> {
        let bad = |what: &str| {
            Err(IdentError::InvalidModel(format!(
                "fit report: {what} is not finite"
            )))
        };
        if self.residual_rms.iter().any(|v| !v.is_finite()) {
            return bad("residual_rms");
        }
        if self.torque_rms.iter().any(|v| !v.is_finite()) {
            return bad("torque_rms");
        }
        if !self.sample_rate_hz.is_finite() {
            return bad("sample_rate_hz");
        }
        if !self.min_inertia_eigenvalue.is_finite() {
            return bad("min_inertia_eigenvalue");
        }
        let conditions = [self.condition_number, self.raw_condition_number];
        if conditions
            .iter()
            .chain(&self.joint_condition_numbers)
            .any(|v| v.is_nan())
        {
            return bad("a condition number");
        }
        Ok(())
    }
}

/// A condition number in JSON: a number, or the string `"inf"` for `+∞` (JSON has no
/// infinity; serde_json would write `null`, which does not load back as an `f64`).
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Condition {
    Number(f64),
    Text(String),
}

impl Condition {
    fn of(v: f64) -> Self {
        if v.is_finite() {
            Condition::Number(v)
        } else if v == f64::INFINITY {
            Condition::Text("inf".into())
        } else {
            Condition::Text("nan".into())
        }
    }
    fn value<E: serde::de::Error>(self) -> Result<f64, E> {
        match self {
            Condition::Number(v) => Ok(v),
            Condition::Text(t) if t == "inf" => Ok(f64::INFINITY),
            Condition::Text(t) if t == "nan" => Ok(f64::NAN),
            Condition::Text(t) => Err(E::custom(format!(
                "condition number must be a number or \"inf\", got \"{t}\""
            ))),
        }
    }
}

mod condition_serde {
    use super::Condition;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        Condition::of(*v).serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Condition::deserialize(d)?.value()
    }
}

mod condition_vec_serde {
    use super::Condition;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let c: Vec<Condition> = v.iter().map(|&x| Condition::of(x)).collect();
        c.serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Vec::<Condition>::deserialize(d)?
            .into_iter()
            .map(Condition::value)
            .collect()
    }
}
