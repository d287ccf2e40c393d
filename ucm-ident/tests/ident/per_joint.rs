//! Per-joint model on a simulated 2-joint system with known parameters.

use ucm_core::{NominalInertia, TorqueModel};
use ucm_ident::rng::SplitMix64;
use ucm_ident::{
    ExcitationLog, ExcitationOptions, IdentOptions, IdentifiedModel, JointRange, ModelKind,
    RegressorModel, design_excitation, identify_from_csv,
};

use crate::common::{quantize, tmp_path};

/// True parameters: inertia kg·m², viscous N·m·s/rad, Coulomb N·m, offset N·m.
const J: [f64; 2] = [0.05, 0.02];
const B: [f64; 2] = [0.30, 0.10];
const C: [f64; 2] = [0.50, 0.20];
const O: [f64; 2] = [0.10, -0.05];

/// Simulates the plant `J q̈ + B q̇ + C sgn(q̇) + o = τ` under PD + feed-forward tracking of
/// an excitation: control and log at 1 kHz, plant integrated at 20 kHz (semi-implicit Euler,
/// torque held). The log has encoder-quantised positions and torques with Gaussian noise of
/// 1 % of each joint's torque range.
pub fn simulate(seed: u64, periods: usize) -> ExcitationLog {
    simulate_with_velocity(seed, periods, false)
}

/// [`simulate`], optionally logging the (exact) joint velocity in `qd<i>` columns.
pub fn simulate_with_velocity(seed: u64, periods: usize, with_qd: bool) -> ExcitationLog {
    let ranges = [JointRange {
        lower: -1.0,
        upper: 1.0,
        max_velocity: 2.0,
        max_acceleration: 10.0,
    }; 2];
    let mut model = RegressorModel::PerJoint {
        n: 2,
        coulomb_threshold: 1e-3,
    };
    let opts = ExcitationOptions {
        seed,
        ..ExcitationOptions::default()
    };
    let exc = design_excitation(&ranges, &opts, &mut model).unwrap();
    eprintln!(
        "per-joint excitation: condition number {:.2}",
        exc.condition_number
    );
    let traj = exc.trajectory;
    let (fs, sub) = (1000.0, 20);
    let dt = 1.0 / fs;
    let h = dt / sub as f64;
    let steps = (periods as f64 * traj.period() * fs) as usize;
    let (mut qr, mut vr, mut ar) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    traj.eval(0.0, &mut qr, &mut vr, &mut ar);
    let (mut q, mut v) = (qr, [0.0; 2]);
    let mut log = ExcitationLog {
        t: vec![],
        q: vec![vec![]; 2],
        qd: None,
        tau: vec![vec![]; 2],
    };
    let mut taus = vec![vec![]; 2];
    for k in 0..steps {
        let t = k as f64 * dt;
        traj.eval(t, &mut qr, &mut vr, &mut ar);
        let mut tau = [0.0; 2];
        for i in 0..2 {
            let wn = 30.0;
            tau[i] = J[i] * (ar[i] + wn * wn * (qr[i] - q[i]) + 2.0 * wn * (vr[i] - v[i]));
        }
        log.t.push(t);
        for i in 0..2 {
            if with_qd {
                log.qd.get_or_insert_with(|| vec![vec![]; 2])[i].push(v[i]);
            }
            log.q[i].push(quantize(q[i]));
            taus[i].push(tau[i]);
        }
        for _ in 0..sub {
            for i in 0..2 {
                let fr = B[i] * v[i] + C[i] * v[i].signum() * (v[i] != 0.0) as u8 as f64 + O[i];
                let a = (tau[i] - fr) / J[i];
                v[i] += a * h;
                q[i] += v[i] * h;
            }
        }
    }
    let mut rng = SplitMix64::new(seed ^ 0xabc);
    for i in 0..2 {
        let (lo, hi) = taus[i]
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let sigma = 0.01 * (hi - lo);
        log.tau[i] = taus[i].iter().map(|&x| x + sigma * rng.normal()).collect();
    }
    log
}

