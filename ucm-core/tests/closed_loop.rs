//! Per-equation and closed-loop tests of the controller on plants written here (see
//! `common/mod.rs`). No contact detection anywhere: the walls only produce forces.

mod common;

use common::*;
use ucm_core::{
    AxisMode, ConstantInertia, ConvergenceLaw, Discretization, ForceSource, JointSpace, TaskAlpha,
    TickError, TickInput, Umc, UmcParams,
};

const DT: f64 = 200e-6;

fn joint_umc(mass: &[f64], nominal_scale: f64, k: f64) -> Umc<JointSpace, ConstantInertia> {
    let n = mass.len();
    let mut p = UmcParams::new(n, n);
    p.k = vec![k; n];
    // These tests exercise the paper's algorithm from the initial error itself.
    p.soft_start_speed = vec![f64::INFINITY; n];
    let nominal: Vec<f64> = mass.iter().map(|m| m * nominal_scale).collect();
    Umc::new(
        JointSpace { dof: n },
        ConstantInertia::diagonal(&nominal),
        p,
    )
    .unwrap()
}

/// (3): with the exact nominal inertia and a plant that integrates a held torque exactly, the
/// DOB estimate of a disturbance step is the first-order response `d (1 − a^k)`, with
/// `a = exp(−g Δt)` for the exact discretisation (so `d (1 − e^{−g t})` at the sample
/// instants) and `a = 1 − g Δt` for forward Euler.
#[test]
fn dob_step_response_is_the_first_order_closed_form() {
    for disc in [Discretization::Exact, Discretization::ForwardEuler] {
        let mut p = UmcParams::new(1, 1);
        p.discretization = disc;
        let g = p.dob_bandwidth[0];
        let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
        let mut plant = PointMass::new(&[0.5], &[0.0]);
        let d = 1.5;
        let j0 = 100;
        let mut state = umc.new_state();
        let mut out = umc.new_output();
        let mut worst: f64 = 0.0;
        for j in 0..400 {
            let f = [0.0];
            let input = TickInput {
                q: &plant.q,
                qd: &plant.qd,
                x_ref: &[0.0],
                xd_ref: &[0.0],
                xdd_ref: &[0.0],
                f_pos: &[2.0],
                f_neg: &[-2.0],
                force: Some(&f),
                dt: DT,
            };
            umc.step(&mut state, &input, &mut out).unwrap();
            let k = j as i64 - j0 as i64;
            let expected = if k <= 0 {
                0.0
            } else {
                let a = match disc {
                    Discretization::Exact => (-g * DT).exp(),
                    Discretization::ForwardEuler => 1.0 - g * DT,
                };
                d * (1.0 - a.powi(k as i32))
            };
            if disc == Discretization::Exact && k > 0 {
                // The same number as the continuous response at t = k Δt.
                let cont = d * (1.0 - (-g * k as f64 * DT).exp());
                assert!((expected - cont).abs() < 1e-12);
            }
            worst = worst.max((out.t_dis_hat[0] - expected).abs());
            if j == j0 {
                plant.disturbance[0] = d;
            }
            plant.advance(&out.torque, DT);
        }
        assert!(worst < 1e-9, "{disc:?}: worst deviation {worst}");
    }
}

/// (27) and (15): the three branches, their boundaries, and σ (28).
#[test]
fn saturation_boundaries_of_eq27() {
    let mut p = UmcParams::new(1, 1);
    p.c = vec![32.0];
    p.rho = vec![0.0625];
    p.d_en = vec![16.0];
    p.soft_start_speed = vec![f64::INFINITY];
    let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[1.0]), p).unwrap();
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    // s = c (q − x_ref) with q̇ = ẋ_ref = 0; limits −ρF⁺ = −0.125 and −ρF⁻ = +0.1875.
    let cases = [
        (-0.125 + 1e-9, AxisMode::Position),
        (-0.125, AxisMode::ForcePositive),
        (-0.5, AxisMode::ForcePositive),
        (0.1875 - 1e-9, AxisMode::Position),
        (0.1875, AxisMode::ForceNegative),
        (3.0, AxisMode::ForceNegative),
        (0.0, AxisMode::Position),
    ];
    for (s, mode) in cases {
        state.reset();
        let x_ref = [-s / 32.0];
        let force = [0.4];
        let input = TickInput {
            q: &[0.0],
            qd: &[0.0],
            x_ref: &x_ref,
            xd_ref: &[0.0],
            xdd_ref: &[0.0],
            f_pos: &[2.0],
            f_neg: &[-3.0],
            force: Some(&force),
            dt: DT,
        };
        umc.step(&mut state, &input, &mut out).unwrap();
        assert_eq!(out.mode[0], mode, "s = {s}");
        let (eta, alpha) = match mode {
            AxisMode::Position => (s, 1.0),
            AxisMode::ForcePositive => (-0.125, 1.0),
            AxisMode::ForceNegative => (0.1875, 1.0),
        };
        assert!((out.s[0] - s).abs() < 1e-15);
        assert!((out.eta[0] - eta).abs() < 1e-15, "eta at s = {s}");
        let alpha = if mode.is_force() {
            0.0625 * 16.0
        } else {
            alpha
        };
        assert_eq!(out.alpha[0], alpha);
        assert!((out.sigma_x[0] - (eta + 0.0625 * 0.4)).abs() < 1e-15);
        assert_eq!(out.sigma_q[0], out.sigma_x[0]);
    }
}

