//! The supervisor: watchdog, caps, latched faults, safe output, resume.

use ucm_core::{
    ConstantInertia, Fault, JointSpace, SafetyLimits, Supervisor, TickInput, TorqueModel, Umc,
    UmcParams,
};

const DT: f64 = 200e-6;

/// Gravity on a 1-DOF pendulum of 1 kg at 0.5 m: g(q) = 4.905 cos q.
struct Pendulum;

impl TorqueModel for Pendulum {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn model_torque(&self, _: &mut (), q: &[f64], _qd: &[f64], out: &mut [f64]) -> bool {
        out[0] = 9.81 * 0.5 * q[0].cos();
        true
    }
}

fn supervisor(limits: SafetyLimits) -> Supervisor<JointSpace, ConstantInertia, Pendulum> {
    let mut p = UmcParams::new(1, 1);
    p.torque_limit = vec![10.0];
    p.soft_start_speed = vec![f64::INFINITY];
    let umc = Umc::with_model(
        JointSpace { dof: 1 },
        ConstantInertia::diagonal(&[0.25]),
        Pendulum,
        p,
    )
    .unwrap();
    Supervisor::new(umc, limits).unwrap()
}

fn input<'a>(q: &'a [f64], qd: &'a [f64], f: &'a [f64], dt: f64) -> TickInput<'a> {
    TickInput {
        q,
        qd,
        x_ref: &[0.0],
        xd_ref: &[0.0],
        xdd_ref: &[0.0],
        f_pos: &[5.0],
        f_neg: &[-5.0],
        force: Some(f),
        dt,
    }
}

#[test]
fn watchdog_latches_on_repeated_and_stale_periods() {
    for dt in [0.0, -DT, 10.0 * DT, f64::NAN, 0.1 * DT] {
        let sup = supervisor(SafetyLimits::default());
        let mut st = sup.new_state();
        let mut out = sup.controller().new_output();
        for _ in 0..10 {
            sup.step(&mut st, &input(&[0.3], &[0.0], &[0.0], DT), &mut out)
                .unwrap();
        }
        let r = sup.step(&mut st, &input(&[0.3], &[0.0], &[0.0], dt), &mut out);
        assert!(matches!(r, Err(Fault::Period { .. })), "dt = {dt}: {r:?}");
        // Latched: good ticks still get the safe output until resume().
        let r = sup.step(&mut st, &input(&[0.3], &[0.2], &[0.0], DT), &mut out);
        assert!(r.is_err());
        // Safe output: gravity compensation minus damping, A_n b q̇ = 0.25 · 20 · 0.2 = 1.
        let expected = 4.905 * 0.3f64.cos() - 1.0;
        assert!(
            (out.torque[0] - expected).abs() < 1e-12,
            "{}",
            out.torque[0]
        );
        assert!(matches!(st.resume(), Some(Fault::Period { .. })));
        sup.step(&mut st, &input(&[0.3], &[0.0], &[0.0], DT), &mut out)
            .unwrap();
    }
    // ±20 % jitter and a dropped tick (2 × the period) are accepted.
    let sup = supervisor(SafetyLimits::default());
    let mut st = sup.new_state();
    let mut out = sup.controller().new_output();
    for dt in [0.8 * DT, 1.2 * DT, 2.0 * DT] {
        sup.step(&mut st, &input(&[0.3], &[0.0], &[0.0], dt), &mut out)
            .unwrap();
    }
}

#[test]
fn force_references_are_capped_and_excess_force_faults() {
    let sup = supervisor(SafetyLimits {
        force_reference_cap: 2.0,
        contact_force_fault: 8.0,
        ..SafetyLimits::default()
    });
    let mut st = sup.new_state();
    let mut out = sup.controller().new_output();
    // Reference 1 m ahead: saturated at −ρ·min(F⁺, cap) = −0.06 · 2.
    let inp = TickInput {
        x_ref: &[1.0],
        ..input(&[0.0], &[0.0], &[0.0], DT)
    };
    sup.step(&mut st, &inp, &mut out).unwrap();
    assert!((out.eta[0] + 0.12).abs() < 1e-15);
    let r = sup.step(&mut st, &input(&[0.0], &[0.0], &[9.0], DT), &mut out);
    assert_eq!(
        r,
        Err(Fault::ContactForce {
            axis: 0,
            force: 9.0
        })
    );
}

#[test]
fn free_motion_speed_faults() {
    // A wide force band (±50 N) keeps the axis in position mode at these speeds.
    let wide = |qd: &'static [f64]| TickInput {
        f_pos: &[50.0],
        f_neg: &[-50.0],
        ..input(&[0.0], qd, &[0.0], DT)
    };
    let sup = supervisor(SafetyLimits {
        free_speed_fault: 0.5,
        ..SafetyLimits::default()
    });
    let mut st = sup.new_state();
    let mut out = sup.controller().new_output();
    assert!(sup.step(&mut st, &wide(&[0.4]), &mut out).is_ok());
    let r = sup.step(&mut st, &wide(&[-0.6]), &mut out);
    assert_eq!(
        r,
        Err(Fault::Speed {
            axis: 0,
            speed: -0.6
        })
    );
    // In force mode the speed check does not apply (the axis is pushing).
    let sup = supervisor(SafetyLimits {
        free_speed_fault: 0.5,
        ..SafetyLimits::default()
    });
    let mut st = sup.new_state();
    let r = sup.step(&mut st, &input(&[0.0], &[-0.6], &[0.0], DT), &mut out);
    assert!(r.is_ok() && out.mode[0].is_force());
}

#[test]
fn bad_input_latches_and_the_safe_torque_is_finite() {
    let sup = supervisor(SafetyLimits::default());
    let mut st = sup.new_state();
    let mut out = sup.controller().new_output();
    let r = sup.step(&mut st, &input(&[f64::NAN], &[0.0], &[0.0], DT), &mut out);
    assert!(matches!(r, Err(Fault::Tick(_))));
    assert!(out.torque[0].is_finite() && out.torque[0].abs() <= 10.0);
}

#[test]
fn contact_force_fault_waits_for_its_time() {
    // 3 ticks above the cap latch; 2 ticks above, then one below, do not.
    let sup = supervisor(SafetyLimits {
        contact_force_fault: 8.0,
        contact_force_fault_time: 3.0 * DT - 1e-12,
        ..SafetyLimits::default()
    });
    let mut st = sup.new_state();
    let mut out = sup.controller().new_output();
    for f in [9.0, 9.0, 1.0, 9.0, 9.0] {
        sup.step(&mut st, &input(&[0.0], &[0.0], &[f], DT), &mut out)
            .unwrap();
    }
    let r = sup.step(&mut st, &input(&[0.0], &[0.0], &[9.5], DT), &mut out);
    assert_eq!(
        r,
        Err(Fault::ContactForce {
            axis: 0,
            force: 9.5
        })
    );
    // A negative or infinite time is refused.
    for t in [-1.0, f64::INFINITY, f64::NAN] {
        let umc = sup.controller();
        let limits = SafetyLimits {
            contact_force_fault_time: t,
            ..SafetyLimits::default()
        };
        let p = umc.params().clone();
        let u = Umc::with_model(
            JointSpace { dof: 1 },
            ConstantInertia::diagonal(&[0.25]),
            Pendulum,
            p,
        )
        .unwrap();
        assert!(Supervisor::new(u, limits).is_err(), "{t}");
    }
}
