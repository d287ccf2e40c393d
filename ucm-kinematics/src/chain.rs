//! A serial chain compiled from a [`UrdfModel`]: flat arrays, fixed transforms folded,
//! forward kinematics and the geometric Jacobian in one allocation-free pass.

use nalgebra::{DMatrix, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::ModelError;
use crate::math::Frame;
use crate::model::{JointKind, JointLimits, MAX_LENGTH, UrdfModel};

/// Most actuated joints a [`SerialChain`] may have: 512. The dynamics store `n × n`
/// matrices and their algorithms are `O(n²)`; a 9,999-joint chain took 6.7 GB. Real arms,
/// legs and humanoid chains have fewer than 50.
pub const MAX_CHAIN_DOF: usize = 512;

/// Largest joint angle [`SerialChain::check_coordinates`] accepts after mimic scaling, rad
/// (10⁶ rad: beyond it `sin`/`cos` keep fewer than 10 significant digits of the angle).
pub const MAX_JOINT_ANGLE: f64 = 1e6;

/// Largest joint speed [`SerialChain::check_coordinates`] accepts after mimic scaling, rad/s
/// or m/s (10⁴; the bias torques grow with its square).
pub const MAX_JOINT_SPEED: f64 = 1e4;

/// The motion of one chain element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Motion {
    Revolute,
    Prismatic,
}

/// One moving joint of the chain (an actuated joint or a mimic of one), with everything fixed
/// before it folded into its origin. Element frames are turned so that every joint axis is
/// the local `z` axis: `F'_i = F_i Q_i` with `Q_i z = a_i`, so the motion is `Rz(q)` or a
/// translation along `z`, and the origin is `Q_{i−1}ᵀ · (fixed transforms) · O_i · Q_i`.
#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub(crate) motion: Motion,
    /// Index of the actuated joint (column of `J`) that drives this element.
    pub(crate) src: usize,
    /// `q_e = multiplier · q[src] + offset`.
    pub(crate) multiplier: f64,
    pub(crate) offset: f64,
    /// Origin: previous element's (turned) frame to this joint's turned frame.
    pub(crate) origin_r: Matrix3<f64>,
    pub(crate) origin_p: Vector3<f64>,
    /// Index into the model's joints (for names and dynamics).
    pub(crate) joint: usize,
}

/// One step of the forward pass: updates the frame `(r, p)` through element `e` at
/// coordinate `qe` and returns the joint axis `z` in base axes.
#[inline(always)]
pub(crate) fn advance(
    e: &Element,
    qe: f64,
    r: &mut Matrix3<f64>,
    p: &mut Vector3<f64>,
) -> Vector3<f64> {
    *p += *r * e.origin_p;
    *r *= e.origin_r;
    let z = r.column(2).into_owned();
    match e.motion {
        Motion::Revolute => {
            let (s, c) = qe.sin_cos();
            let x = r.column(0).into_owned();
            let y = r.column(1).into_owned();
            r.set_column(0, &(x * c + y * s));
            r.set_column(1, &(y * c - x * s));
        }
        Motion::Prismatic => *p += z * qe,
    }
    z
}

/// `Q` with `Q z = a` (identity for `a = z`).
fn axis_to_z(a: &Unit<Vector3<f64>>) -> Frame {
    let rot = nalgebra::Rotation3::rotation_between(&Vector3::z(), &a.into_inner()).unwrap_or_else(
        || nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), core::f64::consts::PI),
    );
    Frame::from_parts(Translation3::identity(), rot)
}

/// A serial chain from a base link to a tip link of a [`UrdfModel`].
///
/// Joint coordinates `q` are the chain's actuated joints in order from base to tip
/// ([`joint_names`](Self::joint_names)): revolute and continuous joints in rad, prismatic in
/// m. Fixed joints are folded into the next joint's origin (or into the tip offset). A mimic
/// joint on the chain is driven by its (ultimately non-mimic) master,
/// `q_mimic = multiplier · q_master + offset`, and its Jacobian column is added to the
/// master's (`J_master += multiplier · J_mimic`). Joints off the chain are locked at zero
/// (a mimic of a locked joint at its offset; a mimic on the chain whose master is off the
/// chain is locked at its offset too). The base may be any link above the tip, not only the
/// URDF root: everything is expressed in the base link's frame.
///
/// [`forward`](Self::forward) allocates nothing.
#[derive(Clone, Debug)]
pub struct SerialChain {
    pub(crate) elements: Vec<Element>,
    /// Last element's frame to the tip link's frame.
    pub(crate) tip_offset: Frame,
    /// Tip link's frame to the tool frame (identity by default).
    tool: Frame,
    /// `tip_offset · tool`, split for speed.
    pub(crate) end_r: Matrix3<f64>,
    pub(crate) end_p: Vector3<f64>,
    names: Vec<String>,
    limits: Vec<JointLimits>,
    /// Model indices of the actuated joints.
    pub(crate) actuated: Vec<usize>,
    base: String,
    tip: String,
    /// For every link on the path (base first): the element whose body it belongs to
    /// (`None`: rigid with the base) and the transform from that element's frame (or the base
    /// frame) to the link frame.
    pub(crate) path_links: Vec<(usize, Option<usize>, Frame)>,
}

