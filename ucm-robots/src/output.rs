//! Files and tables from run records: the time series as CSV, the metrics as JSON, and summary
//! tables (fixed-width text for terminals, Markdown for docs).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::record::RunRecord;

/// The metrics of the summary tables, in column order (names as in `docs/metrics.md`).
pub const SUMMARY_METRICS: [&str; 6] = [
    "free_rms_position_error_m",
    "force_rms_error_rel",
    "peak_force_ratio",
    "settle_time_s",
    "chatter_tv_per_s",
    "max_abs_torque_nm",
];

/// The flag shown as the last column of the summary tables.
pub const SUMMARY_FLAG: &str = "diverged";

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating or writing the file (or its directory) failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A column is not as long as `time`.
    #[error("run `{scenario}`: column `{name}` has {len} samples but time has {expected}")]
    ColumnLength {
        /// Scenario of the record.
        scenario: String,
        /// Column name.
        name: String,
        /// Its length.
        len: usize,
        /// The length of `time`.
        expected: usize,
    },
    /// Serialising the JSON failed.
    #[error("cannot serialise {path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The serde_json error.
        source: serde_json::Error,
    },
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Creates `path`'s parent directory if needed and writes the file atomically with `fill`
/// (a temporary file renamed into place: a failed write, such as a full disk, leaves
/// nothing that looks like a result).
fn create(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    ucm_kinematics::atomic::write_atomic_with(path, fill).map_err(io_error(path))
}

/// Writes a number so that it parses back to the same `f64`: plain decimal notation for
/// `1e-5 ≤ |v| < 1e15` (and 0), exponent notation otherwise, `NaN`, `inf`, `-inf`.
fn write_number(out: &mut (impl Write + ?Sized), v: f64) -> std::io::Result<()> {
    if v.is_nan() {
        out.write_all(b"NaN")
    } else if v.is_infinite() {
        out.write_all(if v > 0.0 { b"inf" } else { b"-inf" })
    } else if v == 0.0 || (1e-5..1e15).contains(&v.abs()) {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    }
}

/// Writes the record's time series as CSV: a header `t,<columns…>` (columns sorted by name),
/// then one row per sample. Numbers round-trip exactly; non-finite values are written `NaN`,
/// `inf`, `-inf`. The parent directory is created if needed.
///
/// # Errors
/// [`OutputError::ColumnLength`] if a column is not as long as `time` (nothing is written), or
/// [`OutputError::Io`].
pub fn write_csv(record: &RunRecord, path: &Path) -> Result<(), OutputError> {
    let n = record.time.len();
    for (name, values) in &record.columns {
        if values.len() != n {
            return Err(OutputError::ColumnLength {
                scenario: record.scenario.clone(),
                name: name.clone(),
                len: values.len(),
                expected: n,
            });
        }
    }
    let write = |out: &mut dyn Write| -> std::io::Result<()> {
        out.write_all(b"t")?;
        for name in record.columns.keys() {
            write!(out, ",{}", csv_field(name))?;
        }
        out.write_all(b"\n")?;
        let cols: Vec<&[f64]> = record.columns.values().map(Vec::as_slice).collect();
        for (k, &t) in record.time.iter().enumerate() {
            write_number(out, t)?;
            for col in &cols {
                out.write_all(b",")?;
                write_number(out, col[k])?;
            }
            out.write_all(b"\n")?;
        }
        out.flush()
    };
    create(path, write)
}

/// A column name as a CSV field (quoted if it holds a comma, a quote or a line break).
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// The JSON document of [`write_metrics_json`].
#[derive(Serialize)]
struct MetricsDoc<'a> {
    scenario: &'a str,
    controller: &'a str,
    force_source: &'a str,
    /// `None` (null) for non-finite values.
    metrics: BTreeMap<&'a str, Option<f64>>,
    flags: &'a BTreeMap<String, bool>,
    /// `true` if the controller ran under the supervisor.
    supervised: bool,
    /// The supervisor's latched faults, `[{"time_s", "kind", "detail"}]`.
    supervisor_faults: &'a [crate::record::FaultEvent],
}

/// The record's metrics as a JSON string:
/// `{"scenario":…, "controller":…, "force_source":…, "metrics": {...}, "flags": {...},
/// "supervised": bool, "supervisor_faults": [{"time_s":…, "kind":…, "detail":…}]}`.
/// JSON has no NaN or infinity: non-finite metrics are written as `null`.
///
/// # Errors
/// Only if serde_json fails, which it does not for these types.
pub fn metrics_json(record: &RunRecord) -> Result<String, serde_json::Error> {
    let doc = MetricsDoc {
        scenario: &record.scenario,
        controller: &record.controller,
        force_source: &record.force_source,
        metrics: record
            .metrics
            .iter()
            .map(|(k, &v)| (k.as_str(), v.is_finite().then_some(v)))
            .collect(),
        flags: &record.flags,
        supervised: record.supervised,
        supervisor_faults: &record.supervisor_faults,
    };
    serde_json::to_string_pretty(&doc)
}