#[test]
fn per_joint_model_recovers_known_parameters() {
    let log = simulate(3, 3);
    let path = tmp_path("per_joint.csv");
    log.write_csv(&path).unwrap();
    let model = identify_from_csv(&path, None, &IdentOptions::default()).unwrap();
    let ModelKind::PerJoint { joints, .. } = &model.kind else {
        panic!("per-joint model expected")
    };
    for (i, j) in joints.iter().enumerate() {
        let rel = |est: f64, truth: f64| (est - truth).abs() / truth.abs();
        eprintln!(
            "joint {i}: J {:.5} ± {:.1e} (true {}, err {:.2} %), B {:.4} ± {:.1e} (true {}, err {:.2} %), \
             C {:.4} ± {:.1e} (true {}, err {:.2} %), o {:.4} (true {}); cond {:.2}",
            j.inertia.value,
            j.inertia.std,
            J[i],
            100.0 * rel(j.inertia.value, J[i]),
            j.viscous.value,
            j.viscous.std,
            B[i],
            100.0 * rel(j.viscous.value, B[i]),
            j.coulomb.value,
            j.coulomb.std,
            C[i],
            100.0 * rel(j.coulomb.value, C[i]),
            j.offset.value,
            O[i],
            model.fit.joint_condition_numbers[i],
        );
        assert!(rel(j.inertia.value, J[i]) < 0.05, "inertia of joint {i}");
        assert!(
            rel(j.viscous.value, B[i]) < 0.10,
            "viscous friction of joint {i}"
        );
        assert!(
            rel(j.coulomb.value, C[i]) < 0.10,
            "Coulomb friction of joint {i}"
        );
    }
    // Save, load, and use as the controller's nominal model and the observer's friction model.
    let json = tmp_path("per_joint.json");
    model.save(&json).unwrap();
    let loaded = IdentifiedModel::load(&json).unwrap();
    let ModelKind::PerJoint { joints: lj, .. } = &loaded.kind else {
        panic!()
    };
    for (a, b) in lj.iter().zip(joints) {
        assert!((a.inertia.value - b.inertia.value).abs() <= 1e-12 * b.inertia.value.abs());
        assert!((a.coulomb.value - b.coulomb.value).abs() <= 1e-12 * b.coulomb.value.abs());
    }
    let dynamics = loaded.dynamics().unwrap();
    assert!(dynamics.is_constant());
    let mut a = nalgebra::DMatrix::zeros(2, 2);
    dynamics.inertia(
        &mut NominalInertia::new_scratch(&dynamics),
        &[0.0, 0.0],
        &mut a,
    );
    assert_eq!(a[(0, 0)], joints[0].inertia.value);
    assert_eq!(a[(0, 1)], 0.0);
    let mut out = [0.0; 2];
    assert!(dynamics.model_torque(
        &mut TorqueModel::new_scratch(&dynamics),
        &[0.0; 2],
        &[1.0, -1.0],
        &mut out
    ));
    let expect0 = joints[0].viscous.value + joints[0].coulomb.value + joints[0].offset.value;
    assert!((out[0] - expect0).abs() < 1e-12);
    // ucm-core accepts it as its nominal inertia.
    let _ = ucm_core::ConstantInertia::diagonal(&[a[(0, 0)], a[(1, 1)]]);
}

#[test]
fn identified_model_builds_a_controller() {
    let log = simulate(5, 2);
    let samples = ucm_ident::prepare(&log, &IdentOptions::default()).unwrap();
    let model = ucm_ident::identify_per_joint(&samples, None, &IdentOptions::default()).unwrap();
    let dynamics = model.dynamics().unwrap();
    let umc = ucm_core::Umc::with_model(
        ucm_core::JointSpace { dof: 2 },
        dynamics.clone(),
        dynamics,
        ucm_core::UmcParams::new(2, 2),
    );
    assert!(umc.is_ok(), "{:?}", umc.err());
}

#[test]
fn per_joint_model_from_logged_velocities() {
    let log = simulate_with_velocity(4, 3, true);
    let text = log.to_csv_string();
    assert!(text.starts_with("t,q0,q1,qd0,qd1,tau0,tau1\n"));
    let log = ExcitationLog::from_csv_str(&text).unwrap();
    let model = ucm_ident::identify_log(&log, None, &IdentOptions::default()).unwrap();
    let ModelKind::PerJoint { joints, .. } = &model.kind else {
        panic!()
    };
    for (i, j) in joints.iter().enumerate() {
        let rel = |est: f64, truth: f64| (est - truth).abs() / truth.abs();
        eprintln!(
            "with logged q̇, joint {i}: J err {:.2} %, B err {:.2} %, C err {:.2} %",
            100.0 * rel(j.inertia.value, J[i]),
            100.0 * rel(j.viscous.value, B[i]),
            100.0 * rel(j.coulomb.value, C[i])
        );
        assert!(rel(j.inertia.value, J[i]) < 0.05);
        assert!(rel(j.viscous.value, B[i]) < 0.10);
        assert!(rel(j.coulomb.value, C[i]) < 0.10);
    }
}
