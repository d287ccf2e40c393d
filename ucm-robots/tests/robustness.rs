//! Faults in closed loop: each fault of the robustness issue on Exp-1 (F/T sensor model),
//! with a numeric bound. The numbers, the commands that reproduce them and the boundary
//! sweeps are in `docs/robustness.md`; `documented_boundaries_hold` pins both sides of each
//! boundary, and the ignored report `boundary_sweeps` prints the tables
//! (`cargo test --release -p ucm-robots --test robustness -- --ignored --nocapture`).
//!
//! The common bounds (the issue's): no divergence, `peak_force_ratio ≤ 2`,
//! `force_rms_error_rel ≤ 0.10`.

use ucm_robots::environment::Shape;
use ucm_robots::pantograph::PlantParams;
use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{Scenario, ScenarioOptions, TorqueLimit, run_scenario};
use ucm_robots::sim::Supervision;

const MAX_PEAK: f64 = 2.0;
const MAX_FORCE_ERR: f64 = 0.10;

fn run(opts: ScenarioOptions) -> RunRecord {
    run_scenario(&Scenario::exp1(), &opts).expect("run")
}

fn metric(r: &RunRecord, key: &str) -> f64 {
    r.metrics.get(key).copied().unwrap_or(f64::NAN)
}

fn diverged(r: &RunRecord) -> bool {
    r.flags.get("diverged").copied().unwrap_or(true)
}

fn line(label: &str, r: &RunRecord) -> String {
    format!(
        "{label}: ferr {:.4} peak {:.3} free {:.2e} m tv {:.0} maxT {:.3} div {}",
        metric(r, "force_rms_error_rel"),
        metric(r, "peak_force_ratio"),
        metric(r, "free_rms_position_error_m"),
        metric(r, "chatter_tv_per_s"),
        metric(r, "max_abs_torque_nm"),
        diverged(r)
    )
}

/// The bounds.
#[track_caller]
fn assert_bounded(label: &str, r: &RunRecord) {
    println!("{}", line(label, r));
    assert!(!diverged(r), "{label}: diverged");
    let peak = metric(r, "peak_force_ratio");
    let ferr = metric(r, "force_rms_error_rel");
    assert!(peak <= MAX_PEAK, "{label}: peak_force_ratio {peak}");
    assert!(ferr <= MAX_FORCE_ERR, "{label}: force_rms_error_rel {ferr}");
}

#[test]
fn nominal_is_bounded() {
    assert_bounded("nominal", &run(ScenarioOptions::default()));
}

#[test]
fn inertia_half_is_bounded() {
    let r = run(ScenarioOptions {
        inertia_scale: 0.5,
        ..ScenarioOptions::default()
    });
    assert_bounded("inertia x0.5", &r);
}

#[test]
fn inertia_double_is_bounded() {
    let r = run(ScenarioOptions {
        inertia_scale: 2.0,
        ..ScenarioOptions::default()
    });
    assert_bounded("inertia x2", &r);
}

#[test]
fn soft_environment_500_is_bounded() {
    let r = run(ScenarioOptions {
        stiffness: 500.0,
        nominal_stiffness: Some(500.0),
        ..ScenarioOptions::default()
    });
    assert_bounded("stiffness 500 (rule)", &r);
    // The rule leaves soft contacts alone: the same run without it is identical.
    let plain = run(ScenarioOptions {
        stiffness: 500.0,
        ..ScenarioOptions::default()
    });
    assert_eq!(format!("{:?}", plain.metrics), format!("{:?}", r.metrics));
}

/// 50 kN/m with the default gains fails the bounds (pinned here so that a change is
/// noticed); with the stiffness rule of `ucm_robots::tuning` it meets them.
#[test]
fn stiff_environment_50000_needs_and_meets_the_rule() {
    let plain = run(ScenarioOptions {
        stiffness: 50_000.0,
        ..ScenarioOptions::default()
    });
    println!("{}", line("stiffness 50000, default gains", &plain));
    assert!(
        metric(&plain, "force_rms_error_rel") > MAX_FORCE_ERR
            || metric(&plain, "peak_force_ratio") > MAX_PEAK,
        "the default gains now meet the bounds at 50 kN/m: update docs/robustness.md"
    );
    let r = run(ScenarioOptions {
        stiffness: 50_000.0,
        nominal_stiffness: Some(50_000.0),
        ..ScenarioOptions::default()
    });
    assert_bounded("stiffness 50000 (rule)", &r);
}

