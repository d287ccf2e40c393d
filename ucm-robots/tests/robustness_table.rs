//! The robustness table of `docs/results.md` (`ucm_robots::robust_table`, printed by
//! `cargo run --release -p ucm-robots --example robustness_table`): a few of its Exp-1 cells,
//! recomputed and checked against the numbers the docs quote (within 10 % on force errors and
//! peaks; the flags exactly).

use ucm_robots::baselines::BaselineKind;
use ucm_robots::robust_table::{Cell, Column, rows, run_cell};
use ucm_robots::scenario::Scenario;

fn cell(row: &str, column: Column) -> Cell {
    let r = rows().into_iter().find(|r| r.label == row).unwrap();
    run_cell(&Scenario::exp1(), &r, column).unwrap()
}

#[track_caller]
fn near(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 0.1 * want.abs(),
        "{what}: {got}, the docs say {want}"
    );
}

#[track_caller]
fn check(row: &str, column: Column, force: f64, peak: f64, diverged: bool) {
    let c = cell(row, column);
    let what = format!("{row} / {}", column.name());
    assert_eq!(c.diverged, diverged, "{what}: diverged");
    near(&format!("{what}: force"), c.force, force);
    near(&format!("{what}: peak"), c.peak, peak);
}

#[test]
fn umc_with_the_sensor_nominal_and_at_50_kn_per_m() {
    check("nominal", Column::UmcSensor, 0.00801, 1.01, false);
    check("stiffness 50 kN/m", Column::UmcSensor, 0.0113, 1.67, false);
}

#[test]
fn umc_with_the_rfob_under_inertia_and_delay() {
    check("inertia × 1.2", Column::UmcRfob, 0.0399, 1.10, false);
    check("delay 1 tick", Column::UmcRfob, 0.0908, 1.14, false);
}

#[test]
fn baselines_nominal() {
    check(
        "nominal",
        Column::Baseline(BaselineKind::Switching),
        0.0190,
        1.05,
        false,
    );
    check(
        "nominal",
        Column::Baseline(BaselineKind::Impedance),
        1.80,
        2.88,
        false,
    );
}

/// The stiffness column: the tuned parallel scheme diverges at 50 kN/m (its force error is
/// NaN: it never holds force mode 50 ms), the switching scheme holds.
#[test]
fn stiff_contact_column() {
    let c = cell(
        "stiffness 50 kN/m",
        Column::Baseline(BaselineKind::Parallel),
    );
    assert!(c.diverged, "{c:?}");
    check(
        "stiffness 50 kN/m",
        Column::Baseline(BaselineKind::Switching),
        0.0645,
        1.52,
        false,
    );
    check(
        "stiffness 50 kN/m",
        Column::Baseline(BaselineKind::Admittance),
        0.263,
        1.96,
        false,
    );
}

/// The delay column: the tuned parallel scheme diverges with one tick of delay, the one with
/// the previous (smaller) integral gain does not.
#[test]
fn delay_column() {
    let c = cell("delay 1 tick", Column::Baseline(BaselineKind::Parallel));
    assert!(c.diverged, "{c:?}");
    check("delay 1 tick", Column::ParallelMargin, 0.0975, 1.51, false);
    check("delay 2 ticks", Column::UmcSensor, 0.0161, 1.33, false);
}

/// The delay of the table's rows is a validated option: a delay line the size of a typo is
/// refused with the option's name before anything is allocated.
#[test]
fn a_delay_beyond_the_limit_is_refused() {
    use ucm_robots::scenario::{MAX_DELAY_TICKS, ScenarioOptions, SimError, run_scenario};
    for (opts, name) in [
        (
            ScenarioOptions {
                delay_ticks: MAX_DELAY_TICKS + 1,
                ..ScenarioOptions::default()
            },
            "delay_ticks",
        ),
        (
            ScenarioOptions {
                sensor: ucm_robots::sensors::ForceSensorParams {
                    delay_ticks: usize::MAX,
                    ..Default::default()
                },
                ..ScenarioOptions::default()
            },
            "sensor.delay_ticks",
        ),
    ] {
        match run_scenario(&Scenario::exp1(), &opts) {
            Err(SimError::Option { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: expected a refusal, got {:?}", other.map(|_| ())),
        }
    }
}