/// Free motion: σ goes to zero at the rate K, then the error at the rate C.
#[test]
fn free_motion_converges_at_the_rates_of_c_and_k() {
    let k = 2000.0;
    let umc = joint_umc(&[0.5], 1.0, k);
    let e0 = 1e-3; // s = c e0 = 0.04, inside the ±0.12 band
    let mut plant = PointMass::new(&[0.5], &[e0]);
    let log = run_point_mass(
        &umc,
        &mut plant,
        1000,
        DT,
        |_| Reference::hold(&[0.0], 2.0),
        |_, _| {},
    );
    let sigma0 = log[0].sigma[0];
    // σ(t) ≈ σ0 e^{−K t}: after 1 ms (K t = 2) below 20 % of σ0; after 3 ms below 1 %.
    let at = |t: f64| log[(t / DT).round() as usize].clone();
    let r1 = at(1e-3).sigma[0] / sigma0;
    let r3 = at(3e-3).sigma[0] / sigma0;
    println!("sigma ratio after 1 ms {r1:.4}, after 3 ms {r3:.5}");
    assert!(r1.abs() < 0.2 && r3.abs() < 0.01);
    // Then ė = −C e: the log-slope of |e| between 20 and 150 ms is −C within 2 %.
    let (t1, t2) = (20e-3, 150e-3);
    let rate = ((at(t2).e[0].abs()).ln() - (at(t1).e[0].abs()).ln()) / (t2 - t1);
    println!("measured error rate {rate:.3} 1/s (C = 40)");
    assert!((rate + 40.0).abs() < 0.8, "rate {rate}");
}

fn wall_scenario(nominal_scale: f64, ref_pos: f64) -> (Vec<Sample>, f64) {
    let umc = joint_umc(&[0.5], nominal_scale, 5000.0);
    let mut plant = PointMass::new(&[0.5], &[0.0]);
    plant.walls.push(Wall::new(0, 0.01, 1.0));
    let f_ref = 2.0;
    // Reference ramps from 0 to ref_pos (behind the wall) in 0.4 s, then holds: it reaches the
    // wall at 0.075 m/s, so the impact force stays near v/ρ = 1.25 N.
    let log = run_point_mass(
        &umc,
        &mut plant,
        (0.8 / DT) as usize,
        DT,
        |t| {
            let r = ref_pos * (t / 0.4).min(1.0);
            let v = if t < 0.4 { ref_pos / 0.4 } else { 0.0 };
            let mut rf = Reference::hold(&[r], f_ref);
            rf.xd[0] = v;
            rf
        },
        |_, _| {},
    );
    (log, f_ref)
}

fn settled_force_error(log: &[Sample], f_ref: f64, from: f64) -> (f64, f64) {
    let tail: Vec<f64> = log
        .iter()
        .filter(|s| s.t >= from)
        .map(|s| s.force[0] - f_ref)
        .collect();
    let rms_rel = rms(tail.iter().copied()) / f_ref;
    let max_rel = tail.iter().fold(0.0f64, |a, e| a.max(e.abs())) / f_ref;
    (rms_rel, max_rel)
}

/// Pressing beyond the wall: the axis saturates and the force converges to F⁺_ref within 2 %.
#[test]
fn pressing_beyond_the_wall_regulates_the_force() {
    let (log, f_ref) = wall_scenario(1.0, 0.03);
    let first_contact = log.iter().find(|s| s.force[0] > 0.0).unwrap().t;
    let (rms_rel, max_rel) = settled_force_error(&log, f_ref, first_contact + 0.1);
    let peak = log.iter().fold(0.0f64, |a, s| a.max(s.force[0]));
    println!(
        "contact at {first_contact:.3} s; settled force error rms {:.4} %, max {:.4} %; peak {peak:.3} N",
        100.0 * rms_rel,
        100.0 * max_rel
    );
    assert!(max_rel < 0.02);
    assert!(peak < 1.25 * f_ref);
    assert!(log.last().unwrap().modes_force[0]);
}

/// Leaving contact: the reference comes back out of the wall and the axis returns to position
/// tracking, with no contact force and a small error.
#[test]
fn leaving_contact_returns_to_position_tracking() {
    let umc = joint_umc(&[0.5], 1.0, 5000.0);
    let mut plant = PointMass::new(&[0.5], &[0.0]);
    plant.walls.push(Wall::new(0, 0.01, 1.0));
    // Into the wall (0 → 0.03 in 0.2 s), hold, then back out to 0 over 0.3 s from t = 0.5 s.
    let reference = |t: f64| {
        let (r, v) = if t < 0.2 {
            (0.03 * t / 0.2, 0.15)
        } else if t < 0.5 {
            (0.03, 0.0)
        } else if t < 0.8 {
            (0.03 * (1.0 - (t - 0.5) / 0.3), -0.1)
        } else {
            (0.0, 0.0)
        };
        let mut rf = Reference::hold(&[r], 2.0);
        rf.xd[0] = v;
        rf
    };
    let log = run_point_mass(
        &umc,
        &mut plant,
        (1.2 / DT) as usize,
        DT,
        reference,
        |_, _| {},
    );
    let in_contact = log
        .iter()
        .filter(|s| s.t > 0.3 && s.t < 0.5)
        .all(|s| s.modes_force[0]);
    assert!(in_contact);
    let tail: Vec<&Sample> = log.iter().filter(|s| s.t > 1.0).collect();
    let max_e = tail.iter().fold(0.0f64, |a, s| a.max(s.e[0].abs()));
    let max_f = tail.iter().fold(0.0f64, |a, s| a.max(s.force[0].abs()));
    let max_v = log
        .iter()
        .filter(|s| s.t > 0.5)
        .fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    println!("after release: max |e| {max_e:.2e} m, max force {max_f}, max speed {max_v:.3} m/s");
    assert!(tail.iter().all(|s| !s.modes_force[0]));
    assert!(max_f == 0.0);
    assert!(max_e < 1e-5);
    assert!(max_v < 0.25 + 1e-3);
}

