//! Errors of the set-up layer (loading, validating and compiling a model) and of the
//! pantograph's inverse kinematics.
//!
//! Set-up errors ([`ModelError`]) own their strings: they name the link, joint and field at
//! fault. Errors that can happen in a control tick ([`IkError`], [`DynamicsFault`]) are small
//! `Copy` values.

use std::path::PathBuf;

use crate::model::JointKind;

/// Where a non-finite or otherwise invalid number was found.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Element {
    /// A `<link name=..>` (its inertial, visual or collision).
    Link(String),
    /// A `<joint name=..>`.
    Joint(String),
}

impl core::fmt::Display for Element {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Link(name) => write!(f, "link '{name}'"),
            Self::Joint(name) => write!(f, "joint '{name}'"),
        }
    }
}

/// A URDF file or model that cannot be used, or a chain that cannot be built from it.
///
/// Every variant names what is wrong and where (link, joint, field).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read '{}': {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file or string is larger than [`MAX_URDF_BYTES`](crate::MAX_URDF_BYTES).
    #[error("URDF is {size} bytes, larger than the limit of {max} bytes")]
    TooLarge {
        /// Size in bytes.
        size: u64,
        /// The limit in bytes.
        max: u64,
    },
    /// XML elements are nested deeper than [`MAX_XML_DEPTH`](crate::MAX_XML_DEPTH).
    #[error("XML elements are nested deeper than {max} levels")]
    TooDeep {
        /// The limit.
        max: usize,
    },
    /// The text has a `<!DOCTYPE>` or `<!ENTITY>` declaration. URDF needs none; refusing
    /// them rules out entity-expansion bombs and external entities.
    #[error("URDF must not contain a <!DOCTYPE> or <!ENTITY> declaration")]
    Doctype,
    /// The root XML element is not `<robot>`.
    #[error("root element is <{0}>, not <robot>")]
    WrongRootElement(String),
    /// More links or joints than [`MAX_LINKS`](crate::MAX_LINKS) /
    /// [`MAX_JOINTS`](crate::MAX_JOINTS).
    #[error("URDF has {count} {what}, more than the limit of {max}")]
    TooMany {
        /// `"links"` or `"joints"`.
        what: &'static str,
        /// How many the file has.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// urdf-rs rejected the text (not XML, missing required attribute, non-numeric value...).
    /// urdf-rs gives no line or column; its message is kept as is.
    #[error("URDF parse error: {0}")]
    Parse(String),
    /// The robot has no `<link>`.
    #[error("URDF has no links")]
    NoLinks,
    /// A link or joint has an empty name.
    #[error("a {what} has an empty name")]
    EmptyName {
        /// `"link"` or `"joint"`.
        what: &'static str,
    },
    /// Two links have the same name.
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    /// Two joints have the same name.
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    /// A joint names a parent or child link that does not exist.
    #[error("joint '{joint}': {role} link '{link}' does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link '{link}' has two parent joints, '{first}' and '{second}'")]
    MultipleParents {
        /// The link.
        link: String,
        /// First parent joint.
        first: String,
        /// Second parent joint.
        second: String,
    },
    /// The joints form a cycle (the link named is on it).
    #[error("kinematic cycle through link '{link}'")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("URDF has {} root links: {}", roots.len(), list(roots))]
    MultipleRoots {
        /// The root links' names.
        roots: Vec<String>,
    },
    /// A number is NaN or infinite.
    #[error("{element}: field '{field}' is not finite")]
    NonFinite {
        /// Link or joint.
        element: Element,
        /// The field, e.g. `origin.xyz`, `axis`, `limit.lower`, `inertial.mass`.
        field: &'static str,
    },
    /// A number is finite but beyond its bound in magnitude
    /// ([`MAX_MAGNITUDE`](crate::model::MAX_MAGNITUDE), [`MAX_LENGTH`](crate::model::MAX_LENGTH)
    /// for joint origins and centres of mass, the mimic bounds).
    #[error("{element}: field '{field}' exceeds {max:e} in magnitude")]
    OutOfRange {
        /// Link or joint.
        element: Element,
        /// The field.
        field: &'static str,
        /// The largest accepted magnitude.
        max: f64,
    },
    /// A moving joint's axis is (numerically) the zero vector.
    #[error("joint '{joint}': axis is zero")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// The strict policy ([`UrdfModel::check_strict`](crate::UrdfModel::check_strict)):
    /// the model loaded with warnings.
    #[error("strict: {warning}{}", if *more > 0 { format!(" (and {more} more warnings)") } else { String::new() })]
    Strict {
        /// The first warning.
        warning: String,
        /// How many more there are.
        more: usize,
    },
    /// A chain of mimics whose resolved multiplier or offset (`q_joint = gain · q_master +
    /// offset`) exceeds [`MAX_MIMIC_GAIN`](crate::model::MAX_MIMIC_GAIN) or
    /// [`MAX_MIMIC_OFFSET`](crate::model::MAX_MIMIC_OFFSET).
    #[error("joint '{joint}': mimic chain to '{master}' has {field} {value:e}, beyond {max:e}")]
    MimicChainOutOfRange {
        /// The mimic joint.
        joint: String,
        /// The joint reached when the bound was exceeded.
        master: String,
        /// `mimic.multiplier` or `mimic.offset`.
        field: &'static str,
        /// The resolved value.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// `lower > upper` in a joint's `<limit>`.
    #[error("joint '{joint}': limit lower {lower} > upper {upper}")]
    InvertedLimits {
        /// The joint.
        joint: String,
        /// Lower limit (rad or m).
        lower: f64,
        /// Upper limit (rad or m).
        upper: f64,
    },
    /// A negative effort or velocity limit, or a negative `<dynamics>` coefficient.
    #[error("joint '{joint}': field '{field}' is negative ({value})")]
    NegativeValue {
        /// The joint.
        joint: String,
        /// `limit.effort`, `limit.velocity`, `dynamics.damping` or `dynamics.friction`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A `<mimic>` names a joint that does not exist.
    #[error("joint '{joint}': mimics missing joint '{mimicked}'")]
    MimicMissing {
        /// The mimic joint.
        joint: String,
        /// The name it gives.
        mimicked: String,
    },
    /// `<mimic>` elements form a cycle (a joint mimics itself, directly or not).
    #[error("joint '{joint}': mimic cycle")]
    MimicCycle {
        /// A joint on the cycle.
        joint: String,
    },
    /// A `<mimic>` on a joint that is not revolute, continuous or prismatic, or that mimics one
    /// that is not.
    #[error("joint '{joint}': mimic on or of a {kind:?} joint is not supported")]
    UnsupportedMimic {
        /// The mimic joint.
        joint: String,
        /// The offending joint type.
        kind: JointKind,
    },
    /// A negative mass.
    #[error("link '{link}': mass {mass} kg is negative")]
    NegativeMass {
        /// The link.
        link: String,
        /// The mass in kg.
        mass: f64,
    },
    /// An inertia tensor that is not physically possible.
    #[error("link '{link}': invalid inertia: {reason}")]
    InvalidInertia {
        /// The link.
        link: String,
        /// What is wrong (not positive definite, triangle inequality, inertia without mass).
        reason: &'static str,
    },
    /// A link name given for a chain does not exist.
    #[error("unknown link '{0}'")]
    UnknownLink(String),
    /// The tip link is not below the base link in the tree.
    #[error("tip link '{tip}' is not below base link '{base}'")]
    TipNotBelowBase {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// The chain from base to tip has no actuated joint.
    #[error("chain '{base}' -> '{tip}' has no actuated joint")]
    NoJoints {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A floating, planar or spherical joint lies on the requested chain.
    #[error("joint '{joint}': {kind:?} joints are not supported in a serial chain")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: JointKind,
    },
    /// A joint of a chain moves no mass: its body (the link it moves, with everything rigidly
    /// attached) and every body after it are massless, so the mass matrix is singular.
    #[error("link '{link}': the joint before it moves no mass (add an <inertial>)")]
    MasslessBody {
        /// The first link of the body.
        link: String,
    },
    /// Joint coordinates of the wrong length
    /// ([`SerialChain::check_coordinates`](crate::SerialChain::check_coordinates)).
    #[error("{what} has {len} values, the chain has {dof} joints ({joints})")]
    WrongLength {
        /// `q` or `qd`.
        what: &'static str,
        /// Values given.
        len: usize,
        /// The chain's DOF.
        dof: usize,
        /// The first joint names (at most 5, then how many more).
        joints: String,
    },
    /// A joint coordinate that is not finite or beyond its bound
    /// ([`SerialChain::check_coordinates`](crate::SerialChain::check_coordinates)).
    #[error(
        "joint '{joint}': {what} {value:e} is not finite or beyond {max:e} (after mimic scaling)"
    )]
    InvalidCoordinate {
        /// The actuated joint.
        joint: String,
        /// `position` (rad or m) or `velocity` (rad/s or m/s).
        what: &'static str,
        /// The value given.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// A task or option given by the caller is invalid.
    #[error("invalid task: {0}")]
    InvalidTask(&'static str),
    /// An option given by the caller is invalid (e.g. a non-finite gravity).
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
    /// A pantograph geometry parameter is invalid.
    #[error("pantograph: '{field}' = {value} must be finite and positive")]
    InvalidGeometry {
        /// `h`, `l1` or `l2`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

/// At most the first 5 names of `names`, then how many more.
pub(crate) fn list(names: &[String]) -> String {
    let shown: Vec<String> = names
        .iter()
        .take(5)
        .map(|n| crate::model::short(n))
        .collect();
    if names.len() > 5 {
        format!("{}, ... ({} more)", shown.join(", "), names.len() - 5)
    } else {
        shown.join(", ")
    }
}

/// The pantograph's inverse kinematics has no solution in the documented assembly mode.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The target has a NaN or infinite coordinate.
    #[error("target is not finite")]
    NonFinite,
    /// The target is out of reach of arm `arm` (1 = left, 2 = right): its distance from that
    /// arm's base joint is outside `[|l1 - l2|, l1 + l2]`.
    #[error("target out of reach of arm {arm}: distance {distance} m outside [{min}, {max}] m")]
    OutOfReach {
        /// 1 (left arm, base at `-h/2`) or 2 (right arm, base at `+h/2`).
        arm: u8,
        /// Distance from the base joint to the target, m.
        distance: f64,
        /// Minimum reach `|l1 - l2|`, m.
        min: f64,
        /// Maximum reach `l1 + l2`, m.
        max: f64,
    },
    /// The elbows-out solution exists but does not assemble in the forward kinematics'
    /// assembly mode (the end effector would be on the other side of the elbows' line).
    #[error("target reachable only in the other assembly mode")]
    WrongAssemblyMode,
}

/// A forward-dynamics evaluation failed (tick-time error: `Copy`, no heap).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsFault {
    /// `A(q)` is not numerically positive definite (pivot `index` ≤ 0).
    #[error("mass matrix not positive definite at pivot {index}")]
    NotPositiveDefinite {
        /// Zero-based pivot index.
        index: usize,
    },
}
