//! Plug-in points: the robot's kinematics, its nominal inertia, and an optional torque model.
//!
//! Each trait has one or two required methods; everything else has a default. Blanket
//! implementations for `&T` and `Box<T>` let a caller keep ownership of a provider and lend it
//! to a controller, or box it behind a `dyn`.
//!
//! ## Model and scratch (why `type Scratch`)
//!
//! As Pinocchio keeps its `Model` (never modified by the algorithms) apart from its `Data`
//! (the buffers, "in order to prevent memory allocation"), a provider is immutable during a
//! tick: every method takes `&self`. A provider that needs mutable working memory (a full
//! 6 × n Jacobian to pick rows from, the spatial quantities of a recursive algorithm) declares
//! it as its associated type `Scratch`, allocates it once in `new_scratch` (at set-up, by
//! [`crate::Umc::new_state`]) and receives it as `&mut Self::Scratch` in every evaluation.
//! Providers that need none use `()`. So one model can serve several controller states (two
//! arms of the same kind, a simulation and its replay) and a tick never allocates.

use nalgebra::DMatrix;

/// The sizes a [`Kinematics`] provider works with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KinematicsDims {
    /// Configuration-space dimension `n` (number of actuated joints).
    pub dof: usize,
    /// Task-space dimension `m` (rows of the Jacobian, length of `e`, `ẋ`, `σ^x`, `F_e`).
    pub task: usize,
    /// Length of the task coordinate vector `x` as stored. Equal to `task` for vector tasks;
    /// larger for tasks whose coordinates are not a vector space (a 6-D pose is stored as a
    /// position and a unit quaternion: 7 coordinates, 6 task dimensions).
    pub coords: usize,
}

impl KinematicsDims {
    /// Dimensions of a vector task (`coords == task`).
    pub const fn vector(dof: usize, task: usize) -> Self {
        Self {
            dof,
            task,
            coords: task,
        }
    }
}

/// A kinematic evaluation failed at this configuration (e.g. a closed chain that cannot be
/// assembled). `Copy` and heap-free so that it can be returned from the real-time tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KinematicsFault {
    /// The configuration is outside the mechanism's assembly space; the payload is a
    /// provider-defined code (documented by the provider).
    NotAssemblable(u32),
    /// The configuration is singular in a way the provider refuses to evaluate.
    Singular,
}

impl core::fmt::Display for KinematicsFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotAssemblable(code) => {
                write!(f, "configuration cannot be assembled (code {code})")
            }
            Self::Singular => write!(f, "configuration is singular"),
        }
    }
}

/// Forward kinematics `x(q)` and Jacobian `J(q) = ∂x/∂q` of a robot (paper §II-D).
///
/// Required: [`dims`](Kinematics::dims) and [`forward`](Kinematics::forward). Tasks whose
/// coordinates are not a vector (orientation) also override
/// [`task_error`](Kinematics::task_error).
///
/// The controller calls `forward` once per tick with buffers it allocated at set-up (the
/// Jacobian, `x`, and the provider's own [`Scratch`](Kinematics::Scratch) from
/// [`new_scratch`](Kinematics::new_scratch)), so an implementation for the real-time loop must
/// not allocate. See the module docs for why the scratch is an associated type.
pub trait Kinematics {
    /// Mutable working memory of one evaluation (`()` if none), owned by the controller state.
    type Scratch;

    /// Sizes of configuration and task space. Must not change after construction.
    fn dims(&self) -> KinematicsDims;

    /// Allocates the scratch (called at set-up only, never in the tick).
    fn new_scratch(&self) -> Self::Scratch;

    /// Writes the task coordinates `x(q)` (length `dims().coords`) and the Jacobian `J(q)`
    /// (`dims().task × dims().dof`, already sized; overwrite every entry).
    ///
    /// Rows of `J` are the task velocities: for a pose task, the linear velocity of the tool
    /// point followed by the angular velocity, both in base-frame axes.
    fn forward(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault>;

    /// Task-space error `e = x ⊖ x_ref` (paper (26)), of length `dims().task`.
    ///
    /// The default is the vector difference `x - x_ref`; pose tasks override it with a
    /// rotation error on SO(3).
    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        for ((e, x), r) in e.iter_mut().zip(x).zip(x_ref) {
            *e = x - r;
        }
    }

