//! Rigid-body dynamics of a [`SerialChain`] from the URDF inertials: RNEA for the bias and
//! gravity torques, CRBA for the mass matrix, forward dynamics for simulation. Everything is
//! allocation-free after construction (scratch buffers live in [`ChainDynamics`]).
//!
//! Equation of motion (paper (1)), with `F_e` the force the robot exerts on the environment:
//!
//! $$A(q)\ddot q + b(q,\dot q) + g(q) + J^T F_e = \tau.$$

use nalgebra::{DMatrix, Matrix3, Vector3};
use ucm_core::{NominalInertia, TorqueModel};

use crate::chain::{Element, Motion, SerialChain, advance, joint_motion};
use crate::error::{DynamicsFault, ModelError};
use crate::math::Frame;
use crate::model::{Inertial, JointDynamics, UrdfModel};

/// Which bodies off the base-to-tip path count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum OffChainBodies {
    /// Every link hanging off a moving chain link (including links below the tip) is rigidly
    /// attached at its locked configuration (joints at zero, mimics at their offset) and its
    /// inertia added to that chain link. Default; matches a model whose off-chain joints are
    /// locked (Pinocchio's `buildReducedModel`).
    #[default]
    Locked,
    /// Only the links on the base-to-tip path count (the links rigidly attached by fixed
    /// joints *on* the path are still merged).
    PathOnly,
}

/// Options of [`ChainDynamics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsOptions {
    /// Gravity acceleration in base-frame axes, m/s². Default `[0, 0, −9.81]`.
    pub gravity: Vector3<f64>,
    /// Off-chain bodies. Default [`OffChainBodies::Locked`].
    pub off_chain: OffChainBodies,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            off_chain: OffChainBodies::Locked,
        }
    }
}

/// Mass properties of one moving body, in its element frame.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    /// Centre of mass, element frame, m.
    com: Vector3<f64>,
    /// Inertia about the centre of mass, element-frame axes, kg·m².
    inertia: Matrix3<f64>,
}

/// Per-element scratch of one evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct Scratch {
    z: Vector3<f64>,
    o: Vector3<f64>,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    omega: Vector3<f64>,
    domega: Vector3<f64>,
    acc: Vector3<f64>,
    force: Vector3<f64>,
    moment: Vector3<f64>,
}

/// Rigid-body dynamics of a serial chain.
///
/// One body per moving element of the chain (actuated or mimic joint), carrying the inertial
/// of the joint's child link plus everything rigidly attached to it (fixed joints, and with
/// [`OffChainBodies::Locked`] the locked off-chain subtrees). Links rigid with the base do
/// not move and do not count. Mimic joints are folded as in the kinematics.
#[derive(Clone, Debug)]
pub struct ChainDynamics {
    elements: Vec<Element>,
    bodies: Vec<Body>,
    joint_dynamics: Vec<JointDynamics>,
    gravity: Vector3<f64>,
    scratch: Vec<Scratch>,
    chol: DMatrix<f64>,
    rhs: Vec<f64>,
    n: usize,
}

/// Accumulates mass, first moment and rotational inertia about the body-frame origin.
#[derive(Clone, Copy, Default)]
struct Accum {
    mass: f64,
    h: Vector3<f64>,
    io: Matrix3<f64>,
}

impl Accum {
    fn add(&mut self, at: &Frame, inr: &Inertial) {
        if inr.mass == 0.0 && inr.inertia == Matrix3::zeros() {
            return;
        }
        let r = at.rotation.matrix();
        let c = at * nalgebra::Point3::from(inr.com);
        let c = c.coords;
        self.mass += inr.mass;
        self.h += c * inr.mass;
        self.io += r * inr.inertia * r.transpose() + parallel_axis(inr.mass, &c);
    }

    fn body(&self) -> Body {
        if self.mass <= 0.0 {
            // A rotational inertia without mass (a URDF may give one) is kept.
            return Body {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: self.io,
            };
        }
        let com = self.h / self.mass;
        Body {
            mass: self.mass,
            com,
            inertia: self.io - parallel_axis(self.mass, &com),
        }
    }
}

/// `m (|c|² 1 − c cᵀ)`.
fn parallel_axis(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m
}

