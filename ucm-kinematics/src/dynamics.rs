//! Rigid-body dynamics of a [`SerialChain`] from the URDF inertials: RNEA for the bias and
//! gravity torques, CRBA for the mass matrix, forward dynamics for simulation.
//!
//! Model and data apart, as in Pinocchio: [`ChainDynamics`] is the immutable model (never
//! modified by an algorithm), [`DynamicsData`] the buffers an algorithm works in, made once by
//! [`ChainDynamics::new_data`]. Every query is allocation-free.
//!
//! Equation of motion (paper (1)), with `F_e` the force the robot exerts on the environment:
//!
//! $$A(q)\ddot q + b(q,\dot q) + g(q) + J^T F_e = \tau.$$

use nalgebra::{DMatrix, Matrix3, Vector3};
use ucm_core::{Kinematics, KinematicsDims, KinematicsFault, NominalInertia, TorqueModel};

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

/// Per-element quantities of one evaluation, in base-frame axes.
#[derive(Clone, Copy, Debug, Default)]
struct BodyState {
    /// Rotation of the element frame after its joint's motion (columns: its axes in base axes).
    r: Matrix3<f64>,
    /// Origin of the element frame, m.
    o: Vector3<f64>,
    /// Joint axis `z_i` (unit).
    z: Vector3<f64>,
    /// Centre of mass relative to `o`, m.
    rc: Vector3<f64>,
    /// Motion subspace $S_i = (s_\omega, s_v)$ at the base origin (CRBA).
    s_w: Vector3<f64>,
    s_v: Vector3<f64>,
    /// Net force on the body (RNEA forward pass), N.
    force: Vector3<f64>,
    /// Net moment on the body about `o` (RNEA forward pass), N·m.
    moment: Vector3<f64>,
}

/// The working memory of [`ChainDynamics`]' algorithms, as Pinocchio's `Data` is to its
/// `Model`: per-body frames, velocities and forces, and the factor of `A(q)` for forward
/// dynamics. Made once by [`ChainDynamics::new_data`] (the only allocation) and passed as
/// `&mut` to every query, so one model serves any number of simulations or controllers.
///
/// The values left in it after a query are not part of the API.
#[derive(Clone, Debug)]
pub struct DynamicsData {
    bodies: Vec<BodyState>,
    chol: DMatrix<f64>,
    rhs: Vec<f64>,
}

impl DynamicsData {
    /// Number of moving bodies it is sized for.
    pub fn bodies(&self) -> usize {
        self.bodies.len()
    }
}

