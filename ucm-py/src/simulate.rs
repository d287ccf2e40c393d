//! `ucm.simulate`: the scenarios of `ucm simulate`, through the same Rust functions
//! (`ucm_robots::scenario::run_scenario`, `ucm_robots::arm::run_arm_scenario`), returning the
//! object `ucm simulate SCENARIO --json` prints.

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario};
use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{
    ForceFeed, Scenario, ScenarioOptions, TorqueLimit, run_scenario, tuned_params,
};

use crate::args::{Inf, read_scalar};

/// Scenarios `simulate` knows (those of `ucm simulate`).
const SCENARIOS: &str = "exp1, exp2, exp3, planar2_wall, panda_table, ur5_wall";

/// The options of `ucm simulate`, with the CLI's defaults.
#[derive(Default)]
struct Opts {
    force_source: Option<String>,
    initial_offset: Option<[f64; 2]>,
    inertia_scale: Option<f64>,
    stiffness: Option<f64>,
    nominal_stiffness: Option<f64>,
    damping: Option<f64>,
    delay_ticks: Option<usize>,
    jitter: Option<f64>,
    drop_rate: Option<f64>,
    encoder_lines: Option<f64>,
    ft_noise: Option<f64>,
    torque_limit: Option<String>,
    duration: Option<f64>,
    seed: u64,
    table1: bool,
    urdf: Option<String>,
    base: Option<String>,
    tip: Option<String>,
    q0: Option<Vec<f64>>,
    tool_z: Option<f64>,
    record: bool,
}

fn parse(kw: Option<&Bound<'_, PyDict>>) -> PyResult<Opts> {
    let mut o = Opts {
        seed: 1,
        ..Opts::default()
    };
    let Some(kw) = kw else { return Ok(o) };
    for (key, v) in kw.iter() {
        let key: String = key.extract()?;
        let k = key.as_str();
        if v.is_none() {
            continue; // None means "the default", as an absent CLI option.
        }
        let string = |v: &Bound<'_, PyAny>| -> PyResult<String> {
            v.extract::<String>()
                .map_err(|_| PyTypeError::new_err(format!("{k} must be a string")))
        };
        match k {
            "force_source" => o.force_source = Some(string(&v)?),
            "initial_offset" => {
                let d = crate::args::read_vec(k, &v)?;
                if d.len() != 2 {
                    return Err(PyValueError::new_err(format!(
                        "initial_offset has {} values, expected 2 (dx, dy in m)",
                        d.len()
                    )));
                }
                o.initial_offset = Some([d[0], d[1]]);
            }
            "inertia_scale" => o.inertia_scale = Some(read_scalar(k, &v, Inf::Refused)?),
            "stiffness" => o.stiffness = Some(read_scalar(k, &v, Inf::Refused)?),
            "nominal_stiffness" => o.nominal_stiffness = Some(read_scalar(k, &v, Inf::Refused)?),
            "damping" => o.damping = Some(read_scalar(k, &v, Inf::Refused)?),
            "delay_ticks" => {
                o.delay_ticks =
                    Some(v.extract::<usize>().map_err(|_| {
                        PyValueError::new_err("delay_ticks must be an integer >= 0")
                    })?)
            }
            "jitter" => o.jitter = Some(read_scalar(k, &v, Inf::Refused)?),
            "drop_rate" => o.drop_rate = Some(read_scalar(k, &v, Inf::Refused)?),
            "encoder_lines" => o.encoder_lines = Some(read_scalar(k, &v, Inf::Refused)?),
            "ft_noise" => o.ft_noise = Some(read_scalar(k, &v, Inf::Refused)?),
            "torque_limit" => o.torque_limit = Some(string(&v)?),
            "duration" => o.duration = Some(read_scalar(k, &v, Inf::Refused)?),
            "seed" => {
                o.seed = v
                    .extract::<u64>()
                    .map_err(|_| PyValueError::new_err("seed must be an integer >= 0"))?
            }
            "table1" => {
                o.table1 = v
                    .extract::<bool>()
                    .map_err(|_| PyTypeError::new_err("table1 must be a bool"))?
            }
            "record" => {
                o.record = v
                    .extract::<bool>()
                    .map_err(|_| PyTypeError::new_err("record must be a bool"))?
            }
            "urdf" => {
                o.urdf = Some(
                    v.extract::<std::path::PathBuf>()
                        .map_err(|_| PyTypeError::new_err("urdf must be a path"))?
                        .display()
                        .to_string(),
                )
            }
            "base" => o.base = Some(string(&v)?),
            "tip" => o.tip = Some(string(&v)?),
            "q0" => o.q0 = Some(crate::args::read_vec(k, &v)?),
            "tool_z" => o.tool_z = Some(read_scalar(k, &v, Inf::Refused)?),
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "simulate() got an unexpected keyword argument '{k}'"
                )));
            }
        }
    }
    Ok(o)
}

