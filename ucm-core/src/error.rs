//! Errors by layer: [`ParamError`] at set-up (a `thiserror` enum naming the field and value),
//! [`TickError`] in the real-time tick (`Copy`, no heap).

use crate::plugin::KinematicsFault;

/// A parameter or plug-in rejected when the controller is built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A vector parameter has the wrong length.
    #[error("parameter `{field}` has length {got}, expected {expected}")]
    WrongLength {
        /// Field name.
        field: &'static str,
        /// Length required by the robot's dimensions.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A parameter is NaN or infinite.
    #[error("parameter `{field}[{index}]` is not finite ({value})")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// Index in the vector (0 for scalars).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    #[error("parameter `{field}[{index}]` must be > 0, got {value}")]
    NotPositive {
        /// Field name.
        field: &'static str,
        /// Index in the vector (0 for scalars).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A parameter that must be non-negative is negative.
    #[error("parameter `{field}[{index}]` must be >= 0, got {value}")]
    Negative {
        /// Field name.
        field: &'static str,
        /// Index in the vector (0 for scalars).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A gain × sample period product makes the discrete-time implementation unstable.
    #[error(
        "parameter `{field}[{index}]`: gain × period = {product} must be < {limit} for a stable discretization"
    )]
    UnstableDiscretization {
        /// Field name.
        field: &'static str,
        /// Index in the vector (0 for scalars).
        index: usize,
        /// The product gain × Δt (× α where it applies).
        product: f64,
        /// The limit it must stay below.
        limit: f64,
    },
    /// The finite-time exponent β is outside `(0, 1)`.
    #[error("finite-time exponent beta must be in (0, 1), got {value}")]
    Beta {
        /// The value.
        value: f64,
    },
    /// The robot has no joints.
    #[error("the kinematics has no joints")]
    NoJoints,
    /// The task dimension is zero or exceeds the number of joints.
    #[error("task dimension {task} must be between 1 and the number of joints ({dof})")]
    TaskDimension {
        /// Task dimension `m`.
        task: usize,
        /// Number of joints `n`.
        dof: usize,
    },
    /// [`crate::TaskAlpha::PaperLiteral`] needs as many task axes as joints.
    #[error("TaskAlpha::PaperLiteral needs task dimension == joints, got {task} and {dof}")]
    LiteralNeedsSquare {
        /// Task dimension `m`.
        task: usize,
        /// Number of joints `n`.
        dof: usize,
    },
    /// The nominal inertia is not symmetric positive definite (or not finite) at the
    /// configuration it was checked at.
    #[error("nominal inertia is not symmetric positive definite")]
    InertiaNotPositiveDefinite,
    /// The nominal inertia is to come from the kinematics provider
    /// ([`crate::KinematicsInertia`]), which computes none
    /// ([`crate::Kinematics::inertia_after_forward`] returned `false`).
    #[error("the nominal inertia is to come from the kinematics, which has none")]
    InertiaUnavailable,
    /// The nominal inertia provider resized the `n × n` matrix it was handed
    /// ([`crate::NominalInertia::inertia`], [`crate::Kinematics::inertia_after_forward`]).
    #[error("the nominal inertia provider returned a {rows} × {cols} matrix for {dof} joints")]
    InertiaShape {
        /// Rows of the returned matrix.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// Number of joints `n`.
        dof: usize,
    },
    /// A parameter lies outside its documented range (finite and of the right sign, but too
    /// large or too small).
    #[error("parameter `{field}`[{index}] = {value} is outside its documented range")]
    OutOfRange {
        /// The parameter.
        field: &'static str,
        /// Index in a vector parameter (0 for scalars).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The kinematics reports `coords < task`.
    #[error("kinematics stores {coords} coordinates for a task of dimension {task}")]
    Coordinates {
        /// Stored coordinates.
        coords: usize,
        /// Task dimension.
        task: usize,
    },
}

/// Which tick input was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputField {
    /// Joint positions `q`.
    Q,
    /// Joint velocities `q̇`.
    Qd,
    /// Task reference `x_ref`.
    XRef,
    /// Task reference velocity `ẋ_ref`.
    XdRef,
    /// Task reference acceleration `ẍ_ref`.
    XddRef,
    /// Positive force reference `F⁺_ref`.
    ForcePositive,
    /// Negative force reference `F⁻_ref`.
    ForceNegative,
    /// Measured contact force `F_e`.
    Force,
    /// Tick period Δt.
    Dt,
}

impl core::fmt::Display for InputField {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Q => "q",
            Self::Qd => "qd",
            Self::XRef => "x_ref",
            Self::XdRef => "xd_ref",
            Self::XddRef => "xdd_ref",
            Self::ForcePositive => "f_pos",
            Self::ForceNegative => "f_neg",
            Self::Force => "force",
            Self::Dt => "dt",
        })
    }
}

/// A tick that could not run. The output then holds the documented safe torque
/// ([`crate::TickOutput::torque`]: hold the last disturbance estimate, damp the velocity, clamp
/// to the limits) and the observers are not advanced.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TickError {
    /// An input slice has the wrong length.
    #[error("input `{field}` has length {got}, expected {expected}")]
    WrongLength {
        /// Which input.
        field: InputField,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An input is NaN or infinite.
    #[error("input `{field}[{index}]` is not finite")]
    NotFinite {
        /// Which input.
        field: InputField,
        /// Index of the first bad entry.
        index: usize,
    },
    /// A force reference has the wrong sign (`F⁺ ≤ 0` or `F⁻ ≥ 0`).
    #[error("input `{field}[{index}]` has the wrong sign (need f_pos > 0 > f_neg)")]
    ForceSign {
        /// Which input.
        field: InputField,
        /// Axis.
        index: usize,
    },
    /// Δt is not positive.
    #[error("tick period must be positive")]
    Period,
    /// The measured force is missing although the force source is
    /// [`crate::ForceSource::Measured`].
    #[error("force source is Measured but no force was given")]
    MissingForce,
    /// The measured force was given although the force source is the reaction force
    /// observer (it would be ignored).
    #[error("force source is ReactionObserver but a measured force was given")]
    UnusedForce,
    /// The output buffers do not have this controller's sizes (use [`crate::Umc::new_output`]).
    #[error("output buffers have the wrong sizes for this controller")]
    OutputBuffers,
    /// The state was not made by this controller (use [`crate::Umc::new_state`]); the output
    /// torque is then zero.
    #[error("controller state has the wrong sizes for this controller")]
    StateBuffers,
    /// The kinematics could not be evaluated.
    #[error("kinematics: {0}")]
    Kinematics(KinematicsFault),
    /// The nominal inertia at this configuration is not positive definite (or its provider
    /// resized the `n × n` matrix it was handed).
    #[error("nominal inertia is not positive definite at this configuration")]
    Inertia,
    /// The kinematics provider resized the `m × n` Jacobian it was handed
    /// ([`crate::Kinematics::forward`]).
    #[error("the kinematics returned a {rows} × {cols} Jacobian, expected {task} × {dof}")]
    JacobianShape {
        /// Rows of the returned Jacobian.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// Task dimension `m`.
        task: usize,
        /// Number of joints `n`.
        dof: usize,
    },
    /// The computation produced a non-finite number (inputs far outside physical ranges);
    /// the observers were reset.
    #[error("numerical overflow in the tick; observers reset")]
    Numerical,
}