/// Rigid-body dynamics of a serial chain: the immutable model (bodies, joint structure,
/// gravity). The algorithms take `&self` and a [`DynamicsData`] for their buffers.
///
/// One body per moving element of the chain (actuated or mimic joint), carrying the inertial
/// of the joint's child link plus everything rigidly attached to it (fixed joints, and with
/// [`OffChainBodies::Locked`] the locked off-chain subtrees). Links rigid with the base do
/// not move and do not count. Mimic joints are folded as in the kinematics.
///
/// ```
/// # use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../ucm-robots/models/panda.urdf");
/// let model = UrdfModel::from_file(path)?;
/// let chain = SerialChain::new(&model, "panda_link0", "panda_link8")?;
/// let dynamics = ChainDynamics::new(&model, &chain)?; // the model, immutable
/// let mut data = dynamics.new_data(); // the buffers: the only allocation
/// let mut a = nalgebra::DMatrix::zeros(7, 7);
/// let mut g = [0.0; 7];
/// dynamics.mass_matrix(&mut data, &[0.0; 7], &mut a);
/// dynamics.gravity_torque(&mut data, &[0.0; 7], &mut g);
/// assert!(a[(0, 0)] > 0.0);
/// # Ok::<(), ucm_kinematics::ModelError>(())
/// ```
#[derive(Clone, Debug)]
pub struct ChainDynamics {
    elements: Vec<Element>,
    bodies: Vec<Body>,
    joint_dynamics: Vec<JointDynamics>,
    gravity: Vector3<f64>,
    n: usize,
    /// Element `i` drives column `i` with multiplier 1 (no mimic joint on the chain): the
    /// CRBA writes every entry of `A` once instead of accumulating.
    direct: bool,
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
#[inline(always)]
fn parallel_axis(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    let (x, y, z) = (c.x, c.y, c.z);
    let (mx, my, mz) = (m * x, m * y, m * z);
    let (xy, xz, yz) = (-mx * y, -mx * z, -my * z);
    Matrix3::new(
        my * y + mz * z,
        xy,
        xz,
        xy,
        mx * x + mz * z,
        yz,
        xz,
        yz,
        mx * x + my * y,
    )
}

/// The inertia about the base origin, in base axes, of a body of mass `m` with centre of mass
/// `c` and inertia `i` about it in body axes `r`: `R I Rᵀ + m (|c|² 1 − c cᵀ)`, as its six
/// distinct entries `[xx, yy, zz, xy, xz, yz]`.
#[inline(always)]
fn inertia_about_origin(r: &Matrix3<f64>, i: &Matrix3<f64>, m: f64, c: &Vector3<f64>) -> [f64; 6] {
    let t = r * i;
    let e =
        |a: usize, b: usize| t[(a, 0)] * r[(b, 0)] + t[(a, 1)] * r[(b, 1)] + t[(a, 2)] * r[(b, 2)];
    let (mx, my, mz) = (m * c.x, m * c.y, m * c.z);
    [
        e(0, 0) + my * c.y + mz * c.z,
        e(1, 1) + mx * c.x + mz * c.z,
        e(2, 2) + mx * c.x + my * c.y,
        e(0, 1) - mx * c.y,
        e(0, 2) - mx * c.z,
        e(1, 2) - my * c.z,
    ]
}

/// A symmetric tensor `[xx, yy, zz, xy, xz, yz]` times `w`.
#[inline(always)]
fn sym_mul(s: &[f64; 6], w: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[0] * w.x + s[3] * w.y + s[4] * w.z,
        s[3] * w.x + s[1] * w.y + s[5] * w.z,
        s[4] * w.x + s[5] * w.y + s[2] * w.z,
    )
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
        let direct = chain.elements.len() == n
            && chain
                .elements
                .iter()
                .enumerate()
                .all(|(i, e)| e.src == i && e.multiplier == 1.0);
        Ok(Self {
            elements: chain.elements.clone(),
            bodies,
            joint_dynamics: chain.actuated.iter().map(|&j| joints[j].dynamics).collect(),
            gravity: options.gravity,
            n,
            direct,
        })
    }

    /// The buffers for this model's queries (the only allocation; at set-up).
    pub fn new_data(&self) -> DynamicsData {
        DynamicsData {
            bodies: vec![BodyState::default(); self.elements.len()],
            chol: DMatrix::zeros(self.n, self.n),
            rhs: vec![0.0; self.n],
        }
    }

    /// Number of actuated joints `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Gravity in base axes, m/s².
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Sets gravity in base axes, m/s² (default `[0, 0, −9.81]`). A change of the model:
    /// at set-up, not in the loop.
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
    /// If `q.len() != n` or `data` was made for another model.
    #[track_caller]
    pub fn center_of_mass(&self, data: &mut DynamicsData, q: &[f64]) -> Vector3<f64> {
        self.check(q, "q");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        let mut h = Vector3::zeros();
        let mut m = 0.0;
        for (s, b) in data.bodies.iter().zip(&self.bodies) {
            h += (s.o + s.rc) * b.mass;
            m += b.mass;
        }
        h / m
    }

    #[track_caller]
    fn check(&self, v: &[f64], what: &str) {
        assert_eq!(v.len(), self.n, "{what} has the wrong length");
    }

    #[track_caller]
    fn check_data(&self, data: &DynamicsData) {
        assert!(
            data.bodies.len() == self.elements.len() && data.rhs.len() == self.n,
            "DynamicsData made for another model"
        );
    }

    /// Frames, axes and centres of mass of every body at `q`.
    #[inline]
    fn kinematic_pass(&self, st: &mut [BodyState], q: &[f64]) {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for ((e, s), b) in self.elements.iter().zip(st.iter_mut()).zip(&self.bodies) {
            let qe = e.multiplier * q[e.src] + e.offset;
            s.z = advance(e, qe, &mut r, &mut p);
            s.r = r;
            s.o = p;
            s.rc = r * b.com;
        }
    }

    /// Recursive Newton-Euler after [`kinematic_pass`](Self::kinematic_pass):
    /// `τ = A(q) q̈ + b(q, q̇) + g(q)` (no contact force), in base axes, with every body's
    /// velocity and acceleration at its frame origin. `None` stands for a zero vector.
    #[inline]
    fn rnea_passes(
        &self,
        st: &mut [BodyState],
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        let mut omega = Vector3::zeros();
        let mut domega = Vector3::zeros();
        // The base accelerates upwards at −g: gravity for free.
        let mut acc = -self.gravity;
        let mut prev_o = Vector3::zeros();
        for ((e, s), b) in self.elements.iter().zip(st.iter_mut()).zip(&self.bodies) {
            let qde = qd.map_or(0.0, |v| e.multiplier * v[e.src]);
            let qdde = qdd.map_or(0.0, |v| e.multiplier * v[e.src]);
            let d = s.o - prev_o;
            acc += domega.cross(&d) + omega.cross(&omega.cross(&d));
            match e.motion {
                Motion::Revolute => {
                    let wz = s.z * qde;
                    domega += s.z * qdde + omega.cross(&wz);
                    omega += wz;
                }
                Motion::Prismatic => {
                    acc += omega.cross(&s.z) * (2.0 * qde) + s.z * qdde;
                }
            }
            let a_c = acc + domega.cross(&s.rc) + omega.cross(&omega.cross(&s.rc));
            let force = a_c * b.mass;
            // Euler's equation about the centre of mass, in body axes (no world inertia).
            let w_l = s.r.tr_mul(&omega);
            let dw_l = s.r.tr_mul(&domega);
            let n_l = b.inertia * dw_l + w_l.cross(&(b.inertia * w_l));
            s.force = force;
            s.moment = s.r * n_l + s.rc.cross(&force);
            prev_o = s.o;
        }
        if !self.direct {
            tau.fill(0.0);
        }
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros();
        let mut o_next = Vector3::zeros();
        for (e, s) in self.elements.iter().zip(st.iter()).rev() {
            let f = s.force + f_next;
            let n = s.moment + n_next + (o_next - s.o).cross(&f_next);
            let t = match e.motion {
                Motion::Revolute => s.z.dot(&n),
                Motion::Prismatic => s.z.dot(&f),
            };
            if self.direct {
                tau[e.src] = t;
            } else {
                tau[e.src] += e.multiplier * t;
            }
            f_next = f;
            n_next = n;
            o_next = s.o;
        }
    }

    /// Composite rigid body algorithm after [`kinematic_pass`](Self::kinematic_pass).
    /// `a` is `n × n` column-major.
    #[inline]
    fn crba_passes(&self, st: &mut [BodyState], a: &mut [f64]) {
        let n = self.n;
        for (e, s) in self.elements.iter().zip(st.iter_mut()) {
            (s.s_w, s.s_v) = match e.motion {
                Motion::Revolute => (s.z, s.o.cross(&s.z)),
                Motion::Prismatic => (Vector3::zeros(), s.z),
            };
        }
        if !self.direct {
            a.fill(0.0);
        }
        // Composite of bodies j.. about the base origin: mass, first moment, inertia (the
        // six distinct entries of the symmetric tensor).
        let mut mass = 0.0;
        let mut h = Vector3::zeros();
        let mut io = [0.0; 6];
        for j in (0..self.elements.len()).rev() {
            let (sj, bj) = (&st[j], &self.bodies[j]);
            let c = sj.o + sj.rc;
            mass += bj.mass;
            h += c * bj.mass;
            for (acc, x) in io
                .iter_mut()
                .zip(inertia_about_origin(&sj.r, &bj.inertia, bj.mass, &c))
            {
                *acc += x;
            }
            let (w, v) = (sj.s_w, sj.s_v);
            // Momentum of composite j under the unit motion S_j: F_j = I^C_j S_j.
            let lin = v * mass + w.cross(&h);
            let ang = sym_mul(&io, &w) + h.cross(&v);
            if self.direct {
                // Column j, rows 0..=j; the lower triangle is mirrored below.
                for (aij, si) in a[j * n..j * n + j + 1].iter_mut().zip(&st[..=j]) {
                    *aij = si.s_w.dot(&ang) + si.s_v.dot(&lin);
                }
            } else {
                let ej = &self.elements[j];
                for (i, (ei, si)) in self.elements[..=j].iter().zip(&st[..=j]).enumerate() {
                    let val = si.s_w.dot(&ang) + si.s_v.dot(&lin);
                    let scaled = ei.multiplier * ej.multiplier * val;
                    a[ej.src * n + ei.src] += scaled;
                    if i != j {
                        a[ei.src * n + ej.src] += scaled;
                    }
                }
            }
        }
        if self.direct {
            for c in 0..n {
                for r in c + 1..n {
                    a[c * n + r] = a[r * n + c];
                }
            }
        }
    }

    /// Inverse dynamics (RNEA) `τ = A(q) q̈ + b(q, q̇) + g(q)` (N·m or N), allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n` or `data` was made for another model.
    #[track_caller]
    pub fn inverse_dynamics(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(qdd, "qdd");
        self.check(tau, "tau");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.rnea_passes(&mut data.bodies, Some(qd), Some(qdd), tau);
    }

    /// `bias(q, q̇) = b(q, q̇) + g(q)`: Coriolis, centrifugal and gravity torques (N·m or N),
    /// i.e. the RNEA at `q̈ = 0`.
    ///
    /// # Panics
    /// If a slice is not of length `n` or `data` was made for another model.
    #[track_caller]
    pub fn bias(&self, data: &mut DynamicsData, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(out, "out");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.rnea_passes(&mut data.bodies, Some(qd), None, out);
    }

    /// Gravity torques `g(q)` (N·m or N).
    ///
    /// # Panics
    /// If a slice is not of length `n` or `data` was made for another model.
    #[track_caller]
    pub fn gravity_torque(&self, data: &mut DynamicsData, q: &[f64], out: &mut [f64]) {
        self.check(q, "q");
        self.check(out, "out");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.rnea_passes(&mut data.bodies, None, None, out);
    }

    /// The joint-space mass matrix `A(q)` (`n × n`, kg·m² / kg), by the composite rigid body
    /// algorithm; exactly symmetric (every entry is written).
    ///
    /// With spatial motion vectors at the base origin, $S_i = (z_i, o_i \times z_i)$
    /// (revolute) or $(0, z_i)$ (prismatic), and the composite inertia $I^C_j$ of bodies
    /// $j..$: $A_{ij} = S_i^T I^C_j S_j$ for $i \le j$.
    ///
    /// # Panics
    /// If `q.len() != n`, `a` is not `n × n`, or `data` was made for another model.
    #[track_caller]
    pub fn mass_matrix(&self, data: &mut DynamicsData, q: &[f64], a: &mut DMatrix<f64>) {
        self.check(q, "q");
        assert_eq!(a.shape(), (self.n, self.n), "a must be n x n");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.crba_passes(&mut data.bodies, a.as_mut_slice());
    }

    /// Forward dynamics $\ddot q = A^{-1}(\tau - b - g)$ (no contact), allocation-free (one
    /// kinematic pass shared by the RNEA and the CRBA).
    ///
    /// # Panics
    /// If a slice is not of length `n` or `data` was made for another model.
    #[track_caller]
    pub fn forward_dynamics(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsFault> {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(tau, "tau");
        self.check(qdd, "qdd");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.rnea_passes(&mut data.bodies, Some(qd), None, qdd);
        for (x, t) in qdd.iter_mut().zip(tau) {
            *x = t - *x;
        }
        self.solve_mass(data, qdd)
    }

    /// Forward dynamics with a contact force,
    /// $\ddot q = A^{-1}(\tau - b - g - J^T F_e)$, where `jacobian` (`m × n`) maps joint
    /// velocities to the task velocities along which `f_ext` (length `m`, N or N·m) acts, and
    /// `f_ext` is the force the robot exerts on the environment (the crate-wide sign
    /// convention). Allocation-free.
    ///
    /// # Panics
    /// If a slice is not of length `n`, `jacobian` is not `f_ext.len() × n`, or `data` was
    /// made for another model.
    #[track_caller]
    #[allow(clippy::too_many_arguments)]
    pub fn forward_dynamics_with_contact(
        &self,
        data: &mut DynamicsData,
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
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(tau, "tau");
        self.check(qdd, "qdd");
        self.check_data(data);
        self.kinematic_pass(&mut data.bodies, q);
        self.rnea_passes(&mut data.bodies, Some(qd), None, qdd);
        for c in 0..self.n {
            let mut jt_f = 0.0;
            for (r, f) in f_ext.iter().enumerate() {
                jt_f += jacobian[(r, c)] * f;
            }
            qdd[c] = tau[c] - qdd[c] - jt_f;
        }
        self.solve_mass(data, qdd)
    }

    /// Overwrites `b` with `A(q)⁻¹ b`, `q` being the configuration of the last kinematic
    /// pass (in-place Cholesky on the data's buffer).
    fn solve_mass(&self, data: &mut DynamicsData, b: &mut [f64]) -> Result<(), DynamicsFault> {
        self.crba_passes(&mut data.bodies, data.chol.as_mut_slice());
        cholesky_solve(&mut data.chol, b, &mut data.rhs)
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
            *o = friction(d, *v);
        }
    }

    /// The model torque of [`ModelTorque`]:
    /// `out = b(q, q̇) + g(q) + damping ∘ q̇ + friction ∘ sign(q̇)` (N·m or N).
    ///
    /// # Panics
    /// If a slice is not of length `n` or `data` was made for another model.
    #[track_caller]
    pub fn model_torque(&self, data: &mut DynamicsData, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.bias(data, q, qd, out);
        for ((o, v), d) in out.iter_mut().zip(qd).zip(&self.joint_dynamics) {
            *o += friction(d, *v);
        }
    }
}