/// The CLI's mapping of options for the pantograph scenarios (`ucm-cli/src/simulate.rs`).
fn pantograph_options(a: &Opts) -> Result<ScenarioOptions, String> {
    for (opt, given) in [
        ("urdf", a.urdf.is_some()),
        ("base", a.base.is_some()),
        ("tip", a.tip.is_some()),
        ("q0", a.q0.is_some()),
        ("tool_z", a.tool_z.is_some()),
    ] {
        if given {
            return Err(format!(
                "{opt} is not supported for the pantograph scenarios (arm scenarios only)"
            ));
        }
    }
    let mut o = ScenarioOptions {
        seed: a.seed,
        ..ScenarioOptions::default()
    };
    o.force_source = match a.force_source.as_deref().unwrap_or("sensor") {
        "sensor" => ForceFeed::Sensor,
        "rfob" => ForceFeed::Rfob,
        "ideal" => ForceFeed::Ideal,
        other => {
            return Err(format!(
                "force_source must be sensor, rfob or ideal, got `{other}`"
            ));
        }
    };
    o.initial_offset = a.initial_offset;
    if let Some(s) = a.inertia_scale {
        o.inertia_scale = s;
    }
    if let Some(k) = a.stiffness {
        o.stiffness = k;
    }
    if let Some(d) = a.damping {
        o.damping = d;
    }
    o.nominal_stiffness = a.nominal_stiffness;
    if let Some(n) = a.delay_ticks {
        if n > 1000 {
            return Err(format!("delay_ticks {n} is unreasonable (max 1000)"));
        }
        o.delay_ticks = n;
    }
    if let Some(j) = a.jitter {
        o.jitter = j;
    }
    if let Some(p) = a.drop_rate {
        o.drop_rate = p;
    }
    if let Some(l) = a.encoder_lines {
        o.encoder.lines_per_rev = l;
    }
    if let Some(s) = a.ft_noise {
        if s < 0.0 {
            return Err(format!("ft_noise must be >= 0, got {s}"));
        }
        o.sensor.noise_sigma = s;
    }
    if let Some(t) = &a.torque_limit {
        o.torque_limit = match t.as_str() {
            "peak" => TorqueLimit::Peak,
            "continuous" => TorqueLimit::Continuous,
            other => {
                return Err(format!(
                    "torque_limit must be peak or continuous, got `{other}`"
                ));
            }
        };
    }
    if let Some(d) = a.duration {
        if !(d > 0.0 && d <= 600.0) {
            return Err(format!("duration must be in (0, 600] s, got {d}"));
        }
        o.duration = Some(d);
    }
    o.params = Some(if a.table1 {
        ucm_core::UmcParams::paper_table1()
    } else {
        tuned_params()
    });
    Ok(o)
}

/// The CLI's checks for the arm scenarios: only `seed` and `ft_noise` apply.
fn arm_options(a: &Opts, name: &str) -> Result<ArmOptions, String> {
    let unsupported = [
        ("initial_offset", a.initial_offset.is_some()),
        ("inertia_scale", a.inertia_scale.is_some()),
        ("stiffness", a.stiffness.is_some()),
        ("damping", a.damping.is_some()),
        ("nominal_stiffness", a.nominal_stiffness.is_some()),
        ("delay_ticks", a.delay_ticks.is_some()),
        ("jitter", a.jitter.is_some()),
        ("drop_rate", a.drop_rate.is_some()),
        ("encoder_lines", a.encoder_lines.is_some()),
        ("torque_limit", a.torque_limit.is_some()),
        ("duration", a.duration.is_some()),
        ("table1", a.table1),
        (
            "force_source other than sensor",
            a.force_source.as_deref().is_some_and(|s| s != "sensor"),
        ),
    ];
    if let Some((opt, _)) = unsupported.iter().find(|(_, given)| *given) {
        return Err(format!(
            "{opt} is not supported for the arm scenario `{name}` (pantograph scenarios only)"
        ));
    }
    let mut o = ArmOptions {
        seed: a.seed,
        ..ArmOptions::default()
    };
    if let Some(s) = a.ft_noise {
        if s < 0.0 {
            return Err(format!("ft_noise must be >= 0, got {s}"));
        }
        o.sensor.noise_sigma = s;
    }
    Ok(o)
}

/// One run, moved to the thread that runs it without the GIL (built once per call).
#[allow(clippy::large_enum_variant)]
enum Job {
    Pantograph(Scenario, ScenarioOptions),
    Arm(ArmScenario, ArmOptions),
}