/// Starting 10 × beyond the saturation limit (|s0| = 10 ρF⁺): converges; torque and
/// overshoot bounded. Without anti-windup the same start runs away.
#[test]
fn converges_from_ten_times_beyond_saturation() {
    let e0 = -10.0 * 0.06 * 2.0 / 40.0; // −3 cm
    let run = |anti_windup: bool| {
        let mut p = UmcParams::new(1, 1);
        p.torque_limit = vec![50.0];
        p.soft_start_speed = vec![f64::INFINITY];
        if !anti_windup {
            p.anti_windup.saturated_speed_limit = vec![f64::INFINITY];
            p.anti_windup.observe_applied_acceleration = false;
        }
        let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
        let mut plant = PointMass::new(&[0.5], &[e0]);
        run_point_mass(
            &umc,
            &mut plant,
            (1.0 / DT) as usize,
            DT,
            |_| Reference::hold(&[0.0], 2.0),
            |_, _| {},
        )
    };
    let log = run(true);
    let overshoot = log.iter().fold(0.0f64, |a, s| a.max(s.e[0]));
    let max_tau = log.iter().fold(0.0f64, |a, s| a.max(s.torque[0].abs()));
    let max_v = log.iter().fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    let final_e = log.last().unwrap().e[0];
    println!(
        "anti-windup: overshoot {overshoot:.2e} m, max |T| {max_tau:.2} N, max speed {max_v:.3}, final e {final_e:.2e}"
    );
    assert!(final_e.abs() < 1e-6);
    assert!(overshoot < 1e-3);
    // Saturated, the speed is held below 0.25 m/s; in the unsaturated band |ė + Ce| < ρF⁺
    // the speed can reach v_max + 2ρF⁺ at most (0.49 m/s).
    assert!(max_v < 0.25 + 2.0 * 0.12);
    let at_limit = log.iter().filter(|s| s.torque[0].abs() >= 50.0).count() as f64 * DT;
    println!("time at the torque limit {:.1} ms", 1e3 * at_limit);
    assert!(max_tau <= 50.0 && at_limit < 0.02);
    let literal = run(false);
    let lit_v = literal.iter().fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    let lit_over = literal.iter().fold(0.0f64, |a, s| a.max(s.e[0]));
    println!("no anti-windup: overshoot {lit_over:.2e} m, max speed {lit_v:.3} m/s");
    assert!(
        lit_v > 4.0 * max_v,
        "the literal algorithm should run much faster"
    );
}

/// A 30 % error in the nominal inertia (either way): free motion and contact still converge.
#[test]
fn thirty_percent_inertia_error_still_converges() {
    for scale in [0.7, 1.3] {
        let (log, f_ref) = wall_scenario(scale, 0.03);
        let first_contact = log.iter().find(|s| s.force[0] > 0.0).unwrap().t;
        let (rms_rel, max_rel) = settled_force_error(&log, f_ref, first_contact + 0.1);
        println!(
            "A_n = {scale} A: force error rms {:.3} %, max {:.3} %",
            100.0 * rms_rel,
            100.0 * max_rel
        );
        assert!(max_rel < 0.02, "scale {scale}");
        let umc = joint_umc(&[0.5], scale, 5000.0);
        let mut plant = PointMass::new(&[0.5], &[1e-3]);
        let log = run_point_mass(
            &umc,
            &mut plant,
            2000,
            DT,
            |_| Reference::hold(&[0.0], 2.0),
            |_, _| {},
        );
        let e_end = log.last().unwrap().e[0];
        assert!(
            e_end.abs() < 1e-3 * (-40.0f64 * 0.35).exp() * 1.5,
            "free e_end {e_end}"
        );
    }
}

/// 2-DOF point mass: x tracks a sinusoid in free motion while y presses a wall with a
/// sinusoidal force reference, as in the paper's Exp-1.
#[test]
fn two_dof_tracks_position_on_one_axis_and_force_on_the_other() {
    let mut p = UmcParams::paper_table1();
    p.torque_limit = vec![50.0, 50.0];
    let mass = [0.4, 0.6];
    let umc = Umc::new(JointSpace { dof: 2 }, ConstantInertia::diagonal(&mass), p).unwrap();
    let mut plant = PointMass::new(&mass, &[0.0, 0.0]);
    plant.walls.push(Wall::new(1, 0.005, 1.0));
    let pi = std::f64::consts::PI;
    let fy = |t: f64| 2.0 * (1.0 + 0.3 * (2.0 * pi * t).sin());
    let reference = |t: f64| {
        let mut r = Reference::hold(&[0.03 * (pi * t).sin(), 0.02 * (t / 0.2).min(1.0)], 2.0);
        r.xd = vec![0.03 * pi * (pi * t).cos(), if t < 0.2 { 0.1 } else { 0.0 }];
        r.xdd = vec![-0.03 * pi * pi * (pi * t).sin(), 0.0];
        r.f_pos[1] = fy(t);
        r.f_neg[1] = -fy(t);
        r
    };
    let log = run_point_mass(
        &umc,
        &mut plant,
        (2.0 / DT) as usize,
        DT,
        reference,
        |_, _| {},
    );
    let x_rms = rms(log.iter().filter(|s| s.t > 0.5).map(|s| s.e[0]));
    let f_err: Vec<f64> = log
        .iter()
        .filter(|s| s.t > 0.5)
        .map(|s| s.force[1] - fy(s.t))
        .collect();
    let f_rel = rms(f_err) / rms(log.iter().filter(|s| s.t > 0.5).map(|s| fy(s.t)));
    println!(
        "x rms error {x_rms:.2e} m, y force rms error {:.3} %",
        100.0 * f_rel
    );
    assert!(x_rms < 1e-5);
    assert!(f_rel < 0.02);
    assert!(
        log.iter()
            .filter(|s| s.t > 0.5)
            .all(|s| s.modes_force[1] && !s.modes_force[0])
    );
}

