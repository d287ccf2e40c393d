//! `ucm.metrics` and the table task of `ucm simulate table` for simulators outside ucm
//! (MuJoCo): the Rust metrics (`ucm_robots::metrics::compute`) on a record built from numpy
//! columns, and the Rust reference (`ucm_robots::table::table_reference`), so that a run in
//! another simulator is driven and measured by the same code as `ucm simulate table`.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ucm_robots::record::{RunRecord, columns as col};
use ucm_robots::sim::RefSample;
use ucm_robots::table::{
    TABLE_BELOW, TABLE_CIRCLE_RADIUS, TABLE_DAMPING, TABLE_DURATION, TABLE_FORCE, TABLE_STIFFNESS,
    TABLE_STROKE, TORQUE_REFERENCE, contact_rms_tangential_error,
    table_reference as rust_table_reference, torque_rate_stats,
};

use crate::args::{read_scalar, read_vec};

/// Time after which `contact_rms_tangential_error_m` of the table task counts, s (the start
/// of its circle phase; the value `ucm simulate table` uses).
pub const TANGENTIAL_AFTER_S: f64 = 1.0;

/// Whether `name` is a column of the record vocabulary (`ucm_robots::record::columns`).
fn known_column(name: &str) -> bool {
    if [col::CONTACT, col::DEPTH, col::FAULT].contains(&name) {
        return true;
    }
    for a in col::AXES {
        if name == a
            || name == col::reference(a)
            || name == col::force(a)
            || name == col::force_used(a)
            || name == col::force_measured(a)
            || name == col::force_ref_pos(a)
            || name == col::force_ref_neg(a)
            || name == col::mode(a)
        {
            return true;
        }
    }
    for prefix in ["qd", "q", "tau"] {
        if let Some(i) = name.strip_prefix(prefix)
            && !i.is_empty()
            && !i.starts_with('0')
            && i.bytes().all(|b| b.is_ascii_digit())
        {
            return true;
        }
    }
    false
}

/// The record `columns` describe, checked: every name in the vocabulary, every column as
/// long as `time`, every value finite, `time` non-decreasing.
fn record(time: Vec<f64>, columns: &Bound<'_, PyDict>) -> PyResult<RunRecord> {
    if let Some(k) = time.windows(2).position(|w| w[1] < w[0]) {
        return Err(PyValueError::new_err(format!(
            "time must be non-decreasing: time[{}] = {} < time[{k}] = {}",
            k + 1,
            time[k + 1],
            time[k]
        )));
    }
    let mut rec = RunRecord {
        time,
        ..RunRecord::default()
    };
    for (key, value) in columns.iter() {
        let name: String = key
            .extract()
            .map_err(|_| PyValueError::new_err("column names must be strings"))?;
        if !known_column(&name) {
            return Err(PyValueError::new_err(format!(
                "unknown column '{name}' (the vocabulary of ucm_robots::record::columns: x, y, z, \
                 x_ref, fx, fx_used, fx_meas, fx_ref_pos, fx_ref_neg, mode_x (and y, z), q1, qd1, \
                 tau1, ..., contact, depth, fault)"
            )));
        }
        let v = read_vec(&format!("columns['{name}']"), &value)?;
        if v.len() != rec.time.len() {
            return Err(PyValueError::new_err(format!(
                "columns['{name}'] has {} values, time has {}",
                v.len(),
                rec.time.len()
            )));
        }
        rec.columns.insert(name, v);
    }
    Ok(rec)
}

/// The metrics as `ucm simulate --json` prints them: finite numbers, `"never"` for a settle
/// time never reached, None where a metric does not apply, and the flags as bools.
pub fn metrics_dict<'py>(py: Python<'py>, rec: &RunRecord) -> PyResult<Bound<'py, PyDict>> {
    let metrics = PyDict::new(py);
    for (k, v) in &rec.metrics {
        if v.is_finite() {
            metrics.set_item(k, *v)?;
        } else if *v == f64::INFINITY {
            metrics.set_item(k, "never")?;
        } else {
            metrics.set_item(k, py.None())?;
        }
    }
    for (k, v) in &rec.flags {
        metrics.set_item(k, *v)?;
    }
    Ok(metrics)
}

