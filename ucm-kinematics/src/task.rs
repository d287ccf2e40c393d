//! Tasks over a [`SerialChain`] that implement [`ucm_core::Kinematics`]: the tool position
//! ([`Position3`]), the full pose ([`Pose6`]) and a user-chosen subset of the six rows
//! ([`Axes`]).

use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};
use ucm_core::{Kinematics, KinematicsDims, KinematicsFault};

use crate::chain::SerialChain;
use crate::error::ModelError;

/// One row of the 6-D task velocity `[v; ω]` (base axes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// Linear x (m).
    X,
    /// Linear y (m).
    Y,
    /// Linear z (m).
    Z,
    /// Angular about base x (rad).
    Rx,
    /// Angular about base y (rad).
    Ry,
    /// Angular about base z (rad).
    Rz,
}

impl Axis {
    /// Row index in `[v; ω]`: X = 0 ... Rz = 5.
    pub fn row(self) -> usize {
        self as usize
    }
}

/// The [`Kinematics::Scratch`] of the chain tasks ([`Position3`], [`Pose6`], [`Axes`]): the
/// full `6 × n` Jacobian the task's rows are picked from. One type for the three, so that a
/// task chosen at run time can be boxed as `Box<dyn Kinematics<Scratch = TaskScratch>>`.
#[derive(Clone, Debug)]
pub struct TaskScratch {
    full: DMatrix<f64>,
}

impl TaskScratch {
    fn new(dof: usize) -> Self {
        Self {
            full: DMatrix::zeros(6, dof),
        }
    }
}

/// The tool position in the base frame: `x = p` (m), `m = 3`, `J = J_v`.
#[derive(Clone, Debug)]
pub struct Position3 {
    chain: SerialChain,
}

impl Position3 {
    /// The task on `chain` (its tool frame, [`SerialChain::set_tool`], is the tool point).
    pub fn new(chain: SerialChain) -> Self {
        Self { chain }
    }

    /// The chain.
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }
}

impl Kinematics for Position3 {
    type Scratch = TaskScratch;

    fn dims(&self) -> KinematicsDims {
        KinematicsDims::vector(self.chain.dof(), 3)
    }

    fn new_scratch(&self) -> TaskScratch {
        TaskScratch::new(self.chain.dof())
    }

    fn forward(
        &self,
        scratch: &mut TaskScratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let f = self.chain.forward(q, &mut scratch.full);
        x[..3].copy_from_slice(f.translation.vector.as_slice());
        jacobian.copy_from(&scratch.full.rows(0, 3));
        Ok(())
    }
}

/// The tool pose in the base frame, `m = 6`.
///
/// Coordinates (7): `x = [p_x, p_y, p_z, q_x, q_y, q_z, q_w]`, the position in m followed by
/// the orientation as a unit quaternion (vector part first, scalar last, with `q_w ≥ 0`).
/// Jacobian rows: linear velocity of the tool point, then angular velocity, base axes.
///
/// [`task_error`](Kinematics::task_error): `e = [p − p_ref; log(R R_refᵀ)]`, the rotation
/// error as a rotation vector (axis × angle, angle in `[0, π]`) in base axes, so that
/// $\dot e_{3..6} \approx \omega$ near the reference. No Euler angles. A zero reference
/// quaternion gives a zero rotation error.
#[derive(Clone, Debug)]
pub struct Pose6 {
    chain: SerialChain,
}

impl Pose6 {
    /// The task on `chain`.
    pub fn new(chain: SerialChain) -> Self {
        Self { chain }
    }

    /// The chain.
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }
}

/// Writes `[p, q_xyzw]` of a pose.
pub(crate) fn write_pose(frame: &crate::Frame, x: &mut [f64]) {
    x[..3].copy_from_slice(frame.translation.vector.as_slice());
    let mut quat = SerialChain::quaternion(frame).into_inner();
    if quat.w < 0.0 {
        quat = -quat;
    }
    x[3..7].copy_from_slice(quat.coords.as_slice());
}

/// `log(R R_refᵀ)` from quaternions stored as `[x, y, z, w]`.
pub(crate) fn rotation_error(qx: &[f64], qr: &[f64]) -> Vector3<f64> {
    let q = Quaternion::new(qx[3], qx[0], qx[1], qx[2]);
    let r = Quaternion::new(qr[3], qr[0], qr[1], qr[2]);
    let (nq, nr) = (q.norm(), r.norm());
    if !(nq > 0.0 && nr > 0.0) {
        return Vector3::zeros();
    }
    let e = UnitQuaternion::new_unchecked(q / nq) * UnitQuaternion::new_unchecked(r / nr).inverse();
    let mut e = e.into_inner();
    if e.w < 0.0 {
        e = -e;
    }
    let v = e.imag();
    let s = v.norm();
    if s < 1e-300 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(e.w) / s)
}

impl Kinematics for Pose6 {
    /// Unused (the task is the full Jacobian), shared with the other chain tasks.
    type Scratch = TaskScratch;

    fn dims(&self) -> KinematicsDims {
        KinematicsDims {
            dof: self.chain.dof(),
            task: 6,
            coords: 7,
        }
    }