/// Moves the linear rows of a 6-row Jacobian (column-major, linear then angular, each
/// column's linear part the velocity of the base origin's image) to the point `p`:
/// `v_p = v_0 + ω × p`.
#[inline]
pub(crate) fn shift_jacobian_to(j: &mut [f64], p: &Vector3<f64>) {
    for col in j.chunks_exact_mut(6) {
        let w = Vector3::new(col[3], col[4], col[5]);
        let add = w.cross(p);
        col[0] += add.x;
        col[1] += add.y;
        col[2] += add.z;
    }
}

/// The transform of a one-DOF joint's motion at coordinate `q` about/along `axis`.
pub(crate) fn joint_motion(kind: JointKind, axis: &Unit<Vector3<f64>>, q: f64) -> Frame {
    match kind {
        JointKind::Revolute | JointKind::Continuous => Frame::from_parts(
            Translation3::identity(),
            nalgebra::Rotation3::from_axis_angle(axis, q),
        ),
        JointKind::Prismatic => Frame::from_parts(
            Translation3::from(axis.into_inner() * q),
            nalgebra::Rotation3::identity(),
        ),
        _ => Frame::identity(),
    }
}

impl SerialChain {
    /// Compiles the chain from link `base` down to link `tip`.
    ///
    /// Errors: [`ModelError::UnknownLink`], [`ModelError::TipNotBelowBase`],
    /// [`ModelError::UnsupportedJoint`] (floating, planar or spherical joint on the chain),
    /// [`ModelError::NoJoints`].
    pub fn new(model: &UrdfModel, base: &str, tip: &str) -> Result<Self, ModelError> {
        let b = model
            .link_index(base)
            .ok_or_else(|| ModelError::UnknownLink(base.to_owned()))?;
        let t = model
            .link_index(tip)
            .ok_or_else(|| ModelError::UnknownLink(tip.to_owned()))?;
        let path = model
            .path(b, t)
            .ok_or_else(|| ModelError::TipNotBelowBase {
                base: base.to_owned(),
                tip: tip.to_owned(),
            })?;
        let joints = model.joints();
        for &j in &path {
            let kind = joints[j].kind;
            if !kind.is_one_dof() && kind != JointKind::Fixed {
                return Err(ModelError::UnsupportedJoint {
                    joint: joints[j].name.clone(),
                    kind,
                });
            }
        }
        // Resolves a mimic to its non-mimic master: (master, multiplier, offset).
        let resolve = |j: usize| {
            let (mut k, mut mul, mut off) = (j, 1.0, 0.0);
            while let Some(m) = joints[k].mimic {
                // q_k = m.mul q_m + m.off, and q_j = mul q_k + off.
                off += mul * m.offset;
                mul *= m.multiplier;
                k = m.joint;
            }
            (k, mul, off)
        };
        let actuated: Vec<usize> = path
            .iter()
            .copied()
            .filter(|&j| joints[j].kind.is_one_dof() && joints[j].mimic.is_none())
            .collect();
        if actuated.is_empty() {
            return Err(ModelError::NoJoints {
                base: base.to_owned(),
                tip: tip.to_owned(),
            });
        }
        if actuated.len() > MAX_CHAIN_DOF {
            return Err(ModelError::TooMany {
                what: "actuated joints in the chain",
                count: actuated.len(),
                max: MAX_CHAIN_DOF,
            });
        }
        let mut elements = Vec::new();
        let mut pending = Frame::identity();
        let mut path_links = vec![(b, None, Frame::identity())];
        for &j in &path {
            let jt = &joints[j];
            let driven = if jt.kind.is_one_dof() {
                let (master, mul, off) = resolve(j);
                actuated
                    .iter()
                    .position(|&a| a == master)
                    .map(|src| (src, mul, off))
                    .ok_or(off)
            } else {
                Err(0.0)
            };
            match driven {
                Ok((src, multiplier, offset)) => {
                    let turn = axis_to_z(&jt.axis);
                    let o = pending * jt.origin * turn;
                    elements.push(Element {
                        motion: if jt.kind == JointKind::Prismatic {
                            Motion::Prismatic
                        } else {
                            Motion::Revolute
                        },
                        src,
                        multiplier,
                        offset,
                        origin_r: *o.rotation.matrix(),
                        origin_p: o.translation.vector,
                        joint: j,
                    });
                    pending = turn.inverse();
                }
                Err(locked_q) => {
                    pending = pending * jt.origin * joint_motion(jt.kind, &jt.axis, locked_q);
                }
            }
            let owner = elements.len().checked_sub(1);
            path_links.push((jt.child, owner, pending));
        }
        let names = actuated.iter().map(|&j| joints[j].name.clone()).collect();
        let limits = actuated.iter().map(|&j| joints[j].limits).collect();
        let mut chain = Self {
            elements,
            tip_offset: pending,
            tool: Frame::identity(),
            end_r: Matrix3::identity(),
            end_p: Vector3::zeros(),
            names,
            limits,
            actuated,
            base: base.to_owned(),
            tip: tip.to_owned(),
            path_links,
        };
        chain.set_tool(Frame::identity());
        Ok(chain)
    }

