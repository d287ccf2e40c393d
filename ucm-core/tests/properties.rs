//! Property tests: whatever the inputs (NaN, ±∞, huge, wrong signs), a tick never panics,
//! never outputs a non-finite torque, and respects the torque and torque-rate limits; building
//! a controller from arbitrary parameters never panics.

use proptest::prelude::*;
use ucm_core::nalgebra::DMatrix;
use ucm_core::{
    ConstantInertia, ForceSource, JointSpace, Kinematics, KinematicsDims, KinematicsFault,
    SafetyLimits, Supervisor, TickInput, Umc, UmcParams,
};

const DT: f64 = 200e-6;
const LIMIT: f64 = 3.0;
const RATE: f64 = 2000.0;

/// Mostly plausible values, often garbage.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -0.1..0.1f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => -1e300..1e300f64,
    ]
}

fn period() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => Just(DT),
        2 => 1e-5..1e-2f64,
        1 => value(),
    ]
}

#[derive(Debug, Clone)]
struct Tick {
    v: Vec<f64>,
    dt: f64,
    with_force: bool,
}

fn tick(len: usize) -> impl Strategy<Value = Tick> {
    (
        prop::collection::vec(value(), len),
        period(),
        prop::bool::weighted(0.9),
    )
        .prop_map(|(v, dt, with_force)| Tick { v, dt, with_force })
}

/// A 3-joint robot with a 2-D task whose Jacobian depends on q (and can be singular).
struct Planar3;

impl Kinematics for Planar3 {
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
        let l = [0.3, 0.25, 0.1];
        let mut a = 0.0;
        x[0] = 0.0;
        x[1] = 0.0;
        let mut angles = [0.0; 3];
        for i in 0..3 {
            a += q[i];
            angles[i] = a;
            x[0] += l[i] * a.cos();
            x[1] += l[i] * a.sin();
        }
        for c in 0..3 {
            j[(0, c)] = -(c..3).map(|i| l[i] * angles[i].sin()).sum::<f64>();
            j[(1, c)] = (c..3).map(|i| l[i] * angles[i].cos()).sum::<f64>();
        }
        Ok(())
    }
}

fn check_torque(prev: &[f64], torque: &[f64], dt: f64) -> Result<(), TestCaseError> {
    let step = if dt.is_finite() && dt > 0.0 {
        dt.max(DT)
    } else {
        DT
    };
    for (i, (&t, &p)) in torque.iter().zip(prev).enumerate() {
        prop_assert!(t.is_finite(), "torque[{i}] = {t}");
        prop_assert!(t.abs() <= LIMIT, "torque[{i}] = {t} beyond the limit");
        prop_assert!(
            (t - p).abs() <= RATE * step * (1.0 + 1e-12),
            "rate: {p} -> {t}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn joint_space_tick_is_total(ticks in prop::collection::vec(tick(15), 1..40)) {
        let mut p = UmcParams::paper_table1();
        p.torque_limit = vec![LIMIT; 2];
        p.torque_rate_limit = vec![RATE; 2];
        let umc = Umc::new(JointSpace { dof: 2 }, ConstantInertia::diagonal(&[0.3, 0.4]), p).unwrap();
        let mut state = umc.new_state();
        let mut out = umc.new_output();
        let mut prev = vec![0.0; 2];
        for t in &ticks {
            let v = &t.v;
            let input = TickInput {
                q: &v[0..2], qd: &v[2..4], x_ref: &v[4..6], xd_ref: &v[6..8], xdd_ref: &v[8..10],
                f_pos: &[v[10].abs() + 1.0, v[11]], f_neg: &[-2.0, v[12]],
                force: if t.with_force { Some(&v[13..15]) } else { None },
                dt: t.dt,
            };
            let _ = umc.step(&mut state, &input, &mut out);
            check_torque(&prev, &out.torque, t.dt)?;
            prev.copy_from_slice(&out.torque);
        }
    }

    #[test]
    fn redundant_rfob_tick_is_total(ticks in prop::collection::vec(tick(17), 1..40)) {
        let mut p = UmcParams::new(3, 2);
        p.force_source = ForceSource::ReactionObserver { bandwidth: 2500.0 };
        p.torque_limit = vec![LIMIT; 3];
        p.torque_rate_limit = vec![RATE; 3];
        let umc = Umc::new(Planar3, ConstantInertia::diagonal(&[0.3, 0.2, 0.05]), p).unwrap();
        let sup = Supervisor::new(umc, SafetyLimits { contact_force_fault: 50.0, ..SafetyLimits::default() }).unwrap();
        let mut state = sup.new_state();
        let mut out = sup.controller().new_output();
        let mut prev = vec![0.0; 3];
        for (k, t) in ticks.iter().enumerate() {
            let v = &t.v;
            let input = TickInput {
                q: &v[0..3], qd: &v[3..6], x_ref: &v[6..8], xd_ref: &v[8..10], xdd_ref: &v[10..12],
                f_pos: &v[12..14], f_neg: &v[14..16],
                force: if t.with_force { None } else { Some(&v[16..17]) },
                dt: t.dt,
            };
            let _ = sup.step(&mut state, &input, &mut out);
            check_torque(&prev, &out.torque, t.dt)?;
            prev.copy_from_slice(&out.torque);
            if k % 7 == 6 {
                state.resume();
            }
        }
    }

    #[test]
    fn building_from_arbitrary_parameters_never_panics(
        c in value(), k in value(), rho in value(), d in value(), g in value(), dt in value(),
        lim in value(), len in 0usize..4, inertia in value(),
    ) {
        let mut p = UmcParams::new(2, 2);
        p.c[0] = c; p.k[1] = k; p.rho[0] = rho; p.d_en[1] = d; p.dob_bandwidth[0] = g;
        p.dt = dt.abs(); p.torque_limit[1] = lim;
        p.sigma_bandwidth = vec![2500.0; len];
        let r = Umc::new(JointSpace { dof: 2 }, ConstantInertia::diagonal(&[inertia, 1.0]), p);
        if let Ok(umc) = r {
            // Whatever was accepted is usable.
            prop_assert!(umc.params().validate(umc.dims()).is_ok());
        }
    }
}