impl ChainDynamics {
    /// Dynamics of `chain` (compiled from `model`) with default options.
    ///
    /// Errors: [`ModelError::MasslessBody`] if a joint moves no mass (its body and all bodies
    /// after it are massless); the first [`Link::defect`](crate::Link::defect) of a link whose
    /// inertial the dynamics use.
    pub fn new(model: &UrdfModel, chain: &SerialChain) -> Result<Self, ModelError> {
        Self::with_options(model, chain, DynamicsOptions::default())
    }

    /// Dynamics of `chain` with `options`.
    ///
    /// Errors: [`ModelError::MasslessBody`] if a joint moves no mass; a link defect;
    /// [`ModelError::InvalidOption`] for a non-finite gravity.
    pub fn with_options(
        model: &UrdfModel,
        chain: &SerialChain,
        options: DynamicsOptions,
    ) -> Result<Self, ModelError> {
        if !options.gravity.iter().all(|g| g.is_finite()) {
            return Err(ModelError::InvalidOption("gravity must be finite"));
        }
        chain.check_inertials(model, options.off_chain != OffChainBodies::PathOnly)?;
        let nb = chain.elements.len();
        let links = model.links();
        let joints = model.joints();
        let mut acc = vec![Accum::default(); nb];
        let on_path: Vec<usize> = chain.path_links.iter().map(|&(l, _, _)| l).collect();
        for &(link, owner, ref at) in &chain.path_links {
            let Some(b) = owner else { continue };
            acc[b].add(at, &links[link].inertial);
            if options.off_chain == OffChainBodies::PathOnly {
                continue;
            }
            let mut stack: Vec<(usize, Frame)> = links[link]
                .child_joints
                .iter()
                .filter(|&&j| !on_path.contains(&joints[j].child))
                .map(|&j| (j, *at))
                .collect();
            while let Some((j, parent_at)) = stack.pop() {
                let jt = &joints[j];
                let locked = jt.mimic.map_or(0.0, |m| m.offset);
                let at = parent_at * jt.origin * joint_motion(jt.kind, &jt.axis, locked);
                acc[b].add(&at, &links[jt.child].inertial);
                stack.extend(links[jt.child].child_joints.iter().map(|&k| (k, at)));
            }
        }
        let bodies: Vec<Body> = acc.iter().map(Accum::body).collect();
        // Every joint must move some mass: the mass of its body and of all bodies after it
        // (a massless intermediate link, such as the virtual links of a spherical joint made
        // of three revolute joints, is fine).
        let mut distal = 0.0;
        for (e, body) in chain.elements.iter().zip(&bodies).rev() {
            distal += body.mass;
            if distal <= 0.0 {
                return Err(ModelError::MasslessBody {
                    link: links[joints[e.joint].child].name.clone(),
                });
            }
        }
        let n = chain.dof();
        Ok(Self {
            elements: chain.elements.clone(),
            bodies,
            joint_dynamics: chain.actuated.iter().map(|&j| joints[j].dynamics).collect(),
            gravity: options.gravity,
            scratch: vec![Scratch::default(); nb],
            chol: DMatrix::zeros(n, n),
            rhs: vec![0.0; n],
            n,
        })
    }

    /// Number of actuated joints `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Gravity in base axes, m/s².
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Sets gravity in base axes, m/s² (default `[0, 0, −9.81]`).
    pub fn set_gravity(&mut self, gravity: Vector3<f64>) {
        self.gravity = gravity;
    }

    /// The URDF `<dynamics>` (damping, friction) of the actuated joints, in the order of `q`.
    pub fn joint_dynamics(&self) -> &[JointDynamics] {
        &self.joint_dynamics
    }

    /// Total mass of the moving bodies, kg.
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Centre of mass of the moving bodies at `q`, in the base frame, m.
    ///
    /// # Panics
    /// If `q.len() != n`.
    #[track_caller]
    pub fn center_of_mass(&mut self, q: &[f64]) -> Vector3<f64> {
        self.check(q, "q");
        self.kinematic_pass(q);
        let mut h = Vector3::zeros();
        let mut m = 0.0;
        for (s, b) in self.scratch.iter().zip(&self.bodies) {
            h += s.com * b.mass;
            m += b.mass;
        }
        h / m
    }

