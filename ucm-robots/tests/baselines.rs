//! The conventional baselines (`ucm_robots::baselines`) in the same simulation: each runs
//! Exp-1 with the F/T sensor model without diverging and tracks free motion; the switching
//! scheme detects contact; one baseline on the Panda table task.

use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_with};
use ucm_robots::baselines::{BaselineKind, arm_baseline, pantograph_baseline};
use ucm_robots::record::columns as col;
use ucm_robots::scenario::{Scenario, ScenarioOptions, run_with};
use ucm_robots::sim::TaskController;

/// Free-motion RMS error bounds on Exp-1, m (measured with the tuned defaults: impedance
/// 9.9e-4, at the tuning rule's 1 mm limit because its force axis is soft, admittance 2.9e-4,
/// switching 5.7e-5, parallel 7.2e-5).
fn free_bound(kind: BaselineKind) -> f64 {
    match kind {
        BaselineKind::Admittance | BaselineKind::Impedance => 1.2e-3,
        _ => 2e-4,
    }
}

#[test]
fn every_baseline_runs_exp1_and_tracks_free_motion() {
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    for kind in BaselineKind::all() {
        let (mut ctrl, limit) = pantograph_baseline(kind, &scenario);
        assert_eq!(ctrl.name(), kind.name());
        let rec = run_with(&scenario, &opts, &mut ctrl, &limit).unwrap();
        assert_eq!(rec.flags.get("diverged"), Some(&false), "{}", kind.name());
        let free = rec.metrics["free_rms_position_error_m"];
        assert!(
            free < free_bound(kind),
            "{}: free RMS error {free} m",
            kind.name()
        );
        // The force loops regulate: peak force within 3 × the reference (impedance does not
        // regulate and is excluded).
        if kind != BaselineKind::Impedance {
            let peak = rec.metrics["peak_force_ratio"];
            assert!(peak < 3.0, "{}: peak force ratio {peak}", kind.name());
        }
    }
}

#[test]
fn switching_baseline_detects_contact_and_releases() {
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    let (mut ctrl, limit) = pantograph_baseline(BaselineKind::Switching, &scenario);
    let rec = run_with(&scenario, &opts, &mut ctrl, &limit).unwrap();
    // Two contact episodes in 4 s: at least two detections, and the mode returns to position.
    assert!(ctrl.contact_switches() >= 2, "{}", ctrl.contact_switches());
    let mode = rec.column(col::MODE_Y).unwrap();
    assert!(mode.contains(&1.0));
    let releases = mode
        .windows(2)
        .filter(|w| w[0] != 0.0 && w[1] == 0.0)
        .count();
    assert!(releases >= 2, "{releases} releases");
    // Measured 0.019 (the UMC: 0.011).
    assert!(rec.metrics["force_rms_error_rel"] < 0.05);
}

#[test]
fn switching_baseline_on_the_panda_table() {
    let mut panda = ArmScenario::panda_table();
    panda.duration = 3.0;
    let mut ctrl = arm_baseline(BaselineKind::Switching, &panda).unwrap();
    let rec = run_arm_with(&panda, &ArmOptions::default(), ctrl.as_mut()).unwrap();
    assert_eq!(rec.flags.get("diverged"), Some(&false));
    assert!(rec.column("mode_z").unwrap().contains(&-1.0));
    let err = rec.metrics["force_rms_error_rel"];
    assert!(err < 0.05, "force error {err}");
}