fn run(job: Job) -> Result<RunRecord, String> {
    match job {
        Job::Pantograph(s, o) => run_scenario(&s, &o).map_err(|e| e.to_string()),
        Job::Arm(s, o) => run_arm_scenario(&s, &o).map_err(|e| e.to_string()),
    }
}

/// A `'static` copy of `text`, made once per distinct text (the arm scenarios hold their
/// URDF and link names as `&'static str`); the copies live as long as the process.
fn interned(text: String) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static TEXTS: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = TEXTS
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(s) = set.get(text.as_str()) {
        return s;
    }
    let s: &'static str = Box::leak(text.into_boxed_str());
    set.insert(s);
    s
}

/// The arm scenario with the robot replaced as the options say: the same task, obstacle,
/// references and gains on another URDF chain (the cross-check of docs/results.md).
fn arm_scenario(mut s: ArmScenario, a: &Opts) -> Result<ArmScenario, String> {
    if let Some(path) = &a.urdf {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read '{path}': {e}"))?;
        s.urdf = interned(text);
        if a.base.is_none() || a.tip.is_none() || a.q0.is_none() {
            return Err("urdf needs base, tip and q0 too".into());
        }
    }
    if let Some(b) = &a.base {
        s.base = interned(b.clone());
    }
    if let Some(t) = &a.tip {
        s.tip = interned(t.clone());
    }
    if let Some(q0) = &a.q0 {
        s.q0 = q0.clone();
    }
    if let Some(z) = a.tool_z {
        s.tool_z = z;
    }
    Ok(s)
}

/// Runs a scenario of `ucm simulate` and returns what `ucm simulate SCENARIO --json` prints,
/// as a dict: `scenario`, `controller`, `force_source`, and `metrics` (the metrics of
/// docs/metrics.md, None where undefined, "never" for a settle time never reached, and flags such as `diverged` as bools).
///
/// `scenario`: exp1, exp2, exp3 (the paper's pantograph experiments), planar2_wall,
/// panda_table, ur5_wall. Keyword options are those of the CLI with `_` for `-`:
/// `force_source` ("sensor", "rfob", "ideal"), `initial_offset` ((dx, dy) m),
/// `inertia_scale`, `stiffness` N/m, `nominal_stiffness` N/m, `damping` N·s/m, `delay_ticks`,
/// `jitter` (fraction of the period), `drop_rate`, `encoder_lines`, `ft_noise` N,
/// `torque_limit` ("peak", "continuous"), `duration` s, `seed` (default 1), `table1` (bool).
/// The arm scenarios take only `seed` and `ft_noise`, as the CLI, and (extras of the
/// bindings) another robot for the same task: `urdf` (path), `base`, `tip`, `q0` (rad),
/// `tool_z` (m along the tip's z). `record=True` adds `record`: `time` and every column of
/// the run (the CSV of `--out`), numpy arrays. An unknown keyword raises
/// `TypeError`, an invalid value `ValueError`. The simulation runs without the GIL.
#[pyfunction]
#[pyo3(signature = (scenario, **options))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = parse(options)?;
    let job = match scenario {
        "exp1" | "exp2" | "exp3" => {
            let s = match scenario {
                "exp1" => Scenario::exp1(),
                "exp2" => Scenario::exp2(),
                _ => Scenario::exp3(),
            };
            Job::Pantograph(s, pantograph_options(&a).map_err(PyValueError::new_err)?)
        }
        name => match ArmScenario::by_name(name) {
            Some(s) => {
                let o = arm_options(&a, name).map_err(PyValueError::new_err)?;
                Job::Arm(arm_scenario(s, &a).map_err(PyValueError::new_err)?, o)
            }
            None => {
                return Err(PyValueError::new_err(format!(
                    "unknown scenario `{name}` (expected one of {SCENARIOS})"
                )));
            }
        },
    };
    let rec = py
        .detach(move || run(job))
        .map_err(PyRuntimeError::new_err)?;
    let metrics = crate::metrics::metrics_dict(py, &rec)?;
    let d = PyDict::new(py);
    d.set_item("scenario", &rec.scenario)?;
    d.set_item("controller", &rec.controller)?;
    d.set_item("force_source", &rec.force_source)?;
    d.set_item("metrics", metrics)?;
    if a.record {
        let r = PyDict::new(py);
        r.set_item("time", numpy::PyArray1::from_slice(py, &rec.time))?;
        for (k, v) in &rec.columns {
            r.set_item(k, numpy::PyArray1::from_slice(py, v))?;
        }
        d.set_item("record", r)?;
    }
    Ok(d)
}