/// The rule tolerates a wrong nominal stiffness by a factor of 2 either way at 50 kN/m.
#[test]
fn stiffness_rule_tolerates_a_misestimate() {
    for k_en in [25_000.0, 100_000.0] {
        let r = run(ScenarioOptions {
            stiffness: 50_000.0,
            nominal_stiffness: Some(k_en),
            ..ScenarioOptions::default()
        });
        assert_bounded(&format!("stiffness 50000, K_en {k_en}"), &r);
    }
}

/// 1-3 ticks (200-600 µs) of measurement delay on the encoder and the force signal. The
/// boundary is at 4 ticks (force error 0.71, `docs/robustness.md`).
#[test]
fn delay_one_to_three_ticks() {
    for d in [1, 2, 3] {
        let r = run(ScenarioOptions {
            delay_ticks: d,
            ..ScenarioOptions::default()
        });
        assert_bounded(&format!("delay {d}"), &r);
    }
}

#[test]
fn period_jitter_20_percent() {
    for seed in [1, 2, 3] {
        let r = run(ScenarioOptions {
            jitter: 0.2,
            seed,
            ..ScenarioOptions::default()
        });
        assert_bounded(&format!("jitter 0.2 seed {seed}"), &r);
    }
}

/// The controller alone (no supervisor) rides through dropped ticks. Under the supervisor (the
/// default) a run of consecutive drops longer than the watchdog's window (`5 Δt`) latches a
/// `period` fault: at a drop rate of 0.2 that happens (four drops in a row has probability
/// 0.2⁴ per tick), at 0.01 it does not.
#[test]
fn dropped_ticks() {
    for p in [0.01, 0.05, 0.2] {
        let r = run(ScenarioOptions {
            drop_rate: p,
            supervisor: Supervision::Off,
            ..ScenarioOptions::default()
        });
        assert_bounded(&format!("drop rate {p}"), &r);
    }
    let calm = run(ScenarioOptions {
        drop_rate: 0.01,
        ..ScenarioOptions::default()
    });
    assert!(
        calm.supervisor_faults.is_empty(),
        "{:?}",
        calm.supervisor_faults
    );
    let stale = run(ScenarioOptions {
        drop_rate: 0.2,
        ..ScenarioOptions::default()
    });
    assert_eq!(stale.supervisor_faults.len(), 1);
    assert_eq!(stale.supervisor_faults[0].kind, "period");
}

/// Actuator saturation and recovery: the continuous (thermal) torque limit, starting 3 cm
/// below the reference so that the first 100 ms are spent at the limit.
#[test]
fn continuous_torque_limit_saturation_and_recovery() {
    let limit = PlantParams::paper().motor.continuous_output_torque();
    let r = run(ScenarioOptions {
        torque_limit: TorqueLimit::Continuous,
        initial_offset: Some([0.0, -0.03]),
        ..ScenarioOptions::default()
    });
    assert_bounded("continuous limit, 3 cm offset", &r);
    let tau1 = r.column("tau1").unwrap();
    let tau2 = r.column("tau2").unwrap();
    let max_t = tau1.iter().chain(tau2).fold(0.0f64, |m, t| m.max(t.abs()));
    let saturated = tau1
        .iter()
        .zip(tau2)
        .filter(|(a, b)| a.abs() >= 0.999 * limit || b.abs() >= 0.999 * limit)
        .count();
    println!(
        "continuous limit {limit:.3} N·m, max |tau| {max_t:.3}, saturated ticks {saturated} of {}",
        tau1.len()
    );
    assert!(max_t <= limit * (1.0 + 1e-9));
    assert!(
        saturated > 0,
        "the run never reached the limit: not a saturation test"
    );
    // Recovery: free-motion tracking after the start is as good as 0.1 mm RMS.
    assert!(metric(&r, "free_rms_position_error_m") < 1e-4);
}

