//! The supervisor (`ucm_core::Supervisor`) in the simulation loop: the nominal runs never trip
//! it and keep their metrics; each fault (contact-force cap, free-motion speed, a late tick for
//! the watchdog) latches in closed loop, the output goes safe, and `resume()` brings the
//! controller back.

use ucm_core::{Fault, SafetyLimits};
use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario, run_with};
use ucm_robots::sim::{Observation, StepInfo, Supervision, TaskController, UmcController};

/// A controller that makes one tick late (period × `late_factor` at `late_at`) and calls
/// `resume()` at `resume_at`.
struct Inject<C> {
    inner: C,
    late_at: Option<f64>,
    late_factor: f64,
    resume_at: Option<f64>,
    resumed: Vec<(f64, Option<Fault>)>,
}

impl<C: TaskController> Inject<C> {
    fn new(inner: C) -> Self {
        Self {
            inner,
            late_at: None,
            late_factor: 10.0,
            resume_at: None,
            resumed: Vec::new(),
        }
    }
}

impl<C: TaskController> TaskController for Inject<C> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn wants_force(&self) -> bool {
        self.inner.wants_force()
    }
    fn supervised(&self) -> bool {
        self.inner.supervised()
    }
    fn resume(&mut self) -> Option<Fault> {
        self.inner.resume()
    }
    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        if self.resume_at.is_some_and(|t| obs.t >= t) {
            self.resume_at = None;
            let f = self.inner.resume();
            self.resumed.push((obs.t, f));
        }
        if self.late_at.is_some_and(|t| obs.t >= t) {
            self.late_at = None;
            let late = Observation {
                dt: obs.dt * self.late_factor,
                ..*obs
            };
            return self.inner.step(&late, torque);
        }
        self.inner.step(obs, torque)
    }
}

/// The supervised UMC of `run_scenario` with `limits`.
fn supervised(scenario: &Scenario, opts: &ScenarioOptions, limits: SafetyLimits) -> UmcController {
    let plant = ucm_robots::pantograph::PantographPlant::new(scenario.plant);
    let params = scenario.controller_params(opts, &plant);
    UmcController::new(plant, opts.inertia_scale, params)
        .unwrap()
        .supervised(Some(limits))
        .unwrap()
}

fn col<'a>(r: &'a RunRecord, name: &str) -> &'a [f64] {
    r.column(name).unwrap()
}

/// Index of the first sample at or after `t`.
fn at(r: &RunRecord, t: f64) -> usize {
    r.time.iter().position(|&s| s >= t).unwrap()
}

fn tool_speed(r: &RunRecord, k: usize) -> f64 {
    let dt = r.time[k + 1] - r.time[k];
    let (x, y) = (col(r, "x"), col(r, "y"));
    ((x[k + 1] - x[k]).powi(2) + (y[k + 1] - y[k]).powi(2)).sqrt() / dt
}

/// The six paper runs latch no fault under the default limits, and their metrics are those of
/// the bare controller, bit for bit (the supervisor only watches).
#[test]
fn nominal_paper_runs_never_trip_and_keep_their_metrics() {
    for scenario in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        for feed in [ForceFeed::Sensor, ForceFeed::Rfob] {
            let opts = ScenarioOptions {
                force_source: feed,
                ..ScenarioOptions::default()
            };
            let sup = run_scenario(&scenario, &opts).unwrap();
            let bare = run_scenario(
                &scenario,
                &ScenarioOptions {
                    supervisor: Supervision::Off,
                    ..opts.clone()
                },
            )
            .unwrap();
            assert!(sup.supervised && !bare.supervised);
            assert!(
                sup.supervisor_faults.is_empty(),
                "{} {}: {:?}",
                scenario.name,
                feed.name(),
                sup.supervisor_faults
            );
            // Bit for bit (NaN metrics compare equal as bits).
            let bits = |r: &RunRecord| -> Vec<(String, u64)> {
                r.metrics
                    .iter()
                    .map(|(k, v)| (k.clone(), v.to_bits()))
                    .collect()
            };
            assert_eq!(bits(&sup), bits(&bare), "{} {}", scenario.name, feed.name());
            for (name, c) in &sup.columns {
                let b = &bare.columns[name];
                assert!(
                    c.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()) && c.len() == b.len(),
                    "{} {}: column {name} differs",
                    scenario.name,
                    feed.name()
                );
            }
        }
    }
}

