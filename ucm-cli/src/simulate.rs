//! `ucm simulate SCENARIO [options]`: one simulated run with metrics, files and fault
//! injection.

use std::path::PathBuf;

use serde_json::json;
use ucm_plot as plot;
use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario};
use ucm_robots::output;
use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{
    ForceFeed, Scenario, ScenarioOptions, TorqueLimit, run_scenario, tuned_params,
};
use ucm_robots::sim::Supervision;

use crate::CliError;

/// Scenarios `ucm simulate` knows.
const SCENARIOS: &str = "exp1, exp2, exp3, planar2_wall, panda_table, ur5_wall, table";

/// Arguments of `ucm simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario: exp1, exp2, exp3 (the paper's pantograph experiments), planar2_wall,
    /// panda_table, ur5_wall (URDF arms), table (any URDF arm: --urdf, --base, --tip).
    pub scenario: String,
    /// `table`: the URDF file of the arm.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// `table`: base link of the chain.
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// `table`: tip link of the chain (the tool point is its origin).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// `table`: start configuration, comma-separated, rad or m (default: IK to a point in
    /// front of the base, `ucm_robots::table::default_q0`).
    #[arg(long, value_name = "a,b,...", allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// `table`: pressing force F⁺_z, N. Default 5.
    #[arg(long, value_name = "N")]
    pub force: Option<f64>,
    /// `table`: the task, `pose` (position and orientation, default) or `position` (x, y, z;
    /// orientation free, posture in the null space).
    #[arg(long, value_name = "position|pose")]
    pub task: Option<String>,
    /// `table`: per-joint torque-rate limit of the controller's output stage, N·m/s
    /// (libfranka: 1000). Default none.
    #[arg(long, value_name = "R")]
    pub torque_rate_limit: Option<f64>,
    /// Force fed to the controller: sensor (F/T model), rfob (the controller's reaction force
    /// observer), ideal (exact contact force; pantograph scenarios only). The shipped arm
    /// scenarios take only sensor; `table` takes sensor and rfob.
    #[arg(long, default_value = "sensor")]
    pub force_source: String,
    /// Start at reference + (DX, DY), m.
    #[arg(long, num_args = 2, value_names = ["DX", "DY"], allow_hyphen_values = true)]
    pub initial_offset: Option<Vec<f64>>,
    /// Write CSV, metrics JSON and plots (PNG, SVG) into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print `{"scenario": ..., "metrics": {...}}` on standard output.
    #[arg(long)]
    pub json: bool,
    /// Nominal inertia = S × true inertia.
    #[arg(long, value_name = "S")]
    pub inertia_scale: Option<f64>,
    /// Environment stiffness, N/m.
    #[arg(long, value_name = "K")]
    pub stiffness: Option<f64>,
    /// Nominal environment stiffness K_en, N/m: applies the stiffness rule of
    /// `ucm_robots::tuning` (K scaled by 5000/K_en above 5000 N/m) to the controller gains.
    #[arg(long, value_name = "K_EN")]
    pub nominal_stiffness: Option<f64>,
    /// Environment damping, N·s/m.
    #[arg(long, value_name = "D")]
    pub damping: Option<f64>,
    /// Measurement delay of encoder and force signals, control periods.
    #[arg(long, value_name = "N")]
    pub delay_ticks: Option<usize>,
    /// Period jitter: ± this fraction of the period.
    #[arg(long, value_name = "R")]
    pub jitter: Option<f64>,
    /// Probability that a controller tick is dropped.
    #[arg(long, value_name = "P")]
    pub drop_rate: Option<f64>,
    /// Encoder lines per motor revolution (quadrature, 1:19 gear); default 10000 (paper).
    #[arg(long, value_name = "LINES")]
    pub encoder_lines: Option<f64>,
    /// F/T sensor noise standard deviation, N.
    #[arg(long, value_name = "SIGMA")]
    pub ft_noise: Option<f64>,
    /// Actuator torque limit: peak or continuous (the drive's data).
    #[arg(long, value_name = "peak|continuous")]
    pub torque_limit: Option<String>,
    /// Simulated duration, s.
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Random seed of sensor noise and jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Use the paper's Table 1 gains unchanged instead of the tuned ones (with the library's
    /// algorithm choices: consistent task α, exact observers, anti-windup, soft start). Same as
    /// `--preset table1`.
    #[arg(long)]
    pub table1: bool,
    /// Controller parameters: `tuned` (default, `ucm_robots::scenario::tuned_params`),
    /// `table1` (as `--table1`), `paper-literal` (`UmcParams::paper_literal`: Table 1, the
    /// paper-literal task mode, forward-Euler observers, no anti-windup, no soft start).
    #[arg(long, value_name = "tuned|table1|paper-literal")]
    pub preset: Option<String>,
    /// Feed the controller the exact joint velocity instead of the encoder estimate (a
    /// diagnostic, not a sensor).
    #[arg(long)]
    pub exact_velocity: bool,
    /// Scale of the controller's nominal friction model against the plant's (0 = none).
    #[arg(long, value_name = "F")]
    pub friction_scale: Option<f64>,
    /// The controller's nominal inertia and friction from an identified model (JSON written
    /// by `ucm identify`) instead of the plant model. Pantograph scenarios only.
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    /// Run the bare controller, without the supervisor (`ucm_core::Supervisor`: watchdog,
    /// contact-force and free-motion speed faults), for comparison. By default every run is
    /// supervised and its latched faults are listed (`supervisor_faults` in the JSON).
    #[arg(long)]
    pub no_supervisor: bool,
}

