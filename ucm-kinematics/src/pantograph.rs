//! The pantograph of the paper's experiments (§III, Fig. 3): a planar five-bar linkage with
//! two actuated base joints, analytic in closed form (no URDF).
//!
//! # Geometry and coordinates
//!
//! Base joints at $A_1 = (-h/2, 0)$ and $A_2 = (+h/2, 0)$ (m). Proximal links of length
//! $l_1$ end at the elbows $E_i = A_i + l_1(\cos q_i, \sin q_i)$; distal links of length
//! $l_2$ meet at the end effector $P$. `q1`, `q2` are the base-joint angles measured
//! counter-clockwise from the $+x$ axis (rad). Task coordinates are $P = (x, y)$ in m, in the
//! base frame ($x$ along $A_1 \to A_2$, $y$ towards the end effector).
//!
//! # Assembly modes
//!
//! *Forward kinematics*: $P$ is the intersection of the circles of radius $l_2$ about $E_1$
//! and $E_2$ that lies to the **left of the vector $E_1 \to E_2$** (for elbows side by side,
//! the $+y$ side: the end effector above the elbows).
//!
//! *Inverse kinematics*: the **elbows-out** solution: the left elbow $E_1$ to the left of the
//! line $A_1 \to P$, the right elbow $E_2$ to the right of $A_2 \to P$:
//! $q_1 = \varphi_1 + \gamma_1$, $q_2 = \varphi_2 - \gamma_2$, with $\varphi_i$ the direction of
//! $P - A_i$ and $\gamma_i$ the angle at $A_i$ of the triangle $A_i E_i P$. A solution that does
//! not satisfy the forward kinematics' mode is rejected ([`IkError::WrongAssemblyMode`]).
//!
//! # Fault codes of [`KinematicsFault::NotAssemblable`]
//!
//! * `1`: the elbows are farther apart than $2 l_2$ (the distal links cannot meet);
//! * `2`: the elbows coincide (the end effector is undetermined);
//! * `3`: `q` is not finite.
//!
//! [`KinematicsFault::Singular`] is returned when the distal links are aligned (type-2
//! singularity, $|u_1 \times u_2| < 10^{-12} l_2^2$), where the Jacobian is unbounded.

use nalgebra::{DMatrix, Matrix2, Vector2};
use ucm_core::{Kinematics, KinematicsDims, KinematicsFault};

use crate::error::{IkError, ModelError};

/// Code of [`KinematicsFault::NotAssemblable`]: elbows farther apart than `2 l2`.
pub const FAULT_TOO_FAR: u32 = 1;
/// Code of [`KinematicsFault::NotAssemblable`]: elbows coincide.
pub const FAULT_ELBOWS_COINCIDE: u32 = 2;
/// Code of [`KinematicsFault::NotAssemblable`]: non-finite joint angle.
pub const FAULT_NON_FINITE: u32 = 3;

/// Planar five-bar pantograph (module docs give the geometry, coordinates and modes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pantograph {
    h: f64,
    l1: f64,
    l2: f64,
}

impl Default for Pantograph {
    /// The paper's robot: `h = 0.09 m`, `l1 = 0.15 m`, `l2 = 0.20 m`.
    fn default() -> Self {
        Self {
            h: 0.09,
            l1: 0.15,
            l2: 0.20,
        }
    }
}

/// Measures of closeness to a singularity, each in `[0, 1]`, 0 at the singularity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Singularity {
    /// Inverse condition number of the Jacobian, `σ_min / σ_max`.
    pub inverse_condition: f64,
    /// `|sin|` of the angle between the two distal links (0: aligned, type-2 singularity,
    /// where the end effector can move with the motors locked).
    pub distal_alignment: f64,
    /// `|sin|` of the angle between proximal and distal link of each arm (0: arm stretched or
    /// folded, type-1 singularity at the workspace boundary).
    pub arm_alignment: [f64; 2],
}

/// Intermediate quantities of one forward solution.
#[derive(Clone, Copy, Debug)]
struct Solved {
    p: Vector2<f64>,
    /// `u_i = P − E_i` (distal link vectors, length `l2`).
    u: [Vector2<f64>; 2],
    /// `dE_i/dq_i`.
    de: [Vector2<f64>; 2],
}

