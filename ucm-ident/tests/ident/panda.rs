//! Panda: base parameters from simulated excitation data, validated on another trajectory.

use std::time::Instant;

use nalgebra::DMatrix;
use ucm_core::NominalInertia;
use ucm_ident::rng::SplitMix64;
use ucm_ident::{
    ChainSetup, ExcitationLog, ExcitationOptions, IdentOptions, IdentifiedModel, ModelKind,
    RegressorModel, UrdfChainSpec, design_excitation, identify_from_csv,
};
use ucm_kinematics::{ChainDynamics, DynamicsData, SerialChain, UrdfModel};

use crate::common::{models_dir, quantize, rms, tmp_path};

/// Friction added to the URDF torques as the "true" robot: viscous N·m·s/rad, Coulomb N·m.
/// Length of the identification log, in excitation periods (10 s each).
const PERIODS: f64 = 4.0;

const FV: [f64; 7] = [0.20, 0.20, 0.15, 0.15, 0.05, 0.05, 0.05];
const FC: [f64; 7] = [0.60, 0.50, 0.50, 0.40, 0.20, 0.20, 0.15];

fn truth(
    (dynamics, data): (&ChainDynamics, &mut DynamicsData),
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    dynamics.inverse_dynamics(data, q, qd, qdd, tau);
    for i in 0..7 {
        tau[i] += FV[i] * qd[i] + FC[i] * qd[i].signum() * (qd[i] != 0.0) as u8 as f64;
    }
}