/// The metrics of docs/metrics.md of a run recorded outside ucm, computed by ucm's own Rust
/// code (`ucm_robots::metrics::compute`, the one metrics function of every `ucm simulate`
/// run) on a record built from `columns`.
///
/// - `time`: sample times, s, non-decreasing (one per control tick for the torque-rate
///   metrics).
/// - `columns`: dict of 1-D arrays as long as `time`, named as in `ucm simulate --out`'s CSV
///   (`ucm_robots::record::columns`): `x, y, z` (tool position at the sample, m), `x_ref,
///   y_ref, z_ref`, `fx, fy, fz` (force the robot exerts, N), per force axis `fx_used`,
///   `fx_ref_pos`, `fx_ref_neg`, `mode_x` (0 position, +1 force+, −1 force−), `q1, qd1,
///   tau1, ...`, `contact` (0/1), `depth` (m), `fault` (0/1). A name outside the vocabulary,
///   a wrong length or a non-finite value raises `ValueError` naming the column.
/// - `diverged`: the simulation's verdict (a state left its sane bounds), reported as the
///   flag `diverged`.
/// - `table`: also the extra metrics of `ucm simulate table`:
///   `contact_rms_tangential_error_m` (x-y error in contact after 1 s),
///   `torque_rate_max_nm_s`, `torque_rate_p99_nm_s`.
///
/// Returns the dict `ucm simulate --json` prints under `metrics` (`max_depth_m` from the
/// `depth` column when given).
#[pyfunction]
#[pyo3(signature = (time, columns, *, diverged=false, table=false))]
pub fn metrics<'py>(
    py: Python<'py>,
    time: &Bound<'py, PyAny>,
    columns: &Bound<'py, PyDict>,
    diverged: bool,
    table: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let time = read_vec("time", time)?;
    let mut rec = record(time, columns)?;
    if let Some(d) = rec.column(col::DEPTH) {
        let max = d.iter().fold(0.0f64, |m, v| m.max(*v));
        rec.metrics.insert("max_depth_m".into(), max);
    }
    ucm_robots::metrics::fill(&mut rec, diverged);
    if table {
        if let Some(e) = contact_rms_tangential_error(&rec, TANGENTIAL_AFTER_S) {
            rec.metrics
                .insert("contact_rms_tangential_error_m".into(), e);
        }
        if let Some((max, p99)) = torque_rate_stats(&rec) {
            rec.metrics.insert("torque_rate_max_nm_s".into(), max);
            rec.metrics.insert("torque_rate_p99_nm_s".into(), p99);
        }
    }
    metrics_dict(py, &rec)
}

/// The reference of `ucm simulate table` at time `t` (s), from the start task coordinates
/// `x0` (3: tool position, m; or 7: position and orientation quaternion x, y, z, w, held),
/// pressing `force` N (> 0, default 5): the Rust function `ucm_robots::table::table_reference`.
///
/// Returns a dict of numpy arrays: `x` (like `x0`), `xd`, `xdd` (3 or 6: m/s, m/s²; zero on
/// the rotation axes), `f_pos`, `f_neg` (`±force` N on x, y, z and ±5 N·m on the rotation
/// axes), `position` (3, the tool position the reference stands for, m).
#[pyfunction]
#[pyo3(signature = (t, x0, force=TABLE_FORCE))]
pub fn table_reference<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    x0: &Bound<'py, PyAny>,
    force: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let t = read_scalar("t", t, crate::args::Inf::Refused)?;
    let x0 = read_vec("x0", x0)?;
    let m = match x0.len() {
        3 => 3,
        7 => 6,
        n => {
            return Err(PyValueError::new_err(format!(
                "x0 has {n} values, expected 3 (position) or 7 (pose)"
            )));
        }
    };
    if !(force.is_finite() && force > 0.0) {
        return Err(PyValueError::new_err(format!(
            "force must be finite and > 0 N, got {force}"
        )));
    }
    let mut r = RefSample::new(x0.len(), m);
    rust_table_reference(t, &x0, force, &mut r);
    let d = PyDict::new(py);
    d.set_item("x", PyArray1::from_slice(py, &r.x))?;
    d.set_item("xd", PyArray1::from_slice(py, &r.xd))?;
    d.set_item("xdd", PyArray1::from_slice(py, &r.xdd))?;
    d.set_item("f_pos", PyArray1::from_slice(py, &r.f_pos))?;
    d.set_item("f_neg", PyArray1::from_slice(py, &r.f_neg))?;
    d.set_item("position", PyArray1::from_slice(py, &r.position))?;
    Ok(d)
}

/// The constants of `ucm simulate table` (`ucm_robots::table`), dict: `duration` s, `below`
/// (table depth below the start tool point) m, `stiffness` N/m, `damping` N·s/m, `force` N,
/// `torque_reference` N·m, `stroke` m, `circle_radius` m, `tangential_after` s.
pub fn table_constants<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("duration", TABLE_DURATION),
        ("below", TABLE_BELOW),
        ("stiffness", TABLE_STIFFNESS),
        ("damping", TABLE_DAMPING),
        ("force", TABLE_FORCE),
        ("torque_reference", TORQUE_REFERENCE),
        ("stroke", TABLE_STROKE),
        ("circle_radius", TABLE_CIRCLE_RADIUS),
        ("tangential_after", TANGENTIAL_AFTER_S),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}
