//! `ucm simulate table --urdf FILE --base LINK --tip LINK [...]`: the table task of
//! `ucm_robots::table` on any URDF arm, with the gains of the URDF rule
//! (`ucm_kinematics::for_chain`) and, unless `--q0` is given, the default start
//! configuration `ucm_robots::table::default_q0` (IK to a point in front of the base).
//!
//! It runs on the existing arm simulation (`ucm_robots::arm::run_arm_scenario`), whose
//! scenario type takes `'static` strings and `fn` pointers: this one-run-per-process command
//! leaks the URDF text once and hands the derived gains over through a process-wide
//! `OnceLock`. Supported so far: `--task pose`, `--force-source sensor`.

use std::sync::OnceLock;

use ucm_core::UmcParams;
use ucm_kinematics::{Axis, ChainDynamics, SerialChain, for_chain};
use ucm_robots::arm::{ArmOptions, ArmScenario, ArmTask, run_arm_scenario};
use ucm_robots::record::RunRecord;
use ucm_robots::sim::RefSample;
use ucm_robots::table::{
    TABLE_BELOW, TABLE_DAMPING, TABLE_DURATION, TABLE_FORCE, TABLE_STIFFNESS,
    contact_rms_tangential_error, default_q0, table_obstacle, table_reference, torque_rate_stats,
};

use crate::CliError;
use crate::args::{load, parse_list};
use crate::simulate::Args;

const POSE: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];
/// Control period of the table task, s (1 kHz, the Franka and UR real-time rate).
const DT: f64 = 1e-3;

static PARAMS: OnceLock<UmcParams> = OnceLock::new();
static FORCE: OnceLock<f64> = OnceLock::new();
static SURFACE: OnceLock<f64> = OnceLock::new();

fn params(_: usize, _: usize) -> UmcParams {
    PARAMS
        .get()
        .cloned()
        .unwrap_or_else(|| UmcParams::new(0, 0))
}

fn reference(t: f64, x0: &[f64], r: &mut RefSample) {
    table_reference(t, x0, *FORCE.get().unwrap_or(&TABLE_FORCE), r)
}

fn obstacle(p: [f64; 3]) -> ucm_robots::environment::Obstacle {
    let k = *SURFACE.get().unwrap_or(&TABLE_STIFFNESS);
    table_obstacle(p, TABLE_BELOW, k, TABLE_DAMPING)
}

/// Runs the table task for `ucm simulate table`.
pub fn run_table(a: &Args) -> Result<RunRecord, CliError> {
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
        ("--inertia-scale", a.inertia_scale.is_some()),
        ("--damping", a.damping.is_some()),
        ("--nominal-stiffness", a.nominal_stiffness.is_some()),
        ("--delay-ticks", a.delay_ticks.is_some()),
        ("--jitter", a.jitter.is_some()),
        ("--drop-rate", a.drop_rate.is_some()),
        ("--encoder-lines", a.encoder_lines.is_some()),
        ("--torque-limit", a.torque_limit.is_some()),
        ("--duration", a.duration.is_some()),
        ("--table1", a.table1),
        ("--model", a.model.is_some()),
        (
            "--force-source other than sensor",
            a.force_source != "sensor",
        ),
        (
            "--task other than pose",
            a.task.as_deref().is_some_and(|t| t != "pose"),
        ),
    ] {
        if given {
            return Err(CliError(format!(
                "{name} is not supported by `ucm simulate table` yet"
            )));
        }
    }
    let force = a.force.unwrap_or(TABLE_FORCE);
    if !(force.is_finite() && force > 0.0) {
        return Err(CliError(format!(
            "--force must be finite and > 0 N, got {force}"
        )));
    }
    let stiffness = a.stiffness.unwrap_or(TABLE_STIFFNESS);
    if !(stiffness.is_finite() && stiffness > 0.0) {
        return Err(CliError(format!(
            "--stiffness must be finite and > 0 N/m, got {stiffness}"
        )));
    }
    let rate = a.torque_rate_limit.unwrap_or(f64::INFINITY);
    if rate.is_nan() || rate <= 0.0 {
        return Err(CliError(format!(
            "--torque-rate-limit must be > 0 N·m/s, got {rate}"
        )));
    }
    let urdf =
        std::fs::read_to_string(&path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    let model = load(&path, false)?;
    for w in model.warnings() {
        eprintln!("warning: {}: {w}", path.display());
    }
    let chain = SerialChain::new(&model, &base, &tip)?;
    let n = chain.dof();
    let q0 = match &a.q0 {
        Some(text) => {
            let q = parse_list("q0", text)?;
            if q.len() != n {
                return Err(CliError(format!(
                    "--q0 has {} values, the chain {base} → {tip} has {n} joints",
                    q.len()
                )));
            }
            for (i, (x, l)) in q.iter().zip(chain.limits()).enumerate() {
                if *x < l.lower || *x > l.upper {
                    return Err(CliError(format!(
                        "--q0: value {} ({x}) is outside the limits [{}, {}] of joint '{}'",
                        i + 1,
                        l.lower,
                        l.upper,
                        chain.joint_names()[i]
                    )));
                }
            }
            q
        }
        None => default_q0(&chain).map_err(|e| CliError(format!("default q0 (IK): {e}")))?,
    };
    let dynamics = ChainDynamics::new(&model, &chain)?;
    let gains = for_chain(&dynamics, &chain, &q0, DT, &POSE)
        .map_err(|e| CliError(format!("gain rule: {e}")))?;
    for w in &gains.warnings {
        eprintln!("warning: {w}");
    }
    let mut p = gains.params;
    p.torque_rate_limit = vec![rate; n];
    let set = PARAMS.set(p).is_ok() && FORCE.set(force).is_ok() && SURFACE.set(stiffness).is_ok();
    if !set {
        return Err(CliError("the table task runs once per process".into()));
    }
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let s = ArmScenario {
        name: "table",
        urdf: leak(urdf),
        base: leak(base),
        tip: leak(tip),
        tool_z: 0.0,
        q0,
        task: ArmTask::Pose,
        obstacle,
        reference,
        duration: TABLE_DURATION,
        dt: DT,
        params,
        force_axis: 2,
    };
    let o = ArmOptions {
        seed: a.seed,
        ..ArmOptions::default()
    };
    let mut rec = run_arm_scenario(&s, &o)?;
    if let Some(e) = contact_rms_tangential_error(&rec, 1.0) {
        rec.metrics
            .insert("contact_rms_tangential_error_m".into(), e);
    }
    if let Some((max, p99)) = torque_rate_stats(&rec) {
        rec.metrics.insert("torque_rate_max_nm_s".into(), max);
        rec.metrics.insert("torque_rate_p99_nm_s".into(), p99);
    }
    Ok(rec)
}