/// `damping q̇ + friction sign(q̇)`, `sign(0) = 0`.
#[inline]
fn friction(d: &JointDynamics, v: f64) -> f64 {
    let sign = if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    };
    d.damping * v + d.friction * sign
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
/// The model is shared (`&self`); the controller state owns the [`DynamicsData`] (its
/// `Scratch`, made once by [`new_scratch`](NominalInertia::new_scratch)).
#[derive(Clone, Debug)]
pub struct ModelInertia(pub ChainDynamics);

impl ModelInertia {
    /// Wraps `dynamics`.
    pub fn new(dynamics: ChainDynamics) -> Self {
        Self(dynamics)
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &ChainDynamics {
        &self.0
    }
}

impl NominalInertia for ModelInertia {
    /// The buffers of the CRBA.
    type Scratch = DynamicsData;

    fn new_scratch(&self) -> DynamicsData {
        self.0.new_data()
    }

    fn inertia(&self, data: &mut DynamicsData, q: &[f64], a_n: &mut DMatrix<f64>) {
        self.0.mass_matrix(data, q, a_n);
    }
}

/// The 6-D pose task of [`Pose6`](crate::Pose6) and the nominal inertia of [`ModelInertia`]
/// from one kinematic pass per tick: [`forward`](Kinematics::forward) runs the dynamics'
/// pass over the chain's frames (the one [`ChainDynamics::mass_matrix`] runs) and assembles
/// the pose and the Jacobian from its frames, and
/// [`inertia_after_forward`](Kinematics::inertia_after_forward) runs the CRBA on the same
/// frames. Use it with [`ucm_core::KinematicsInertia`] as the controller's inertia:
///
/// ```
/// # use ucm_kinematics::{Pose6Dynamics, SerialChain, UrdfModel};
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../ucm-robots/models/panda.urdf");
/// let model = UrdfModel::from_file(path)?;
/// let chain = SerialChain::new(&model, "panda_link0", "panda_link8")?;
/// let kin = Pose6Dynamics::new(&model, chain)?;
/// let params = ucm_core::UmcParams::new(7, 6);
/// let umc = ucm_core::Umc::new(kin, ucm_core::KinematicsInertia, params).unwrap();
/// # let _ = umc;
/// # Ok::<(), ucm_kinematics::ModelError>(())
/// ```
///
/// `x`, `J` and `A_n(q)` are bitwise equal to those of [`Pose6`](crate::Pose6) and
/// [`ModelInertia`] on the same chain (the same operations in the same order).
#[derive(Clone, Debug)]
pub struct Pose6Dynamics {
    chain: SerialChain,
    dynamics: ChainDynamics,
}

impl Pose6Dynamics {
    /// The task on `chain`, with the dynamics of [`ChainDynamics::new`].
    ///
    /// Errors: those of [`ChainDynamics::new`].
    pub fn new(model: &UrdfModel, chain: SerialChain) -> Result<Self, ModelError> {
        Self::with_options(model, chain, DynamicsOptions::default())
    }

