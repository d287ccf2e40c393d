//! Issue 12, item 2: stiff contact without being told. Exp-1 with the default settings (the
//! user passes no stiffness) against a wall of 50 kN/m, 200 kN/m and 1 MN/m, under the
//! supervisor as `ucm simulate` runs it. Bounds: no divergence, no fault, force RMS error
//! ≤ 0.10 at 50 and 200 kN/m (F/T sensor; RFOB at 50 kN/m), ≤ 0.25 at 1 MN/m (sensor). The
//! impact peak is physics (about `v √(K_e Λ)`): printed, not bounded. Mechanism, numbers and
//! commands: docs/robustness.md, "Stiff contact without being told".

use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario};
use ucm_robots::sim::Supervision;

fn run(opts: ScenarioOptions) -> RunRecord {
    run_scenario(&Scenario::exp1(), &opts).expect("run")
}

fn metric(r: &RunRecord, key: &str) -> f64 {
    r.metrics.get(key).copied().unwrap_or(f64::NAN)
}

#[test]
fn stiff_walls_meet_the_bounds_with_the_default_settings() {
    // (stiffness N/m, force source, bound, measured on commit of this test, seed 1)
    let cases = [
        (50_000.0, ForceFeed::Sensor, 0.10, 0.0113),
        (200_000.0, ForceFeed::Sensor, 0.10, 0.0274),
        (1_000_000.0, ForceFeed::Sensor, 0.25, 0.1770),
        (50_000.0, ForceFeed::Rfob, 0.10, 0.0564),
    ];
    for (k, src, bound, measured) in cases {
        let r = run(ScenarioOptions {
            stiffness: k,
            force_source: src,
            ..ScenarioOptions::default()
        });
        let e = metric(&r, "force_rms_error_rel");
        println!(
            "{k} N/m {src:?}: force error {e:.4} (bound {bound}), peak {:.2} (impact), faults {:?}",
            metric(&r, "peak_force_ratio"),
            r.supervisor_faults
        );
        assert!(!r.flags["diverged"], "{k} {src:?}: diverged");
        assert!(
            !r.flags["faulted"] && r.supervisor_faults.is_empty(),
            "{k} {src:?}: faulted"
        );
        assert_eq!(metric(&r, "fault_ticks"), 0.0);
        assert!(e <= bound, "{k} {src:?}: force error {e} > {bound}");
        // The documented number (docs/robustness.md), to its last printed digit.
        assert!(
            (e - measured).abs() < 5e-4,
            "{k} {src:?}: {e}, docs say {measured}"
        );
    }
}

/// The 1 MN/m bound over noise seeds 1-8 (docs: 0.177 … 0.220).
#[test]
fn one_meganewton_per_metre_over_seeds() {
    for seed in 1..=8 {
        let r = run(ScenarioOptions {
            stiffness: 1_000_000.0,
            seed,
            ..ScenarioOptions::default()
        });
        let e = metric(&r, "force_rms_error_rel");
        println!("seed {seed}: {e:.4}");
        assert!(!r.flags["diverged"] && !r.flags["faulted"]);
        assert!(e <= 0.25, "seed {seed}: {e}");
    }
}

/// The supervisor's contact-force fault waits 5 ms (`contact_force_fault_time`): the impact
/// at 1 MN/m (above the 26 N cap for less than that) passes, as it did not with the old
/// immediate fault, and a force held above the cap still latches.
#[test]
fn contact_force_fault_passes_the_impact_and_catches_a_held_force() {
    let mut immediate = Scenario::exp1().safety_limits();
    assert_eq!(immediate.contact_force_fault_time, 5e-3);
    immediate.contact_force_fault_time = 0.0;
    let r = run(ScenarioOptions {
        stiffness: 1_000_000.0,
        supervisor: Supervision::Limits(immediate),
        ..ScenarioOptions::default()
    });
    assert_eq!(r.supervisor_faults.len(), 1);
    assert_eq!(r.supervisor_faults[0].kind, "contact_force");
    assert!(r.flags["faulted"] && metric(&r, "fault_ticks") > 10_000.0);
    // A cap below the reference (1 N against 1.4-2.6 N): held, so it latches at the first
    // contact even with the 5 ms wait.
    let mut low = Scenario::exp1().safety_limits();
    low.contact_force_fault = 1.0;
    let r = run(ScenarioOptions {
        supervisor: Supervision::Limits(low),
        ..ScenarioOptions::default()
    });
    assert_eq!(r.supervisor_faults.len(), 1, "{:?}", r.supervisor_faults);
    assert_eq!(r.supervisor_faults[0].kind, "contact_force");
    let t = r.supervisor_faults[0].time_s;
    assert!(t > 0.3 && t < 0.5, "latched at {t}");
}