/// Nominal inertia of the 2-link arm from its model, `A_n(q) = s · M(q)`.
struct ModelInertia {
    plant: TwoLinkPlant,
    scale: f64,
}

impl ucm_core::NominalInertia for ModelInertia {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn inertia(&self, _: &mut (), q: &[f64], a_n: &mut ucm_core::nalgebra::DMatrix<f64>) {
        let m = self.plant.mass_matrix(q);
        for r in 0..2 {
            for c in 0..2 {
                a_n[(r, c)] = self.scale * m[r][c];
            }
        }
    }
}

/// RMS path error after 0.5 s of the 2-link arm tracking a circle (radius 5 cm, 0.5 Hz).
fn two_link_circle(mode: TaskAlpha, nominal: impl ucm_core::NominalInertia) -> f64 {
    let arm = TwoLink { l1: 0.3, l2: 0.25 };
    let q0 = [0.4, 1.2];
    let x0 = arm.fk(&q0);
    let mut plant = two_link_plant(q0);
    let mut p = UmcParams::new(2, 2);
    p.task_alpha = mode;
    p.k = vec![3000.0; 2];
    let umc = Umc::new(arm, nominal, p).unwrap();
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let mut errs = Vec::new();
    let w = std::f64::consts::PI;
    for k in 0..(2.0 / DT) as usize {
        let t = k as f64 * DT;
        let x_ref = [
            x0[0] + 0.05 * (w * t).sin(),
            x0[1] + 0.05 * (1.0 - (w * t).cos()),
        ];
        let xd_ref = [0.05 * w * (w * t).cos(), 0.05 * w * (w * t).sin()];
        let xdd_ref = [-0.05 * w * w * (w * t).sin(), 0.05 * w * w * (w * t).cos()];
        let f = [0.0, 0.0];
        let input = TickInput {
            q: &plant.q,
            qd: &plant.qd,
            x_ref: &x_ref,
            xd_ref: &xd_ref,
            xdd_ref: &xdd_ref,
            f_pos: &[2.0, 2.0],
            f_neg: &[-2.0, -2.0],
            force: Some(&f),
            dt: DT,
        };
        if umc.step(&mut state, &input, &mut out).is_err() || plant.q.iter().any(|q| !q.is_finite())
        {
            return f64::INFINITY;
        }
        if t > 0.5 {
            errs.push((out.e[0].powi(2) + out.e[1].powi(2)).sqrt());
        }
        plant.advance(&out.torque, DT);
    }
    rms(errs)
}

fn two_link_plant(q0: [f64; 2]) -> TwoLinkPlant {
    TwoLinkPlant {
        arm: TwoLink { l1: 0.3, l2: 0.25 },
        m1: 1.0,
        m2: 0.6,
        jm: 0.02,
        q: q0.to_vec(),
        qd: vec![0.0; 2],
        walls: Vec::new(),
    }
}

/// α in task space: on a 2-link arm with configuration-dependent inertia and Coriolis forces,
/// both choices track a circle to a fraction of a micrometre. The paper-literal one runs (21)-(22)
/// on σ^q = Jᵀσ^x with α^q = Jᵀ diag(α^x) J, the true loop gain. (With α^q = I, as before
/// issue 12, it did not converge here with the same gains: the loop gain JᵀJ was absorbed by
/// the σ-observer alone.)
#[test]
fn paper_literal_alpha_q_tracks_like_consistent_on_a_two_link_arm() {
    let q0 = [0.4, 1.2];
    for scale in [1.0, 0.7] {
        let nominal = || ModelInertia {
            plant: two_link_plant(q0),
            scale,
        };
        let consistent = two_link_circle(TaskAlpha::Consistent, nominal());
        let literal = two_link_circle(TaskAlpha::PaperLiteral, nominal());
        println!(
            "A_n = {scale} M(q): path error rms consistent {consistent:.3e} m, literal {literal:.3e} m"
        );
        assert!(consistent < 1e-6);
        assert!(literal < 1e-6);
    }
}

