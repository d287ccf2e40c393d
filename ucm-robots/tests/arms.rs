//! The URDF arm example applications in closed loop (F/T sensor model, σ = 0.05 N).

use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario};

fn run(s: ArmScenario) -> ucm_robots::record::RunRecord {
    let rec = run_arm_scenario(&s, &ArmOptions::default()).unwrap();
    let m = &rec.metrics;
    println!(
        "{}: free {:.3e} m, force err {:.4}, peak {:.3}, tv {:.0} N·m/s, max|τ| {:.1} N·m, diverged {}",
        s.name,
        m["free_rms_position_error_m"],
        m["force_rms_error_rel"],
        m["peak_force_ratio"],
        m["chatter_tv_per_s"],
        m["max_abs_torque_nm"],
        rec.flags["diverged"]
    );
    assert!(!rec.flags["diverged"], "{} diverged", s.name);
    // Under the supervisor (the default), with its default limits: nothing latches.
    assert!(rec.supervised);
    assert!(
        rec.supervisor_faults.is_empty(),
        "{:?}",
        rec.supervisor_faults
    );
    // The shared metrics function gives the arms the contact metrics too.
    println!(
        "{}: settle {:.4} s, force err in contact {:.4}, max depth {:.2e} m",
        s.name, m["settle_time_s"], m["force_rms_error_rel_contact"], m["max_depth_m"]
    );
    assert!(m["settle_time_s"].is_finite() && m["settle_time_s"] < 0.5);
    assert!(m["force_rms_error_rel_contact"].is_finite());
    rec
}

/// Panda: in contact the normal force within 5 % of 10 N (RMS, after 50 ms in force mode);
/// free-motion RMS path error ≤ 1 mm; the circle is tracked on the table as well.
#[test]
fn panda_presses_10_n_on_the_table_and_tracks_the_circle() {
    let rec = run(ArmScenario::panda_table());
    let m = &rec.metrics;
    assert!(m["force_rms_error_rel"] <= 0.05);
    assert!(m["free_rms_position_error_m"] <= 1e-3);
    // Tangential tracking while pressing: x and y errors in contact below 1 mm RMS.
    let (x, xr, y, yr, c) = (
        rec.column("x").unwrap(),
        rec.column("x_ref").unwrap(),
        rec.column("y").unwrap(),
        rec.column("y_ref").unwrap(),
        rec.column("contact").unwrap(),
    );
    let e: Vec<f64> = (0..x.len())
        .filter(|&k| c[k] > 0.5 && rec.time[k] > 1.5)
        .map(|k| ((x[k] - xr[k]).powi(2) + (y[k] - yr[k]).powi(2)).sqrt())
        .collect();
    let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
    println!(
        "panda tangential error in contact: {rms:.3e} m over {} ticks",
        e.len()
    );
    assert!(e.len() > 2000 && rms < 1e-3);
}

#[test]
fn planar_arm_runs_into_the_wall_and_along_it() {
    let rec = run(ArmScenario::planar2_wall());
    let m = &rec.metrics;
    assert!(m["force_rms_error_rel"] <= 0.05);
    assert!(m["peak_force_ratio"] <= 1.5);
    assert!(m["free_rms_position_error_m"] <= 1e-3);
}

#[test]
fn ur5_pushes_the_wall_with_the_force_profile() {
    let rec = run(ArmScenario::ur5_wall());
    let m = &rec.metrics;
    assert!(m["force_rms_error_rel"] <= 0.05);
    assert!(m["free_rms_position_error_m"] <= 1e-3);
}