#[inline]
fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Pantograph {
    /// A pantograph with base length `h`, proximal links `l1` and distal links `l2` (m; finite
    /// and positive).
    pub fn new(h: f64, l1: f64, l2: f64) -> Result<Self, ModelError> {
        for (field, value) in [("h", h), ("l1", l1), ("l2", l2)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ModelError::InvalidGeometry { field, value });
            }
        }
        Ok(Self { h, l1, l2 })
    }

    /// Base length `h`, m.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Proximal link length `l1`, m.
    pub fn l1(&self) -> f64 {
        self.l1
    }

    /// Distal link length `l2`, m.
    pub fn l2(&self) -> f64 {
        self.l2
    }

    /// The base joints `A_1`, `A_2`, m.
    #[inline]
    pub fn base_joints(&self) -> [Vector2<f64>; 2] {
        [
            Vector2::new(-self.h / 2.0, 0.0),
            Vector2::new(self.h / 2.0, 0.0),
        ]
    }

    /// The elbows `E_1`, `E_2` at `q`, m.
    #[inline]
    pub fn elbows(&self, q: [f64; 2]) -> [Vector2<f64>; 2] {
        let a = self.base_joints();
        [0, 1].map(|i| a[i] + Vector2::new(q[i].cos(), q[i].sin()) * self.l1)
    }

    #[inline]
    fn solve(&self, q: [f64; 2]) -> Result<Solved, KinematicsFault> {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return Err(KinematicsFault::NotAssemblable(FAULT_NON_FINITE));
        }
        let e = self.elbows(q);
        let d = e[1] - e[0];
        let dist = d.norm();
        if dist < 1e-12 * self.l2 {
            return Err(KinematicsFault::NotAssemblable(FAULT_ELBOWS_COINCIDE));
        }
        let half = dist / 2.0;
        if half > self.l2 {
            return Err(KinematicsFault::NotAssemblable(FAULT_TOO_FAR));
        }
        let height = (self.l2 * self.l2 - half * half).max(0.0).sqrt();
        // Left of E1 -> E2: d rotated by +90°.
        let normal = Vector2::new(-d.y, d.x) / dist;
        let p = (e[0] + e[1]) / 2.0 + normal * height;
        let de = [0, 1].map(|i| Vector2::new(-q[i].sin(), q[i].cos()) * self.l1);
        Ok(Solved {
            p,
            u: [p - e[0], p - e[1]],
            de,
        })
    }

    /// End-effector position `P(q)`, m (forward kinematics, closed form).
    pub fn position(&self, q: [f64; 2]) -> Result<Vector2<f64>, KinematicsFault> {
        self.solve(q).map(|s| s.p)
    }

    #[inline]
    fn jacobian_of(&self, s: &Solved) -> Result<Matrix2<f64>, KinematicsFault> {
        // u_iᵀ Ṗ = u_iᵀ (dE_i/dq_i) q̇_i  =>  U Ṗ = diag(b) q̇.
        let u = Matrix2::new(s.u[0].x, s.u[0].y, s.u[1].x, s.u[1].y);
        let det = u.determinant();
        if det.abs() < 1e-12 * self.l2 * self.l2 {
            return Err(KinematicsFault::Singular);
        }
        let b = [s.u[0].dot(&s.de[0]), s.u[1].dot(&s.de[1])];
        let inv = Matrix2::new(u[(1, 1)], -u[(0, 1)], -u[(1, 0)], u[(0, 0)]) / det;
        Ok(Matrix2::new(
            inv[(0, 0)] * b[0],
            inv[(0, 1)] * b[1],
            inv[(1, 0)] * b[0],
            inv[(1, 1)] * b[1],
        ))
    }

    /// The analytic Jacobian `J = ∂P/∂q` (2 × 2, m/rad):
    /// $J = U^{-1}\operatorname{diag}(u_i \cdot \partial E_i/\partial q_i)$ with rows of $U$ the
    /// distal link vectors $u_i = P - E_i$.
    pub fn jacobian(&self, q: [f64; 2]) -> Result<Matrix2<f64>, KinematicsFault> {
        let s = self.solve(q)?;
        self.jacobian_of(&s)
    }

    /// The passive (distal) joint angles `θ_i`: the absolute direction of distal link `i`
    /// (from `E_i` to `P`) counter-clockwise from `+x`, rad, in `(−π, π]`. The passive joint
    /// angle at elbow `i` relative to its proximal link is `θ_i − q_i`.
    pub fn passive_angles(&self, q: [f64; 2]) -> Result<[f64; 2], KinematicsFault> {
        let s = self.solve(q)?;
        Ok([s.u[0].y.atan2(s.u[0].x), s.u[1].y.atan2(s.u[1].x)])
    }

    /// `∂θ/∂q` (2 × 2, rad/rad) of [`passive_angles`](Self::passive_angles):
    /// $\dot\theta_i = (u_i \times \dot u_i)/l_2^2$ with $\dot u_i = J\dot q - (\partial E_i /
    /// \partial q_i)\dot q_i$. Together with [`jacobian`](Self::jacobian) it gives every link's
    /// velocity, which the closed-chain dynamics need.
    pub fn passive_jacobian(&self, q: [f64; 2]) -> Result<Matrix2<f64>, KinematicsFault> {
        let s = self.solve(q)?;
        let j = self.jacobian_of(&s)?;
        let l2sq = self.l2 * self.l2;
        let mut out = Matrix2::zeros();
        for i in 0..2 {
            for c in 0..2 {
                let mut du = Vector2::new(j[(0, c)], j[(1, c)]);
                if c == i {
                    du -= s.de[i];
                }
                out[(i, c)] = cross(&s.u[i], &du) / l2sq;
            }
        }
        Ok(out)
    }

    /// Singularity measures at `q`.
    pub fn singularity(&self, q: [f64; 2]) -> Result<Singularity, KinematicsFault> {
        let s = self.solve(q)?;
        let distal_alignment = (cross(&s.u[0], &s.u[1]) / (self.l2 * self.l2)).abs();
        let arm_alignment =
            [0, 1].map(|i| (s.u[i].dot(&s.de[i]) / (self.l1 * self.l2)).abs().min(1.0));
        let inverse_condition = match self.jacobian_of(&s) {
            Ok(j) => {
                let f = j.norm_squared();
                let d = j.determinant().abs();
                let smax2 = (f + (f * f - 4.0 * d * d).max(0.0).sqrt()) / 2.0;
                if smax2 > 0.0 { d / smax2 } else { 0.0 }
            }
            Err(_) => 0.0,
        };
        Ok(Singularity {
            inverse_condition: inverse_condition.min(1.0),
            distal_alignment: distal_alignment.min(1.0),
            arm_alignment,
        })
    }

    /// Inverse kinematics in the elbows-out mode (module docs): `q` such that `P(q) = p`.
    pub fn inverse(&self, p: [f64; 2]) -> Result<[f64; 2], IkError> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(IkError::NonFinite);
        }
        let target = Vector2::new(p[0], p[1]);
        let a = self.base_joints();
        let (min, max) = ((self.l1 - self.l2).abs(), self.l1 + self.l2);
        let mut q = [0.0; 2];
        for i in 0..2 {
            let w = target - a[i];
            let dist = w.norm();
            if !(dist >= min && dist <= max) || dist == 0.0 {
                return Err(IkError::OutOfReach {
                    arm: i as u8 + 1,
                    distance: dist,
                    min,
                    max,
                });
            }
            let phi = w.y.atan2(w.x);
            let cos_g = ((self.l1 * self.l1 + dist * dist - self.l2 * self.l2)
                / (2.0 * self.l1 * dist))
                .clamp(-1.0, 1.0);
            let gamma = cos_g.acos();
            q[i] = if i == 0 { phi + gamma } else { phi - gamma };
        }
        match self.position(q) {
            Ok(back) if (back - target).norm() <= 1e-9 * max => Ok(q),
            _ => Err(IkError::WrongAssemblyMode),
        }
    }
}

impl Kinematics for Pantograph {
    type Scratch = ();

    fn dims(&self) -> KinematicsDims {
        KinematicsDims::vector(2, 2)
    }

    fn new_scratch(&self) {}

    #[inline]
    fn forward(
        &self,
        _scratch: &mut (),
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let s = self.solve([q[0], q[1]])?;
        let j = self.jacobian_of(&s)?;
        let (x, js) = (&mut x[..2], &mut jacobian.as_mut_slice()[..4]);
        x[0] = s.p.x;
        x[1] = s.p.y;
        // Column-major, as `j`.
        js.copy_from_slice(j.as_slice());
        Ok(())
    }
}
