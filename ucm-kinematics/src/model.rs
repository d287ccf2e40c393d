//! A validated URDF model ([`UrdfModel`]): parsed with urdf-rs 0.9, then checked before use.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};

use crate::error::{Element, ModelError};
use crate::math::{Frame, frame_from_xyz_rpy};

/// Largest URDF accepted, in bytes (16 MiB).
pub const MAX_URDF_BYTES: u64 = 16 * 1024 * 1024;
/// Largest number of links accepted.
pub const MAX_LINKS: usize = 10_000;
/// Largest number of joints accepted.
pub const MAX_JOINTS: usize = 10_000;
/// Deepest XML element nesting accepted (a URDF needs about 5; urdf-rs recurses over the
/// element tree, so a deeply nested file would otherwise exhaust the stack).
pub const MAX_XML_DEPTH: usize = 64;

/// Largest length accepted in a joint `<origin xyz>` and in an `<inertial>` origin (the
/// centre of mass), m: 1 km. Beyond about 1e6 m the products of the dynamics (`m |c|²`, sums
/// of terms of that size) lose every significant digit of the mass matrix, and no robot is
/// that large.
pub const MAX_LENGTH: f64 = 1e3;

/// A joint limit (`lower`, `upper`, `effort`, `velocity`) at or beyond this magnitude means
/// "no limit" (files write `1e10` or `1e16` for that) and reads as ±∞.
pub const LIMIT_MEANS_NONE: f64 = 1e9;

/// Largest accepted magnitude of a mimic multiplier, and of the product of the multipliers
/// along a chain of mimics (dimensionless): 1000. Each multiplier within 1e9 is not enough:
/// 40 of them multiply to infinity.
pub const MAX_MIMIC_GAIN: f64 = 1e3;

/// Largest accepted magnitude of a mimic offset, and of the offset of a chain of mimics
/// resolved to its master, rad or m.
pub const MAX_MIMIC_OFFSET: f64 = 1e3;

/// Tolerance for negative eigenvalues of an inertia tensor, relative to its trace: an
/// eigenvalue `λ ≥ −INERTIA_EIG_RTOL · tr(I) − 1e-15 kg·m²` is rounding (accepted as zero);
/// below that the tensor is rejected as [`ModelError::InvalidInertia`].
pub const INERTIA_EIG_RTOL: f64 = 1e-6;

/// Tolerance of the triangle inequality of the principal moments `a + b ≥ c`, relative to
/// the trace: a violation `c − a − b ≤ TRIANGLE_RTOL · tr(I)` is rounding in the file and
/// accepted silently; a larger one is accepted with [`Warning::TriangleInequality`].
pub const TRIANGLE_RTOL: f64 = 1e-3;

/// A joint's type, as in the URDF `type` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// Rotation about the axis, within `<limit>` (rad).
    Revolute,
    /// Rotation about the axis, unlimited (rad).
    Continuous,
    /// Translation along the axis (m).
    Prismatic,
    /// No motion.
    Fixed,
    /// Six-DOF free joint (not supported in a chain; locked at identity outside one).
    Floating,
    /// Planar joint (not supported in a chain; locked at identity outside one).
    Planar,
    /// Spherical joint (not supported in a chain; locked at identity outside one).
    Spherical,
}

impl JointKind {
    /// `true` for revolute, continuous and prismatic joints (one degree of freedom).
    pub fn is_one_dof(self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous | Self::Prismatic)
    }

    /// `true` for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous)
    }

    /// The URDF spelling (`"revolute"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Floating => "floating",
            Self::Planar => "planar",
            Self::Spherical => "spherical",
        }
    }
}

/// Limits of a joint. Position limits are rad (revolute) or m (prismatic); infinite when the
/// joint is unlimited (continuous joints; fixed, floating and planar joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad or m. Default `-∞`.
    pub lower: f64,
    /// Upper position limit, rad or m. Default `+∞`.
    pub upper: f64,
    /// Effort limit, N·m or N. Default `+∞` (continuous joint without `<limit>`).
    pub effort: f64,
    /// Velocity limit, rad/s or m/s. Default `+∞` (continuous joint without `<limit>`).
    pub velocity: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        }
    }
}

/// The URDF `<dynamics>` of a joint. Both default to 0 (no `<dynamics>`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointDynamics {
    /// Viscous damping, N·m·s/rad or N·s/m.
    pub damping: f64,
    /// Coulomb (dry) friction, N·m or N.
    pub friction: f64,
}

/// A `<mimic>`: `q = multiplier · q_joint + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// Index (into [`UrdfModel::joints`]) of the mimicked joint.
    pub joint: usize,
    /// Multiplier, dimensionless. Default 1.
    pub multiplier: f64,
    /// Offset, rad or m. Default 0.
    pub offset: f64,
}

/// A validated joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// `<origin>`: the joint frame in the parent link frame.
    pub origin: Frame,
    /// Unit axis in the joint frame (normalised from `<axis>`; default x).
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// `<dynamics>`.
    pub dynamics: JointDynamics,
    /// `<mimic>`, if any.
    pub mimic: Option<Mimic>,
}