fn finite(name: &str, v: Option<f64>) -> Result<Option<f64>, CliError> {
    match v {
        Some(x) if !x.is_finite() => Err(CliError(format!(
            "--{name} must be finite, got {}",
            crate::Num(x)
        ))),
        other => Ok(other),
    }
}

fn pantograph(scenario: Scenario, a: &Args) -> Result<RunRecord, CliError> {
    let mut o = ScenarioOptions {
        seed: a.seed,
        ..ScenarioOptions::default()
    };
    o.force_source = match a.force_source.as_str() {
        "sensor" => ForceFeed::Sensor,
        "rfob" => ForceFeed::Rfob,
        "ideal" => ForceFeed::Ideal,
        other => {
            return Err(CliError(format!(
                "--force-source must be sensor, rfob or ideal, got `{other}`"
            )));
        }
    };
    if let Some(v) = &a.initial_offset {
        let (dx, dy) = (v[0], v[1]);
        if !(dx.is_finite() && dy.is_finite()) {
            return Err(CliError("--initial-offset must be finite".into()));
        }
        o.initial_offset = Some([dx, dy]);
    }
    if let Some(s) = finite("inertia-scale", a.inertia_scale)? {
        use ucm_robots::scenario::{MAX_INERTIA_SCALE, MIN_INERTIA_SCALE};
        if !(MIN_INERTIA_SCALE..=MAX_INERTIA_SCALE).contains(&s) {
            return Err(CliError(format!(
                "--inertia-scale must be in [{MIN_INERTIA_SCALE}, {MAX_INERTIA_SCALE}], got {}",
                crate::Num(s),
            )));
        }
        o.inertia_scale = s;
    }
    if let Some(f) = finite("friction-scale", a.friction_scale)? {
        if !(0.0..=100.0).contains(&f) {
            return Err(CliError(format!(
                "--friction-scale must be in [0, 100], got {}",
                crate::Num(f),
            )));
        }
        o.friction_scale = f;
    }
    o.exact_velocity = a.exact_velocity;
    if let Some(k) = finite("stiffness", a.stiffness)? {
        o.stiffness = k;
    }
    if let Some(d) = finite("damping", a.damping)? {
        o.damping = d;
    }
    if let Some(k) = finite("nominal-stiffness", a.nominal_stiffness)? {
        o.nominal_stiffness = Some(k);
    }
    if let Some(n) = a.delay_ticks {
        if n > 1000 {
            return Err(CliError(format!(
                "--delay-ticks {n} is unreasonable (max 1000)"
            )));
        }
        o.delay_ticks = n;
    }
    if let Some(j) = finite("jitter", a.jitter)? {
        o.jitter = j;
    }
    if let Some(p) = finite("drop-rate", a.drop_rate)? {
        o.drop_rate = p;
    }
    if let Some(l) = finite("encoder-lines", a.encoder_lines)? {
        use ucm_robots::scenario::MAX_ENCODER_LINES;
        if !(1.0..=MAX_ENCODER_LINES).contains(&l) {
            return Err(CliError(format!(
                "--encoder-lines must be in [1, {MAX_ENCODER_LINES:e}], got {}",
                crate::Num(l),
            )));
        }
        o.encoder.lines_per_rev = l;
    }
    if let Some(s) = finite("ft-noise", a.ft_noise)? {
        use ucm_robots::scenario::MAX_FT_NOISE;
        if !(0.0..=MAX_FT_NOISE).contains(&s) {
            return Err(CliError(format!(
                "--ft-noise must be in [0, {MAX_FT_NOISE}] N, got {}",
                crate::Num(s),
            )));
        }
        o.sensor.noise_sigma = s;
    }
    if let Some(t) = &a.torque_limit {
        o.torque_limit = match t.as_str() {
            "peak" => TorqueLimit::Peak,
            "continuous" => TorqueLimit::Continuous,
            other => {
                return Err(CliError(format!(
                    "--torque-limit must be peak or continuous, got `{other}`"
                )));
            }
        };
    }
    if let Some(d) = finite("duration", a.duration)? {
        if !(d > 0.0 && d <= 600.0) {
            return Err(CliError(format!(
                "--duration must be in (0, 600] s, got {}",
                crate::Num(d),
            )));
        }
        o.duration = Some(d);
    }
    if a.no_supervisor {
        o.supervisor = Supervision::Off;
    }
    o.params = Some(match (a.preset.as_deref(), a.table1) {
        (None | Some("tuned"), false) => tuned_params(),
        (None | Some("table1"), true) | (Some("table1"), false) => {
            ucm_core::UmcParams::paper_table1()
        }
        (Some("paper-literal"), false) => ucm_core::UmcParams::paper_literal(),
        (Some(p @ ("tuned" | "paper-literal")), true) => {
            return Err(CliError(format!(
                "--table1 and --preset {p} exclude each other"
            )));
        }
        (Some(other), _) => {
            return Err(CliError(format!(
                "--preset must be tuned, table1 or paper-literal, got `{other}`"
            )));
        }
    });
    let Some(path) = &a.model else {
        return Ok(run_scenario(&scenario, &o)?);
    };
    if a.inertia_scale.is_some() {
        return Err(CliError(
            "--model and --inertia-scale exclude each other".into(),
        ));
    }
    let model = ucm_ident::IdentifiedModel::load(path)
        .map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    let dynamics = model
        .dynamics()
        .map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    if dynamics.dof() != 2 {
        return Err(CliError(format!(
            "{}: the model has {} joints, the pantograph 2",
            path.display(),
            dynamics.dof()
        )));
    }
    let plant = ucm_robots::pantograph::PantographPlant::new(scenario.plant);
    let params = scenario.controller_params(&o, &plant);
    let mut ctrl = ucm_robots::sim::UmcController::with_models(
        dynamics.clone(),
        dynamics,
        params.clone(),
        "umc (identified model)",
    )?
    .supervised(o.supervisor.limits(scenario.safety_limits()))?;
    Ok(ucm_robots::scenario::run_with(
        &scenario,
        &o,
        &mut ctrl,
        &params.torque_limit,
    )?)
}