/// A contact-force cap below the force reference (1.5 N against F⁺ = 2 ± 0.6 N) latches at the
/// first contact; the output is safe (finite, within the torque limit, the robot comes to rest
/// against the wall instead of regulating 2 N); after `resume()` the controller runs again and
/// the cap latches again at the next contact.
#[test]
fn contact_force_cap_latches_goes_safe_and_resumes() {
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    let limits = SafetyLimits {
        contact_force_fault: 1.5,
        ..scenario.safety_limits()
    };
    let mut ctrl = Inject::new(supervised(&scenario, &opts, limits));
    ctrl.resume_at = Some(1.6);
    let limit = tuned_limit(&scenario, &opts);
    let r = run_with(&scenario, &opts, &mut ctrl, &limit).unwrap();
    println!("faults: {:?}", r.supervisor_faults);
    assert_eq!(r.supervisor_faults.len(), 2, "{:?}", r.supervisor_faults);
    let (f1, f2) = (&r.supervisor_faults[0], &r.supervisor_faults[1]);
    assert_eq!(f1.kind, "contact_force");
    assert_eq!(f2.kind, "contact_force");
    // The first latch is in the first contact episode, the second after the resume, in the
    // second episode.
    let contact = col(&r, "contact");
    let first_contact = r.time[contact.iter().position(|&c| c > 0.5).unwrap()];
    assert!(f1.time_s >= first_contact && f1.time_s < first_contact + 0.3);
    assert!(f2.time_s > 1.6);
    assert_eq!(ctrl.resumed.len(), 1);
    assert!(matches!(
        ctrl.resumed[0].1,
        Some(Fault::ContactForce { .. })
    ));
    // Safe output from the latch to the resume: every tick flagged, torque finite and within
    // the drive's limit, and the robot at rest (the safe damping) before the resume.
    let (fault, tau1, tau2) = (col(&r, "fault"), col(&r, "tau1"), col(&r, "tau2"));
    let (k1, kr, k2) = (at(&r, f1.time_s), at(&r, 1.6), at(&r, f2.time_s));
    assert!(fault[k1..kr].iter().all(|&f| f == 1.0));
    assert!(
        fault[kr..k2].iter().all(|&f| f == 0.0),
        "running again after resume()"
    );
    for k in k1..kr {
        assert!(tau1[k].is_finite() && tau1[k].abs() <= limit[0] + 1e-12);
        assert!(tau2[k].is_finite() && tau2[k].abs() <= limit[1] + 1e-12);
    }
    let v_rest = tool_speed(&r, at(&r, 1.55));
    println!("tool speed 50 ms before the resume: {v_rest:.3e} m/s");
    assert!(
        v_rest < 1e-3,
        "not at rest under the safe output: {v_rest} m/s"
    );
    // Tracking between the resume and the next contact: the robot, which rested against the
    // wall while the reference moved 6 cm away, follows the reference again (the soft start
    // takes the error down from where it was at the resume).
    let err = |t: f64| {
        let k = at(&r, t);
        ((col(&r, "x")[k] - col(&r, "x_ref")[k]).powi(2)
            + (col(&r, "y")[k] - col(&r, "y_ref")[k]).powi(2))
        .sqrt()
    };
    let (e0, e1, e2) = (err(1.6), err(1.95), err(2.3));
    println!(
        "position error at the resume {e0:.3e} m, 0.35 s later {e1:.3e} m, 0.7 s later {e2:.3e} m"
    );
    assert!(
        e1 < 0.2 * e0 && e2 < 0.5 * e1,
        "not tracking after resume()"
    );
}

