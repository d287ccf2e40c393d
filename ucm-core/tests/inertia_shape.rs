//! A plug-in that resizes the matrix it is handed (the nominal inertia, the kinematics'
//! Jacobian) gets a typed error, at construction or in the tick, not a panic.

use nalgebra::DMatrix;
use ucm_core::{JointSpace, NominalInertia, ParamError, TickError, TickInput, Umc, UmcParams};

/// Writes a unit inertia, but `rows × rows` from the call `from` on (counting from 0).
struct Resizing {
    rows: usize,
    from: usize,
}

impl NominalInertia for Resizing {
    type Scratch = usize;
    fn new_scratch(&self) -> usize {
        0
    }
    fn inertia(&self, calls: &mut usize, _q: &[f64], a_n: &mut DMatrix<f64>) {
        if *calls >= self.from {
            *a_n = DMatrix::identity(self.rows, self.rows);
        } else {
            a_n.fill_with_identity();
        }
        *calls += 1;
    }
}

/// The UMC in joint space over two joints with the [`Resizing`] inertia.
fn resizing_umc(rows: usize, from: usize) -> Result<Umc<JointSpace, Resizing>, ParamError> {
    Umc::new(
        JointSpace { dof: 2 },
        Resizing { rows, from },
        UmcParams::new(2, 2),
    )
}

fn input(dt: f64) -> TickInput<'static> {
    TickInput {
        q: &[0.1, 0.2],
        qd: &[0.0, 0.0],
        x_ref: &[0.0, 0.0],
        xd_ref: &[0.0, 0.0],
        xdd_ref: &[0.0, 0.0],
        f_pos: &[2.0, 2.0],
        f_neg: &[-2.0, -2.0],
        force: Some(&[0.0, 0.0]),
        dt,
    }
}

#[test]
fn a_resized_inertia_is_an_error_at_construction() {
    for rows in [0, 1, 3] {
        assert_eq!(
            resizing_umc(rows, 0).err(),
            Some(ParamError::InertiaShape {
                rows,
                cols: rows,
                dof: 2
            })
        );
    }
}

#[test]
fn a_resized_inertia_is_an_error_in_the_tick() {
    for rows in [0, 1, 3] {
        // Construction's call is the plug-in's first (its own scratch); the state's is new.
        let umc = resizing_umc(rows, 3).unwrap();
        let mut state = umc.new_state();
        let mut out = umc.new_output();
        for k in 0..3 {
            assert_eq!(
                umc.step(&mut state, &input(200e-6), &mut out),
                Ok(()),
                "tick {k}"
            );
        }
        for k in 3..6 {
            assert_eq!(
                umc.step(&mut state, &input(200e-6), &mut out),
                Err(TickError::Inertia),
                "rows {rows}, tick {k}"
            );
            assert!(out.torque.iter().all(|t| t.is_finite()), "{:?}", out.torque);
        }
    }
}

/// [`JointSpace`] kinematics that hands back a Jacobian resized to `rows × 2` from its call
/// `from` on.
struct ResizingJacobian {
    rows: usize,
    from: std::cell::Cell<usize>,
}

impl ucm_core::Kinematics for ResizingJacobian {
    type Scratch = ();
    fn dims(&self) -> ucm_core::KinematicsDims {
        ucm_core::KinematicsDims::vector(2, 2)
    }
    fn new_scratch(&self) {}
    fn forward(
        &self,
        _: &mut (),
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), ucm_core::KinematicsFault> {
        let left = self.from.get();
        if left == 0 {
            x.copy_from_slice(q);
            *jacobian = DMatrix::zeros(self.rows, 2);
            return Ok(());
        }
        self.from.set(left - 1);
        ucm_core::Kinematics::forward(&JointSpace { dof: 2 }, &mut (), q, x, jacobian)
    }
}

#[test]
fn a_resized_jacobian_is_an_error_in_the_tick() {
    for rows in [0, 1, 3] {
        let umc = Umc::new(
            ResizingJacobian {
                rows,
                from: std::cell::Cell::new(3),
            },
            ucm_core::ConstantInertia::diagonal(&[0.5, 0.5]),
            UmcParams::new(2, 2),
        )
        .unwrap();
        let mut state = umc.new_state();
        let mut out = umc.new_output();
        let mut k = 0;
        while umc.step(&mut state, &input(200e-6), &mut out).is_ok() {
            k += 1;
            assert!(k < 10, "rows {rows}: never refused");
        }
        assert_eq!(k, 3, "rows {rows}");
        for _ in 0..3 {
            assert_eq!(
                umc.step(&mut state, &input(200e-6), &mut out),
                Err(TickError::JacobianShape {
                    rows,
                    cols: 2,
                    task: 2,
                    dof: 2
                })
            );
            assert!(out.torque.iter().all(|t| t.is_finite()), "{:?}", out.torque);
        }
    }
}