/// A link's mass properties (`<inertial>`; all zero when absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, link-frame axes, kg·m².
    pub inertia: Matrix3<f64>,
}

/// A validated link.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Name.
    pub name: String,
    /// Mass properties.
    pub inertial: Inertial,
    /// Index of the joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
    /// Indices of the joints whose parent this link is.
    pub child_joints: Vec<usize>,
    /// Why the inertial cannot be used ([`ModelError::NegativeMass`] or
    /// [`ModelError::InvalidInertia`]), `None` when it can. Such a link loads (with
    /// [`Warning::InvalidInertial`]) so that chains not using it work; dynamics that include it
    /// fail with this error.
    pub defect: Option<ModelError>,
}

/// Something accepted but worth telling the user (see the loading policy in
/// `docs/kinematics.md`). [`UrdfModel::check_strict`] turns these into an error.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A joint axis that was not of unit length and was normalised.
    AxisNormalised {
        /// The joint.
        joint: String,
        /// Its length before normalisation.
        norm: f64,
    },
    /// A revolute or prismatic joint without `<limit>` (or with an all-zero one; urdf-rs
    /// cannot tell them apart), which the URDF spec requires: read as unlimited in position,
    /// effort and velocity.
    MissingLimit {
        /// The joint.
        joint: String,
    },
    /// Principal moments `a ≤ b ≤ c` with `c > a + b` by more than [`TRIANGLE_RTOL`] of the
    /// trace: no rigid body has this inertia. Kept as given.
    TriangleInequality {
        /// The link.
        link: String,
        /// `(c − a − b) / (a + b + c)`, dimensionless.
        excess: f64,
    },
    /// A link with zero mass but a non-zero (positive semi-definite) inertia tensor. Kept as
    /// given (a rotational inertia without mass).
    InertiaWithoutMass {
        /// The link.
        link: String,
    },
    /// A `<mimic>` that cannot apply (it names a missing joint, or a joint that is not
    /// revolute, continuous or prismatic, or sits on one): ignored, so the joint moves on its
    /// own (what Pinocchio does with every mimic).
    MimicIgnored {
        /// The joint with the `<mimic>`.
        joint: String,
        /// Why it was ignored.
        reason: String,
    },
    /// A link whose `<inertial>` is physically impossible (a negative mass, or a tensor with
    /// a clearly negative eigenvalue). The model loads, so that chains which do not use this
    /// link work; building dynamics that would use it fails with [`Link::defect`]
    /// ([`ModelError::NegativeMass`] or [`ModelError::InvalidInertia`]).
    InvalidInertial {
        /// The link.
        link: String,
        /// The error the dynamics will report.
        error: String,
    },
}

impl Warning {
    /// The link or joint the warning is about.
    pub fn element(&self) -> Element {
        match self {
            Self::AxisNormalised { joint, .. }
            | Self::MissingLimit { joint }
            | Self::MimicIgnored { joint, .. } => Element::Joint(joint.clone()),
            Self::TriangleInequality { link, .. }
            | Self::InertiaWithoutMass { link }
            | Self::InvalidInertial { link, .. } => Element::Link(link.clone()),
        }
    }
}

impl core::fmt::Display for Warning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::AxisNormalised { joint, norm } => {
                write!(
                    f,
                    "joint '{}': axis of length {norm} normalised",
                    short(joint)
                )
            }
            Self::MissingLimit { joint } => write!(
                f,
                "joint '{}': revolute/prismatic joint without <limit> (or an all-zero one), read as unlimited",
                short(joint)
            ),
            Self::TriangleInequality { link, excess } => write!(
                f,
                "link '{}': principal moments violate the triangle inequality by {excess:.3e} of the trace (kept as given)",
                short(link)
            ),
            Self::InertiaWithoutMass { link } => write!(
                f,
                "link '{}': non-zero inertia tensor with zero mass (kept as given)",
                short(link)
            ),
            Self::MimicIgnored { joint, reason } => {
                write!(f, "joint '{}': <mimic> ignored: {reason}", short(joint))
            }
            Self::InvalidInertial { error, .. } => {
                write!(f, "{error} (an error for dynamics that include this link)")
            }
        }
    }
}

/// At most 120 characters of `s` (longer names and messages are cut with `…`), so that an
/// error or warning stays one short line whatever the file contains.
pub(crate) fn short(s: &str) -> String {
    const MAX: usize = 120;
    if s.chars().count() <= MAX {
        s.to_owned()
    } else {
        let mut t: String = s.chars().take(MAX).collect();
        t.push('…');
        t
    }
}

