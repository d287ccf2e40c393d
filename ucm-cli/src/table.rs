//! `ucm simulate table --urdf FILE --base LINK --tip LINK [...]`: the table task of
//! `ucm_robots::table` on any URDF arm, built with `ArmScenario::builder` (the library route of
//! `examples/custom_arm.rs`), the gains of the URDF rule (`ucm_kinematics::for_chain`) and,
//! unless `--q0` is given, the default start configuration `ucm_robots::table::default_q0`
//! (IK to a point in front of the base). Options: `--task position|pose`, `--force-source
//! sensor|rfob`, `--inertia-scale S`, `--force N`, `--stiffness K`, `--damping D`,
//! `--torque-rate-limit R`, `--ft-noise N`, `--seed`.

use ucm_robots::arm::{ArmError, ArmOptions, ArmRobot, ArmScenario, ArmTask, run_arm_scenario};
use ucm_robots::record::RunRecord;
use ucm_robots::sim::ForceFeed;
use ucm_robots::table::{TABLE_BELOW, table_metrics};

use crate::CliError;
use crate::args::parse_list;
use crate::simulate::Args;

/// The scenario of `ucm simulate table` from the command line, checked (every error names the
/// option), and the options of the run.
pub fn table_scenario(a: &Args) -> Result<(ArmScenario, ArmOptions), CliError> {
    let need = |v: &Option<String>, name: &str| {
        v.clone()
            .ok_or_else(|| CliError(format!("`ucm simulate table` needs --{name}")))
    };
    let path = a
        .urdf
        .clone()
        .ok_or_else(|| CliError("`ucm simulate table` needs --urdf FILE".into()))?;
    let base = need(&a.base, "base LINK")?;
    let tip = need(&a.tip, "tip LINK")?;
    for (name, given) in [
        ("--initial-offset", a.initial_offset.is_some()),
        ("--nominal-stiffness", a.nominal_stiffness.is_some()),
        ("--delay-ticks", a.delay_ticks.is_some()),
        ("--jitter", a.jitter.is_some()),
        ("--drop-rate", a.drop_rate.is_some()),
        ("--encoder-lines", a.encoder_lines.is_some()),
        ("--torque-limit", a.torque_limit.is_some()),
        ("--duration", a.duration.is_some()),
        ("--table1", a.table1),
        ("--model", a.model.is_some()),
        ("--preset", a.preset.is_some()),
        ("--exact-velocity", a.exact_velocity),
        ("--friction-scale", a.friction_scale.is_some()),
    ] {
        if given {
            return Err(CliError(format!(
                "{name} is not supported by `ucm simulate table`"
            )));
        }
    }
    let task = match a.task.as_deref().unwrap_or("pose") {
        "pose" => ArmTask::Pose,
        "position" => ArmTask::Position,
        other => {
            return Err(CliError(format!(
                "--task must be `position` or `pose`, got `{other}`"
            )));
        }
    };
    let force_source = match a.force_source.as_str() {
        "sensor" => ForceFeed::Sensor,
        "rfob" => ForceFeed::Rfob,
        other => {
            return Err(CliError(format!(
                "--force-source must be `sensor` or `rfob` for `ucm simulate table`, got `{other}`"
            )));
        }
    };
    let model = crate::args::load(&path, false)?;
    for w in model.warnings() {
        eprintln!("warning: {}: {w}", path.display());
    }
    let mut b = ArmScenario::builder(path.as_path(), base, tip)
        .task(task)
        .table_below(TABLE_BELOW);
    if let Some(text) = &a.q0 {
        b = b.q0(parse_list("q0", text)?);
    }
    if let Some(f) = a.force {
        b = b.press(f);
    }
    if let Some(k) = a.stiffness {
        b = b.stiffness(k);
    }
    if let Some(d) = a.damping {
        b = b.damping(d);
    }
    if let Some(r) = a.torque_rate_limit {
        b = b.torque_rate_limit(r);
    }
    // The builder's errors name its setters; on the command line they are options.
    let s = b.build().map_err(|e| match e {
        ArmError::Length {
            what: "q0",
            expected,
            got,
        } => CliError(format!(
            "--q0 has {got} values, the chain {} → {} has {expected} joints",
            a.base.as_deref().unwrap_or_default(),
            a.tip.as_deref().unwrap_or_default()
        )),
        ArmError::JointLimit {
            index,
            joint,
            value,
            lower,
            upper,
        } => CliError(format!(
            "--q0: value {} ({value}) is outside the limits [{lower}, {upper}] of joint '{joint}'",
            index + 1
        )),
        ArmError::Field {
            field,
            value,
            expected,
        } => {
            let option = match field {
                "press" => "--force",
                "stiffness" => "--stiffness",
                "damping" => "--damping",
                "torque_rate_limit" => "--torque-rate-limit",
                "q0" => "--q0",
                other => other,
            };
            CliError(format!("{option} = {value}: {expected}"))
        }
        other => CliError(other.to_string()),
    })?;
    let robot = ArmRobot::load(&s)?;
    let gains = s.rule_gains(&robot)?;
    for w in &gains.warnings {
        eprintln!("warning: {w}");
    }
    let mut o = ArmOptions {
        seed: a.seed,
        force_source,
        ..ArmOptions::default()
    };
    if let Some(scale) = a.inertia_scale {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(CliError(format!(
                "--inertia-scale must be finite and > 0, got {}",
                crate::Num(scale),
            )));
        }
        o.inertia_scale = scale;
    }
    if let Some(n) = a.ft_noise {
        if !(n.is_finite() && n >= 0.0) {
            return Err(CliError(format!(
                "--ft-noise must be finite and >= 0 N, got {}",
                crate::Num(n),
            )));
        }
        o.sensor.noise_sigma = n;
    }
    if a.no_supervisor {
        o.supervisor = ucm_robots::sim::Supervision::Off;
    }
    Ok((s, o))
}

/// Runs the table task for `ucm simulate table`; the record carries the table metrics
/// (`contact_rms_tangential_error_m`, `torque_rate_max_nm_s`, `torque_rate_p99_nm_s`).
pub fn run_table(a: &Args) -> Result<RunRecord, CliError> {
    let (s, o) = table_scenario(a)?;
    let mut rec = run_arm_scenario(&s, &o)?;
    table_metrics(&mut rec);
    Ok(rec)
}