/// A free-motion speed limit below the reference's speed (0.05 m/s; the path reaches 0.126 m/s)
/// latches in free motion; the safe damping brings the robot to rest.
#[test]
fn free_motion_speed_latches_and_the_robot_stops() {
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions {
        supervisor: Supervision::Limits(SafetyLimits {
            free_speed_fault: 0.05,
            ..scenario.safety_limits()
        }),
        ..ScenarioOptions::default()
    };
    let r = run_scenario(&scenario, &opts).unwrap();
    println!("faults: {:?}", r.supervisor_faults);
    assert_eq!(r.supervisor_faults.len(), 1);
    let f = &r.supervisor_faults[0];
    assert_eq!(f.kind, "speed");
    let k = at(&r, f.time_s);
    assert_eq!(col(&r, "contact")[k], 0.0, "free motion");
    assert!(col(&r, "fault")[k..].iter().all(|&v| v == 1.0));
    let v_latch = tool_speed(&r, k);
    let v_later = tool_speed(&r, at(&r, f.time_s + 0.5));
    println!("tool speed at the latch {v_latch:.3e} m/s, 0.5 s later {v_later:.3e} m/s");
    assert!(v_latch > 0.04);
    assert!(v_later < 1e-3);
    assert!(!r.flags["diverged"]);
}

/// One tick 10 periods late latches the watchdog; the output is safe until `resume()`, after
/// which the controller tracks and regulates as before: the metrics of the rest of the run match
/// the nominal run's.
#[test]
fn late_tick_trips_the_watchdog_and_resume_restores_control() {
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    let mut ctrl = Inject::new(supervised(&scenario, &opts, scenario.safety_limits()));
    ctrl.late_at = Some(0.5);
    ctrl.resume_at = Some(0.7);
    let limit = tuned_limit(&scenario, &opts);
    let r = run_with(&scenario, &opts, &mut ctrl, &limit).unwrap();
    println!("faults: {:?}", r.supervisor_faults);
    assert_eq!(r.supervisor_faults.len(), 1);
    assert_eq!(r.supervisor_faults[0].kind, "period");
    assert!((r.supervisor_faults[0].time_s - 0.5).abs() < 1e-3);
    assert!(matches!(ctrl.resumed[0].1, Some(Fault::Period { .. })));
    let fault = col(&r, "fault");
    let (k1, kr) = (at(&r, 0.5), at(&r, 0.7));
    assert!(fault[k1..kr].iter().all(|&f| f == 1.0));
    assert!(fault[kr..].iter().all(|&f| f == 0.0));
    // After the resume: the second contact episode regulates the force as the nominal run does.
    let nominal = run_scenario(&scenario, &opts).unwrap();
    let window = |rec: &RunRecord| {
        let (fy, fr, mode) = (col(rec, "fy"), col(rec, "fy_ref_pos"), col(rec, "mode_y"));
        let (mut se, mut sr) = (0.0, 0.0);
        for k in at(rec, 2.0)..rec.time.len() {
            if mode[k] > 0.5 {
                se += (fy[k] - fr[k]).powi(2);
                sr += fr[k].powi(2);
            }
        }
        (se / sr).sqrt()
    };
    let (after, nom) = (window(&r), window(&nominal));
    println!("force error from 2 s on: after resume {after:.4}, nominal {nom:.4}");
    assert!((after - nom).abs() < 0.2 * nom, "{after} vs {nom}");
}

fn tuned_limit(scenario: &Scenario, opts: &ScenarioOptions) -> Vec<f64> {
    let plant = ucm_robots::pantograph::PantographPlant::new(scenario.plant);
    scenario.controller_params(opts, &plant).torque_limit
}