/// A URDF robot, parsed and validated: a tree of links and joints with finite numbers,
/// unit axes, consistent limits and physically possible inertials.
///
/// The loading policy (the full table is in `docs/kinematics.md`): an error only for what
/// makes the computation impossible or meaningless; everything else loads, some of it with a
/// [`Warning`] ([`warnings`](Self::warnings); [`check_strict`](Self::check_strict) turns them
/// into an error).
///
/// Errors, in order of checking: a `<!DOCTYPE>` (no DTD, so no entity expansion or external
/// entities); size limits ([`MAX_URDF_BYTES`], [`MAX_XML_DEPTH`], [`MAX_LINKS`],
/// [`MAX_JOINTS`]); what urdf-rs cannot parse; empty or duplicate names; joints naming
/// missing links; a link with two parents, several roots, a cycle; a NaN or infinite number
/// anywhere; a number beyond [`MAX_MAGNITUDE`], a joint origin or centre of mass beyond
/// [`MAX_LENGTH`]; a zero axis on a moving joint; `lower > upper`; a negative effort,
/// velocity, damping or friction; a mimic naming a missing or multi-DOF joint, a mimic cycle,
/// a mimic multiplier or offset (or their products along a mimic chain) beyond
/// [`MAX_MIMIC_GAIN`] / [`MAX_MIMIC_OFFSET`]; a negative mass; an inertia tensor with a clearly
/// negative eigenvalue ([`INERTIA_EIG_RTOL`]).
///
/// Loads silently: point masses (positive mass, zero or positive semi-definite tensor),
/// triangle-inequality violations within [`TRIANGLE_RTOL`], limits beyond
/// [`LIMIT_MEANS_NONE`] (read as unlimited). Loads with a warning: a non-unit axis
/// (normalised), a revolute or prismatic joint without `<limit>` (unlimited), a
/// triangle-inequality violation beyond the tolerance, a non-zero tensor with zero mass.
/// Whether moving bodies have a positive mass is checked when dynamics are built
/// ([`ChainDynamics::new`](crate::ChainDynamics::new)), and joint types when a chain is
/// ([`SerialChain::new`](crate::SerialChain::new)), so a problem on a link or joint off the
/// requested chain never blocks it.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfModel {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    root: usize,
    warnings: Vec<Warning>,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
}