    fn new_scratch(&self) -> TaskScratch {
        TaskScratch::new(0)
    }

    fn forward(
        &self,
        _scratch: &mut TaskScratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let f = self.chain.forward(q, jacobian);
        write_pose(&f, x);
        Ok(())
    }

    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        pose_error(x, x_ref, e);
    }
}

/// The error of [`Pose6`]: `[p − p_ref; log(R R_refᵀ)]`.
pub(crate) fn pose_error(x: &[f64], x_ref: &[f64], e: &mut [f64]) {
    for k in 0..3 {
        e[k] = x[k] - x_ref[k];
    }
    let w = rotation_error(&x[3..7], &x_ref[3..7]);
    e[3..6].copy_from_slice(w.as_slice());
}

/// A subset of the six rows `[x, y, z, rx, ry, rz]`, in the order given.
///
/// If every selected axis is linear, the task is a vector task: coordinates are the selected
/// position components (m), e.g. `[Axis::X, Axis::Y]` for a planar arm. If any angular axis
/// is selected, coordinates are the full 7-D pose of [`Pose6`] and
/// [`task_error`](Kinematics::task_error) picks the selected rows of the 6-D pose error.
#[derive(Clone, Debug)]
pub struct Axes {
    chain: SerialChain,
    rows: Vec<usize>,
    pose_coords: bool,
}

impl Axes {
    /// Selects `axes` (non-empty, no repeats) of `chain`'s tool motion.
    pub fn new(chain: SerialChain, axes: &[Axis]) -> Result<Self, ModelError> {
        if axes.is_empty() {
            return Err(ModelError::InvalidTask("no axis selected"));
        }
        let rows: Vec<usize> = axes.iter().map(|a| a.row()).collect();
        for (i, r) in rows.iter().enumerate() {
            if rows[..i].contains(r) {
                return Err(ModelError::InvalidTask("an axis is selected twice"));
            }
        }
        let pose_coords = rows.iter().any(|&r| r >= 3);
        Ok(Self {
            chain,
            rows,
            pose_coords,
        })
    }

    /// The chain.
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }
}

impl Kinematics for Axes {
    type Scratch = TaskScratch;

    fn new_scratch(&self) -> TaskScratch {
        TaskScratch::new(self.chain.dof())
    }

    fn dims(&self) -> KinematicsDims {
        KinematicsDims {
            dof: self.chain.dof(),
            task: self.rows.len(),
            coords: if self.pose_coords { 7 } else { self.rows.len() },
        }
    }

    fn forward(
        &self,
        scratch: &mut TaskScratch,
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let f = self.chain.forward(q, &mut scratch.full);
        if self.pose_coords {
            write_pose(&f, x);
        } else {
            for (k, &r) in self.rows.iter().enumerate() {
                x[k] = f.translation.vector[r];
            }
        }
        for (k, &r) in self.rows.iter().enumerate() {
            for c in 0..scratch.full.ncols() {
                jacobian[(k, c)] = scratch.full[(r, c)];
            }
        }
        Ok(())
    }

    fn task_error(&self, x: &[f64], x_ref: &[f64], e: &mut [f64]) {
        if !self.pose_coords {
            for k in 0..self.rows.len() {
                e[k] = x[k] - x_ref[k];
            }
            return;
        }
        let w = rotation_error(&x[3..7], &x_ref[3..7]);
        for (k, &r) in self.rows.iter().enumerate() {
            e[k] = if r < 3 { x[r] - x_ref[r] } else { w[r - 3] };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::rotation_error;
    use nalgebra::{UnitQuaternion, Vector3};

    fn xyzw(q: UnitQuaternion<f64>) -> [f64; 4] {
        let c = q.into_inner().coords;
        [c.x, c.y, c.z, c.w]
    }

    #[test]
    fn rotation_error_is_the_log_of_r_rref_transpose() {
        let r_ref = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let w = Vector3::new(0.4, -0.7, 1.1);
        let r = UnitQuaternion::from_scaled_axis(w) * r_ref;
        let e = rotation_error(&xyzw(r), &xyzw(r_ref));
        assert!((e - w).norm() < 1e-14);
        // Both quaternion signs give the same error.
        let neg = -r.into_inner();
        let e2 = rotation_error(&[neg.i, neg.j, neg.k, neg.w], &xyzw(r_ref));
        assert!((e2 - w).norm() < 1e-14);
        // Unnormalised input is normalised; zero gives zero.
        let c = xyzw(r).map(|v| 3.0 * v);
        assert!((rotation_error(&c, &xyzw(r_ref)) - w).norm() < 1e-14);
        assert_eq!(rotation_error(&[0.0; 4], &xyzw(r_ref)), Vector3::zeros());
        // Tiny angles keep full relative precision.
        let tiny = Vector3::new(1e-9, -2e-9, 3e-9);
        let e = rotation_error(
            &xyzw(UnitQuaternion::from_scaled_axis(tiny)),
            &[0.0, 0.0, 0.0, 1.0],
        );
        assert!((e - tiny).norm() < 1e-22);
    }
}