fn arm(scenario: ArmScenario, a: &Args) -> Result<RunRecord, CliError> {
    let unsupported = [
        ("--initial-offset", a.initial_offset.is_some()),
        ("--inertia-scale", a.inertia_scale.is_some()),
        ("--stiffness", a.stiffness.is_some()),
        ("--damping", a.damping.is_some()),
        ("--nominal-stiffness", a.nominal_stiffness.is_some()),
        ("--delay-ticks", a.delay_ticks.is_some()),
        ("--jitter", a.jitter.is_some()),
        ("--drop-rate", a.drop_rate.is_some()),
        ("--encoder-lines", a.encoder_lines.is_some()),
        ("--torque-limit", a.torque_limit.is_some()),
        ("--duration", a.duration.is_some()),
        ("--table1", a.table1),
        ("--preset", a.preset.is_some()),
        ("--exact-velocity", a.exact_velocity),
        ("--friction-scale", a.friction_scale.is_some()),
        ("--model", a.model.is_some()),
        (
            "--force-source other than sensor",
            a.force_source != "sensor",
        ),
    ];
    if let Some((name, _)) = unsupported.iter().find(|(_, given)| *given) {
        return Err(CliError(format!(
            "{name} is not supported for the arm scenario `{}` (pantograph scenarios only)",
            scenario.name
        )));
    }
    let mut o = ArmOptions {
        seed: a.seed,
        ..ArmOptions::default()
    };
    if a.no_supervisor {
        o.supervisor = Supervision::Off;
    }
    if let Some(s) = finite("ft-noise", a.ft_noise)? {
        if s < 0.0 {
            return Err(CliError(format!(
                "--ft-noise must be >= 0, got {}",
                crate::Num(s)
            )));
        }
        o.sensor.noise_sigma = s;
    }
    Ok(run_arm_scenario(&scenario, &o)?)
}