impl UrdfModel {
    /// Reads and validates a URDF file (a regular file of at most [`MAX_URDF_BYTES`], UTF-8).
    /// xacro is not run.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let io = |e: std::io::Error| ModelError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            // A directory, FIFO or device could block or never end.
            return Err(ModelError::Io {
                path: path.to_path_buf(),
                message: "not a regular file".to_owned(),
            });
        }
        if meta.len() > MAX_URDF_BYTES {
            return Err(ModelError::TooLarge {
                size: meta.len(),
                max: MAX_URDF_BYTES,
            });
        }
        let mut bytes = Vec::with_capacity(meta.len() as usize);
        std::io::Read::read_to_end(
            &mut std::io::Read::take(std::fs::File::open(path).map_err(io)?, MAX_URDF_BYTES + 1),
            &mut bytes,
        )
        .map_err(io)?;
        if bytes.len() as u64 > MAX_URDF_BYTES {
            return Err(ModelError::TooLarge {
                size: bytes.len() as u64,
                max: MAX_URDF_BYTES,
            });
        }
        let text = String::from_utf8(bytes).map_err(|e| ModelError::Io {
            path: path.to_path_buf(),
            message: format!("not UTF-8: {e}"),
        })?;
        Self::from_str(&text)
    }

    /// Parses and validates URDF text (at most [`MAX_URDF_BYTES`]).
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Self, ModelError> {
        if text.len() as u64 > MAX_URDF_BYTES {
            return Err(ModelError::TooLarge {
                size: text.len() as u64,
                max: MAX_URDF_BYTES,
            });
        }
        let text = prescan(text)?;
        let robot = urdf_rs::read_from_string(&text).map_err(|e| {
            let msg = e.to_string();
            ModelError::Parse(short(msg.lines().next().unwrap_or("")))
        })?;
        Self::from_robot(&robot)
    }

    /// Validates an already parsed `urdf_rs::Robot`.
    pub fn from_robot(robot: &urdf_rs::Robot) -> Result<Self, ModelError> {
        if robot.links.len() > MAX_LINKS {
            return Err(ModelError::TooMany {
                what: "links",
                count: robot.links.len(),
                max: MAX_LINKS,
            });
        }
        if robot.joints.len() > MAX_JOINTS {
            return Err(ModelError::TooMany {
                what: "joints",
                count: robot.joints.len(),
                max: MAX_JOINTS,
            });
        }
        if robot.links.is_empty() {
            return Err(ModelError::NoLinks);
        }
        let mut warnings = Vec::new();

        // Names.
        let mut link_index = HashMap::with_capacity(robot.links.len());
        for (i, l) in robot.links.iter().enumerate() {
            if l.name.is_empty() {
                return Err(ModelError::EmptyName { what: "link" });
            }
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(ModelError::DuplicateLink(l.name.clone()));
            }
        }
        let mut joint_index = HashMap::with_capacity(robot.joints.len());
        for (i, j) in robot.joints.iter().enumerate() {
            if j.name.is_empty() {
                return Err(ModelError::EmptyName { what: "joint" });
            }
            if joint_index.insert(j.name.clone(), i).is_some() {
                return Err(ModelError::DuplicateJoint(j.name.clone()));
            }
        }

        // Links (numbers and inertials).
        let mut links = Vec::with_capacity(robot.links.len());
        for l in &robot.links {
            let (inertial, defect) = validate_inertial(l, &mut warnings)?;
            if let Some(e) = &defect {
                warnings.push(Warning::InvalidInertial {
                    link: l.name.clone(),
                    error: e.to_string(),
                });
            }
            links.push(Link {
                name: l.name.clone(),
                inertial,
                parent_joint: None,
                child_joints: Vec::new(),
                defect,
            });
        }

        // Joints (topology, numbers, limits).
        let mut joints = Vec::with_capacity(robot.joints.len());
        for (i, j) in robot.joints.iter().enumerate() {
            let find = |name: &str, role| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| ModelError::MissingLink {
                        joint: j.name.clone(),
                        role,
                        link: name.to_owned(),
                    })
            };
            let parent = find(&j.parent.link, "parent")?;
            let child = find(&j.child.link, "child")?;
            if parent == child {
                return Err(ModelError::Cycle {
                    link: j.child.link.clone(),
                });
            }
            if let Some(first) = links[child].parent_joint {
                return Err(ModelError::MultipleParents {
                    link: j.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: j.name.clone(),
                });
            }
            links[child].parent_joint = Some(i);
            links[parent].child_joints.push(i);
            joints.push(validate_joint(j, parent, child, &mut warnings)?);
        }

        // One root, everything reachable from it.
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| links[i].parent_joint.is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => {
                return Err(ModelError::Cycle {
                    link: links[0].name.clone(),
                });
            }
            [r] => *r,
            many => {
                return Err(ModelError::MultipleRoots {
                    roots: many.iter().map(|&i| links[i].name.clone()).collect(),
                });
            }
        };
        let mut seen = vec![false; links.len()];
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            seen[l] = true;
            for &j in &links[l].child_joints {
                stack.push(joints[j].child);
            }
        }
        if let Some(l) = seen.iter().position(|s| !s) {
            return Err(ModelError::Cycle {
                link: links[l].name.clone(),
            });
        }

        // Mimics.
        for (i, j) in robot.joints.iter().enumerate() {
            let Some(m) = &j.mimic else { continue };
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            for (v, field, max) in [
                (multiplier, "mimic.multiplier", MAX_MIMIC_GAIN),
                (offset, "mimic.offset", MAX_MIMIC_OFFSET),
            ] {
                if !v.is_finite() {
                    return Err(ModelError::NonFinite {
                        element: Element::Joint(j.name.clone()),
                        field,
                    });
                }
                if v.abs() > max {
                    return Err(ModelError::OutOfRange {
                        element: Element::Joint(j.name.clone()),
                        field,
                        max,
                    });
                }
            }
            // A mimic that cannot apply is ignored (the joint moves on its own, as in
            // Pinocchio), with a warning.
            let ignore = |reason: String| Warning::MimicIgnored {
                joint: j.name.clone(),
                reason,
            };
            let Some(target) = joint_index.get(&m.joint).copied() else {
                warnings.push(ignore(format!(
                    "the mimicked joint '{}' does not exist; the joint moves on its own",
                    short(&m.joint)
                )));
                continue;
            };
            if let Some(k) = [i, target]
                .into_iter()
                .find(|&k| !joints[k].kind.is_one_dof())
            {
                warnings.push(ignore(format!(
                    "joint '{}' is {}, not revolute, continuous or prismatic",
                    short(&joints[k].name),
                    joints[k].kind.as_str()
                )));
                continue;
            }
            joints[i].mimic = Some(Mimic {
                joint: target,
                multiplier,
                offset,
            });
        }
        for i in 0..joints.len() {
            let mut k = i;
            let mut steps = 0;
            // q_i = gain · q_k + offset, resolved down the mimic chain.
            let (mut gain, mut off) = (1.0_f64, 0.0_f64);
            while let Some(m) = joints[k].mimic {
                off += gain * m.offset;
                gain *= m.multiplier;
                k = m.joint;
                steps += 1;
                if k == i || steps > joints.len() {
                    return Err(ModelError::MimicCycle {
                        joint: joints[i].name.clone(),
                    });
                }
                // Bounded at every step, so the products stay finite.
                for (v, field, max) in [
                    (gain, "mimic.multiplier", MAX_MIMIC_GAIN),
                    (off, "mimic.offset", MAX_MIMIC_OFFSET),
                ] {
                    if v.abs() > max {
                        return Err(ModelError::MimicChainOutOfRange {
                            joint: joints[i].name.clone(),
                            master: joints[k].name.clone(),
                            field,
                            value: v,
                            max,
                        });
                    }
                }
            }
        }

        Ok(Self {
            name: robot.name.clone(),
            links,
            joints,
            root,
            warnings,
            link_index,
            joint_index,
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All links, in file order.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints, in file order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Index of the root link.
    pub fn root(&self) -> usize {
        self.root
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_index.get(name).copied()
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    /// What was accepted with a remark, in file order (links first, then joints), each
    /// naming its link or joint: normalised axes, missing limits, triangle-inequality
    /// violations beyond [`TRIANGLE_RTOL`], inertia without mass.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// The strict policy: `Err(ModelError::Strict)` naming the first warning (and how many
    /// more there are) if the model has any, `Ok(())` otherwise. `ucm --strict` uses it.
    pub fn check_strict(&self) -> Result<(), ModelError> {
        match self.warnings.first() {
            None => Ok(()),
            Some(w) => Err(ModelError::Strict {
                warning: w.to_string(),
                more: self.warnings.len() - 1,
            }),
        }
    }

    /// Links without child joints, in file order.
    pub fn leaves(&self) -> Vec<usize> {
        (0..self.links.len())
            .filter(|&i| self.links[i].child_joints.is_empty())
            .collect()
    }

    /// Joint indices from `base` down to `tip` (both link indices), or `None` if `tip` is not
    /// below `base`. Empty when `base == tip`.
    pub fn path(&self, base: usize, tip: usize) -> Option<Vec<usize>> {
        let mut path = Vec::new();
        let mut l = tip;
        while l != base {
            let j = self.links.get(l)?.parent_joint?;
            path.push(j);
            l = self.joints[j].parent;
        }
        path.reverse();
        Some(path)
    }
}

impl core::str::FromStr for UrdfModel {
    type Err = ModelError;

    /// Same as [`UrdfModel::from_str`].
    fn from_str(text: &str) -> Result<Self, ModelError> {
        UrdfModel::from_str(text)
    }
}

/// Checks the text before the recursive parsers see it, and returns it with what urdf-rs
/// 0.9 cannot parse (and ucm does not use) blanked out.
///
/// * Rejects nesting deeper than [`MAX_XML_DEPTH`] and any `<!DOCTYPE` / `<!ENTITY`
///   declaration, and checks that the root element is `<robot>` (urdf-rs accepts any).
///   The scan follows XML's lexical rules closely enough to be exact on well-formed input:
///   a tag ends at the first `>` outside a quoted attribute value (so `/>` or `>` inside
///   `x="/>"` neither closes nor opens anything); comments, CDATA and processing
///   instructions are skipped to their proper terminators (`-->`, `]]>`, `?>`). On
///   malformed input it may over-count, never under-count: an unterminated construct ends
///   the scan, and the parser then fails on it.
/// * Blanks out self-closing `<texture/>` elements without a `filename` (urdf-rs 0.9 fails
///   on them with "missing field filename"; icub, icub_reduced and romeo_laas_small of
///   example-robot-data have them). Materials are not used by ucm.
fn prescan(text: &str) -> Result<std::borrow::Cow<'_, str>, ModelError> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    let mut seen_root = false;
    // Byte ranges of empty `<texture/>` elements to blank out.
    let mut blank: Vec<(usize, usize)> = Vec::new();
    let find = |from: usize, pat: &[u8]| {
        b[from..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|p| from + p + pat.len())
    };
    let mut i = 0;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->").unwrap_or(b.len());
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>").unwrap_or(b.len());
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>").unwrap_or(b.len());
        } else if rest.starts_with(b"<!") {
            return Err(ModelError::Doctype);
        } else {
            let closing = rest.starts_with(b"</");
            if !closing && !seen_root {
                seen_root = true;
                let name: String = text[i + 1..]
                    .chars()
                    .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
                    .take(64)
                    .collect();
                if name != "robot" {
                    return Err(ModelError::WrongRootElement(name));
                }
            }
            // The tag's end: the first '>' outside quotes.
            let mut k = i + 1;
            let mut quote = 0u8;
            let mut last = 0u8; // last byte outside quotes before '>'
            while k < b.len() {
                let c = b[k];
                if quote != 0 {
                    if c == quote {
                        quote = 0;
                    }
                } else if c == b'"' || c == b'\'' {
                    quote = c;
                } else if c == b'>' {
                    break;
                } else if !c.is_ascii_whitespace() {
                    last = c;
                }
                k += 1;
            }
            if k >= b.len() {
                break; // unterminated tag: the parser reports it
            }
            if !closing && last == b'/' {
                let name_end = (i + 1..k)
                    .find(|&x| b[x].is_ascii_whitespace() || b[x] == b'/')
                    .unwrap_or(k);
                let tag = &b[i..=k];
                if &b[i + 1..name_end] == b"texture" && !tag.windows(8).any(|w| w == b"filename") {
                    blank.push((i, k + 1));
                }
            }
            if closing {
                depth = depth.saturating_sub(1);
            } else if last != b'/' {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(ModelError::TooDeep { max: MAX_XML_DEPTH });
                }
            }
            i = k + 1;
        }
    }
    if blank.is_empty() {
        return Ok(std::borrow::Cow::Borrowed(text));
    }
    let mut out = b.to_vec();
    for (from, to) in blank {
        out[from..to].fill(b' ');
    }
    // Whole tags from '<' to '>' became spaces: still UTF-8.
    Ok(std::borrow::Cow::Owned(
        String::from_utf8(out).unwrap_or_else(|_| text.to_owned()),
    ))
}