/// The limit of a constant diagonal nominal inertia: diag(M(q0)) over-estimates the true
/// inertia by 1.87 × in one direction on this arm and the DOB/σ-observer loop limit-cycles
/// (millimetre error); scaled by 0.7 it stays below the true inertia and tracks.
#[test]
fn diagonal_nominal_inertia_must_not_exceed_the_true_one() {
    let p = two_link_plant([0.4, 1.2]);
    let m = p.mass_matrix(&[0.4, 1.2]);
    let over = two_link_circle(
        TaskAlpha::Consistent,
        ConstantInertia::diagonal(&[m[0][0], m[1][1]]),
    );
    let under = two_link_circle(
        TaskAlpha::Consistent,
        ConstantInertia::diagonal(&[0.7 * m[0][0], 0.7 * m[1][1]]),
    );
    println!("diag(M(q0)): {over:.3e} m; 0.7 diag(M(q0)): {under:.3e} m");
    assert!(over > 1e-4);
    assert!(under < 1e-6);
}

/// Redundant robot (n = 3, m = 2, constant J): the task converges and the posture task holds
/// the null-space motion.
#[test]
fn redundant_robot_holds_its_posture_in_the_null_space() {
    use ucm_core::nalgebra::DMatrix;
    use ucm_core::{Kinematics, KinematicsDims, KinematicsFault};
    struct Linear;
    impl Kinematics for Linear {
        type Scratch = ();
        fn new_scratch(&self) {}
        fn dims(&self) -> KinematicsDims {
            KinematicsDims::vector(3, 2)
        }
        fn forward(
            &self,
            _: &mut (),
            q: &[f64],
            x: &mut [f64],
            j: &mut DMatrix<f64>,
        ) -> Result<(), KinematicsFault> {
            let jm = [[1.0, 0.5, 0.2], [0.0, 1.0, 0.7]];
            for r in 0..2 {
                x[r] = (0..3).map(|c| jm[r][c] * q[c]).sum();
                for c in 0..3 {
                    j[(r, c)] = jm[r][c];
                }
            }
            Ok(())
        }
    }
    let mass = [0.5, 0.4, 0.3];
    let mut p = UmcParams::new(3, 2);
    p.null_space.posture = Some(vec![0.0, 0.0, 0.0]);
    let umc = Umc::new(Linear, ConstantInertia::diagonal(&mass), p).unwrap();
    let mut plant = PointMass::new(&mass, &[0.002, -0.001, 0.003]);
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    for _ in 0..(4.0 / DT) as usize {
        let f = [0.0, 0.0];
        let input = TickInput {
            q: &plant.q,
            qd: &plant.qd,
            x_ref: &[0.004, 0.002],
            xd_ref: &[0.0, 0.0],
            xdd_ref: &[0.0, 0.0],
            f_pos: &[2.0, 2.0],
            f_neg: &[-2.0, -2.0],
            force: Some(&f),
            dt: DT,
        };
        umc.step(&mut state, &input, &mut out).unwrap();
        plant.advance(&out.torque, DT);
    }
    // Task converged; the remaining freedom went to the configuration closest to the posture
    // in the A_n-weighted sense (q = A⁻¹Jᵀ(JA⁻¹Jᵀ)⁻¹ x_ref for posture 0).
    assert!(
        out.e.iter().all(|e| e.abs() < 1e-7),
        "task error {:?}",
        out.e
    );
    let a_inv = [1.0 / 0.5, 1.0 / 0.4, 1.0 / 0.3];
    let jm = [[1.0, 0.5, 0.2], [0.0, 1.0, 0.7]];
    let mut mm = [[0.0; 2]; 2];
    for r in 0..2 {
        for c in 0..2 {
            mm[r][c] = (0..3).map(|k| jm[r][k] * a_inv[k] * jm[c][k]).sum();
        }
    }
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    let w = [
        (mm[1][1] * 0.004 - mm[0][1] * 0.002) / det,
        (-mm[1][0] * 0.004 + mm[0][0] * 0.002) / det,
    ];
    for k in 0..3 {
        let q_star = a_inv[k] * (jm[0][k] * w[0] + jm[1][k] * w[1]);
        println!("q[{k}] = {:.6e}, expected {q_star:.6e}", plant.q[k]);
        assert!((plant.q[k] - q_star).abs() < 2e-5);
    }
}

