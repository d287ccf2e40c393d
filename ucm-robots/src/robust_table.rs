//! The robustness table of `docs/results.md`: the UMC (F/T sensor, and its own RFOB) and the
//! four baselines of [`crate::baselines`] with their tuned defaults
//! ([`crate::baseline_tuning`]), each run on the same scenario under the same faults.
//!
//! Rows ([`rows`]): nominal; the controller's nominal inertia × 0.8 and × 1.2
//! (`ScenarioOptions::inertia_scale`: every controller's `A_n` and its Coriolis model); its
//! friction model × 0 and × 2 (`friction_scale`: the UMC's RFOB model, the baselines' DOB seed
//! and the impedance controller's compensation; the UMC with the sensor uses no friction model,
//! so its cells do not move); contact stiffness 50 kN/m and 200 kN/m (the plant's `K_e`, no
//! controller is told); 1 and 2 control periods of delay on the encoder and the force signal
//! (`delay_ticks`). Cells: `force_rms_error_rel`, `peak_force_ratio`, and whether the run
//! diverged (`docs/metrics.md`; the force error leaves out the first 50 ms of every force-mode
//! episode, the peak covers the whole run).
//!
//! Regenerate: `cargo run --release -p ucm-robots --example robustness_table`.

use crate::baselines::{BaselineKind, ModelError, pantograph_baseline_with};
use crate::record::RunRecord;
use crate::scenario::{ForceFeed, Scenario, ScenarioOptions, SimError, run_scenario, run_with};

/// A column of the table: a controller and its force signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// The UMC with the F/T sensor model.
    UmcSensor,
    /// The UMC with its reaction force observer.
    UmcRfob,
    /// A baseline (F/T sensor model), default parameters.
    Baseline(BaselineKind),
    /// The parallel baseline with its previous default force gains, `k_fp = 5` m/s²/N,
    /// `k_fi = 50 000` m/s²/(N·s): second-best on the nominal case (0.073 against 0.043),
    /// with a gain margin of about 2 in `k_fi` where the tuned default has none in the grid.
    /// Shows what a margin buys under the faults.
    ParallelMargin,
}

impl Column {
    /// `umc sensor`, `umc rfob`, or the baseline's name.
    pub fn name(self) -> &'static str {
        match self {
            Column::UmcSensor => "umc sensor",
            Column::UmcRfob => "umc rfob",
            Column::Baseline(k) => k.name(),
            Column::ParallelMargin => "parallel, k_fi = 50 000",
        }
    }
}

/// The seven columns: UMC sensor, UMC RFOB, impedance, admittance, switching, parallel, and
/// parallel with a gain margin ([`Column::ParallelMargin`]).
pub fn columns() -> Vec<Column> {
    let mut c = vec![Column::UmcSensor, Column::UmcRfob];
    c.extend(BaselineKind::all().map(Column::Baseline));
    c.push(Column::ParallelMargin);
    c
}

/// A row of the table: a fault and the run options that make it.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// What the row changes, e.g. `inertia × 1.2`.
    pub label: &'static str,
    /// The options of every run in the row (the force source is set per column).
    pub opts: ScenarioOptions,
}

/// The nine rows (module docs).
pub fn rows() -> Vec<Row> {
    let d = ScenarioOptions::default;
    let row = |label, opts| Row { label, opts };
    vec![
        row("nominal", d()),
        row(
            "inertia × 0.8",
            ScenarioOptions {
                inertia_scale: 0.8,
                ..d()
            },
        ),
        row(
            "inertia × 1.2",
            ScenarioOptions {
                inertia_scale: 1.2,
                ..d()
            },
        ),
        row(
            "friction model × 0",
            ScenarioOptions {
                friction_scale: 0.0,
                ..d()
            },
        ),
        row(
            "friction model × 2",
            ScenarioOptions {
                friction_scale: 2.0,
                ..d()
            },
        ),
        row(
            "stiffness 50 kN/m",
            ScenarioOptions {
                stiffness: 50_000.0,
                ..d()
            },
        ),
        row(
            "stiffness 200 kN/m",
            ScenarioOptions {
                stiffness: 200_000.0,
                ..d()
            },
        ),
        row(
            "delay 1 tick",
            ScenarioOptions {
                delay_ticks: 1,
                ..d()
            },
        ),
        row(
            "delay 2 ticks",
            ScenarioOptions {
                delay_ticks: 2,
                ..d()
            },
        ),
    ]
}