    #[track_caller]
    fn check(&self, v: &[f64], what: &str) {
        assert_eq!(v.len(), self.n, "{what} has the wrong length");
    }

    /// Positions, axes and world inertias of every body at `q`.
    fn kinematic_pass(&mut self, q: &[f64]) {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for ((e, s), b) in self
            .elements
            .iter()
            .zip(&mut self.scratch)
            .zip(&self.bodies)
        {
            let qe = e.multiplier * q[e.src] + e.offset;
            s.z = advance(e, qe, &mut r, &mut p);
            s.o = p;
            s.com = p + r * b.com;
            s.inertia = r * b.inertia * r.transpose();
        }
    }

    /// Recursive Newton-Euler: `τ = A(q) q̈ + b(q, q̇) + g(q)` (no contact force). With
    /// `qdd = None`, `q̈ = 0`.
    fn rnea_inner(&mut self, q: &[f64], qd: Option<&[f64]>, qdd: Option<&[f64]>, tau: &mut [f64]) {
        self.kinematic_pass(q);
        let mut omega = Vector3::zeros();
        let mut domega = Vector3::zeros();
        // The base accelerates upwards at −g: gravity for free.
        let mut acc = -self.gravity;
        let mut prev_o = Vector3::zeros();
        for ((e, s), b) in self
            .elements
            .iter()
            .zip(&mut self.scratch)
            .zip(&self.bodies)
        {
            let qde = qd.map_or(0.0, |v| e.multiplier * v[e.src]);
            let qdde = qdd.map_or(0.0, |v| e.multiplier * v[e.src]);
            match e.motion {
                Motion::Revolute => {
                    let d = s.o - prev_o;
                    acc += domega.cross(&d) + omega.cross(&omega.cross(&d));
                    let wz = s.z * qde;
                    domega += s.z * qdde + omega.cross(&wz);
                    omega += wz;
                }
                Motion::Prismatic => {
                    let d = s.o - prev_o;
                    acc += domega.cross(&d)
                        + omega.cross(&omega.cross(&d))
                        + omega.cross(&s.z) * (2.0 * qde)
                        + s.z * qdde;
                }
            }
            s.omega = omega;
            s.domega = domega;
            s.acc = acc;
            let rc = s.com - s.o;
            let a_c = acc + domega.cross(&rc) + omega.cross(&omega.cross(&rc));
            s.force = a_c * b.mass;
            s.moment = s.inertia * domega + omega.cross(&(s.inertia * omega)) + rc.cross(&s.force);
            prev_o = s.o;
        }
        tau.fill(0.0);
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
        let mut o_next = Vector3::zeros();
        for (e, s) in self.elements.iter().zip(&self.scratch).rev() {
            let f = s.force + f_next;
            let n = s.moment + n_next + (o_next - s.o).cross(&f_next);
            let t = match e.motion {
                Motion::Revolute => s.z.dot(&n),
                Motion::Prismatic => s.z.dot(&f),
            };
            tau[e.src] += e.multiplier * t;
            f_next = f;
            n_next = n;
            o_next = s.o;
        }
    }