/// Bad input: every field, NaN and ±∞: an error naming it, and a finite safe torque.
#[test]
fn non_finite_inputs_give_an_error_and_a_finite_safe_output() {
    let umc = joint_umc(&[0.5, 0.5], 1.0, 5000.0);
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let good = |umc: &Umc<JointSpace, ConstantInertia>,
                state: &mut ucm_core::UmcState<JointSpace, ConstantInertia, ()>,
                out: &mut ucm_core::TickOutput| {
        let input = TickInput {
            q: &[0.01, 0.0],
            qd: &[0.0, 0.1],
            x_ref: &[0.0, 0.0],
            xd_ref: &[0.0, 0.0],
            xdd_ref: &[0.0, 0.0],
            f_pos: &[2.0, 2.0],
            f_neg: &[-2.0, -2.0],
            force: Some(&[0.0, 0.0]),
            dt: DT,
        };
        umc.step(state, &input, out)
    };
    for _ in 0..10 {
        good(&umc, &mut state, &mut out).unwrap();
    }
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for field in 0..9 {
            let mut v: Vec<Vec<f64>> = vec![
                vec![0.01, 0.0],
                vec![0.0, 0.1],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
                vec![2.0, 2.0],
                vec![-2.0, -2.0],
                vec![0.0, 0.0],
                vec![DT],
            ];
            let idx = field % v[field].len();
            v[field][idx] = bad;
            let input = TickInput {
                q: &v[0],
                qd: &v[1],
                x_ref: &v[2],
                xd_ref: &v[3],
                xdd_ref: &v[4],
                f_pos: &v[5],
                f_neg: &v[6],
                force: Some(&v[7]),
                dt: v[8][0],
            };
            let r = umc.step(&mut state, &input, &mut out);
            assert!(r.is_err(), "field {field} value {bad}");
            assert!(out.torque.iter().all(|t| t.is_finite()));
            // The next good tick works again.
            good(&umc, &mut state, &mut out).unwrap();
        }
    }
    // Wrong lengths and wrong signs.
    let input = TickInput {
        q: &[0.0],
        qd: &[0.0, 0.0],
        x_ref: &[0.0, 0.0],
        xd_ref: &[0.0, 0.0],
        xdd_ref: &[0.0, 0.0],
        f_pos: &[2.0, 2.0],
        f_neg: &[-2.0, 2.0],
        force: Some(&[0.0, 0.0]),
        dt: DT,
    };
    assert!(matches!(
        umc.step(&mut state, &input, &mut out),
        Err(TickError::WrongLength { .. })
    ));
    let input = TickInput {
        q: &[0.0, 0.0],
        ..input
    };
    assert!(matches!(
        umc.step(&mut state, &input, &mut out),
        Err(TickError::ForceSign { index: 1, .. })
    ));
    let input = TickInput {
        f_neg: &[-2.0, -2.0],
        force: None,
        ..input
    };
    assert_eq!(
        umc.step(&mut state, &input, &mut out),
        Err(TickError::MissingForce)
    );
    let input = TickInput {
        force: Some(&[0.0, 0.0]),
        dt: 0.0,
        ..input
    };
    assert_eq!(
        umc.step(&mut state, &input, &mut out),
        Err(TickError::Period)
    );
    // Finite but absurd inputs overflow inside the tick: reported, torque still finite.
    let input = TickInput {
        dt: DT,
        q: &[1e300, -1e300],
        ..input
    };
    let r = umc.step(&mut state, &input, &mut out);
    assert!(out.torque.iter().all(|t| t.is_finite()), "{r:?}");
}

/// The reaction force observer in place of a sensor: force regulation without a force input.
/// The estimate lags the true force by the RFOB's low-pass; the force loop is stable only
/// when `K·g_σ` stays below about `g_r²` (here `1000 · 2500 < 2500²`). With the Table 1
/// values (`K = 5000`) and the same RFOB it bounces off the wall (second half of the test).
#[test]
fn reaction_force_observer_regulates_the_force() {
    let (err, peak) = rfob_wall(1000.0);
    println!(
        "RFOB, K = 1000: force rms error {:.3} %, peak {peak:.3} N",
        100.0 * err
    );
    assert!(err < 0.02);
    assert!(peak < 1.1 * 2.0);
    let (err, peak) = rfob_wall(5000.0);
    println!(
        "RFOB, K = 5000: force rms error {:.3} %, peak {peak:.3} N",
        100.0 * err
    );
    assert!(
        err > 0.2,
        "documented instability no longer occurs: update the docs"
    );
}

fn rfob_wall(k: f64) -> (f64, f64) {
    let mut p = UmcParams::new(1, 1);
    p.force_source = ForceSource::ReactionObserver { bandwidth: 2500.0 };
    // The rule K g_σ < g_r² was measured with the RFOB removing all of A_n q̈ (the exact
    // model here, so β < 1 buys nothing).
    p.rfob_inertia_fraction = 1.0;
    p.k = vec![k];
    let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
    let mut plant = PointMass::new(&[0.5], &[0.0]);
    plant.walls.push(Wall::new(0, 0.01, 1.0));
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let mut forces = Vec::new();
    for k in 0..(0.8 / DT) as usize {
        let t = k as f64 * DT;
        let r = 0.03 * (t / 0.4).min(1.0);
        let v = if t < 0.4 { 0.075 } else { 0.0 };
        let input = TickInput {
            q: &plant.q,
            qd: &plant.qd,
            x_ref: &[r],
            xd_ref: &[v],
            xdd_ref: &[0.0],
            f_pos: &[2.0],
            f_neg: &[-2.0],
            force: None,
            dt: DT,
        };
        if umc.step(&mut state, &input, &mut out).is_err() {
            // The unstable case can overflow: a fault is a failed regulation.
            return (f64::INFINITY, f64::INFINITY);
        }
        forces.push((t, plant.contact_force()[0], out.force[0]));
        plant.advance(&out.torque, DT);
    }
    let tail: Vec<_> = forces.iter().filter(|f| f.0 > 0.6).collect();
    let err = rms(tail.iter().map(|f| f.1 - 2.0)) / 2.0;
    let peak = forces.iter().fold(0.0f64, |a, f| a.max(f.1));
    (err, peak)
}

/// Finite-time (25) and sliding-mode (β = 0) laws converge in free motion and in contact.
#[test]
fn finite_time_and_sliding_mode_laws_converge() {
    for (law, k) in [
        (ConvergenceLaw::FiniteTime { beta: 0.5 }, 300.0),
        (ConvergenceLaw::SlidingMode, 2.0),
    ] {
        let mut p = UmcParams::new(1, 1);
        p.law = law;
        p.k = vec![k];
        let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
        let mut plant = PointMass::new(&[0.5], &[1e-3]);
        let log = run_point_mass(
            &umc,
            &mut plant,
            3000,
            DT,
            |_| Reference::hold(&[0.0], 2.0),
            |_, _| {},
        );
        let e_end = log.last().unwrap().e[0];
        let s_end = log.last().unwrap().sigma[0];
        println!("{law:?}: final e {e_end:.2e}, final sigma {s_end:.2e}");
        // Sliding mode in discrete time chatters in |σ| ≲ K Δt, i.e. |e| ≲ K Δt / C = 1e-5.
        assert!(e_end.abs() < 1.5e-5, "{law:?}");
    }
}