/// Runs `ucm simulate`.
pub fn run(a: &Args) -> Result<(), CliError> {
    let (rec, planar) = match a.scenario.as_str() {
        "exp1" => (pantograph(Scenario::exp1(), a)?, true),
        "exp2" => (pantograph(Scenario::exp2(), a)?, true),
        "exp3" => (pantograph(Scenario::exp3(), a)?, true),
        "table" => (crate::table::run_table(a)?, false),
        name => match ArmScenario::by_name(name) {
            Some(s) => (arm(s, a)?, false),
            None => {
                return Err(CliError(format!(
                    "unknown scenario `{name}` (expected one of {SCENARIOS})"
                )));
            }
        },
    };
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError(format!("cannot create {}: {e}", dir.display())))?;
        let stem = dir.join(format!("{}_{}", rec.scenario, rec.force_source));
        output::write_csv(&rec, &stem.with_extension("csv"))?;
        output::write_metrics_json(&rec, &stem.with_extension("json"))?;
        if planar {
            plot::plot_planar_run(&rec, &stem)?;
        } else {
            // The force axis of the arm's task: the one that leaves position mode most.
            let axis = ["x", "y", "z"]
                .into_iter()
                .max_by_key(|a| {
                    rec.column(&format!("mode_{a}"))
                        .map_or(0, |m| m.iter().filter(|v| **v != 0.0).count())
                })
                .unwrap_or("z");
            let (f, mode) = (format!("f{axis}"), format!("mode_{axis}"));
            plot::plot_timeseries(&rec, &["x", "y", "z", &f, &mode], &stem)?;
            // The tool path in 3-D against the reference, beside the force plot.
            let mut path = stem.clone().into_os_string();
            path.push("_path");
            plot::plot_path_3d(&rec, std::path::Path::new(&path))?;
        }
        if !a.json {
            eprintln!("wrote {}.{{csv,json,png,svg}}", stem.display());
            if !planar {
                eprintln!("wrote {}_path.{{png,svg}}", stem.display());
            }
        }
    }
    if a.json {
        let metrics: serde_json::Map<String, serde_json::Value> = rec
            .metrics
            .iter()
            .map(|(k, v)| {
                let v = if v.is_finite() {
                    json!(v)
                } else if *v == f64::INFINITY {
                    // A settle time that is never reached.
                    json!("never")
                } else {
                    serde_json::Value::Null
                };
                (k.clone(), v)
            })
            .chain(rec.flags.iter().map(|(k, v)| (k.clone(), json!(v))))
            .collect();
        let obj = json!({
            "scenario": rec.scenario,
            "controller": rec.controller,
            "force_source": rec.force_source,
            "metrics": metrics,
            "supervised": rec.supervised,
            "supervisor_faults": rec.supervisor_faults,
        });
        println!("{obj}");
    } else {
        println!("{}", output::summary_table(&[&rec]));
        for f in &rec.supervisor_faults {
            println!(
                "supervisor fault at {:.4} s: {} ({})",
                f.time_s, f.kind, f.detail
            );
        }
    }
    Ok(())
}
