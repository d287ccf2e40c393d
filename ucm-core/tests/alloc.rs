//! The tick allocates nothing: a counting global allocator over 10 000 steps, for a 2-DOF and
//! a 7-DOF (redundant, 6-D task, full inertia, reaction force observer, torque model)
//! configuration, including ticks that fail on bad input. The counter
//! ([`ucm_testkit::CountingAlloc`]) counts only on the thread that measures, so other threads
//! of the test process cannot land in the window.

use ucm_core::nalgebra::DMatrix;
use ucm_core::{
    ConstantInertia, ForceSource, JointSpace, Kinematics, KinematicsDims, KinematicsFault,
    NominalInertia, TickInput, TorqueModel, Umc, UmcParams,
};

#[global_allocator]
static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

/// A 7-joint robot with a configuration-dependent 6 × 7 Jacobian.
struct Seven;

impl Kinematics for Seven {
    type Scratch = ();
    fn dims(&self) -> KinematicsDims {
        KinematicsDims::vector(7, 6)
    }
    fn new_scratch(&self) {}
    fn forward(
        &self,
        _: &mut (),
        q: &[f64],
        x: &mut [f64],
        j: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        for r in 0..6 {
            x[r] = 0.0;
            for c in 0..7 {
                let a = 0.3 + 0.1 * ((r * 7 + c) as f64).sin() + if r == c { 1.0 } else { 0.0 };
                j[(r, c)] = a * (1.0 + 0.1 * q[c].cos());
                x[r] += a * q[c];
            }
        }
        Ok(())
    }
}

/// Configuration-dependent inertia.
struct Varying;

impl NominalInertia for Varying {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn inertia(&self, _: &mut (), q: &[f64], a: &mut DMatrix<f64>) {
        for r in 0..7 {
            for c in 0..7 {
                a[(r, c)] = if r == c {
                    1.0 + 0.2 * q[r].cos()
                } else {
                    0.05 * (q[r] - q[c]).cos()
                };
            }
        }
    }
}

struct Gravity;

impl TorqueModel for Gravity {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn model_torque(&self, _: &mut (), q: &[f64], qd: &[f64], out: &mut [f64]) -> bool {
        for i in 0..out.len() {
            out[i] = 2.0 * q[i].sin() + 0.1 * qd[i];
        }
        true
    }
}

fn count<F: FnMut(usize)>(steps: usize, mut f: F) -> usize {
    let ((), counted) = ucm_testkit::measure(|| {
        for k in 0..steps {
            f(k);
        }
    });
    counted.calls
}

#[test]
fn ticks_allocate_nothing() {
    // 2-DOF, measured force, Table 1 gains.
    let mut p = UmcParams::paper_table1();
    p.torque_limit = vec![1.0, 1.0];
    let umc = Umc::new(
        JointSpace { dof: 2 },
        ConstantInertia::diagonal(&[0.3, 0.4]),
        p,
    )
    .unwrap();
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let (mut q, mut qd) = ([0.0f64; 2], [0.0f64; 2]);
    let n2 = count(10_000, |k| {
        let t = k as f64 * 200e-6;
        let x_ref = [0.03 * t.sin(), 0.02];
        let force = [
            0.0,
            if q[1] > 0.01 {
                5000.0 * (q[1] - 0.01)
            } else {
                0.0
            },
        ];
        let input = TickInput {
            q: &q,
            qd: &qd,
            x_ref: &x_ref,
            xd_ref: &[0.03 * t.cos(), 0.0],
            xdd_ref: &[-0.03 * t.sin(), 0.0],
            f_pos: &[2.0, 2.0],
            f_neg: &[-2.0, -2.0],
            force: Some(&force),
            dt: 200e-6,
        };
        let _ = umc.step(&mut state, &input, &mut out);
        if k % 1000 == 999 {
            // A failing tick must not allocate either.
            let bad = TickInput {
                dt: f64::NAN,
                ..input
            };
            assert!(umc.step(&mut state, &bad, &mut out).is_err());
        }
        for i in 0..2 {
            qd[i] += 200e-6 * (out.torque[i] - force[i]) / 0.35;
            q[i] += 200e-6 * qd[i];
        }
    });
    assert_eq!(n2, 0, "2-DOF tick allocated {n2} times");

    // 7-DOF, 6-D task, redundant, A_n(q), RFOB with a torque model.
    let mut p = UmcParams::new(7, 6);
    p.force_source = ForceSource::ReactionObserver { bandwidth: 2500.0 };
    p.torque_limit = vec![50.0; 7];
    let umc = Umc::with_model(Seven, Varying, Gravity, p).unwrap();
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let mut q = [0.1f64; 7];
    let mut qd = [0.0f64; 7];
    let n7 = count(10_000, |k| {
        let t = k as f64 * 200e-6;
        let x_ref = [0.1 * t.sin(), 0.2, 0.1, 0.0, 0.05, 0.0];
        let input = TickInput {
            q: &q,
            qd: &qd,
            x_ref: &x_ref,
            xd_ref: &[0.1 * t.cos(), 0.0, 0.0, 0.0, 0.0, 0.0],
            xdd_ref: &[0.0; 6],
            f_pos: &[2.0; 6],
            f_neg: &[-2.0; 6],
            force: None,
            dt: 200e-6,
        };
        let _ = umc.step(&mut state, &input, &mut out);
        for i in 0..7 {
            qd[i] += 200e-6 * (out.torque[i] - 2.0 * q[i].sin()) / 1.0;
            q[i] += 200e-6 * qd[i];
        }
    });
    assert_eq!(n7, 0, "7-DOF tick allocated {n7} times");
    assert!(out.torque.iter().all(|t| t.is_finite()));
    // The counter itself works on this thread.
    assert!(ucm_testkit::is_installed());
}