/// The largest magnitude accepted for any number in a URDF (m, rad, kg, kg·m², N·m, …):
/// 1e9. Finite but larger numbers (the fuzzer found `1e308` in an origin) overflow in the
/// products of the dynamics (`m |c|²`), so they are rejected as [`ModelError::OutOfRange`].
pub const MAX_MAGNITUDE: f64 = 1e9;

fn finite(
    v: &[f64],
    element: impl FnOnce() -> Element,
    field: &'static str,
) -> Result<(), ModelError> {
    bounded(v, element, field, MAX_MAGNITUDE)
}

/// Finite and at most `max` in magnitude.
fn bounded(
    v: &[f64],
    element: impl FnOnce() -> Element,
    field: &'static str,
    max: f64,
) -> Result<(), ModelError> {
    if !v.iter().all(|x| x.is_finite()) {
        Err(ModelError::NonFinite {
            element: element(),
            field,
        })
    } else if v.iter().any(|x| x.abs() > max) {
        Err(ModelError::OutOfRange {
            element: element(),
            field,
            max,
        })
    } else {
        Ok(())
    }
}

/// The link's inertial, and its defect if it is physically impossible (see
/// [`Link::defect`]). Non-finite or out-of-range numbers are errors.
fn validate_inertial(
    l: &urdf_rs::Link,
    warnings: &mut Vec<Warning>,
) -> Result<(Inertial, Option<ModelError>), ModelError> {
    let el = || Element::Link(l.name.clone());
    let inr = &l.inertial;
    bounded(&inr.origin.xyz.0, el, "inertial.origin.xyz", MAX_LENGTH)?;
    finite(&inr.origin.rpy.0, el, "inertial.origin.rpy")?;
    finite(&[inr.mass.value], el, "inertial.mass")?;
    let i = &inr.inertia;
    finite(
        &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
        el,
        "inertial.inertia",
    )?;
    // Visuals and collisions are not used: finite is enough.
    for v in &l.visual {
        bounded(&v.origin.xyz.0, el, "visual.origin.xyz", f64::MAX)?;
        bounded(&v.origin.rpy.0, el, "visual.origin.rpy", f64::MAX)?;
    }
    for c in &l.collision {
        bounded(&c.origin.xyz.0, el, "collision.origin.xyz", f64::MAX)?;
        bounded(&c.origin.rpy.0, el, "collision.origin.rpy", f64::MAX)?;
    }
    let mass = inr.mass.value;
    let frame = frame_from_xyz_rpy(inr.origin.xyz.0, inr.origin.rpy.0);
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let bad = |reason| ModelError::InvalidInertia {
        link: l.name.clone(),
        reason,
    };
    let inertial = Inertial {
        mass,
        com: frame.translation.vector,
        inertia: frame.rotation.matrix() * local * frame.rotation.matrix().transpose(),
    };
    if mass < 0.0 {
        return Ok((
            inertial,
            Some(ModelError::NegativeMass {
                link: l.name.clone(),
                mass,
            }),
        ));
    }
    if local.iter().any(|&x| x != 0.0) {
        let eig = SymmetricEigen::new(local).eigenvalues;
        let trace = eig.sum();
        let min = eig.min();
        if min < -INERTIA_EIG_RTOL * trace.max(0.0) - 1e-15 {
            return Ok((
                inertial,
                Some(bad(
                    "tensor has a clearly negative eigenvalue (not positive semi-definite)",
                )),
            ));
        }
        let mut e = [eig[0], eig[1], eig[2]];
        e.sort_by(f64::total_cmp);
        let excess = (e[2] - e[0] - e[1]) / trace;
        if trace > 0.0 && excess > TRIANGLE_RTOL {
            warnings.push(Warning::TriangleInequality {
                link: l.name.clone(),
                excess,
            });
        }
        if mass == 0.0 {
            warnings.push(Warning::InertiaWithoutMass {
                link: l.name.clone(),
            });
        }
    }
    Ok((inertial, None))
}