    /// Inverse dynamics `τ = A(q) q̈ + b(q, q̇) + g(q)` (N·m or N), allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(qdd, "qdd");
        self.check(tau, "tau");
        self.rnea_inner(q, Some(qd), Some(qdd), tau);
    }

    /// `bias(q, q̇) = b(q, q̇) + g(q)`: Coriolis, centrifugal and gravity torques (N·m or N),
    /// i.e. the RNEA at `q̈ = 0`.
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn bias(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(out, "out");
        self.rnea_inner(q, Some(qd), None, out);
    }

    /// Gravity torques `g(q)` (N·m or N).
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn gravity_torque(&mut self, q: &[f64], out: &mut [f64]) {
        self.check(q, "q");
        self.check(out, "out");
        self.rnea_inner(q, None, None, out);
    }

    /// The joint-space mass matrix `A(q)` (`n × n`, kg·m² / kg), by the composite rigid body
    /// algorithm; exactly symmetric.
    ///
    /// With spatial motion vectors at the base origin, $S_i = (z_i, o_i \times z_i)$
    /// (revolute) or $(0, z_i)$ (prismatic), and the composite inertia $I^C_j$ of bodies
    /// $j..$: $A_{ij} = S_i^T I^C_j S_j$ for $i \le j$.
    ///
    /// # Panics
    /// If `q.len() != n` or `a` is not `n × n`.
    #[track_caller]
    pub fn mass_matrix(&mut self, q: &[f64], a: &mut DMatrix<f64>) {
        self.check(q, "q");
        assert_eq!(a.shape(), (self.n, self.n), "a must be n x n");
        self.kinematic_pass(q);
        a.fill(0.0);
        let motion = |e: &Element, s: &Scratch| match e.motion {
            Motion::Revolute => (s.z, s.o.cross(&s.z)),
            Motion::Prismatic => (Vector3::zeros(), s.z),
        };
        let mut mass = 0.0;
        let mut h = Vector3::zeros();
        let mut io = Matrix3::zeros();
        for j in (0..self.elements.len()).rev() {
            let (ej, sj, bj) = (&self.elements[j], &self.scratch[j], &self.bodies[j]);
            mass += bj.mass;
            h += sj.com * bj.mass;
            io += sj.inertia + parallel_axis(bj.mass, &sj.com);
            let (w, v) = motion(ej, sj);
            // Momentum of composite j under the unit motion S_j.
            let lin = v * mass + w.cross(&h);
            let ang = io * w + h.cross(&v);
            for i in 0..=j {
                let (ei, si) = (&self.elements[i], &self.scratch[i]);
                let (wi, vi) = motion(ei, si);
                let val = wi.dot(&ang) + vi.dot(&lin);
                let scaled = ei.multiplier * ej.multiplier * val;
                a[(ei.src, ej.src)] += scaled;
                if i != j {
                    a[(ej.src, ei.src)] += scaled;
                }
            }
        }
    }

    /// Forward dynamics $\ddot q = A^{-1}(\tau - b - g)$ (no contact), allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsFault> {
        self.check(tau, "tau");
        self.check(qdd, "qdd");
        self.bias(q, qd, qdd);
        for (x, t) in qdd.iter_mut().zip(tau) {
            *x = t - *x;
        }
        self.solve_mass(q, qdd)
    }

    /// Forward dynamics with a contact force,
    /// $\ddot q = A^{-1}(\tau - b - g - J^T F_e)$, where `jacobian` (`m × n`) maps joint
    /// velocities to the task velocities along which `f_ext` (length `m`, N or N·m) acts, and
    /// `f_ext` is the force the robot exerts on the environment (the crate-wide sign
    /// convention). Allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n`, or `jacobian` is not `f_ext.len() × n`.
    #[track_caller]
    pub fn forward_dynamics_with_contact(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        jacobian: &DMatrix<f64>,
        f_ext: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsFault> {
        assert_eq!(
            jacobian.shape(),
            (f_ext.len(), self.n),
            "jacobian must be m x n"
        );
        self.check(tau, "tau");
        self.check(qdd, "qdd");
        self.bias(q, qd, qdd);
        for c in 0..self.n {
            let mut jt_f = 0.0;
            for (r, f) in f_ext.iter().enumerate() {
                jt_f += jacobian[(r, c)] * f;
            }
            qdd[c] = tau[c] - qdd[c] - jt_f;
        }
        self.solve_mass(q, qdd)
    }

    /// Overwrites `b` with `A(q)⁻¹ b` (in-place Cholesky on owned scratch).
    fn solve_mass(&mut self, q: &[f64], b: &mut [f64]) -> Result<(), DynamicsFault> {
        let mut a = core::mem::replace(&mut self.chol, DMatrix::zeros(0, 0));
        self.mass_matrix(q, &mut a);
        let res = cholesky_solve(&mut a, b, &mut self.rhs);
        self.chol = a;
        res
    }

    /// Viscous and Coulomb friction of the actuated joints from the URDF `<dynamics>`:
    /// `out_i = damping_i q̇_i + friction_i sign(q̇_i)`, with `sign(0) = 0` (N·m or N).
    ///
    /// # Panics
    /// If a slice is not of length `n`.
    #[track_caller]
    pub fn friction_torque(&self, qd: &[f64], out: &mut [f64]) {
        self.check(qd, "qd");
        self.check(out, "out");
        for ((o, v), d) in out.iter_mut().zip(qd).zip(&self.joint_dynamics) {
            let sign = if *v > 0.0 {
                1.0
            } else if *v < 0.0 {
                -1.0
            } else {
                0.0
            };
            *o = d.damping * v + d.friction * sign;
        }
    }
}

