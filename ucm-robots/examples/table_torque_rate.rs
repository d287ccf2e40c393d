//! Where the torque-rate noise of the Panda table task comes from (issue 13, item 8): the table
//! task of `ucm simulate table` on the shipped Panda, with the rule gains, run with each noise
//! source turned off in turn, and printed as a Markdown table (docs/bring-your-own-robot.md).
//!
//! `cargo run --release -p ucm-robots --example table_torque_rate [-- --velocity-bandwidth W]
//! [--dob-bandwidth G] [--sigma-bandwidth S] [--k K] [--task position|pose]
//! [--urdf FILE --base LINK --tip LINK]`: the gains' DOB and σ-observer bandwidth
//! `G` rad/s (default: the rule's), `K` of (24) capped at `K` 1/s and the velocity-estimate bandwidth `W` rad/s (default:
//! `ArmOptions`'), for trying other settings.

use ucm_robots::arm::{
    ArmGains, ArmOptions, ArmRobot, ArmScenario, ArmTask, PANDA_URDF, UrdfSource, run_arm_scenario,
};
use ucm_robots::table::table_metrics;

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = match arg(&args, "--task").as_deref() {
        Some("position") => ArmTask::Position,
        _ => ArmTask::Pose,
    };
    let robot = match (
        arg(&args, "--urdf"),
        arg(&args, "--base"),
        arg(&args, "--tip"),
    ) {
        (Some(f), Some(b), Some(t)) => (UrdfSource::File(f.into()), b, t),
        _ => (
            UrdfSource::Text(PANDA_URDF.into()),
            "panda_link0".into(),
            "panda_link8".into(),
        ),
    };
    let s = ArmScenario::builder(robot.0, robot.1, robot.2)
        .task(task)
        .build()?;
    let mut s = s;
    let (g, k, gs) = (
        arg(&args, "--dob-bandwidth"),
        arg(&args, "--k"),
        arg(&args, "--sigma-bandwidth"),
    );
    if g.is_some() || k.is_some() || gs.is_some() {
        let mut p = s.controller_params(&ArmRobot::load(&s)?)?;
        if let Some(gs) = &gs {
            p.sigma_bandwidth.fill(gs.parse()?);
        }
        if let Some(g) = g {
            let g: f64 = g.parse()?;
            p.dob_bandwidth.fill(g);
            if gs.is_none() {
                p.sigma_bandwidth.fill(g);
            }
        }
        if let Some(k) = k {
            let k: f64 = k.parse()?;
            for (ki, ci) in p.k.iter_mut().zip(p.c.iter_mut()) {
                *ki = ki.min(k);
                *ci = ci.min(*ki / 2.0);
            }
        }
        s.gains = ArmGains::Params(p);
    }
    let mut base = ArmOptions::default();
    if let Some(w) = arg(&args, "--velocity-bandwidth") {
        base.velocity_bandwidth = w.parse()?;
    }
    let fine = 2f64.powi(52);
    let cases: [(&str, f64, f64); 4] = [
        (
            "all sources on",
            base.encoder_counts,
            base.sensor.noise_sigma,
        ),
        ("encoder quantization off", fine, base.sensor.noise_sigma),
        ("F/T noise off", base.encoder_counts, 0.0),
        ("both off", fine, 0.0),
    ];
    println!(
        "| case | τ̇ p99, N·m/s | τ̇ max, N·m/s | force RMS | peak | free RMS, mm | tangential RMS, mm |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, counts, sigma) in cases {
        let mut o = base.clone();
        o.encoder_counts = counts;
        o.sensor.noise_sigma = sigma;
        let mut rec = run_arm_scenario(&s, &o)?;
        table_metrics(&mut rec);
        let m = |k: &str| rec.metrics.get(k).copied().unwrap_or(f64::NAN);
        println!(
            "| {name} | {:.0} | {:.0} | {:.4} | {:.3} | {:.4} | {:.4} |{}",
            m("torque_rate_p99_nm_s"),
            m("torque_rate_max_nm_s"),
            m("force_rms_error_rel"),
            m("peak_force_ratio"),
            m("free_rms_position_error_m") * 1e3,
            m("contact_rms_tangential_error_m") * 1e3,
            if rec.flags["diverged"] {
                " diverged"
            } else {
                ""
            }
        );
    }
    Ok(())
}