    /// The task on `chain`, with the dynamics of [`ChainDynamics::with_options`].
    ///
    /// Errors: those of [`ChainDynamics::with_options`].
    pub fn with_options(
        model: &UrdfModel,
        chain: SerialChain,
        options: DynamicsOptions,
    ) -> Result<Self, ModelError> {
        let dynamics = ChainDynamics::with_options(model, &chain, options)?;
        Ok(Self { chain, dynamics })
    }

    /// The chain (its tool frame is the task's point).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &ChainDynamics {
        &self.dynamics
    }
}

impl Kinematics for Pose6Dynamics {
    /// The dynamics' buffers: the frames of the last `forward`, then the CRBA's.
    type Scratch = DynamicsData;

    fn dims(&self) -> KinematicsDims {
        KinematicsDims {
            dof: self.chain.dof(),
            task: 6,
            coords: 7,
        }
    }

    fn new_scratch(&self) -> DynamicsData {
        self.dynamics.new_data()
    }

    /// # Panics
    /// If `q.len() != n`, `jacobian` is not `6 × n`, or `data` was made for another model.
    fn forward(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let d = &self.dynamics;
        d.check(q, "q");
        d.check_data(data);
        assert_eq!(jacobian.shape(), (6, d.n), "jacobian must be 6 x dof");
        d.kinematic_pass(&mut data.bodies, q);
        // SerialChain::pass on the stored frames, operation for operation.
        let j = jacobian.as_mut_slice();
        j.fill(0.0);
        for (e, s) in d.elements.iter().zip(&data.bodies) {
            let col = &mut j[6 * e.src..6 * e.src + 6];
            match e.motion {
                Motion::Revolute => {
                    let lin = s.z.cross(&s.o) * (-e.multiplier);
                    for k in 0..3 {
                        col[k] += lin[k];
                        col[3 + k] += e.multiplier * s.z[k];
                    }
                }
                Motion::Prismatic => {
                    for k in 0..3 {
                        col[k] += e.multiplier * s.z[k];
                    }
                }
            }
        }
        let (r, p) = data
            .bodies
            .last()
            .map_or((Matrix3::identity(), Vector3::zeros()), |s| (s.r, s.o));
        let p_end = p + r * self.chain.end_p;
        let r_end = r * self.chain.end_r;
        crate::chain::shift_jacobian_to(j, &p_end);
        let f = Frame::from_parts(
            nalgebra::Translation3::from(p_end),
            nalgebra::Rotation3::from_matrix_unchecked(r_end),
        );
        crate::task::write_pose(&f, x);
        Ok(())
    }

    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        crate::task::pose_error(x, x_ref, e);
    }

    /// The CRBA on the frames of the last [`forward`](Kinematics::forward) on `data`;
    /// `false` if `a_n` is not `n × n`.
    fn inertia_after_forward(&self, data: &mut DynamicsData, a_n: &mut DMatrix<f64>) -> bool {
        let d = &self.dynamics;
        if a_n.shape() != (d.n, d.n) || data.bodies.len() != d.elements.len() {
            return false;
        }
        d.crba_passes(&mut data.bodies, a_n.as_mut_slice());
        true
    }
}

/// [`TorqueModel`] from the model: gravity, Coriolis and centrifugal torques plus the URDF
/// `<dynamics>` friction ([`ChainDynamics::model_torque`]),
/// `out = b(q, q̇) + g(q) + damping ∘ q̇ + friction ∘ sign(q̇)` (N·m or N; see
/// [`ChainDynamics::friction_torque`]). The model is shared; the controller state owns the
/// [`DynamicsData`].
#[derive(Clone, Debug)]
pub struct ModelTorque {
    dynamics: ChainDynamics,
}

impl ModelTorque {
    /// Wraps `dynamics`.
    pub fn new(dynamics: ChainDynamics) -> Self {
        Self { dynamics }
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &ChainDynamics {
        &self.dynamics
    }
}

impl TorqueModel for ModelTorque {
    /// The buffers of the RNEA.
    type Scratch = DynamicsData;

    fn new_scratch(&self) -> DynamicsData {
        self.dynamics.new_data()
    }

    fn model_torque(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool {
        self.dynamics.model_torque(data, q, qd, out);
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