/// A short wall: the obstacle ends at x = 0, and the reference slides the end effector off
/// its edge while it presses with 2 N and the y reference is still 5 cm inside the wall.
/// The saturated axis must not lunge: the end-effector speed stays below the controller's
/// saturated-axis speed limit (0.25 m/s) plus the reference's own speed (≤ 0.126 m/s).
#[test]
fn loss_of_contact_does_not_lunge() {
    let mut s = Scenario::exp1();
    s.name = "short_wall".into();
    s.shape = Shape::Box {
        center: [0.05, 0.32, 0.0],
        half_extents: [0.05, 0.05, 1.0],
    };
    let r = run_scenario(&s, &ScenarioOptions::default()).expect("run");
    println!("{}", line("short wall", &r));
    assert!(!diverged(&r));
    let (t, x, y) = (&r.time, r.column("x").unwrap(), r.column("y").unwrap());
    let contact = r.column("contact").unwrap();
    let mut peak_speed: f64 = 0.0;
    let mut peak_after_loss: f64 = 0.0;
    let mut lost_at = None;
    for k in 1..t.len() {
        let dt = t[k] - t[k - 1];
        let v = ((x[k] - x[k - 1]).powi(2) + (y[k] - y[k - 1]).powi(2)).sqrt() / dt;
        peak_speed = peak_speed.max(v);
        if contact[k - 1] > 0.5 && contact[k] < 0.5 && x[k] < 0.001 && lost_at.is_none() {
            lost_at = Some(t[k]);
        }
        if let Some(t0) = lost_at
            && t[k] < t0 + 0.3
        {
            peak_after_loss = peak_after_loss.max(v);
        }
    }
    let lost_at = lost_at.expect("the end effector never slid off the edge");
    let y_max = y.iter().copied().fold(f64::MIN, f64::max);
    println!(
        "contact lost at {lost_at:.3} s; peak speed {peak_speed:.3} m/s, in the 0.3 s after the loss {peak_after_loss:.3} m/s; y max {y_max:.4} m"
    );
    assert!(
        peak_after_loss <= 0.25 + 0.126,
        "lunged at {peak_after_loss} m/s"
    );
    assert!(peak_speed <= 0.25 + 0.126, "peak speed {peak_speed} m/s");
    // It does not overshoot the reference's deepest point (0.33 m).
    assert!(y_max <= 0.331, "y max {y_max}");
}

/// The boundaries of `docs/robustness.md`, pinned on both sides: where the bounds
/// (no divergence, peak ≤ 2, force error ≤ 0.10) still hold and the next value where they do
/// not.
#[test]
fn documented_boundaries_hold() {
    let within = |r: &RunRecord| {
        !diverged(r)
            && metric(r, "peak_force_ratio") <= MAX_PEAK
            && metric(r, "force_rms_error_rel") <= MAX_FORCE_ERR
    };
    let stiff = |k: f64, rule: bool| {
        run(ScenarioOptions {
            stiffness: k,
            nominal_stiffness: rule.then_some(k),
            ..ScenarioOptions::default()
        })
    };
    let cases: [(&str, RunRecord, bool); 8] = [
        ("30 kN/m, default gains", stiff(30_000.0, false), true),
        ("50 kN/m, default gains", stiff(50_000.0, false), false),
        ("60 kN/m, stiffness rule", stiff(60_000.0, true), true),
        ("70 kN/m, stiffness rule", stiff(70_000.0, true), false),
        (
            "delay 3 ticks",
            run(ScenarioOptions {
                delay_ticks: 3,
                ..ScenarioOptions::default()
            }),
            true,
        ),
        (
            "delay 4 ticks",
            run(ScenarioOptions {
                delay_ticks: 4,
                ..ScenarioOptions::default()
            }),
            false,
        ),
        (
            "inertia x 0.5",
            run(ScenarioOptions {
                inertia_scale: 0.5,
                ..ScenarioOptions::default()
            }),
            true,
        ),
        (
            "inertia x 0.3",
            run(ScenarioOptions {
                inertia_scale: 0.3,
                ..ScenarioOptions::default()
            }),
            false,
        ),
    ];
    for (label, r, expected) in &cases {
        println!("{}", line(label, r));
        assert_eq!(
            within(r),
            *expected,
            "{label}: the documented boundary moved"
        );
    }
}