/// Anti-windup on a reference jump: the reference steps by 5 cm (40 × the saturation band);
/// the axis approaches at the saturated-axis speed limit, without overshoot or runaway.
#[test]
fn reference_jump_is_approached_at_bounded_speed() {
    let umc = joint_umc(&[0.5], 1.0, 5000.0);
    let mut plant = PointMass::new(&[0.5], &[0.0]);
    let log = run_point_mass(
        &umc,
        &mut plant,
        (1.0 / DT) as usize,
        DT,
        |t| Reference::hold(&[if t < 0.1 { 0.0 } else { 0.05 }], 2.0),
        |_, _| {},
    );
    let max_v = log.iter().fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    let overshoot = log.iter().fold(0.0f64, |a, s| a.max(s.e[0]));
    let final_e = log.last().unwrap().e[0];
    let t_arrive = log
        .iter()
        .find(|s| s.t > 0.1 && s.e[0].abs() < 1e-4)
        .unwrap()
        .t
        - 0.1;
    println!(
        "jump: max speed {max_v:.3} m/s, overshoot {overshoot:.2e} m, within 0.1 mm after {t_arrive:.3} s, final {final_e:.1e}"
    );
    assert!(max_v < 0.25 + 2.0 * 0.12);
    assert!(overshoot < 1e-4);
    assert!(final_e.abs() < 1e-6);
    // At most 0.25 m/s most of the way: 5 cm take at least 0.2 s.
    assert!(t_arrive > 0.15 && t_arrive < 0.5);
}

/// Loss of contact during force control: the wall vanishes while the axis presses 2 N with its
/// reference 2 cm behind the wall. The robot must not lunge: its speed stays bounded by the
/// saturated-axis limit until it reaches the reference, which it then holds.
#[test]
fn loss_of_contact_does_not_lunge() {
    let umc = joint_umc(&[0.5], 1.0, 5000.0);
    let mut plant = PointMass::new(&[0.5], &[0.0]);
    plant.walls.push(Wall::new(0, 0.01, 1.0));
    let log = run_point_mass(
        &umc,
        &mut plant,
        (1.2 / DT) as usize,
        DT,
        |t| {
            let mut r = Reference::hold(&[0.03 * (t / 0.4).min(1.0)], 2.0);
            r.xd[0] = if t < 0.4 { 0.075 } else { 0.0 };
            r
        },
        |plant, t| {
            if t >= 0.6 {
                plant.walls.clear();
            }
        },
    );
    let pressing = log
        .iter()
        .filter(|s| s.t > 0.5 && s.t < 0.6)
        .all(|s| (s.force[0] - 2.0).abs() < 0.04);
    assert!(pressing);
    let max_v = log
        .iter()
        .filter(|s| s.t >= 0.6)
        .fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    let overshoot = log.iter().fold(0.0f64, |a, s| a.max(s.e[0]));
    let final_e = log.last().unwrap().e[0];
    println!(
        "loss of contact: max speed {max_v:.3} m/s, overshoot {overshoot:.2e} m, final e {final_e:.1e}"
    );
    assert!(max_v < 0.25 + 2.0 * 0.12);
    assert!(overshoot < 1e-4);
    assert!(final_e.abs() < 1e-6);
}

/// Soft start: from 3 cm off, the internal reference joins the commanded one at 0.15 m/s, so
/// the approach happens in position mode (no saturated "force mode" without contact), at
/// bounded speed and without overshoot.
#[test]
fn soft_start_approaches_in_position_mode() {
    let mut p = UmcParams::new(1, 1);
    p.torque_limit = vec![50.0];
    let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
    let mut plant = PointMass::new(&[0.5], &[-0.03]);
    let log = run_point_mass(
        &umc,
        &mut plant,
        (0.6 / DT) as usize,
        DT,
        |_| Reference::hold(&[0.0], 2.0),
        |_, _| {},
    );
    let max_v = log.iter().fold(0.0f64, |a, s| a.max(s.xd[0].abs()));
    let overshoot = log.iter().fold(0.0f64, |a, s| a.max(s.e[0]));
    let arrive = log.iter().find(|s| s.e[0].abs() < 1e-5).unwrap().t;
    println!(
        "soft start: max speed {max_v:.3} m/s, overshoot {overshoot:.1e} m, within 10 µm after {arrive:.3} s"
    );
    assert!(log.iter().all(|s| !s.modes_force[0]));
    assert!(max_v < 0.15 * 1.05);
    assert!(overshoot < 1e-6);
    assert!(arrive > 0.2 && arrive < 0.45);
}

