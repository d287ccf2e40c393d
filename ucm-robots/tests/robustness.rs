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
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, TorqueLimit, run_scenario};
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

/// 50 kN/m with the default settings (the stiffness scheduling on, no stiffness given)
/// meets the bounds; so does the stiffness rule of `ucm_robots::tuning` given the stiffness.
/// Without the scheduling the default gains fail (pinned so that a change is noticed).
#[test]
fn stiff_environment_50000_without_being_told() {
    let plain = run(ScenarioOptions {
        stiffness: 50_000.0,
        ..ScenarioOptions::default()
    });
    assert_bounded("stiffness 50000, default (scheduling)", &plain);
    let mut p = ucm_robots::scenario::tuned_params();
    p.stiffness.enabled = false;
    let fixed = run(ScenarioOptions {
        stiffness: 50_000.0,
        params: Some(p),
        ..ScenarioOptions::default()
    });
    println!("{}", line("stiffness 50000, fixed alpha", &fixed));
    assert!(
        metric(&fixed, "force_rms_error_rel") > MAX_FORCE_ERR,
        "the fixed-α gains now meet the bounds at 50 kN/m: update docs/robustness.md"
    );
    let r = run(ScenarioOptions {
        stiffness: 50_000.0,
        nominal_stiffness: Some(50_000.0),
        ..ScenarioOptions::default()
    });
    assert_bounded("stiffness 50000 (rule)", &r);
}

/// Issue 12, item 2: 200 kN/m and 1 MN/m with the default settings, bare and under the
/// supervisor, and with the exact force and velocity. The bounds themselves are asserted by
/// `tests/stiff_contact.rs`.
#[test]
fn very_stiff_contact_does_not_diverge() {
    // The bare controller (`--no-supervisor`): the same as under the supervisor, which no
    // longer latches at the impact (`contact_force_fault_time`).
    for (k, worst) in [(200_000.0, 0.10), (1_000_000.0, 0.25)] {
        let r = run(ScenarioOptions {
            stiffness: k,
            supervisor: Supervision::Off,
            ..ScenarioOptions::default()
        });
        println!("{}", line(&format!("stiffness {k}, bare"), &r));
        assert!(!diverged(&r), "{k} N/m diverged");
        let e = metric(&r, "force_rms_error_rel");
        assert!(e.is_finite() && e < worst, "{k} N/m: force error {e}");
        assert_eq!(metric(&r, "fault_ticks"), 0.0);
    }
    // Under the supervisor (the default): at 200 kN/m the peak stays below its contact-force
    // fault (10 × the reference); at 1 MN/m the impact exceeds it for less than the
    // supervisor's 5 ms (`contact_force_fault_time`), so nothing latches.
    let r = run(ScenarioOptions {
        stiffness: 200_000.0,
        ..ScenarioOptions::default()
    });
    println!(
        "{} faults {:?}",
        line("stiffness 200000, supervised", &r),
        r.supervisor_faults
    );
    assert!(r.supervisor_faults.is_empty() && !r.flags["faulted"]);
    let r = run(ScenarioOptions {
        stiffness: 1_000_000.0,
        ..ScenarioOptions::default()
    });
    println!(
        "{} faults {:?}",
        line("stiffness 1000000, supervised", &r),
        r.supervisor_faults
    );
    assert!(!diverged(&r));
    assert!(r.supervisor_faults.is_empty() && !r.flags["faulted"]);
    assert_eq!(metric(&r, "fault_ticks"), 0.0);
    // With the exact contact force, and with the exact velocity too (docs/robustness.md).
    for (k, ideal_max, exact_max) in [(200_000.0, 0.10, 0.10), (1_000_000.0, 0.6, 0.6)] {
        let ideal = run(ScenarioOptions {
            stiffness: k,
            force_source: ForceFeed::Ideal,
            supervisor: Supervision::Off,
            ..ScenarioOptions::default()
        });
        let exact = run(ScenarioOptions {
            stiffness: k,
            force_source: ForceFeed::Ideal,
            exact_velocity: true,
            supervisor: Supervision::Off,
            ..ScenarioOptions::default()
        });
        println!("{}", line(&format!("stiffness {k}, ideal force"), &ideal));
        println!(
            "{}",
            line(&format!("stiffness {k}, ideal, exact velocity"), &exact)
        );
        let (ei, ee) = (
            metric(&ideal, "force_rms_error_rel"),
            metric(&exact, "force_rms_error_rel"),
        );
        assert!(!diverged(&ideal) && !diverged(&exact));
        assert!(ei < ideal_max && ee < exact_max, "{k}: {ei} {ee}");
    }
}