/// One cell: the numbers of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// `force_rms_error_rel`, dimensionless.
    pub force: f64,
    /// `peak_force_ratio`, dimensionless.
    pub peak: f64,
    /// The run diverged.
    pub diverged: bool,
    /// Some tick faulted (under the UMC's supervisor: a latched fault).
    pub faulted: bool,
}

impl Cell {
    /// The cell of a finished run.
    pub fn of(rec: &RunRecord) -> Self {
        let m = |k: &str| rec.metrics.get(k).copied().unwrap_or(f64::NAN);
        let f = |k: &str| rec.flags.get(k).copied().unwrap_or(true);
        Self {
            force: m("force_rms_error_rel"),
            peak: m("peak_force_ratio"),
            diverged: f("diverged"),
            faulted: f("faulted"),
        }
    }

    /// `0.0109 / 1.02 / no` (`faulted` appended when a tick faulted).
    pub fn text(&self) -> String {
        let flag = match (self.diverged, self.faulted) {
            (true, _) => "**diverged**",
            (false, true) => "no, faulted",
            (false, false) => "no",
        };
        format!("{} / {} / {flag}", sig3(self.force), sig3(self.peak))
    }
}

/// Three significant digits (`n/a` for NaN).
fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "n/a".into()
        } else {
            v.to_string()
        };
    }
    let digits = if v == 0.0 {
        2
    } else {
        (2 - v.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{v:.digits$}")
}

/// Runs one cell: `column` on `scenario` with `row`'s options.
///
/// # Errors
/// If the scenario rejects the options or the controller its parameters.
pub fn run_cell(scenario: &Scenario, row: &Row, column: Column) -> Result<Cell, SimError> {
    let rec = match column {
        Column::UmcSensor | Column::UmcRfob => {
            let opts = ScenarioOptions {
                force_source: if column == Column::UmcRfob {
                    ForceFeed::Rfob
                } else {
                    ForceFeed::Sensor
                },
                ..row.opts.clone()
            };
            run_scenario(scenario, &opts)?
        }
        Column::Baseline(_) | Column::ParallelMargin => {
            let opts = ScenarioOptions {
                force_source: ForceFeed::Sensor,
                ..row.opts.clone()
            };
            let (kind, margin) = match column {
                Column::Baseline(k) => (k, false),
                _ => (BaselineKind::Parallel, true),
            };
            let (mut ctrl, lim) =
                pantograph_baseline_with(kind, scenario, &ModelError::of(&opts), |p| {
                    if margin {
                        p.kf_p = 5.0;
                        p.kf_i = 50_000.0;
                    }
                });
            run_with(scenario, &opts, &mut ctrl, &lim)?
        }
    };
    Ok(Cell::of(&rec))
}

/// The whole table as Markdown: one line per row, one cell per column.
///
/// # Errors
/// As [`run_cell`].
pub fn markdown(scenario: &Scenario) -> Result<String, SimError> {
    let cols = columns();
    let mut s = String::from("| fault |");
    for c in &cols {
        s.push_str(&format!(" {} |", c.name()));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(cols.len()));
    s.push('\n');
    for row in rows() {
        s.push_str(&format!("| {} |", row.label));
        for &c in &cols {
            s.push_str(&format!(" {} |", run_cell(scenario, &row, c)?.text()));
        }
        s.push('\n');
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_print_three_significant_digits_and_the_flags() {
        let c = Cell {
            force: 0.010893,
            peak: 1.0187,
            diverged: false,
            faulted: false,
        };
        assert_eq!(c.text(), "0.0109 / 1.02 / no");
        let c = Cell {
            force: 6.8287,
            peak: 219.4,
            diverged: true,
            faulted: true,
        };
        assert_eq!(c.text(), "6.83 / 219 / **diverged**");
        assert_eq!(sig3(f64::NAN), "n/a");
    }

    #[test]
    fn rows_and_columns_are_the_stated_ones() {
        let r = rows();
        assert_eq!(r.len(), 9);
        assert_eq!(r[2].opts.inertia_scale, 1.2);
        assert_eq!(r[6].opts.stiffness, 200_000.0);
        assert_eq!(r[8].opts.delay_ticks, 2);
        assert_eq!(columns().len(), 7);
    }
}
