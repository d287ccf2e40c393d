//! Stiff-contact probe (a tuning tool for issue 12 item 2): one run of a pantograph scenario
//! with the knobs of the contact-stiffness scheduling and the measurement chain set by
//! environment variables, printing the metrics and the force error in 50 ms windows.
//!
//! `KE=200000 SRC=sensor cargo run --release -p ucm-robots --example stiff_probe -- exp1`
//! Variables: `KE` (N/m), `SRC` (sensor|rfob|ideal), `SBW` (sensor filter, rad/s), `VB`
//! (velocity bandwidth, rad/s), `EB`, `HP`, `MR`, `DVB`, `DS` (estimate bandwidth, damping
//! high-pass, max ratio, damping-velocity bandwidth, damping scale), `FT` (contact-force fault time, s), `REG` (fwd|rev|geo), `RB` (release bandwidth),
//! `DELAY` (ticks), `GAMMA`, `BETA` (RFOB friction rate, inertia fraction), `IS`, `FS` (inertia,
//! friction scale), `SEED`, `NOSCHED=1`, `NOSUP=1`, `EXACTV=1`, `WIN=1` (print the windows).
use ucm_robots::record::columns as col;
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario, tuned_params};
use ucm_robots::sim::Supervision;

fn env(name: &str) -> Option<f64> {
    std::env::var(name).ok().map(|v| v.parse().expect("number"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scenario = match args.first().map(String::as_str).unwrap_or("exp1") {
        "exp2" => Scenario::exp2(),
        "exp3" => Scenario::exp3(),
        _ => Scenario::exp1(),
    };
    let src = std::env::var("SRC").unwrap_or_else(|_| "sensor".into());
    let mut opts = ScenarioOptions {
        force_source: match src.as_str() {
            "rfob" => ForceFeed::Rfob,
            "ideal" => ForceFeed::Ideal,
            _ => ForceFeed::Sensor,
        },
        ..ScenarioOptions::default()
    };
    if let Some(k) = env("KE") {
        opts.stiffness = k;
    }
    if let Some(v) = env("SBW") {
        opts.sensor.bandwidth = v;
    }
    if let Some(v) = env("VB") {
        opts.velocity_bandwidth = v;
    }
    if let Some(v) = env("SEED") {
        opts.seed = v as u64;
    }
    if let Some(v) = env("DUR") {
        opts.duration = Some(v);
    }
    let mut p = tuned_params();
    if let Some(v) = env("EB") {
        p.stiffness.estimate_bandwidth = v;
    }
    if let Some(v) = env("HP") {
        p.stiffness.damping_highpass = v;
    }
    if let Some(v) = env("MR") {
        p.stiffness.max_ratio = v;
    }
    if let Some(v) = env("DVB") {
        p.stiffness.damping_velocity_bandwidth = Some(v);
    }
    if let Some(v) = env("DELAY") {
        opts.delay_ticks = v as usize;
    }
    if let Some(v) = env("GAMMA") {
        p.rfob_friction.rate = v;
    }
    if let Some(v) = env("BETA") {
        p.rfob_inertia_fraction = v;
    }
    if let Some(v) = env("IS") {
        opts.inertia_scale = v;
    }
    if let Some(v) = env("FS") {
        opts.friction_scale = v;
    }
    if let Some(v) = env("RB") {
        p.stiffness.release_bandwidth = v;
    }
    if let Some(v) = env("DS") {
        p.stiffness.damping_scale = v;
    }
    if let Ok(v) = std::env::var("REG") {
        p.stiffness.regression = match v.as_str() {
            "rev" => ucm_core::StiffnessRegression::PositionOnForce,
            "geo" => ucm_core::StiffnessRegression::Geometric,
            _ => ucm_core::StiffnessRegression::ForceOnPosition,
        };
    }
    if std::env::var("NOSCHED").is_ok() {
        p.stiffness.enabled = false;
    }
    opts.exact_velocity = std::env::var("EXACTV").is_ok();
    if std::env::var("NOSUP").is_ok() {
        opts.supervisor = Supervision::Off;
    }
    if let Some(v) = env("FT") {
        let mut l = scenario.safety_limits();
        l.contact_force_fault_time = v;
        opts.supervisor = Supervision::Limits(l);
    }
    opts.params = Some(p);
    let r = run_scenario(&scenario, &opts).expect("run");
    let g = |k: &str| r.metrics.get(k).copied().unwrap_or(f64::NAN);
    println!(
        "ferr {:.4} peak {:.3} free {:.3e} faults {} div {} {:?}",
        g("force_rms_error_rel"),
        g("peak_force_ratio"),
        g("free_rms_position_error_m"),
        g("fault_ticks"),
        r.flags.get("diverged").copied().unwrap_or(false),
        r.supervisor_faults
            .first()
            .map(|f| (f.time_s, f.detail.clone())),
    );
    if std::env::var("WIN").is_ok() {
        let t = &r.time;
        let f = r.column(&col::force("y")).unwrap();
        let fr = r.column(&col::force_ref_pos("y")).unwrap();
        let m = r.column(&col::mode("y")).unwrap();
        let mut w0 = 0.0;
        let (mut s, mut n) = (0.0, 0);
        for i in 0..t.len() {
            if t[i] >= w0 + 0.05 {
                if n > 0 {
                    println!(
                        "  [{:.2}] rms {:.3} N  ({} force ticks)",
                        w0,
                        (s / n as f64).sqrt(),
                        n
                    );
                }
                w0 += 0.05;
                s = 0.0;
                n = 0;
            }
            if m[i] != 0.0 {
                s += (f[i] - fr[i]).powi(2);
                n += 1;
            }
        }
    }
}