/// The boundary sweeps of `docs/robustness.md`: a report, not a check (the boundaries are
/// pinned by `documented_boundaries_hold`). Run with `--ignored --nocapture` to print the
/// tables (a few seconds).
#[test]
#[ignore = "report: prints the sweep tables of docs/robustness.md"]
fn boundary_sweeps() {
    let row = |label: String, r: &RunRecord| {
        println!(
            "| {label} | {:.4} | {:.3} | {:.2e} | {:.0} | {} |",
            metric(r, "force_rms_error_rel"),
            metric(r, "peak_force_ratio"),
            metric(r, "free_rms_position_error_m"),
            metric(r, "chatter_tv_per_s"),
            if diverged(r) { "yes" } else { "no" }
        )
    };
    println!("\nstiffness sweep (N/m): default gains, then with the stiffness rule");
    for k in [
        500.0, 1000.0, 2000.0, 5000.0, 10_000.0, 20_000.0, 30_000.0, 50_000.0, 60_000.0, 70_000.0,
        100_000.0,
    ] {
        for rule in [false, true] {
            let r = run(ScenarioOptions {
                stiffness: k,
                nominal_stiffness: rule.then_some(k),
                ..ScenarioOptions::default()
            });
            row(format!("{k} {}", if rule { "rule" } else { "default" }), &r);
        }
    }
    println!(
        "\nthe alternative rule (rho ~ 1/K_en, D_en ~ K_en), with and without 2 ticks of delay"
    );
    for k in [20_000.0, 50_000.0, 100_000.0] {
        for d in [0, 2] {
            let mut p = ucm_robots::scenario::tuned_params();
            ucm_robots::tuning::apply_damping_rule(&mut p, k);
            let r = run(ScenarioOptions {
                stiffness: k,
                delay_ticks: d,
                params: Some(p),
                ..ScenarioOptions::default()
            });
            row(format!("{k} damping rule, delay {d}"), &r);
        }
    }
    println!("\ndelay sweep (ticks)");
    for d in [0, 1, 2, 3, 4, 5, 6, 8] {
        let r = run(ScenarioOptions {
            delay_ticks: d,
            ..ScenarioOptions::default()
        });
        row(format!("{d}"), &r);
    }
    println!("\ninertia scale sweep");
    for s in [0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0] {
        let r = run(ScenarioOptions {
            inertia_scale: s,
            ..ScenarioOptions::default()
        });
        row(format!("{s}"), &r);
    }
    println!("\njitter sweep");
    for j in [0.1, 0.2, 0.4, 0.6, 0.8] {
        let r = run(ScenarioOptions {
            jitter: j,
            ..ScenarioOptions::default()
        });
        row(format!("{j}"), &r);
    }
    println!("\ndrop-rate sweep");
    for p in [0.01, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8] {
        let r = run(ScenarioOptions {
            drop_rate: p,
            ..ScenarioOptions::default()
        });
        row(format!("{p}"), &r);
    }
    println!("\nstiffness 50 kN/m with delay (default gains, stiffness rule)");
    for d in [0, 1, 2] {
        for rule in [false, true] {
            let r = run(ScenarioOptions {
                stiffness: 50_000.0,
                nominal_stiffness: rule.then_some(50_000.0),
                delay_ticks: d,
                ..ScenarioOptions::default()
            });
            let name = if rule { "rule" } else { "default" };
            row(format!("50000 {name} delay {d}"), &r);
        }
    }
}

/// The stiffness rule on the other experiments at 50 kN/m: it rescues Exp-2 (the disk; the
/// default gains give force error 0.47, peak 2.95) and keeps Exp-3 (the wedge, within the
/// bounds either way) within them.
#[test]
fn stiffness_rule_on_exp2_and_exp3() {
    for s in [Scenario::exp2(), Scenario::exp3()] {
        let r = run_scenario(
            &s,
            &ScenarioOptions {
                stiffness: 50_000.0,
                nominal_stiffness: Some(50_000.0),
                ..ScenarioOptions::default()
            },
        )
        .expect("run");
        assert_bounded(&format!("{} stiffness 50000 (rule)", s.name), &r);
    }
}
