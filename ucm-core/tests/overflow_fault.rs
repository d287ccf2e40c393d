//! Issue 12, item 6: after a numerical-overflow fault the controller holds its disturbance
//! estimate, as after every other fault (it used to reset the observers and output 0 N·m).

use ucm_core::{ConstantInertia, JointSpace, TickError, TickInput, Umc, UmcParams};

#[test]
fn overflow_fault_holds_the_disturbance_estimate() {
    let umc = Umc::new(
        JointSpace { dof: 1 },
        ConstantInertia::diagonal(&[1.0]),
        UmcParams::new(1, 1),
    )
    .unwrap();
    let mut out = umc.new_output();
    let mut state = umc.new_state();
    // A unit mass under a constant 0.5 N load, held at its reference: T̂_dis → 0.5 N.
    let (mut q, mut qd, dt, load) = (0.0_f64, 0.0_f64, 200e-6, 0.5);
    for _ in 0..5000 {
        let input = TickInput {
            q: &[q],
            qd: &[qd],
            x_ref: &[0.0],
            xd_ref: &[0.0],
            xdd_ref: &[0.0],
            f_pos: &[2.0],
            f_neg: &[-2.0],
            force: Some(&[0.0]),
            dt,
        };
        umc.step(&mut state, &input, &mut out).unwrap();
        qd += dt * (out.torque[0] - load);
        q += dt * qd;
    }
    let held = out.t_dis_hat[0];
    assert!((held - load).abs() < 0.01, "T̂_dis = {held}");
    // A finite velocity whose difference quotient overflows: (q̇_k − q̇_{k−1})/Δt = ∞, and the
    // DOB estimate with it.
    let bad = TickInput {
        q: &[q],
        qd: &[1e306],
        x_ref: &[0.0],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[2.0],
        f_neg: &[-2.0],
        force: Some(&[0.0]),
        dt,
    };
    assert_eq!(
        umc.step(&mut state, &bad, &mut out),
        Err(TickError::Numerical)
    );
    // The safe torque holds the estimate (no model: T_safe = T̂_dis − A_n b q̇, clamped to
    // the torque limit, here none; q̇ = 1e306 makes the damping term dominate, so check the
    // estimate through the next tick instead) and is finite.
    assert!(out.torque[0].is_finite());
    let calm = TickInput {
        q: &[q],
        qd: &[qd],
        x_ref: &[0.0],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[2.0],
        f_neg: &[-2.0],
        force: Some(&[0.0]),
        dt,
    };
    umc.step(&mut state, &calm, &mut out).unwrap();
    assert!(
        (out.t_dis_hat[0] - held).abs() < 1e-6,
        "estimate {} after the overflow, was {held}",
        out.t_dis_hat[0]
    );
    // And the next good tick continues from it: no drift, the load stays compensated.
    for _ in 0..500 {
        let input = TickInput {
            q: &[q],
            qd: &[qd],
            x_ref: &[0.0],
            xd_ref: &[0.0],
            xdd_ref: &[0.0],
            f_pos: &[2.0],
            f_neg: &[-2.0],
            force: Some(&[0.0]),
            dt,
        };
        umc.step(&mut state, &input, &mut out).unwrap();
        assert!(out.torque.iter().all(|t| t.is_finite()));
        qd += dt * (out.torque[0] - load);
        q += dt * qd;
    }
    assert!(q.abs() < 1e-5, "drifted to q = {q} after the fault");
    assert!((out.t_dis_hat[0] - load).abs() < 0.01);
}