    /// The nominal inertia `A_n(q)` (kg·m², kg; `n × n`, already sized) at the `q` of the
    /// last [`forward`](Kinematics::forward) on this `scratch`, computed from that call's
    /// kinematic pass, for a provider that models the dynamics too (so that the frames are
    /// computed once per tick for both). Used by the controller with [`KinematicsInertia`].
    ///
    /// Returns `false` without writing if the provider has no inertia (the default).
    fn inertia_after_forward(&self, scratch: &mut Self::Scratch, a_n: &mut DMatrix<f64>) -> bool {
        let _ = (scratch, a_n);
        false
    }
}

impl<T: Kinematics + ?Sized> Kinematics for &T {
    type Scratch = T::Scratch;
    fn dims(&self) -> KinematicsDims {
        (**self).dims()
    }
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn forward(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        (**self).forward(scratch, q, x, jacobian)
    }
    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        (**self).task_error(x, x_ref, e)
    }
    fn inertia_after_forward(&self, scratch: &mut Self::Scratch, a_n: &mut DMatrix<f64>) -> bool {
        (**self).inertia_after_forward(scratch, a_n)
    }
}

impl<T: Kinematics + ?Sized> Kinematics for alloc::boxed::Box<T> {
    type Scratch = T::Scratch;
    fn dims(&self) -> KinematicsDims {
        (**self).dims()
    }
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn forward(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        (**self).forward(scratch, q, x, jacobian)
    }
    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        (**self).task_error(x, x_ref, e)
    }
    fn inertia_after_forward(&self, scratch: &mut Self::Scratch, a_n: &mut DMatrix<f64>) -> bool {
        (**self).inertia_after_forward(scratch, a_n)
    }
}

/// Configuration-space control (paper §II-C): `x = q`, `J = I`, `m = n`.
///
/// With it the controller is the configuration-space UMC of (7)-(10); forces are joint torques
/// (or forces for prismatic joints) `T_e`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointSpace {
    /// Number of joints `n`.
    pub dof: usize,
}

impl Kinematics for JointSpace {
    type Scratch = ();
    fn dims(&self) -> KinematicsDims {
        KinematicsDims::vector(self.dof, self.dof)
    }
    fn new_scratch(&self) {}
    fn forward(
        &self,
        _scratch: &mut (),
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        x.copy_from_slice(q);
        jacobian.fill(0.0);
        jacobian.fill_diagonal(1.0);
        Ok(())
    }
}

/// The nominal inertia `A_n(q)` of (2)-(4), in kg·m² (revolute) or kg (prismatic).
///
/// Required: [`inertia`](NominalInertia::inertia). Providers whose matrix does not depend on `q`
/// return `true` from [`is_constant`](NominalInertia::is_constant), so the controller factors it
/// once.
pub trait NominalInertia {
    /// Mutable working memory of one evaluation (`()` if none), owned by the controller state.
    type Scratch;

    /// Allocates the scratch (called at set-up only, never in the tick).
    fn new_scratch(&self) -> Self::Scratch;

    /// Writes `A_n(q)` (`n × n`, symmetric positive definite, already sized).
    fn inertia(&self, scratch: &mut Self::Scratch, q: &[f64], a_n: &mut DMatrix<f64>);

    /// `true` if `A_n` does not depend on `q`. Default: `false`.
    fn is_constant(&self) -> bool {
        false
    }

    /// `true` if the controller takes `A_n(q)` from its kinematics provider
    /// ([`Kinematics::inertia_after_forward`], one kinematic pass for both) instead of calling
    /// [`inertia`](NominalInertia::inertia). Default: `false`; `true` only for
    /// [`KinematicsInertia`].
    fn is_from_kinematics(&self) -> bool {
        false
    }
}

impl<T: NominalInertia + ?Sized> NominalInertia for &T {
    type Scratch = T::Scratch;
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn inertia(&self, scratch: &mut Self::Scratch, q: &[f64], a_n: &mut DMatrix<f64>) {
        (**self).inertia(scratch, q, a_n)
    }
    fn is_constant(&self) -> bool {
        (**self).is_constant()
    }
    fn is_from_kinematics(&self) -> bool {
        (**self).is_from_kinematics()
    }
}

