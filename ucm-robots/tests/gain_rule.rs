//! The shipped arm scenarios with the gains of the URDF rule (`ArmGains::Rule`,
//! `ucm_kinematics::for_chain`) instead of their hand-set presets: no divergence, force RMS
//! ≤ 5 %, peak ≤ 2, free-motion RMS ≤ 1 mm (issue 13, item 2), with the true nominal inertia
//! and with `A_n = 0.8 A` (`ArmOptions::inertia_scale`).

use ucm_robots::arm::{ArmGains, ArmOptions, ArmScenario, run_arm_scenario};

fn check(mut s: ArmScenario, inertia_scale: f64) {
    s.gains = ArmGains::Rule;
    let o = ArmOptions {
        inertia_scale,
        ..ArmOptions::default()
    };
    let rec = run_arm_scenario(&s, &o).unwrap();
    let m = &rec.metrics;
    println!(
        "{} (rule gains, ×{inertia_scale}): free {:.3e} m, force err {:.4}, peak {:.3}, tv {:.0} N·m/s, max|τ| {:.1} N·m, diverged {}",
        s.name,
        m["free_rms_position_error_m"],
        m["force_rms_error_rel"],
        m["peak_force_ratio"],
        m["chatter_tv_per_s"],
        m["max_abs_torque_nm"],
        rec.flags["diverged"]
    );
    assert!(!rec.flags["diverged"], "{} diverged", s.name);
    assert!(m["force_rms_error_rel"] <= 0.05, "{}", s.name);
    assert!(m["peak_force_ratio"] <= 2.0, "{}", s.name);
    assert!(m["free_rms_position_error_m"] <= 1e-3, "{}", s.name);
}

#[test]
fn panda_table_with_rule_gains() {
    check(ArmScenario::panda_table(), 1.0);
    check(ArmScenario::panda_table(), 0.8);
}

#[test]
fn ur5_wall_with_rule_gains() {
    check(ArmScenario::ur5_wall(), 1.0);
    check(ArmScenario::ur5_wall(), 0.8);
}

#[test]
fn planar2_wall_with_rule_gains() {
    check(ArmScenario::planar2_wall(), 1.0);
    check(ArmScenario::planar2_wall(), 0.8);
}
