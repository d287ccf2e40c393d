//! Inverse kinematics on a [`SerialChain`]: damped least squares that respects the joint
//! limits ([`SerialChain::inverse_position`], [`SerialChain::inverse_pose`]).
//!
//! Each iteration solves
//!
//! $$\Delta q = J^T (J J^T + \lambda^2 I)^{-1} e$$
//!
//! for the task error `e` (tool position error, m, and for a pose the rotation error
//! $\log(R_{target} R^T)^\vee$, rad, in base axes), limits the step to
//! [`IkOptions::max_step`], and clamps `q + Δq` into `[lower, upper]` of every joint (continuous
//! joints are unlimited). The damping λ keeps the step bounded near singularities. Set-up
//! code: it allocates.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::chain::SerialChain;
use crate::math::Frame;

/// Options of the damped-least-squares IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Damping λ, in the units of the Jacobian (m/rad). Default 0.05.
    pub damping: f64,
    /// Converged when the position error is below this, m. Default 1e-6.
    pub position_tolerance: f64,
    /// Converged when the rotation error is below this, rad (pose only). Default 1e-5.
    pub rotation_tolerance: f64,
    /// Largest joint step per iteration (infinity norm), rad or m. Default 0.2.
    pub max_step: f64,
    /// Iteration limit. Default 500.
    pub max_iterations: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            damping: 0.05,
            position_tolerance: 1e-6,
            rotation_tolerance: 1e-5,
            max_step: 0.2,
            max_iterations: 500,
        }
    }
}

/// Why the IK failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChainIkError {
    /// The initial guess has the wrong length.
    #[error("q_init has length {got}, the chain has {expected} joints")]
    WrongLength {
        /// Chain DOF.
        expected: usize,
        /// `q_init.len()`.
        got: usize,
    },
    /// A target coordinate, an initial joint value or an option is not finite (or an option
    /// not positive).
    #[error("{what} is not finite (or not positive)")]
    NotFinite {
        /// Which input: `target`, `q_init[i]`, `damping`, ...
        what: String,
    },
    /// No solution within the tolerances after the iteration limit (target out of reach, or
    /// reachable only beyond a joint limit). `q` is the best configuration found.
    #[error(
        "no solution within tolerance after {iterations} iterations: position error {position_error} m, rotation error {rotation_error} rad"
    )]
    NotConverged {
        /// Iterations run.
        iterations: usize,
        /// Remaining position error, m.
        position_error: f64,
        /// Remaining rotation error, rad (0 for a position target).
        rotation_error: f64,
        /// The best configuration found (within the joint limits).
        q: Vec<f64>,
    },
}

impl SerialChain {
    /// Joint values that put the tool point at `target` (base frame, m), starting from
    /// `q_init` and staying within the joint limits. Orientation is free.
    pub fn inverse_position(
        &self,
        target: [f64; 3],
        q_init: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<f64>, ChainIkError> {
        self.dls(Target::Position(Vector3::from(target)), q_init, opts)
    }

    /// Joint values that put the tool frame at `target` (base frame), starting from `q_init`
    /// and staying within the joint limits.
    pub fn inverse_pose(
        &self,
        target: &Frame,
        q_init: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<f64>, ChainIkError> {
        self.dls(Target::Pose(*target), q_init, opts)
    }

    /// `q` clamped into the joint limits.
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (x, l) in q.iter_mut().zip(self.limits()) {
            *x = x.clamp(l.lower, l.upper);
        }
    }

    fn dls(
        &self,
        target: Target,
        q_init: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<f64>, ChainIkError> {
        let n = self.dof();
        if q_init.len() != n {
            return Err(ChainIkError::WrongLength {
                expected: n,
                got: q_init.len(),
            });
        }
        let bad = |what: String| Err(ChainIkError::NotFinite { what });
        let target_finite = match &target {
            Target::Position(p) => p.iter().all(|v| v.is_finite()),
            Target::Pose(f) => {
                f.translation.vector.iter().all(|v| v.is_finite())
                    && f.rotation.matrix().iter().all(|v| v.is_finite())
            }
        };
        if !target_finite {
            return bad("target".into());
        }
        if let Some(i) = q_init.iter().position(|v| !v.is_finite()) {
            return bad(format!("q_init[{i}]"));
        }
        for (name, v) in [
            ("damping", opts.damping),
            ("position_tolerance", opts.position_tolerance),
            ("rotation_tolerance", opts.rotation_tolerance),
            ("max_step", opts.max_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name.into());
            }
        }
        let rows = match target {
            Target::Position(_) => 3,
            Target::Pose(_) => 6,
        };
        let mut q = q_init.to_vec();
        self.clamp_to_limits(&mut q);
        let mut jac = DMatrix::zeros(6, n);
        let mut e = DVector::zeros(rows);
        let mut jr = DMatrix::zeros(rows, n);
        let lambda2 = opts.damping * opts.damping;
        let mut best = (f64::INFINITY, f64::INFINITY, q.clone());
        for it in 0..=opts.max_iterations {
            let f = self.forward(&q, &mut jac);
            let ep = match target {
                Target::Position(p) => p - f.translation.vector,
                Target::Pose(t) => t.translation.vector - f.translation.vector,
            };
            let er = match target {
                Target::Position(_) => Vector3::zeros(),
                Target::Pose(t) => (t.rotation * f.rotation.inverse()).scaled_axis(),
            };
            let (pe, re) = (ep.norm(), er.norm());
            if pe.is_finite() && re.is_finite() && pe + re < best.0 + best.1 {
                best = (pe, re, q.clone());
            }
            if pe <= opts.position_tolerance && re <= opts.rotation_tolerance {
                return Ok(q);
            }
            if it == opts.max_iterations {
                break;
            }
            for r in 0..3 {
                e[r] = ep[r];
            }
            if rows == 6 {
                for r in 0..3 {
                    e[3 + r] = er[r];
                }
            }
            jr.copy_from(&jac.rows(0, rows));
            let mut jjt = &jr * jr.transpose();
            for r in 0..rows {
                jjt[(r, r)] += lambda2;
            }
            let Some(ch) = jjt.cholesky() else {
                break;
            };
            let mut dq = jr.transpose() * ch.solve(&e);
            let step = dq.amax();
            if !step.is_finite() {
                break;
            }
            if step > opts.max_step {
                dq *= opts.max_step / step;
            }
            for i in 0..n {
                q[i] += dq[i];
            }
            self.clamp_to_limits(&mut q);
        }
        Err(ChainIkError::NotConverged {
            iterations: opts.max_iterations,
            position_error: best.0,
            rotation_error: best.1,
            q: best.2,
        })
    }
}

#[derive(Clone, Copy)]
enum Target {
    Position(Vector3<f64>),
    Pose(Frame),
}