    /// Number of actuated joints `n` (columns of the Jacobian).
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// Checks joint coordinates given by a user before they are evaluated: `q` (and `qd`, if
    /// given) of length [`dof`](Self::dof), finite, and every chain element's coordinate
    /// `multiplier · q + offset` within [`MAX_JOINT_ANGLE`] (rad, revolute) or
    /// [`MAX_LENGTH`] (m, prismatic), its speed within [`MAX_JOINT_SPEED`]. Within these
    /// bounds, on a model that loaded, FK, Jacobian and dynamics are finite.
    ///
    /// Errors: [`ModelError::InvalidCoordinate`] naming the joint.
    pub fn check_coordinates(&self, q: &[f64], qd: Option<&[f64]>) -> Result<(), ModelError> {
        let n = self.dof();
        for (what, v) in [("q", Some(q)), ("qd", qd)] {
            if let Some(v) = v
                && v.len() != n
            {
                return Err(ModelError::WrongLength {
                    what,
                    len: v.len(),
                    dof: n,
                    joints: crate::error::list(&self.names),
                });
            }
        }
        let bad =
            |e: &Element, what: &'static str, value: f64, max: f64| ModelError::InvalidCoordinate {
                joint: self.names[e.src].clone(),
                what,
                value,
                max,
            };
        for e in &self.elements {
            let qe = e.multiplier * q[e.src] + e.offset;
            let max = match e.motion {
                Motion::Revolute => MAX_JOINT_ANGLE,
                Motion::Prismatic => MAX_LENGTH,
            };
            if qe.is_nan() || qe.abs() > max {
                return Err(bad(e, "position", q[e.src], max));
            }
            if let Some(qd) = qd {
                let v = e.multiplier * qd[e.src];
                if v.is_nan() || v.abs() > MAX_JOINT_SPEED {
                    return Err(bad(e, "velocity", qd[e.src], MAX_JOINT_SPEED));
                }
            }
        }
        Ok(())
    }

    /// The first [`Link::defect`](crate::Link::defect) among the links whose inertials the
    /// chain's dynamics use: the links moved by the chain's joints, and with `distal` the
    /// subtrees hanging off them (the bodies [`OffChainBodies::Include`](crate::OffChainBodies)
    /// adds). Links rigid with the base, and everything off the chain, are not looked at.
    pub(crate) fn check_inertials(
        &self,
        model: &UrdfModel,
        distal: bool,
    ) -> Result<(), ModelError> {
        let links = model.links();
        let joints = model.joints();
        let on_path: Vec<usize> = self.path_links.iter().map(|&(l, _, _)| l).collect();
        let mut stack = Vec::new();
        for &(link, owner, _) in &self.path_links {
            if owner.is_none() {
                continue;
            }
            stack.push(link);
            while let Some(l) = stack.pop() {
                if let Some(e) = &links[l].defect {
                    return Err(e.clone());
                }
                if distal {
                    stack.extend(
                        links[l]
                            .child_joints
                            .iter()
                            .map(|&j| joints[j].child)
                            .filter(|c| !on_path.contains(c)),
                    );
                }
            }
        }
        Ok(())
    }

    /// Actuated joint names, base to tip (the order of `q`).
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// Limits of the actuated joints, in the order of `q`.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// The base link's name.
    pub fn base(&self) -> &str {
        &self.base
    }

    /// The tip link's name.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// Sets the tool frame: a fixed transform from the tip link's frame to the point (and
    /// axes) that [`forward`](Self::forward) reports. Default: identity.
    pub fn set_tool(&mut self, tool: Frame) {
        self.tool = tool;
        let end = self.tip_offset * tool;
        self.end_r = *end.rotation.matrix();
        self.end_p = end.translation.vector;
    }

    /// The tool frame (tip link frame to tool frame).
    pub fn tool(&self) -> &Frame {
        &self.tool
    }

    /// Forward kinematics: the tool frame in the base frame at `q`.
    ///
    /// # Panics
    /// If `q.len() != self.dof()`.
    #[track_caller]
    pub fn pose(&self, q: &[f64]) -> Frame {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        self.pass(q, None)
    }

    /// Forward kinematics and the geometric Jacobian at `q`, allocation-free.
    ///
    /// Returns the tool frame in the base frame and writes `jacobian` (`6 × n`): rows 0-2 the
    /// linear velocity of the tool-frame origin, rows 3-5 the angular velocity, both in base
    /// axes: $\dot p = J_v \dot q$, $\omega = J_\omega \dot q$.
    ///
    /// Non-finite `q` gives non-finite output, never a panic.
    ///
    /// # Panics
    /// If `q.len() != self.dof()` or `jacobian` is not `6 × n`.
    #[track_caller]
    pub fn forward(&self, q: &[f64], jacobian: &mut DMatrix<f64>) -> Frame {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        assert_eq!(
            jacobian.shape(),
            (6, self.dof()),
            "jacobian must be 6 x dof"
        );
        self.pass(q, Some(jacobian.as_mut_slice()))
    }

    /// Same as [`forward`](Self::forward), writing the Jacobian into a column-major slice of
    /// length `6 n`.
    ///
    /// # Panics
    /// If `q.len() != self.dof()` or `jacobian.len() != 6 * self.dof()`.
    #[track_caller]
    pub fn forward_slice(&self, q: &[f64], jacobian: &mut [f64]) -> Frame {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        assert_eq!(
            jacobian.len(),
            6 * self.dof(),
            "jacobian must have 6 * dof entries"
        );
        self.pass(q, Some(jacobian))
    }

    /// Allocating convenience: pose and a new `6 × n` Jacobian.
    #[must_use = "Did you mean to use forward()?"]
    #[track_caller]
    pub fn forward_alloc(&self, q: &[f64]) -> (Frame, DMatrix<f64>) {
        let mut j = DMatrix::zeros(6, self.dof());
        let f = self.forward(q, &mut j);
        (f, j)
    }

    /// One forward pass. Column `c` of the Jacobian accumulates, over the elements driven by
    /// joint `c`, `μ (−z × p)` and `μ z` (revolute) or `μ z` (prismatic, linear rows); at the
    /// end the linear rows get `ω_c × p_tool`, so that a revolute column is `z × (p_tool − p)`.
    #[inline]
    fn pass(&self, q: &[f64], mut jac: Option<&mut [f64]>) -> Frame {
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for e in &self.elements {
            let qe = e.multiplier * q[e.src] + e.offset;
            let z = advance(e, qe, &mut r, &mut p);
            if let Some(j) = jac.as_deref_mut() {
                let col = &mut j[6 * e.src..6 * e.src + 6];
                match e.motion {
                    Motion::Revolute => {
                        let lin = z.cross(&p) * (-e.multiplier);
                        for k in 0..3 {
                            col[k] += lin[k];
                            col[3 + k] += e.multiplier * z[k];
                        }
                    }
                    Motion::Prismatic => {
                        for k in 0..3 {
                            col[k] += e.multiplier * z[k];
                        }
                    }
                }
            }
        }
        let p_end = p + r * self.end_p;
        let r_end = r * self.end_r;
        if let Some(j) = jac {
            shift_jacobian_to(j, &p_end);
        }
        Frame::from_parts(
            Translation3::from(p_end),
            nalgebra::Rotation3::from_matrix_unchecked(r_end),
        )
    }

    /// The tool orientation as a unit quaternion (helper for pose tasks).
    pub(crate) fn quaternion(frame: &Frame) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&frame.rotation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_turn_maps_z_to_the_axis() {
        for a in [
            Vector3::z(),
            -Vector3::z(),
            Vector3::x(),
            Vector3::new(1.0, -2.0, 0.5),
        ] {
            let a = Unit::new_normalize(a);
            let q = axis_to_z(&a);
            assert!((q.rotation * Vector3::z() - a.into_inner()).norm() < 1e-15);
        }
        assert_eq!(axis_to_z(&Vector3::z_axis()), Frame::identity());
    }
}
