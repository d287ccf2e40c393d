//! The contact-stiffness scheduling stage (`StiffnessScheduling`) against a hand calculation:
//! the stiffness estimate from an exact spring, and the virtual damping on the encoder
//! difference.

use ucm_core::{
    ConstantInertia, JointSpace, StiffnessRegression, TickInput, TickOutput, Umc, UmcParams,
    UmcState,
};

const DT: f64 = 200e-6;
/// The spring the force reading comes from, N/m, and `K_en`.
const K_E: f64 = 50_000.0;
const K_EN: f64 = 5000.0;

fn umc(
    damping_velocity_bandwidth: Option<f64>,
    regression: StiffnessRegression,
) -> Umc<JointSpace, ConstantInertia> {
    let mut p = UmcParams::new(1, 1);
    p.torque_limit = vec![10.0];
    p.soft_start_speed = vec![f64::INFINITY];
    p.stiffness.enabled = true;
    p.stiffness.nominal = vec![K_EN];
    p.stiffness.damping_velocity_bandwidth = damping_velocity_bandwidth;
    p.stiffness.damping_scale = 3.0;
    p.stiffness.regression = regression;
    Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.25]), p).unwrap()
}

fn tick(
    c: &Umc<JointSpace, ConstantInertia>,
    st: &mut UmcState<JointSpace, ConstantInertia, ()>,
    out: &mut TickOutput,
    q: f64,
    qd: f64,
    f: f64,
) {
    let input = TickInput {
        q: &[q],
        qd: &[qd],
        // 1 m ahead: the axis saturates and presses with F⁺ = 5 N.
        x_ref: &[1.0],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[5.0],
        f_neg: &[-5.0],
        force: Some(&[f]),
        dt: DT,
    };
    c.step(st, &input, out).unwrap();
}

/// Presses an exact spring `F = 5 + K_e q` with a 20 Hz, 20 µm oscillation for 1 s (the
/// velocity input the exact difference of `q`, so `∫ẋ dt = q`), then holds still for 0.2 s.
/// Returns the last `q` and the output of the last tick.
fn press(
    c: &Umc<JointSpace, ConstantInertia>,
    st: &mut UmcState<JointSpace, ConstantInertia, ()>,
    out: &mut TickOutput,
) -> f64 {
    let w = 2.0 * std::f64::consts::PI * 20.0;
    let mut q_prev = 0.0;
    let mut q = 0.0;
    for k in 0..5000 {
        q = 20e-6 * (w * k as f64 * DT).sin();
        tick(c, st, out, q, (q - q_prev) / DT, 5.0 + K_E * q);
        q_prev = q;
    }
    for _ in 0..1000 {
        tick(c, st, out, q, 0.0, 5.0 + K_E * q);
    }
    q
}

#[test]
fn stiffness_estimate_and_virtual_damping_on_the_encoder_difference() {
    let (rho, d_en, scale) = (0.06, 17.0, 3.0);
    // The three regressions agree on an exact, noise-free spring: F̃ = K_e x̃ gives
    // ⟨F̃x̃⟩/⟨x̃²⟩ = ⟨F̃²⟩/⟨F̃x̃⟩ = √(⟨F̃²⟩/⟨x̃²⟩) = K_e (up to the start transient of the
    // high-pass of F).
    for reg in [
        StiffnessRegression::PositionOnForce,
        StiffnessRegression::Geometric,
    ] {
        let c = umc(None, reg);
        let mut st = c.new_state();
        let mut out = c.new_output();
        press(&c, &mut st, &mut out);
        let ratio = out.alpha[0] / (rho * d_en);
        assert!(
            (ratio - K_E / K_EN).abs() < 0.02 * K_E / K_EN,
            "{reg:?}: K̂_e/K_en = {ratio}"
        );
    }
    let mut sigma = [0.0; 2];
    for (run, delta) in [0.0, 1e-6].into_iter().enumerate() {
        let c = umc(Some(f64::INFINITY), StiffnessRegression::ForceOnPosition);
        let mut st = c.new_state();
        let mut out = c.new_output();
        let q = press(&c, &mut st, &mut out);
        assert!(out.mode[0].is_force());
        // K̂_e from α = ρ D_en K̂_e / K_en: the regression of the exact spring.
        let ratio = out.alpha[0] / (rho * d_en);
        assert!(
            (ratio - K_E / K_EN).abs() < 0.02 * K_E / K_EN,
            "K̂_e/K_en = {ratio}"
        );
        // One more tick, the same velocity input (0) and force, the encoder moved by δ.
        tick(&c, &mut st, &mut out, q + delta, 0.0, 5.0 + K_E * q);
        sigma[run] = out.sigma_x[0];
        if run == 1 {
            // Hand calculation: Δσ = ρ D_en s (K̂_e/K_en − 1) δ/Δt (the high-pass's state is
            // the same in both runs).
            let expected = rho * d_en * scale * (ratio - 1.0) * delta / DT;
            let got = sigma[1] - sigma[0];
            assert!(
                (got - expected).abs() < 1e-9 * expected.abs().max(1.0),
                "Δσ = {got}, hand {expected}"
            );
            // 3.06 · 9 · 5e-3 ≈ 0.138 (N·(1/D_en) units of σ).
            assert!((expected - 0.1377).abs() < 0.003, "{expected}");
        }
    }
    // With the velocity input instead (the default), the encoder step alone moves nothing but
    // the position terms: σ differs only by what the saturated η and ρF give, i.e. not at all.
    let mut sig = [0.0; 2];
    for (run, delta) in [0.0, 1e-6].into_iter().enumerate() {
        let c = umc(None, StiffnessRegression::ForceOnPosition);
        let mut st = c.new_state();
        let mut out = c.new_output();
        let q = press(&c, &mut st, &mut out);
        tick(&c, &mut st, &mut out, q + delta, 0.0, 5.0 + K_E * q);
        sig[run] = out.sigma_x[0];
    }
    assert!((sig[1] - sig[0]).abs() < 1e-12, "{sig:?}");
}