/// Issue 12, item 1: the RFOB with a wrong inertia (× 0.8 … × 1.2) and a wrong friction model
/// (× 0 … × 2) on Exp-1..3: no divergence, peak ≤ 2 and force error ≤ 0.10 in every cell
/// (docs/robustness.md). Before the friction adaptation (`UmcParams::rfob_friction`) six cells
/// with a wrong friction model missed the error bound (0.101 … 0.124); the test also checks
/// that the adaptation is what holds them (Exp-3, S = 0.8, friction × 0 without it: > 0.10).
#[test]
fn rfob_survives_a_wrong_model() {
    let mut failures = Vec::new();
    let mut worst: f64 = 0.0;
    for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        for scale in [0.8, 1.0, 1.2] {
            for friction in [0.0, 1.0, 2.0] {
                let r = run_scenario(
                    &s,
                    &ScenarioOptions {
                        force_source: ForceFeed::Rfob,
                        inertia_scale: scale,
                        friction_scale: friction,
                        ..ScenarioOptions::default()
                    },
                )
                .unwrap();
                let label = format!("{} rfob S={scale} friction x{friction}", s.name);
                println!("{}", line(&label, &r));
                let e = metric(&r, "force_rms_error_rel");
                worst = worst.max(e);
                if diverged(&r)
                    || r.flags["faulted"]
                    || metric(&r, "peak_force_ratio") > MAX_PEAK
                    || e.is_nan()
                    || e > MAX_FORCE_ERR
                {
                    failures.push(label);
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
    // The largest cell measured 0.0769 (Exp-3, S = 0.8, friction × 2).
    assert!(worst < 0.08, "worst cell {worst}");
    let mut p = ucm_robots::scenario::tuned_params();
    p.rfob_friction.enabled = false;
    let without = run_scenario(
        &Scenario::exp3(),
        &ScenarioOptions {
            force_source: ForceFeed::Rfob,
            inertia_scale: 0.8,
            friction_scale: 0.0,
            params: Some(p),
            ..ScenarioOptions::default()
        },
    )
    .unwrap();
    println!(
        "{}",
        line("exp3 rfob S=0.8 friction x0, no adaptation", &without)
    );
    assert!(metric(&without, "force_rms_error_rel") > MAX_FORCE_ERR);
}

/// Both sides of the friction adaptation's boundary (docs/robustness.md): with the friction
/// model × 5 (a model error of four times the true Coulomb friction) Exp-1 holds the bounds; at
/// × 6 it does not (the model's steep `tanh(q̇ / ε)` term, larger than the correction learned at
/// speed, turns the estimate into a velocity feedback near zero speed).
#[test]
fn rfob_friction_boundary_both_sides() {
    let rfob = |friction: f64| {
        run(ScenarioOptions {
            force_source: ForceFeed::Rfob,
            friction_scale: friction,
            ..ScenarioOptions::default()
        })
    };
    let inside = rfob(5.0);
    println!("{}", line("exp1 rfob friction x5", &inside));
    assert_bounded("exp1 rfob friction x5", &inside);
    let outside = rfob(6.0);
    println!("{}", line("exp1 rfob friction x6", &outside));
    assert!(metric(&outside, "force_rms_error_rel") > 0.3);
}

/// Both sides of the RFOB's inertia boundary (docs/robustness.md, "RFOB and a wrong
/// inertia"): the path `(1 − βS)` from the commanded inertial force into the estimate turns
/// into positive feedback at `βS ≈ 1.11`. With `β = 1` (the RFOB removing all of `A_n q̈`)
/// `S = 1.1` already rings; with the default `β = 0.8`, `S = 1.3` holds and `S = 1.4` does not.
#[test]
fn rfob_inertia_boundary_both_sides() {
    let rfob = |scale: f64, beta: f64| {
        let mut p = ucm_robots::scenario::tuned_params();
        p.rfob_inertia_fraction = beta;
        run(ScenarioOptions {
            force_source: ForceFeed::Rfob,
            inertia_scale: scale,
            params: Some(p),
            ..ScenarioOptions::default()
        })
    };
    let err = |r: &RunRecord| metric(r, "force_rms_error_rel");
    let old = rfob(1.1, 1.0);
    assert!(err(&old) > 0.5, "beta = 1, S = 1.1: {}", line("", &old));
    let held = rfob(1.2, 0.8);
    assert!(!diverged(&held) && err(&held) <= MAX_FORCE_ERR);
    let inside = rfob(1.3, 0.8);
    assert!(
        !diverged(&inside) && err(&inside) < 0.2,
        "{}",
        line("", &inside)
    );
    let outside = rfob(1.4, 0.8);
    assert!(err(&outside) > 0.5, "{}", line("", &outside));
}

/// Issue 12, item 4: the paper's algorithm (`UmcParams::paper_literal`) with the exact force
/// and the exact velocity on Exp-1: no divergence, force error ≤ 0.05, peak ≤ 1.5.
#[test]
fn paper_literal_with_ideal_force_and_exact_velocity() {
    let r = run(ScenarioOptions {
        force_source: ForceFeed::Ideal,
        exact_velocity: true,
        params: Some(ucm_core::UmcParams::paper_literal()),
        ..ScenarioOptions::default()
    });
    println!("{}", line("paper-literal, ideal, exact velocity", &r));
    assert!(!diverged(&r));
    assert!(metric(&r, "force_rms_error_rel") <= 0.05);
    assert!(metric(&r, "peak_force_ratio") <= 1.5);
    assert_eq!(metric(&r, "fault_ticks"), 0.0);
}

/// Issue 12, item 3: from a 3 cm offset Exp-1 is within 1 mm of its reference after at most
/// 0.3 s, and the approach metrics are reported.
#[test]
fn approach_from_an_offset_is_measured() {
    let r = run(ScenarioOptions {
        initial_offset: Some([0.0, -0.03]),
        ..ScenarioOptions::default()
    });
    let t = metric(&r, "time_to_1mm_s");
    println!("time_to_1mm_s {t}, {}", line("offset", &r));
    assert!(t > 0.0 && t <= 0.3, "time_to_1mm_s = {t}");
    let v = metric(&r, "approach_peak_speed_m_s");
    assert!(v > 0.1 && v < 0.3, "approach speed {v}");
    // The whole free motion includes the approach: far larger than the windowed metric.
    assert!(
        metric(&r, "free_rms_position_error_all_m")
            > 10.0 * metric(&r, "free_rms_position_error_m")
    );
    assert!(!r.flags["faulted"]);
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

/// 1-2 ticks (200-400 µs) of measurement delay on the encoder and the force signal. The
/// boundary is at 3 ticks since the stiffness scheduling's virtual damping of issue 12 item 2
/// (force error 0.508, peak 2.11; before it 4 ticks, `docs/robustness.md`).
#[test]
fn delay_one_and_two_ticks() {
    for d in [1, 2] {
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
    // `fault_ticks` counts the ticks on which `step` returned an error: under the supervisor,
    // every tick from the latch to the end of the run (docs/metrics.md).
    assert_eq!(metric(&calm, "fault_ticks"), 0.0);
    assert!(!calm.flags["faulted"]);
    let t_latch = stale.supervisor_faults[0].time_s;
    let after = stale.time.iter().filter(|&&t| t >= t_latch).count() as f64;
    assert_eq!(metric(&stale, "fault_ticks"), after);
    assert!(after > 0.0 && stale.flags["faulted"]);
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
    let cases: [(&str, RunRecord, bool); 7] = [
        ("30 kN/m, default gains", stiff(30_000.0, false), true),
        ("50 kN/m, default gains", stiff(50_000.0, false), true),
        ("70 kN/m, default gains", stiff(70_000.0, false), false),
        (
            "delay 2 ticks",
            run(ScenarioOptions {
                delay_ticks: 2,
                ..ScenarioOptions::default()
            }),
            true,
        ),
        (
            "delay 3 ticks",
            run(ScenarioOptions {
                delay_ticks: 3,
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
            "| {label} | {:.4} | {:.3} | {:.2e} | {:.0} | {} | {} |",
            metric(r, "force_rms_error_rel"),
            metric(r, "peak_force_ratio"),
            metric(r, "free_rms_position_error_m"),
            metric(r, "chatter_tv_per_s"),
            if diverged(r) { "yes" } else { "no" },
            r.supervisor_faults
                .first()
                .map_or("no".to_string(), |f| format!(
                    "{} at {:.3} s",
                    f.kind, f.time_s
                ))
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
    println!("\ndrop-rate sweep, bare (--no-supervisor), then under the supervisor");
    for p in [0.01, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8] {
        for supervisor in [Supervision::Off, Supervision::ScenarioDefault] {
            let bare = supervisor == Supervision::Off;
            let r = run(ScenarioOptions {
                drop_rate: p,
                supervisor,
                ..ScenarioOptions::default()
            });
            row(
                format!("{p} {}", if bare { "bare" } else { "supervised" }),
                &r,
            );
        }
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
    // Issue 12, items 1, 2 and 7: the re-measurements of docs/robustness.md and
    // docs/simulation.md that no CLI flag reaches (parameters of `tuned_params`).
    let on = |s: &Scenario, o: ScenarioOptions| run_scenario(s, &o).expect("run");
    let rfob = |p: ucm_core::UmcParams, scale: f64, friction: f64| ScenarioOptions {
        force_source: ForceFeed::Rfob,
        inertia_scale: scale,
        friction_scale: friction,
        params: Some(p),
        ..ScenarioOptions::default()
    };
    println!("\nRFOB: beta x inertia scale (exp1, exp2, exp3)");
    for beta in [0.8, 0.85, 0.87, 0.9, 1.0] {
        for scale in [1.0, 1.2] {
            for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
                let mut p = ucm_robots::scenario::tuned_params();
                p.rfob_inertia_fraction = beta;
                let r = on(&s, rfob(p, scale, 1.0));
                row(format!("{} beta {beta} S {scale}", s.name), &r);
            }
        }
    }
    println!("\nRFOB: friction model scale, with and without the friction adaptation");
    for friction in [0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0] {
        for adapt in [true, false] {
            for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
                let mut p = ucm_robots::scenario::tuned_params();
                p.rfob_friction.enabled = adapt;
                let r = on(&s, rfob(p, 1.0, friction));
                let name = if adapt { "adaptation" } else { "no adaptation" };
                row(format!("{} friction x{friction} {name}", s.name), &r);
            }
        }
    }
    println!("\nRFOB: adaptation rate (exp3)");
    for rate in [3.0, 10.0, 30.0, 300.0, 1000.0] {
        let mut p = ucm_robots::scenario::tuned_params();
        p.rfob_friction.rate = rate;
        let r = on(&Scenario::exp3(), rfob(p, 1.0, 0.0));
        row(format!("exp3 friction x0 rate {rate}"), &r);
    }
    println!("\nRFOB with the stiffness scheduling on (off by default with the RFOB)");
    for k in [5000.0, 50_000.0] {
        for sched in [false, true] {
            // `controller_params` turns the scheduling off with the RFOB: build the controller
            // here to turn it back on.
            let s = Scenario::exp1();
            let o = ScenarioOptions {
                stiffness: k,
                force_source: ForceFeed::Rfob,
                ..ScenarioOptions::default()
            };
            let plant = ucm_robots::pantograph::PantographPlant::new(s.plant);
            let mut p = s.controller_params(&o, &plant);
            p.stiffness.enabled = sched;
            let mut ctrl = ucm_robots::sim::UmcController::new(plant, 1.0, p.clone())
                .and_then(|c| c.supervised(o.supervisor.limits(s.safety_limits())))
                .expect("controller");
            let r =
                ucm_robots::scenario::run_with(&s, &o, &mut ctrl, &p.torque_limit).expect("run");
            row(format!("exp1 rfob {k} scheduling {sched}"), &r);
        }
    }
    println!("\nsensor: fixed alpha (scheduling off) against the scheduling");
    for k in [5000.0, 50_000.0, 100_000.0] {
        for sched in [false, true] {
            let mut p = ucm_robots::scenario::tuned_params();
            p.stiffness.enabled = sched;
            let r = run(ScenarioOptions {
                stiffness: k,
                params: Some(p),
                ..ScenarioOptions::default()
            });
            row(format!("exp1 {k} scheduling {sched}"), &r);
        }
    }
    println!("\nstiffness estimate bandwidth (50 kN/m), velocity high-pass (at 300 rad/s)");
    for (k, est, hp) in [
        (50_000.0, 20.0, 50.0),
        (50_000.0, 100.0, 50.0),
        (50_000.0, 300.0, 50.0),
        (50_000.0, 1000.0, 50.0),
        (50_000.0, 300.0, 20.0),
        (50_000.0, 300.0, 150.0),
        (200_000.0, 300.0, 20.0),
        (200_000.0, 300.0, 50.0),
        (200_000.0, 300.0, 150.0),
    ] {
        let mut p = ucm_robots::scenario::tuned_params();
        p.stiffness.estimate_bandwidth = est;
        p.stiffness.damping_highpass = hp;
        let r = run(ScenarioOptions {
            stiffness: k,
            params: Some(p),
            ..ScenarioOptions::default()
        });
        row(format!("exp1 {k} estimate {est} high-pass {hp}"), &r);
    }
    println!("\nRK4 substeps: 2 (default) against 10, sensor");
    for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        for substeps in [2, 10] {
            let r = on(
                &s,
                ScenarioOptions {
                    substeps,
                    ..ScenarioOptions::default()
                },
            );
            row(format!("{} substeps {substeps}", s.name), &r);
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