#[test]
fn panda_base_parameters_predict_validation_torques_within_5_percent() {
    let t0 = Instant::now();
    let urdf = models_dir().join("panda.urdf");
    let model = UrdfModel::from_file(&urdf).unwrap();
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    // The "true" friction here is sgn(q̇) down to zero velocity, and the excitation starts
    // (and ends each period) at rest with q̈ = 0, so q̇ stays tiny for tens of ms: a Coulomb
    // dead band of 1e-4 rad/s instead of the default 1e-3 (chosen for real stiction) matches
    // that truth (with 1e-3 the validation error of joint 7 is about 6.5 %).
    let options = IdentOptions {
        decimate: 2,
        coulomb_threshold: 1e-4,
        ..IdentOptions::default()
    };
    let setup = ChainSetup::new(&model, "panda_link0", "panda_link8", &options).unwrap();
    eprintln!(
        "panda: {} candidate parameters → {} base parameters (tolerance {:.0e})",
        setup.candidate_names().len(),
        setup.base().rank(),
        setup.base().tolerance
    );
    let limits = setup.limits().to_vec();
    let mut rm = RegressorModel::Chain(Box::new(setup));
    let exc_opts = ExcitationOptions {
        candidates: 6,
        seed: 11,
        ..ExcitationOptions::default()
    };
    let exc = design_excitation(&limits, &exc_opts, &mut rm).unwrap();
    eprintln!(
        "panda excitation: condition number {:.1} (best of {})",
        exc.condition_number, exc_opts.candidates
    );
    // Log PERIODS periods at 1 kHz: exact torques + 1 % noise, quantised encoders.
    let traj = &exc.trajectory;
    let fs = 1000.0;
    let steps = (PERIODS * traj.period() * fs) as usize;
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; 7], vec![0.0; 7], vec![0.0; 7], vec![0.0; 7]);
    let mut log = ExcitationLog {
        t: vec![],
        q: vec![vec![]; 7],
        qd: None,
        tau: vec![vec![]; 7],
    };
    for k in 0..steps {
        let t = k as f64 / fs;
        traj.eval(t, &mut q, &mut qd, &mut qdd);
        truth((&dynamics, &mut dynamics_data), &q, &qd, &qdd, &mut tau);
        log.t.push(t);
        for i in 0..7 {
            log.q[i].push(quantize(q[i]));
            log.tau[i].push(tau[i]);
        }
    }
    let mut rng = SplitMix64::new(99);
    for i in 0..7 {
        let (lo, hi) = log.tau[i]
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let sigma = 0.01 * (hi - lo);
        for v in &mut log.tau[i] {
            *v += sigma * rng.normal();
        }
    }
    let csv = tmp_path("panda.csv");
    log.write_csv(&csv).unwrap();
    let spec = UrdfChainSpec {
        urdf: urdf.clone(),
        base: "panda_link0".into(),
        tip: "panda_link8".into(),
    };
    let t1 = Instant::now();
    let identified = identify_from_csv(&csv, Some(&spec), &options).unwrap();
    let t_ident = t1.elapsed();
    // Where the time goes (same data, same options).
    let tp = Instant::now();
    let samples =
        ucm_ident::prepare(&ExcitationLog::from_csv_path(&csv).unwrap(), &options).unwrap();
    let t_prep = tp.elapsed();
    let mut setup_t = ChainSetup::new(&model, "panda_link0", "panda_link8", &options).unwrap();
    let tr = Instant::now();
    let w1 = setup_t.base_regressor(&samples);
    let t_reg = tr.elapsed();
    let names: Vec<String> = (0..w1.ncols).map(|c| format!("b{c}")).collect();
    let ts = Instant::now();
    let _ = ucm_ident::lsq::solve(&w1, &samples.tau, &names).unwrap();
    let t_solve = ts.elapsed();
    eprintln!(
        "  time: read + filter {:.2} s, regressor {:.2} s, one faer solve of {} × {} {:.2} s",
        t_prep.as_secs_f64(),
        t_reg.as_secs_f64(),
        w1.nrows,
        w1.ncols,
        t_solve.as_secs_f64()
    );
    let fit = &identified.fit;
    eprintln!(
        "panda fit: {} samples, {} × {} regressor, condition number {:.1} (raw {:.3e}), min eig A {:.3e}, identify_from_csv {:.2} s",
        fit.samples,
        fit.rows,
        fit.parameters,
        fit.condition_number,
        fit.raw_condition_number,
        fit.min_inertia_eigenvalue,
        t_ident.as_secs_f64()
    );
    eprintln!(
        "  fit residual RMS per joint {:?} of torque RMS {:?}",
        fit.residual_rms, fit.torque_rms
    );
    let ModelKind::Chain(cm) = &identified.kind else {
        panic!("chain model expected")
    };
    // Parameter errors against the truth (URDF base values; friction added above).
    let mut worst_rel_std = Vec::new();
    for b in &cm.base_parameters {
        let truth = if b.name.ends_with(".viscous") {
            FV[cm
                .geometry
                .joint_names
                .iter()
                .position(|n| b.name.starts_with(n.as_str()))
                .unwrap()]
        } else if b.name.ends_with(".coulomb") {
            FC[cm
                .geometry
                .joint_names
                .iter()
                .position(|n| b.name.starts_with(n.as_str()))
                .unwrap()]
        } else {
            b.urdf_value
        };
        worst_rel_std.push((b.name.clone(), b.value, truth, b.std));
    }
    let within3 = worst_rel_std
        .iter()
        .filter(|(_, v, t, s)| (v - t).abs() <= 3.0 * s)
        .count();
    let fric_err = worst_rel_std
        .iter()
        .filter(|(n, ..)| n.ends_with(".viscous") || n.ends_with(".coulomb"))
        .map(|(_, v, t, _)| ((v - t) / t).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "  base parameters within 3σ of the truth: {within3}/{}; worst friction error {:.1} %",
        worst_rel_std.len(),
        100.0 * fric_err
    );
    for (name, v, t, s) in &worst_rel_std {
        eprintln!(
            "  {name:>24}: {v:>11.5} ± {s:.1e}  (true {t:>11.5}, error {:+.1e})",
            v - t
        );
    }
    // Validation on a trajectory not used for fitting.
    let setup2 = ChainSetup::new(&model, "panda_link0", "panda_link8", &options).unwrap();
    let mut rm2 = RegressorModel::Chain(Box::new(setup2));
    let val = design_excitation(
        &limits,
        &ExcitationOptions {
            candidates: 1,
            seed: 1234,
            period: 8.0,
            ..ExcitationOptions::default()
        },
        &mut rm2,
    )
    .unwrap()
    .trajectory;
    let json = tmp_path("panda.json");
    identified.save(&json).unwrap();
    let loaded = IdentifiedModel::load(&json).unwrap();
    let mut dynm = loaded.dynamics().unwrap();
    let (mut pred, mut err) = (vec![0.0; 7], vec![vec![]; 7]);
    let mut truth_v = vec![vec![]; 7];
    let (mut a_true, mut a_id) = (DMatrix::zeros(7, 7), DMatrix::zeros(7, 7));
    let mut a_err: f64 = 0.0;
    for k in 0..4000 {
        let t = k as f64 * 2e-3;
        val.eval(t, &mut q, &mut qd, &mut qdd);
        truth((&dynamics, &mut dynamics_data), &q, &qd, &qdd, &mut tau);
        dynm.inverse_dynamics(&q, &qd, &qdd, &mut pred);
        for i in 0..7 {
            err[i].push(pred[i] - tau[i]);
            truth_v[i].push(tau[i]);
        }
        if k % 100 == 0 {
            dynamics.mass_matrix(&mut dynamics_data, &q, &mut a_true);
            dynm.inertia(&mut NominalInertia::new_scratch(&dynm), &q, &mut a_id);
            a_err = a_err.max((&a_id - &a_true).norm() / a_true.norm());
        }
    }
    let mut worst: f64 = 0.0;
    let all_err: Vec<f64> = err.iter().flatten().copied().collect();
    let all_truth: Vec<f64> = truth_v.iter().flatten().copied().collect();
    let overall = rms(&all_err) / rms(&all_truth);
    for i in 0..7 {
        let r = rms(&err[i]) / rms(&truth_v[i]);
        worst = worst.max(r);
        eprintln!(
            "  validation joint {}: RMS error {:.4} N·m of RMS torque {:.3} N·m = {:.2} %",
            i + 1,
            rms(&err[i]),
            rms(&truth_v[i]),
            100.0 * r
        );
    }
    eprintln!(
        "  validation: worst relative RMS {:.2} %, worst ‖A_id − A‖/‖A‖ {:.2} %; total {:.1} s",
        100.0 * worst,
        100.0 * a_err,
        t0.elapsed().as_secs_f64()
    );
    eprintln!(
        "  validation: overall relative RMS (all joints) {:.2} %",
        100.0 * overall
    );
    assert!(overall < 0.05, "overall validation RMS error {overall}");
    assert!(worst < 0.05, "worst joint validation RMS error {worst}");
    assert!(a_err < 0.10, "identified A(q) off by {a_err}");
    // The identified model is accepted by the controller as A_n(q) and as its torque model.
    let dynm = loaded.dynamics().unwrap();
    assert!(!dynm.is_constant());
    let params = ucm_core::UmcParams::new(7, 7);
    let umc =
        ucm_core::Umc::with_model(ucm_core::JointSpace { dof: 7 }, dynm.clone(), dynm, params);
    assert!(umc.is_ok(), "{:?}", umc.err());
}