/// A constant inertia that is not positive definite is rejected at construction; a
/// configuration-dependent one is checked per tick (it may be invalid at q = 0, as a closed
/// chain can be), and a configuration where it is not positive definite is a tick error.
#[test]
fn inertia_is_checked_at_construction_or_per_tick() {
    use ucm_core::nalgebra::DMatrix;
    use ucm_core::{NominalInertia, ParamError};
    let bad = ConstantInertia::full(DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]));
    let r = Umc::new(JointSpace { dof: 2 }, bad, UmcParams::new(2, 2));
    assert!(matches!(r, Err(ParamError::InertiaNotPositiveDefinite)));
    /// Positive definite only for q₀ > 0.
    struct OnlyPositive;
    impl NominalInertia for OnlyPositive {
        type Scratch = ();
        fn new_scratch(&self) {}
        fn inertia(&self, _: &mut (), q: &[f64], a: &mut DMatrix<f64>) {
            a.fill(0.0);
            a[(0, 0)] = q[0];
        }
    }
    let umc = Umc::new(JointSpace { dof: 1 }, OnlyPositive, UmcParams::new(1, 1)).unwrap();
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let input = |q: &'static [f64]| TickInput {
        q,
        qd: &[0.0],
        x_ref: &[0.5],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[2.0],
        f_neg: &[-2.0],
        force: Some(&[0.0]),
        dt: DT,
    };
    assert!(umc.step(&mut state, &input(&[0.5]), &mut out).is_ok());
    assert_eq!(
        umc.step(&mut state, &input(&[-0.5]), &mut out),
        Err(TickError::Inertia)
    );
    assert!(out.torque[0].is_finite());
    assert!(umc.step(&mut state, &input(&[0.5]), &mut out).is_ok());
}

/// A state belongs to the controller that made it: one of other sizes is rejected with a typed
/// error and a zero (finite) torque, never a panic; the controller's own state still works.
#[test]
fn a_state_of_another_controller_is_rejected() {
    let one = joint_umc(&[0.5], 1.0, 5000.0);
    let two = joint_umc(&[0.5, 0.5], 1.0, 5000.0);
    let mut foreign = one.new_state();
    let mut own = two.new_state();
    let mut out = two.new_output();
    out.torque.fill(7.0);
    let input = TickInput {
        q: &[0.01, 0.0],
        qd: &[0.0, 0.0],
        x_ref: &[0.0, 0.0],
        xd_ref: &[0.0, 0.0],
        xdd_ref: &[0.0, 0.0],
        f_pos: &[2.0, 2.0],
        f_neg: &[-2.0, -2.0],
        force: Some(&[0.0, 0.0]),
        dt: DT,
    };
    assert_eq!(
        two.step(&mut foreign, &input, &mut out),
        Err(TickError::StateBuffers)
    );
    assert_eq!(out.torque, [0.0, 0.0]);
    assert!(two.step(&mut own, &input, &mut out).is_ok());
    assert!(out.torque.iter().all(|t| t.is_finite()));
    // And the other way round: the small controller rejects the large one's state.
    let mut out1 = one.new_output();
    let input1 = TickInput {
        q: &[0.01],
        qd: &[0.0],
        x_ref: &[0.0],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[2.0],
        f_neg: &[-2.0],
        force: Some(&[0.0]),
        dt: DT,
    };
    assert_eq!(
        one.step(&mut own, &input1, &mut out1),
        Err(TickError::StateBuffers)
    );
}

/// `UmcParams::rfob_exogenous_acceleration`: on a free point mass following a constant
/// reference acceleration, the RFOB with `β = 0.8` reads the `(1 − β) m a` the reference's
/// inertial force leaves (0.2 · 0.5 kg · 2 m/s² = 0.2 N) as contact force; with the exogenous
/// term it reads (close to) none, for the first-order and the second-order low-pass alike.
#[test]
fn rfob_exogenous_acceleration_removes_the_reference_inertial_force() {
    let run = |exogenous: bool, order: usize| {
        let mut p = UmcParams::new(1, 1);
        // Gains of the arm rule's kind (low K and observers): the feedthrough `ρ (1 − β) m K`
        // = 0.06 · 0.2 · 0.5 · 100 = 0.6 per unit stays below 1, and K g_σ < g_r²
        // (rfob_wall).
        p.force_source = ForceSource::ReactionObserver { bandwidth: 500.0 };
        p.k = vec![100.0];
        p.dob_bandwidth = vec![250.0];
        p.sigma_bandwidth = vec![250.0];
        p.rfob_exogenous_acceleration = exogenous;
        p.rfob_filter_order = order;
        let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[0.5]), p).unwrap();
        let mut plant = PointMass::new(&[0.5], &[0.0]);
        let mut state = umc.new_state();
        let mut out = umc.new_output();
        let a = 2.0;
        let (mut sum, mut cnt) = (0.0, 0);
        for k in 0..(0.3 / DT) as usize {
            let t = k as f64 * DT;
            let input = TickInput {
                q: &plant.q,
                qd: &plant.qd,
                x_ref: &[0.5 * a * t * t],
                xd_ref: &[a * t],
                xdd_ref: &[a],
                f_pos: &[2.0],
                f_neg: &[-2.0],
                force: None,
                dt: DT,
            };
            umc.step(&mut state, &input, &mut out).unwrap();
            assert_eq!(out.mode[0], AxisMode::Position, "t = {t}");
            if t > 0.15 {
                sum += out.force[0];
                cnt += 1;
            }
            plant.advance(&out.torque, DT);
        }
        sum / cnt as f64
    };
    for order in [1, 2] {
        let without = run(false, order);
        let with = run(true, order);
        println!("order {order}: mean F̂ {without:.4} N without, {with:.2e} N with");
        assert!((without - 0.2).abs() < 0.02, "order {order}: {without}");
        assert!(with.abs() < 0.005, "order {order}: {with}");
    }
}