/// In-place `L Lᵀ` factorisation of `a` (lower triangle used) and solve of `a x = b`.
/// `y` is scratch of length `n`. No allocation.
fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut [f64], y: &mut [f64]) -> Result<(), DynamicsFault> {
    let n = b.len();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(DynamicsFault::NotPositiveDefinite { index: j });
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * y[k];
        }
        y[i] = s / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    Ok(())
}

/// [`NominalInertia`] from the model: `A_n(q) = A(q)` of [`ChainDynamics::mass_matrix`].
#[derive(Clone, Debug)]
pub struct ModelInertia(pub ChainDynamics);

impl NominalInertia for ModelInertia {
    /// The dynamics the (mutating) recursive algorithm runs on: a copy of the model made at
    /// set-up.
    type Scratch = ChainDynamics;

    fn new_scratch(&self) -> ChainDynamics {
        self.0.clone()
    }

    fn inertia(&self, scratch: &mut ChainDynamics, q: &[f64], a_n: &mut DMatrix<f64>) {
        scratch.mass_matrix(q, a_n);
    }
}

/// [`TorqueModel`] from the model: gravity, Coriolis and centrifugal torques plus the URDF
/// `<dynamics>` friction,
/// `out = b(q, q̇) + g(q) + damping ∘ q̇ + friction ∘ sign(q̇)` (N·m or N; see
/// [`ChainDynamics::friction_torque`]).
#[derive(Clone, Debug)]
pub struct ModelTorque {
    dynamics: ChainDynamics,
    friction: Vec<f64>,
}

impl ModelTorque {
    /// Wraps `dynamics`.
    pub fn new(dynamics: ChainDynamics) -> Self {
        let friction = vec![0.0; dynamics.dof()];
        Self { dynamics, friction }
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &ChainDynamics {
        &self.dynamics
    }
}

impl TorqueModel for ModelTorque {
    /// The dynamics and friction buffer the (mutating) evaluation runs on: a copy made at
    /// set-up.
    type Scratch = ModelTorque;

    fn new_scratch(&self) -> ModelTorque {
        self.clone()
    }

    fn model_torque(&self, s: &mut ModelTorque, q: &[f64], qd: &[f64], out: &mut [f64]) -> bool {
        s.dynamics.bias(q, qd, out);
        s.dynamics.friction_torque(qd, &mut s.friction);
        for (o, f) in out.iter_mut().zip(&s.friction) {
            *o += f;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_rejects_indefinite() {
        let mut a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let a0 = a.clone();
        let mut b = [1.0, 2.0, 3.0];
        let mut y = [0.0; 3];
        cholesky_solve(&mut a, &mut b, &mut y).unwrap();
        let back = a0 * nalgebra::DVector::from_column_slice(&b);
        assert!((back - nalgebra::DVector::from_column_slice(&[1.0, 2.0, 3.0])).amax() < 1e-14);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(
            cholesky_solve(&mut bad, &mut [1.0, 1.0], &mut [0.0; 2]),
            Err(DynamicsFault::NotPositiveDefinite { index: 1 })
        );
    }

    #[test]
    fn merging_two_point_masses() {
        let point = |m| Inertial {
            mass: m,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        };
        let mut acc = Accum::default();
        acc.add(&Frame::translation(1.0, 0.0, 0.0), &point(1.0));
        acc.add(&Frame::translation(-1.0, 0.0, 0.0), &point(3.0));
        let body = acc.body();
        assert_eq!(body.mass, 4.0);
        assert!((body.com - Vector3::new(-0.5, 0.0, 0.0)).norm() < 1e-15);
        // About the common centre: 1·1.5² + 3·0.5² = 3 about y and z, 0 about x.
        let expect = Matrix3::from_diagonal(&Vector3::new(0.0, 3.0, 3.0));
        assert!((body.inertia - expect).amax() < 1e-14);
    }
}