/// Writes [`metrics_json`] to `path` (with a final newline), creating the parent directory if
/// needed.
///
/// # Errors
/// [`OutputError::Io`] or [`OutputError::Json`].
pub fn write_metrics_json(record: &RunRecord, path: &Path) -> Result<(), OutputError> {
    let text = metrics_json(record).map_err(|source| OutputError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    create(path, |out| {
        out.write_all(text.as_bytes())?;
        out.write_all(b"\n")
    })
}

/// A metric for a table: four significant digits, exponent notation outside
/// `[1e-3, 1e5)`, `n/a` for a missing or non-finite value.
fn format_metric(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => {
            let a = v.abs();
            if a == 0.0 {
                "0".to_string()
            } else if (1e-3..1e5).contains(&a) {
                let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
                format!("{v:.decimals$}")
            } else {
                format!("{v:.3e}")
            }
        }
        _ => "n/a".to_string(),
    }
}

fn format_flag(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "n/a",
    }
}

/// Header and cells of the summary, one row per record.
fn summary_cells(records: &[&RunRecord]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header: Vec<String> = ["scenario", "controller", "force source"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(SUMMARY_METRICS.iter().map(|s| s.to_string()));
    header.push(SUMMARY_FLAG.to_string());
    let rows = records
        .iter()
        .map(|r| {
            let mut row = vec![
                r.scenario.clone(),
                r.controller.clone(),
                r.force_source.clone(),
            ];
            row.extend(
                SUMMARY_METRICS
                    .iter()
                    .map(|m| format_metric(r.metrics.get(*m).copied())),
            );
            row.push(format_flag(r.flags.get(SUMMARY_FLAG).copied()).to_string());
            row
        })
        .collect();
    (header, rows)
}

/// Number of text columns (scenario, controller, force source), left-aligned; the rest are
/// right-aligned.
const TEXT_COLUMNS: usize = 3;

/// A fixed-width text table, one row per run: scenario, controller, force source, the
/// [`SUMMARY_METRICS`] and the [`SUMMARY_FLAG`]. Missing or non-finite metrics show as `n/a`.
/// Ends with a newline.
pub fn summary_table(records: &[&RunRecord]) -> String {
    let (header, rows) = summary_cells(records);
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (k, (cell, &w)) in cells.iter().zip(&widths).enumerate() {
            if k > 0 {
                s.push_str("  ");
            }
            let pad = w - cell.chars().count();
            if k < TEXT_COLUMNS {
                s.push_str(cell);
                if k + 1 < cells.len() {
                    s.push_str(&" ".repeat(pad));
                }
            } else {
                s.push_str(&" ".repeat(pad));
                s.push_str(cell);
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(&header);
    let rule: usize = widths.iter().sum::<usize>() + 2 * widths.len().saturating_sub(1);
    out.push_str(&"-".repeat(rule));
    out.push('\n');
    for row in &rows {
        out.push_str(&line(row));
    }
    out
}

/// The summary as a Markdown table (same columns as [`summary_table`]; metric names in code
/// spans, numbers right-aligned). Ends with a newline.
pub fn markdown_table(records: &[&RunRecord]) -> String {
    let (header, rows) = summary_cells(records);
    let escape = |s: &str| s.replace('|', "\\|");
    let mut out = String::from("|");
    for (k, h) in header.iter().enumerate() {
        if k < TEXT_COLUMNS {
            out.push_str(&format!(" {} |", escape(h)));
        } else {
            out.push_str(&format!(" `{h}` |"));
        }
    }
    out.push_str("\n|");
    for k in 0..header.len() {
        out.push_str(if k < TEXT_COLUMNS { "---|" } else { "---:|" });
    }
    out.push('\n');
    for row in &rows {
        out.push('|');
        for cell in row {
            out.push_str(&format!(" {} |", escape(cell)));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_formatting() {
        assert_eq!(format_metric(Some(0.0)), "0");
        assert_eq!(format_metric(Some(0.012345)), "0.01235");
        assert_eq!(format_metric(Some(123.456)), "123.5");
        assert_eq!(format_metric(Some(12345.0)), "12345");
        assert_eq!(format_metric(Some(1.5e-6)), "1.500e-6");
        assert_eq!(format_metric(Some(f64::NAN)), "n/a");
        assert_eq!(format_metric(None), "n/a");
    }

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, 0.1, -2.5e-7, 1e20, 123.456, f64::MIN_POSITIVE] {
            let mut s = Vec::new();
            write_number(&mut s, v).unwrap();
            let s = String::from_utf8(s).unwrap();
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
    }

    #[test]
    fn table_alignment() {
        let mut r = RunRecord {
            scenario: "exp1".into(),
            controller: "umc".into(),
            force_source: "rfob".into(),
            ..Default::default()
        };
        r.metrics.insert("peak_force_ratio".into(), 1.25);
        r.flags.insert("diverged".into(), false);
        let t = summary_table(&[&r, &r]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0].chars().count(), lines[2].chars().count());
        assert!(lines[2].starts_with("exp1"));
        assert!(lines[2].contains("1.250"));
        assert!(lines[2].ends_with("no"));
        let md = markdown_table(&[&r]);
        assert_eq!(md.lines().count(), 3);
        assert!(md.lines().nth(1).unwrap().starts_with("|---|"));
    }
}