fn validate_joint(
    j: &urdf_rs::Joint,
    parent: usize,
    child: usize,
    warnings: &mut Vec<Warning>,
) -> Result<Joint, ModelError> {
    use urdf_rs::JointType as T;
    let el = || Element::Joint(j.name.clone());
    bounded(&j.origin.xyz.0, el, "origin.xyz", MAX_LENGTH)?;
    finite(&j.origin.rpy.0, el, "origin.rpy")?;
    finite(&j.axis.xyz.0, el, "axis")?;
    let lim = &j.limit;
    // Limits only need to be numbers: huge ones mean "none" (LIMIT_MEANS_NONE).
    bounded(&[lim.lower], el, "limit.lower", f64::MAX)?;
    bounded(&[lim.upper], el, "limit.upper", f64::MAX)?;
    bounded(&[lim.effort], el, "limit.effort", f64::MAX)?;
    bounded(&[lim.velocity], el, "limit.velocity", f64::MAX)?;
    let none = |v: f64| {
        if v >= LIMIT_MEANS_NONE {
            f64::INFINITY
        } else if v <= -LIMIT_MEANS_NONE {
            f64::NEG_INFINITY
        } else {
            v
        }
    };
    let dynamics = match &j.dynamics {
        Some(d) => {
            finite(&[d.damping], el, "dynamics.damping")?;
            finite(&[d.friction], el, "dynamics.friction")?;
            JointDynamics {
                damping: d.damping,
                friction: d.friction,
            }
        }
        None => JointDynamics::default(),
    };
    if let Some(s) = &j.safety_controller {
        // Not used: finite is enough (soft limits may be written as 1e16 too).
        bounded(
            &[
                s.soft_lower_limit,
                s.soft_upper_limit,
                s.k_position,
                s.k_velocity,
            ],
            el,
            "safety_controller",
            f64::MAX,
        )?;
    }
    if let Some(c) = &j.calibration {
        bounded(
            &[c.rising.unwrap_or(0.0), c.falling.unwrap_or(0.0)],
            el,
            "calibration",
            f64::MAX,
        )?;
    }
    let kind = match j.joint_type {
        T::Revolute => JointKind::Revolute,
        T::Continuous => JointKind::Continuous,
        T::Prismatic => JointKind::Prismatic,
        T::Fixed => JointKind::Fixed,
        T::Floating => JointKind::Floating,
        T::Planar => JointKind::Planar,
        T::Spherical => JointKind::Spherical,
    };
    let a = Vector3::from(j.axis.xyz.0);
    let norm = a.norm();
    let axis = if kind == JointKind::Fixed && norm < 1e-12 {
        Vector3::x_axis()
    } else {
        if norm < 1e-12 {
            return Err(ModelError::ZeroAxis {
                joint: j.name.clone(),
            });
        }
        if (norm - 1.0).abs() > 1e-9 && kind != JointKind::Fixed {
            warnings.push(Warning::AxisNormalised {
                joint: j.name.clone(),
                norm,
            });
        }
        Unit::new_normalize(a)
    };
    for (v, field) in [
        (lim.effort, "limit.effort"),
        (lim.velocity, "limit.velocity"),
        (dynamics.damping, "dynamics.damping"),
        (dynamics.friction, "dynamics.friction"),
    ] {
        if v < 0.0 {
            return Err(ModelError::NegativeValue {
                joint: j.name.clone(),
                field,
                value: v,
            });
        }
    }
    let limits = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            let all_zero =
                lim.lower == 0.0 && lim.upper == 0.0 && lim.effort == 0.0 && lim.velocity == 0.0;
            if all_zero {
                warnings.push(Warning::MissingLimit {
                    joint: j.name.clone(),
                });
                JointLimits::default()
            } else {
                if lim.lower > lim.upper {
                    return Err(ModelError::InvertedLimits {
                        joint: j.name.clone(),
                        lower: lim.lower,
                        upper: lim.upper,
                    });
                }
                JointLimits {
                    lower: none(lim.lower),
                    upper: none(lim.upper),
                    effort: none(lim.effort),
                    velocity: none(lim.velocity),
                }
            }
        }
        JointKind::Continuous => {
            // Position limits are ignored for continuous joints (URDF spec); effort and
            // velocity are kept when given.
            let given = |v: f64| if v > 0.0 { none(v) } else { f64::INFINITY };
            JointLimits {
                effort: given(lim.effort),
                velocity: given(lim.velocity),
                ..JointLimits::default()
            }
        }
        _ => JointLimits::default(),
    };
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: frame_from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0),
        axis,
        limits,
        dynamics,
        mimic: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prescan_skips_comments_and_counts_nesting() {
        assert!(
            prescan("<?xml version=\"1.0\"?><!-- <!DOCTYPE x> --><robot><a/><b></b></robot>")
                .is_ok()
        );
        assert_eq!(
            prescan("<robot><!DOCTYPE x></robot>"),
            Err(ModelError::Doctype)
        );
        assert_eq!(
            prescan("<model/>"),
            Err(ModelError::WrongRootElement("model".into()))
        );
        let deep = format!(
            "<robot>{}{}</robot>",
            "<a>".repeat(MAX_XML_DEPTH),
            "</a>".repeat(MAX_XML_DEPTH)
        );
        assert_eq!(
            prescan(&deep),
            Err(ModelError::TooDeep { max: MAX_XML_DEPTH })
        );
        let ok = format!(
            "<robot>{}{}</robot>",
            "<a>".repeat(MAX_XML_DEPTH - 1),
            "</a>".repeat(MAX_XML_DEPTH - 1)
        );
        assert!(prescan(&ok).is_ok());
        // Unterminated constructs end the scan instead of looping.
        assert!(prescan("<robot><!-- never closed").is_ok());
    }

    fn link_with(mass: f64, diag: [f64; 3], ixy: f64) -> urdf_rs::Link {
        let mut l = urdf_rs::Link {
            name: "l".into(),
            inertial: urdf_rs::Inertial::default(),
            visual: vec![],
            collision: vec![],
        };
        l.inertial.mass.value = mass;
        l.inertial.inertia.ixx = diag[0];
        l.inertial.inertia.iyy = diag[1];
        l.inertial.inertia.izz = diag[2];
        l.inertial.inertia.ixy = ixy;
        l
    }

    /// (defect?, warnings) of one inertial.
    fn check(mass: f64, diag: [f64; 3], ixy: f64) -> (Option<ModelError>, Vec<Warning>) {
        let mut w = Vec::new();
        let (_, defect) = validate_inertial(&link_with(mass, diag, ixy), &mut w).unwrap();
        (defect, w)
    }

    #[test]
    fn inertials_follow_the_policy() {
        assert_eq!(check(1.0, [1.0, 1.0, 1.0], 0.0), (None, vec![]));
        // Triangle inequality with equality (a thin rod / flat plate limit) passes.
        assert_eq!(check(1.0, [1.0, 1.0, 2.0], 0.0), (None, vec![]));
        // A violation within TRIANGLE_RTOL of the trace (rounding): silent.
        assert_eq!(check(1.0, [1.0, 1.0, 2.0 + 3e-3], 0.0), (None, vec![]));
        // Beyond it: a warning, kept.
        let (d, w) = check(1.0, [1.0, 1.0, 2.1], 0.0);
        assert!(d.is_none());
        assert!(
            matches!(&w[..], [Warning::TriangleInequality { excess, .. }] if (excess - 0.1 / 4.1).abs() < 1e-12)
        );
        // A point mass (zero tensor) and a positive semi-definite tensor: silent.
        assert_eq!(check(1e-9, [0.0; 3], 0.0), (None, vec![]));
        assert_eq!(check(1.0, [0.0, 1.0, 1.0], 0.0), (None, vec![])); // a thin rod
        // Rounding-level negative eigenvalue: accepted.
        assert_eq!(check(1.0, [-1e-9, 1.0, 1.0], 0.0), (None, vec![]));
        // A line tensor (eigenvalues 0, 0, 2): positive semi-definite, but c = a + b + 2.
        assert!(matches!(
            &check(1.0, [1.0, 1.0, 0.0], 1.0).1[..],
            [Warning::TriangleInequality { .. }]
        ));
        // A clearly negative eigenvalue, a negative mass: a defect (used by the dynamics).
        assert!(matches!(
            check(1.0, [1.0, 1.0, 1.0], 1.5).0,
            Some(ModelError::InvalidInertia { .. })
        ));
        assert!(matches!(
            check(-1.0, [1.0, 1.0, 1.0], 0.0).0,
            Some(ModelError::NegativeMass { .. })
        ));
        // Zero mass with a tensor: a warning, kept.
        let (d, w) = check(0.0, [1.0, 1.0, 1.0], 0.0);
        assert!(d.is_none());
        assert!(matches!(&w[..], [Warning::InertiaWithoutMass { .. }]));
        assert_eq!(check(0.0, [0.0; 3], 0.0), (None, vec![]));
    }

    #[test]
    fn prescan_ignores_markup_inside_attribute_values() {
        // Issue 11, hostile case 1: `/>` inside an attribute value hid the nesting.
        let n = 30_000;
        let text = format!(
            "<robot name=\"r\"><link name=\"base\"/>{}{}</robot>",
            "<a x=\"/>\">".repeat(n),
            "</a>".repeat(n)
        );
        assert_eq!(
            prescan(&text).err(),
            Some(ModelError::TooDeep { max: MAX_XML_DEPTH })
        );
        let text = format!(
            "<robot>{}{}</robot>",
            "<a x='>'>".repeat(100),
            "</a>".repeat(100)
        );
        assert_eq!(
            prescan(&text).err(),
            Some(ModelError::TooDeep { max: MAX_XML_DEPTH })
        );
        // Processing instructions end at `?>`, not at the first `>`.
        assert!(prescan("<?xml a=\">\"?><robot/>").is_ok());
    }

    #[test]
    fn prescan_blanks_empty_textures_only() {
        let t = "<robot><material name=\"m\"><texture /></material></robot>";
        let out = prescan(t).unwrap();
        assert_eq!(out.len(), t.len());
        assert!(!out.contains("texture"));
        let t = "<robot><material name=\"m\"><texture filename=\"a.png\"/></material></robot>";
        assert!(matches!(prescan(t).unwrap(), std::borrow::Cow::Borrowed(_)));
    }
}