impl<T: NominalInertia + ?Sized> NominalInertia for alloc::boxed::Box<T> {
    type Scratch = T::Scratch;
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn inertia(&self, scratch: &mut Self::Scratch, q: &[f64], a_n: &mut DMatrix<f64>) {
        (**self).inertia(scratch, q, a_n)
    }
    fn is_constant(&self) -> bool {
        (**self).is_constant()
    }
    fn is_from_kinematics(&self) -> bool {
        (**self).is_from_kinematics()
    }
}

/// A constant nominal inertia, diagonal or full.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantInertia {
    matrix: DMatrix<f64>,
}

impl ConstantInertia {
    /// `A_n = diag(d)`; entries in kg·m² or kg.
    pub fn diagonal(d: &[f64]) -> Self {
        Self {
            matrix: DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(d)),
        }
    }

    /// A full `n × n` matrix. It is checked for symmetry and positive definiteness when the
    /// controller is built ([`crate::ParamError::InertiaNotPositiveDefinite`]).
    pub fn full(matrix: DMatrix<f64>) -> Self {
        Self { matrix }
    }

    /// The matrix.
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.matrix
    }
}

impl NominalInertia for ConstantInertia {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn inertia(&self, _scratch: &mut (), _q: &[f64], a_n: &mut DMatrix<f64>) {
        a_n.copy_from(&self.matrix);
    }
    fn is_constant(&self) -> bool {
        true
    }
}

/// The nominal inertia computed by the kinematics provider from the frames of its
/// [`forward`](Kinematics::forward) pass ([`Kinematics::inertia_after_forward`]): for a
/// provider that models the robot's dynamics too (`ucm_kinematics::Pose6Dynamics`), the
/// controller then runs one kinematic pass per tick for `x`, `J` and `A_n(q)` instead of one
/// in the kinematics and another in the inertia. [`Umc::new`](crate::Umc::new) rejects it
/// with a kinematics provider that has no inertia
/// ([`ParamError::InertiaUnavailable`](crate::ParamError::InertiaUnavailable)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KinematicsInertia;

impl NominalInertia for KinematicsInertia {
    type Scratch = ();
    fn new_scratch(&self) {}
    /// Has no model of its own: writes NaN (the controller never calls it, see
    /// [`is_from_kinematics`](NominalInertia::is_from_kinematics)).
    fn inertia(&self, _scratch: &mut (), _q: &[f64], a_n: &mut DMatrix<f64>) {
        a_n.fill(f64::NAN);
    }
    fn is_from_kinematics(&self) -> bool {
        true
    }
}

/// An optional model of the torques the DOB sees besides contact: gravity, Coriolis and
/// centrifugal forces, friction (`b + g` of (1)). Used by the reaction force observer to
/// separate `T_e` from `T̂_dis`, and to seed the DOB at start.
///
/// `()` implements it as "no model" at no cost.
pub trait TorqueModel {
    /// Mutable working memory of one evaluation (`()` if none), owned by the controller state.
    type Scratch;

    /// Allocates the scratch (called at set-up only, never in the tick).
    fn new_scratch(&self) -> Self::Scratch;

    /// Adds nothing and returns `false` when there is no model. Otherwise writes the modelled
    /// torque at `(q, q̇)` into `out` (length `n`, N·m or N) and returns `true`.
    fn model_torque(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool;
}

impl TorqueModel for () {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn model_torque(&self, _scratch: &mut (), _q: &[f64], _qd: &[f64], _out: &mut [f64]) -> bool {
        false
    }
}

impl<T: TorqueModel + ?Sized> TorqueModel for &T {
    type Scratch = T::Scratch;
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn model_torque(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool {
        (**self).model_torque(scratch, q, qd, out)
    }
}

impl<T: TorqueModel + ?Sized> TorqueModel for alloc::boxed::Box<T> {
    type Scratch = T::Scratch;
    fn new_scratch(&self) -> Self::Scratch {
        (**self).new_scratch()
    }
    fn model_torque(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> bool {
        (**self).model_torque(scratch, q, qd, out)
    }
}
