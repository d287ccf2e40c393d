//! Plots of runs, as PNG and SVG, laid out like the paper's Fig. 5.
//!
//! Every plot is written twice, `<stem>.png` ([`PNG_SIZE`] pixels) and `<stem>.svg` (same size in
//! user units). The font is Noto Sans Regular (Apache-2.0), embedded in the binary by the
//! `ttf-noto-sans` crate, so no system font is needed at build or run time: it is registered
//! with plotters' `ab_glyph` renderer for text layout, and the PNG's text is rasterized from it
//! by a small backend wrapper (plotters 0.3.7's own ab_glyph drawing drops glyph bearings). The
//! SVG names `sans-serif` and leaves the glyphs to the viewer.
//!
//! Long runs are decimated before drawing: each series keeps the minimum and the maximum of every
//! bucket of samples, so impact peaks survive while a 5 kHz record stays a few thousand points.
//!
//! ```no_run
//! # use std::path::Path;
//! # fn run() -> Result<(), Box<dyn std::error::Error>> {
//! # let record = ucm_robots::record::RunRecord::default();
//! let files = ucm_plot::plot_planar_run(&record, Path::new("out/exp1_sensor"))?;
//! assert_eq!(files.len(), 2); // out/exp1_sensor.png, out/exp1_sensor.svg
//! # Ok(())
//! # }
//! ```

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use ucm_robots::record::{RunRecord, columns};

/// Size of the PNG images (and of the SVG canvas), pixels.
pub const PNG_SIZE: (u32, u32) = (1600, 1200);

/// Samples kept per series after decimation (about twice this many points: min and max of each
/// bucket).
const MAX_BUCKETS: usize = 1500;

/// Font family name the embedded font is registered under.
const FONT: &str = "sans-serif";

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The record has no samples (`time` is empty), or nothing to overlay was given.
    #[error("nothing to plot: {what}")]
    Empty {
        /// What was empty.
        what: String,
    },
    /// A column the plot needs is not in the record.
    #[error("run `{scenario}`: column `{name}` is missing")]
    MissingColumn {
        /// Scenario of the record.
        scenario: String,
        /// Column name.
        name: String,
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
    /// The output directory could not be created, or a finished image could not be moved
    /// into place.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Drawing or saving an image failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The image file.
        path: PathBuf,
        /// plotters' error message.
        message: String,
    },
    /// The embedded font was rejected by the font renderer (a build problem, not a data one).
    #[error("the embedded Noto Sans font could not be registered")]
    Font,
}

// ---------------------------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------------------------

/// Plots one planar run like a column of the paper's Fig. 5 (rows 2-4), and returns the files
/// written (`<path_stem>.png`, `<path_stem>.svg`).
///
/// Left: the Cartesian path (y against x, equal scales) with the reference dashed and the
/// obstacle outlines (closed outlines filled, open ones hatched on their left, which is the
/// obstacle side of `environment::Shape::outline`). Right, top to bottom: x position,
/// x force, y position, y force against time, references dashed, and the spans where the axis is
/// in force mode (`mode_x` / `mode_y` ≠ 0) shaded.
///
/// Needs the columns `x`, `y`, `fx`, `fy`; draws `x_ref`, `y_ref`, `fx_used`, `fy_used`,
/// `f*_ref_pos`, `f*_ref_neg`, `mode_x`, `mode_y` when present. Non-finite samples leave gaps.
///
/// # Errors
/// [`PlotError`] if the record is empty, a needed column is missing or of the wrong length, or
/// a file cannot be written.
pub fn plot_planar_run(record: &RunRecord, path_stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let figure = PlanarFigure::new(record)?;
    render(&figure, path_stem)
}

/// Overlays several runs (controllers or force sources on one scenario): x position, x force,
/// y position and y force against time, one colour per record, with a legend naming each
/// record's controller and force source. The references of the first record are drawn dashed.
/// Returns the files written (`<path_stem>.png`, `<path_stem>.svg`).
///
/// Needs the columns `x`, `y`, `fx`, `fy` in every record.
///
/// # Errors
/// [`PlotError`] if `records` is empty, a record is empty or lacks a needed column, or a file
/// cannot be written.
pub fn plot_overlay(records: &[&RunRecord], path_stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let figure = OverlayFigure::new(records)?;
    render(&figure, path_stem)
}

/// Plots the named columns of a run against time, one stacked subplot per column (for the 3-D
/// arm examples: `z` and `fz`, say). A column `<name>_ref`, when the record has one, is drawn
/// dashed in the same subplot. The y-axis unit is guessed from the name by [`column_unit`].
/// Returns the files written (`<path_stem>.png`, `<path_stem>.svg`).
///
/// # Errors
/// [`PlotError`] if `columns` is empty, the record is empty, a column is missing or of the
/// wrong length, or a file cannot be written.
pub fn plot_timeseries(
    record: &RunRecord,
    columns: &[&str],
    path_stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let figure = TimeseriesFigure::new(record, columns)?;
    render(&figure, path_stem)
}

/// The unit of a column, guessed from its name: `m` for positions (`x`, `y`, `z`, `p*`, and
/// their `_ref`), `N` for forces (`f*`), `N·m` for torques (`tau*`), `rad` for joint positions
/// (`q*`), `rad/s` for joint velocities (`dq*`, `qd*`), `m/s` for task velocities (`v*`, `dx*`),
/// empty for modes, flags and anything else.
pub fn column_unit(name: &str) -> &'static str {
    let base = name.strip_suffix("_ref").unwrap_or(name);
    let starts = |p: &str| base.starts_with(p);
    if starts("mode") || starts("contact") {
        ""
    } else if starts("tau") {
        "N·m"
    } else if starts("dq") || starts("qd") {
        "rad/s"
    } else if starts("dx") || starts("v") {
        "m/s"
    } else if starts("q") {
        "rad"
    } else if starts("f") {
        "N"
    } else if matches!(base.chars().next(), Some('x' | 'y' | 'z' | 'p')) {
        "m"
    } else {
        ""
    }
}

// ---------------------------------------------------------------------------------------------
// Data preparation (backend independent)
// ---------------------------------------------------------------------------------------------

/// How a line is drawn.
#[derive(Clone, Copy, Debug)]
struct Pen {
    color: RGBColor,
    width: u32,
    dashed: bool,
}

impl Pen {
    const fn solid(color: RGBColor, width: u32) -> Self {
        Pen {
            color,
            width,
            dashed: false,
        }
    }

    const fn dashed(color: RGBColor, width: u32) -> Self {
        Pen {
            color,
            width,
            dashed: true,
        }
    }
}

// A palette that survives grey-scale printing and common colour blindness reasonably well.
const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const PURPLE: RGBColor = RGBColor(148, 103, 189);
const BROWN: RGBColor = RGBColor(140, 86, 75);
const PINK: RGBColor = RGBColor(227, 119, 194);
const OLIVE: RGBColor = RGBColor(188, 189, 34);
const CYAN: RGBColor = RGBColor(23, 190, 207);
const INK: RGBColor = RGBColor(20, 20, 20);
const GREY: RGBColor = RGBColor(110, 110, 110);
const OBSTACLE_FILL: RGBColor = RGBColor(200, 200, 200);
const OBSTACLE_EDGE: RGBColor = RGBColor(80, 80, 80);
const SHADE_POS: RGBColor = RGBColor(255, 190, 110);
const SHADE_NEG: RGBColor = RGBColor(170, 150, 230);

const RECORD_COLORS: [RGBColor; 9] = [BLUE, RED, GREEN, ORANGE, PURPLE, BROWN, PINK, OLIVE, CYAN];

/// A labelled line made of finite segments (non-finite samples split it).
#[derive(Clone, Debug)]
struct Line {
    label: String,
    pen: Pen,
    segments: Vec<Vec<(f64, f64)>>,
    /// Only the bulk of the values sets the axis range (estimates with spikes); the rest is
    /// clipped, and the legend says so.
    robust: bool,
}

impl Line {
    fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// A time span in which an axis is in force mode.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    t0: f64,
    t1: f64,
    /// `+1` or `−1`: the sign of the mode.
    sign: i8,
}

/// One subplot against time.
#[derive(Clone, Debug)]
struct TimePanel {
    caption: Option<String>,
    y_desc: String,
    /// Show the time axis description under this panel.
    x_desc: bool,
    lines: Vec<Line>,
    spans: Vec<Span>,
    /// Explain the shading in the legend (once per axis is enough).
    span_legend: bool,
    /// Keep zero inside the y range (force panels).
    include_zero: bool,
}

/// The y-against-x panel.
#[derive(Clone, Debug)]
struct PathPanel {
    caption: String,
    lines: Vec<Line>,
    obstacles: Vec<Vec<(f64, f64)>>,
}

/// Checks a column's presence and length.
fn column<'a>(record: &'a RunRecord, name: &str) -> Result<&'a [f64], PlotError> {
    let values = record
        .column(name)
        .ok_or_else(|| PlotError::MissingColumn {
            scenario: record.scenario.clone(),
            name: name.to_string(),
        })?;
    check_length(record, name, values)?;
    Ok(values)
}

/// A column if present (checked for length), `None` if absent.
fn optional_column<'a>(record: &'a RunRecord, name: &str) -> Result<Option<&'a [f64]>, PlotError> {
    match record.column(name) {
        Some(values) => {
            check_length(record, name, values)?;
            Ok(Some(values))
        }
        None => Ok(None),
    }
}

fn check_length(record: &RunRecord, name: &str, values: &[f64]) -> Result<(), PlotError> {
    if values.len() != record.time.len() {
        return Err(PlotError::ColumnLength {
            scenario: record.scenario.clone(),
            name: name.to_string(),
            len: values.len(),
            expected: record.time.len(),
        });
    }
    Ok(())
}

fn check_not_empty(record: &RunRecord) -> Result<(), PlotError> {
    if record.time.is_empty() {
        return Err(PlotError::Empty {
            what: format!("run `{}` has no samples", record.scenario),
        });
    }
    Ok(())
}

/// Splits `(x[i], y[i])` into runs of finite points and decimates each run: every bucket of
/// `bucket` consecutive samples keeps its first point and its minimum and maximum in `y`, in
/// sample order (the last sample of a run is always kept).
fn decimate(x: &[f64], y: &[f64], bucket: usize) -> Vec<Vec<(f64, f64)>> {
    let bucket = bucket.max(1);
    let mut segments = Vec::new();
    let mut i = 0;
    let n = x.len().min(y.len());
    while i < n {
        while i < n && !(x[i].is_finite() && y[i].is_finite()) {
            i += 1;
        }
        let start = i;
        while i < n && x[i].is_finite() && y[i].is_finite() {
            i += 1;
        }
        if i == start {
            continue;
        }
        let mut seg = Vec::new();
        let mut b = start;
        while b < i {
            let e = (b + bucket).min(i);
            if e - b <= 3 {
                seg.extend((b..e).map(|k| (x[k], y[k])));
            } else {
                let (mut lo, mut hi) = (b, b);
                for k in b..e {
                    if y[k] < y[lo] {
                        lo = k;
                    }
                    if y[k] > y[hi] {
                        hi = k;
                    }
                }
                let mut keep = [b, lo, hi];
                keep.sort_unstable();
                let mut last = usize::MAX;
                for k in keep {
                    if k != last {
                        seg.push((x[k], y[k]));
                        last = k;
                    }
                }
            }
            b = e;
        }
        let last = (x[i - 1], y[i - 1]);
        if seg.last() != Some(&last) {
            seg.push(last);
        }
        segments.push(seg);
    }
    segments
}

/// Decimates a path (y against x) by keeping every `stride`-th finite point.
fn decimate_path(x: &[f64], y: &[f64], stride: usize) -> Vec<Vec<(f64, f64)>> {
    let stride = stride.max(1);
    let mut segments = Vec::new();
    let mut seg: Vec<(f64, f64)> = Vec::new();
    let n = x.len().min(y.len());
    for k in 0..n {
        if x[k].is_finite() && y[k].is_finite() {
            if k % stride == 0 || k + 1 == n || seg.is_empty() {
                seg.push((x[k], y[k]));
            }
        } else if !seg.is_empty() {
            segments.push(std::mem::take(&mut seg));
        }
    }
    if !seg.is_empty() {
        segments.push(seg);
    }
    segments
}

/// Drops the points of a path that come back within about 0.4 % of its extent of a point
/// already kept, splitting the path there: a periodic reference is drawn once, so the dashes of
/// its later laps do not fill the gaps of the first.
fn drop_revisits(segments: Vec<Vec<(f64, f64)>>) -> Vec<Vec<(f64, f64)>> {
    let pts = || segments.iter().flatten();
    let (x0, x1) = padded_range(pts().map(|p| p.0), false, 0.0);
    let (y0, y1) = padded_range(pts().map(|p| p.1), false, 0.0);
    let cell = 0.004 * (x1 - x0).max(y1 - y0);
    if !(cell.is_finite() && cell > 0.0) {
        return segments;
    }
    let key = |p: &(f64, f64)| {
        (
            ((p.0 - x0) / cell).floor() as i64,
            ((p.1 - y0) / cell).floor() as i64,
        )
    };
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for seg in segments {
        let mut current: Vec<(f64, f64)> = Vec::new();
        // Cells of the current run are only marked once the run has moved on, so a slow
        // start does not count as a revisit of itself.
        let mut pending: Vec<(i64, i64)> = Vec::new();
        for p in seg {
            let (i, j) = key(&p);
            let revisit = (-1..=1).any(|di| (-1..=1).any(|dj| seen.contains(&(i + di, j + dj))));
            if revisit {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            } else {
                current.push(p);
            }
            pending.push((i, j));
            // Mark cells a few points behind the head.
            if pending.len() > 8 {
                seen.insert(pending.remove(0));
            }
        }
        if current.len() >= 2 {
            out.push(current);
        }
    }
    out
}

fn bucket_size(n: usize) -> usize {
    n.div_ceil(MAX_BUCKETS).max(1)
}

/// A line of `values` against time, or `None` when it has no finite point.
fn time_line(record: &RunRecord, values: &[f64], label: &str, pen: Pen) -> Option<Line> {
    let segments = decimate(&record.time, values, bucket_size(values.len()));
    (!segments.is_empty()).then(|| Line {
        label: label.to_string(),
        pen,
        segments,
        robust: false,
    })
}

/// The spans where `mode` ≠ 0, merged when closer than `min_gap` s.
fn mode_spans(time: &[f64], mode: &[f64], min_gap: f64) -> Vec<Span> {
    let mut spans: Vec<Span> = Vec::new();
    let n = time.len().min(mode.len());
    let mut k = 0;
    while k < n {
        let sign = mode_sign(mode[k]);
        if sign == 0 {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && mode_sign(mode[k]) == sign {
            k += 1;
        }
        let t0 = time[start];
        let t1 = if k < n { time[k] } else { time[n - 1] };
        match spans.last_mut() {
            Some(last) if last.sign == sign && t0 - last.t1 <= min_gap => last.t1 = t1,
            _ => spans.push(Span { t0, t1, sign }),
        }
    }
    spans
}

fn mode_sign(m: f64) -> i8 {
    if m > 0.5 {
        1
    } else if m < -0.5 {
        -1
    } else {
        0
    }
}

fn time_range(time: &[f64]) -> (f64, f64) {
    let finite = time.iter().copied().filter(|t| t.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

/// A padded range covering the values, never empty.
fn padded_range(values: impl Iterator<Item = f64>, include_zero: bool, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    if include_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let span = hi - lo;
    if span < 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let d = if lo.abs() > 1e-9 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

/// Decimals that show the tick values of a range of this size, about `ticks` ticks, whose step
/// is 1, 2 or 5 times a power of ten.
fn decimals(span: f64, ticks: usize) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    let raw = span / ticks.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    (-(step.log10() + 1e-9).floor()).clamp(0.0, 8.0) as usize
}

fn axis_desc(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// Position and force panels of one task axis of a planar run.
fn axis_panels(record: &RunRecord, axis: &str) -> Result<(TimePanel, TimePanel), PlotError> {
    let (pos_name, ref_name, f_name, f_used, f_pos, f_neg, mode_name) = if axis == "x" {
        (
            columns::X,
            columns::X_REF,
            columns::FX,
            columns::FX_USED,
            columns::FX_REF_POS,
            columns::FX_REF_NEG,
            columns::MODE_X,
        )
    } else {
        (
            columns::Y,
            columns::Y_REF,
            columns::FY,
            columns::FY_USED,
            columns::FY_REF_POS,
            columns::FY_REF_NEG,
            columns::MODE_Y,
        )
    };
    let (t0, t1) = time_range(&record.time);
    let spans = match optional_column(record, mode_name)? {
        Some(mode) => mode_spans(&record.time, mode, (t1 - t0) / 2000.0),
        None => Vec::new(),
    };

    let mut pos_lines = Vec::new();
    if let Some(r) = optional_column(record, ref_name)? {
        pos_lines.extend(time_line(record, r, "reference", Pen::dashed(INK, 2)));
    }
    pos_lines.extend(time_line(
        record,
        column(record, pos_name)?,
        "response",
        Pen::solid(BLUE, 2),
    ));

    let mut force_lines = Vec::new();
    for (name, label, pen) in [
        (f_pos, "F+ref", Pen::dashed(INK, 2)),
        (f_neg, "F−ref", Pen::dashed(GREY, 2)),
    ] {
        if let Some(values) = optional_column(record, name)? {
            force_lines.extend(time_line(record, values, label, pen));
        }
    }
    // The force fed to the controller (noisy sensor, or an estimate with spikes) first, so the
    // true contact force is drawn on top of it.
    if let Some(values) = optional_column(record, f_used)? {
        force_lines.extend(
            time_line(
                record,
                values,
                &format!("fed to controller ({})", record.force_source),
                Pen::solid(GREEN, 1),
            )
            .map(|l| Line { robust: true, ..l }),
        );
    }
    force_lines.extend(time_line(
        record,
        column(record, f_name)?,
        "true contact force",
        Pen::solid(RED, 2),
    ));

    let pos = TimePanel {
        caption: Some(format!("{axis} axis")),
        y_desc: format!("{axis} (m)"),
        x_desc: false,
        lines: pos_lines,
        spans: spans.clone(),
        span_legend: true,
        include_zero: false,
    };
    let force = TimePanel {
        caption: None,
        y_desc: format!("F{axis} (N)"),
        x_desc: true,
        lines: force_lines,
        spans,
        span_legend: false,
        include_zero: true,
    };
    Ok((pos, force))
}

fn run_title(record: &RunRecord) -> String {
    format!(
        "{} — controller: {} — force source: {}",
        record.scenario, record.controller, record.force_source
    )
}

/// The planar figure, data ready to draw.
struct PlanarFigure {
    title: String,
    t_range: (f64, f64),
    path: PathPanel,
    x: (TimePanel, TimePanel),
    y: (TimePanel, TimePanel),
}

impl PlanarFigure {
    fn new(record: &RunRecord) -> Result<Self, PlotError> {
        check_not_empty(record)?;
        let x = column(record, columns::X)?;
        let y = column(record, columns::Y)?;
        let stride = x.len().div_ceil(4 * MAX_BUCKETS).max(1);
        let mut lines = Vec::new();
        if let (Some(xr), Some(yr)) = (
            optional_column(record, columns::X_REF)?,
            optional_column(record, columns::Y_REF)?,
        ) {
            let segments = drop_revisits(decimate_path(xr, yr, stride));
            if !segments.is_empty() {
                lines.push(Line {
                    label: "reference".into(),
                    pen: Pen::dashed(INK, 2),
                    segments,
                    robust: false,
                });
            }
        }
        let segments = decimate_path(x, y, stride);
        if !segments.is_empty() {
            lines.push(Line {
                label: "response".into(),
                pen: Pen::solid(BLUE, 2),
                segments,
                robust: false,
            });
        }
        let obstacles = record
            .obstacle
            .iter()
            .map(|o| {
                o.iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                    .map(|p| (p[0], p[1]))
                    .collect::<Vec<_>>()
            })
            .filter(|o| o.len() >= 2)
            .collect();
        Ok(PlanarFigure {
            title: run_title(record),
            t_range: time_range(&record.time),
            path: PathPanel {
                caption: "Cartesian path".into(),
                lines,
                obstacles,
            },
            x: axis_panels(record, "x")?,
            y: axis_panels(record, "y")?,
        })
    }
}

/// The overlay figure.
struct OverlayFigure {
    title: String,
    t_range: (f64, f64),
    panels: [TimePanel; 4],
}

impl OverlayFigure {
    fn new(records: &[&RunRecord]) -> Result<Self, PlotError> {
        let Some(first) = records.first() else {
            return Err(PlotError::Empty {
                what: "no records to overlay".into(),
            });
        };
        let specs = [
            (columns::X, Some(columns::X_REF), "x axis", "x (m)", false),
            (
                columns::FX,
                Some(columns::FX_REF_POS),
                "x axis",
                "Fx (N)",
                true,
            ),
            (columns::Y, Some(columns::Y_REF), "y axis", "y (m)", false),
            (
                columns::FY,
                Some(columns::FY_REF_POS),
                "y axis",
                "Fy (N)",
                true,
            ),
        ];
        let mut t_lo = f64::INFINITY;
        let mut t_hi = f64::NEG_INFINITY;
        for r in records {
            check_not_empty(r)?;
            let (a, b) = time_range(&r.time);
            t_lo = t_lo.min(a);
            t_hi = t_hi.max(b);
        }
        let panels = specs.map(|(name, reference, caption, y_desc, is_force)| {
            let mut lines = Vec::new();
            if let Some(reference) = reference {
                let mut refs = vec![(reference, if is_force { "F+ref" } else { "reference" })];
                if is_force {
                    let neg = if name == columns::FX {
                        columns::FX_REF_NEG
                    } else {
                        columns::FY_REF_NEG
                    };
                    refs.push((neg, "F−ref"));
                }
                for (i, (col, label)) in refs.into_iter().enumerate() {
                    if let Ok(Some(values)) = optional_column(first, col) {
                        let pen = if i == 0 {
                            Pen::dashed(INK, 2)
                        } else {
                            Pen::dashed(GREY, 2)
                        };
                        lines.extend(time_line(first, values, label, pen));
                    }
                }
            }
            TimePanel {
                caption: (!is_force).then(|| caption.to_string()),
                y_desc: y_desc.to_string(),
                x_desc: is_force,
                lines,
                spans: Vec::new(),
                span_legend: false,
                include_zero: is_force,
            }
        });
        let mut panels = panels;
        for (k, r) in records.iter().enumerate() {
            let color = RECORD_COLORS[k % RECORD_COLORS.len()];
            let label = format!("{} / {}", r.controller, r.force_source);
            for (panel, (name, ..)) in panels.iter_mut().zip(specs) {
                let values = column(r, name)?;
                panel
                    .lines
                    .extend(time_line(r, values, &label, Pen::solid(color, 2)));
            }
        }
        let mut scenarios: Vec<&str> = records.iter().map(|r| r.scenario.as_str()).collect();
        scenarios.dedup();
        Ok(OverlayFigure {
            title: format!(
                "{} — comparison of {} runs",
                scenarios.join(", "),
                records.len()
            ),
            t_range: if t_lo.is_finite() {
                (t_lo, t_hi)
            } else {
                (0.0, 1.0)
            },
            panels,
        })
    }
}

/// The generic time-series figure.
struct TimeseriesFigure {
    title: String,
    t_range: (f64, f64),
    panels: Vec<TimePanel>,
}

impl TimeseriesFigure {
    fn new(record: &RunRecord, names: &[&str]) -> Result<Self, PlotError> {
        check_not_empty(record)?;
        if names.is_empty() {
            return Err(PlotError::Empty {
                what: "no columns to plot".into(),
            });
        }
        let last = names.len() - 1;
        let mut panels = Vec::with_capacity(names.len());
        for (k, &name) in names.iter().enumerate() {
            let values = column(record, name)?;
            let mut lines = Vec::new();
            let ref_name = format!("{name}_ref");
            if let Some(r) = optional_column(record, &ref_name)? {
                lines.extend(time_line(record, r, &ref_name, Pen::dashed(INK, 2)));
            }
            let color = RECORD_COLORS[k % RECORD_COLORS.len()];
            lines.extend(time_line(record, values, name, Pen::solid(color, 2)));
            panels.push(TimePanel {
                caption: None,
                y_desc: axis_desc(name, column_unit(name)),
                x_desc: k == last,
                lines,
                spans: Vec::new(),
                span_legend: false,
                include_zero: column_unit(name) == "N",
            });
        }
        Ok(TimeseriesFigure {
            title: run_title(record),
            t_range: time_range(&record.time),
            panels,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing (generic over the backend)
// ---------------------------------------------------------------------------------------------

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The backend a figure is drawn for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    /// PNG. plotters 0.3.7 polygonizes solid polylines wider than one pixel with unbounded inner
    /// miter joins, which shoot spikes far out of the chart on noisy data (plotters issue
    /// #549); such lines are drawn as overlapping one-pixel polylines instead.
    Bitmap,
    /// SVG: native stroke widths.
    Svg,
}

/// Something that draws itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB>;
}

const TITLE_SIZE: u32 = 34;
const CAPTION_SIZE: u32 = 26;
const DESC_SIZE: u32 = 24;
const TICK_SIZE: u32 = 20;
const LEGEND_SIZE: u32 = 18;

impl Figure for PlanarFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, TITLE_SIZE).into_font().color(&INK))?;
        let (w, _) = root.dim_in_pixel();
        let (left, right) = root.split_horizontally(w * 2 / 5);
        draw_path_panel(&left, &self.path, target)?;
        let (top, bottom) = {
            let (_, h) = right.dim_in_pixel();
            right.split_vertically(h / 2)
        };
        for (area, (pos, force)) in [(top, &self.x), (bottom, &self.y)] {
            let (_, h) = area.dim_in_pixel();
            let (a, b) = area.split_vertically(h * 47 / 100);
            draw_time_panel(&a, pos, self.t_range, target)?;
            draw_time_panel(&b, force, self.t_range, target)?;
        }
        Ok(())
    }
}

impl Figure for OverlayFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, TITLE_SIZE).into_font().color(&INK))?;
        let (w, _) = root.dim_in_pixel();
        let (left, right) = root.split_horizontally(w / 2);
        for (area, pair) in [(left, &self.panels[0..2]), (right, &self.panels[2..4])] {
            let (_, h) = area.dim_in_pixel();
            let (a, b) = area.split_vertically(h * 48 / 100);
            draw_time_panel(&a, &pair[0], self.t_range, target)?;
            draw_time_panel(&b, &pair[1], self.t_range, target)?;
        }
        Ok(())
    }
}

impl Figure for TimeseriesFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, TITLE_SIZE).into_font().color(&INK))?;
        let areas = root.split_evenly((self.panels.len(), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_time_panel(area, panel, self.t_range, target)?;
        }
        Ok(())
    }
}

fn style_of(pen: Pen) -> ShapeStyle {
    pen.color.stroke_width(pen.width)
}

/// Draws a line's segments (values clamped to `clamp` when given) and its legend entry.
fn draw_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    line: &Line,
    label: &str,
    target: Target,
    clamp: Option<(f64, f64)>,
) -> DrawResult<DB> {
    let pen = line.pen;
    let style = style_of(pen);
    let fix = move |p: &(f64, f64)| match clamp {
        Some((lo, hi)) => (p.0, p.1.clamp(lo, hi)),
        None => *p,
    };
    for seg in &line.segments {
        if pen.dashed {
            chart.draw_series(DashedLineSeries::new(seg.iter().map(fix), 10, 7, style))?;
        } else if target == Target::Bitmap && pen.width > 1 {
            let area = chart.plotting_area();
            let base = area.get_base_pixel();
            let pixels: Vec<(i32, i32)> = seg
                .iter()
                .map(|p| {
                    let (x, y) = chart.backend_coord(&fix(p));
                    (x - base.0, y - base.1)
                })
                .collect();
            let flat = area.strip_coord_spec();
            let w = pen.width as i32;
            for dx in 0..w {
                for dy in 0..w {
                    let shifted: Vec<(i32, i32)> = pixels
                        .iter()
                        .map(|&(x, y)| (x + dx - w / 2, y + dy - w / 2))
                        .collect();
                    flat.draw(&PathElement::new(shifted, pen.color.stroke_width(1)))?;
                }
            }
        } else {
            chart.draw_series(LineSeries::new(seg.iter().map(fix), style))?;
        }
    }
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
        .label(label)
        .legend(move |(x, y)| {
            let s = style_of(pen);
            if pen.dashed {
                DashedPathElement::new(vec![(x, y), (x + 30, y)], 8, 5, s).into_dyn()
            } else {
                PathElement::new(vec![(x, y), (x + 30, y)], s).into_dyn()
            }
        });
    Ok(())
}

/// Grid of the legend placement: which cells of the chart the lines pass through.
const GRID: (usize, usize) = (40, 24);

/// The place for the legend (a corner, or the middle of the top or bottom edge) where its box,
/// `size` = (width, height) as fractions of the plotting area, covers the fewest cells the
/// lines pass through. Ties go to the upper places, or the lower ones with `prefer_low`.
fn emptiest_corner(
    lines: &[Line],
    x: (f64, f64),
    y: (f64, f64),
    size: (f64, f64),
    prefer_low: bool,
) -> SeriesLabelPosition {
    use SeriesLabelPosition::{
        LowerLeft, LowerMiddle, LowerRight, UpperLeft, UpperMiddle, UpperRight,
    };
    let (nx, ny) = GRID;
    let mut occupied = vec![false; nx * ny];
    let cell = |u: f64, v: f64| -> Option<usize> {
        let i = (u * nx as f64).floor();
        let j = (v * ny as f64).floor();
        (i >= 0.0 && j >= 0.0 && i < nx as f64 && j < ny as f64)
            .then(|| j as usize * nx + i as usize)
    };
    let norm = |p: &(f64, f64)| ((p.0 - x.0) / (x.1 - x.0), (p.1 - y.0) / (y.1 - y.0));
    for seg in lines.iter().flat_map(|l| &l.segments) {
        for pair in seg.windows(2) {
            let (a, b) = (norm(&pair[0]), norm(&pair[1]));
            let steps = ((b.0 - a.0).abs() * nx as f64)
                .max((b.1 - a.1).abs() * ny as f64)
                .min(1e4)
                .ceil() as usize
                + 1;
            for k in 0..=steps {
                let f = k as f64 / steps as f64;
                if let Some(c) = cell(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)) {
                    occupied[c] = true;
                }
            }
        }
        if let [p] = seg.as_slice() {
            let (u, v) = norm(p);
            if let Some(c) = cell(u, v) {
                occupied[c] = true;
            }
        }
    }
    // Box of each place, in cells (the legend sits 8 px from the edges: about one cell).
    let w = ((size.0.clamp(0.05, 1.0) * nx as f64).ceil() as usize + 1).min(nx);
    let h = ((size.1.clamp(0.05, 1.0) * ny as f64).ceil() as usize + 1).min(ny);
    let (left, right, middle) = (0..w, nx - w..nx, (nx - w) / 2..(nx + w) / 2);
    let (low, high) = (0..h, ny - h..ny);
    let upper = [
        (UpperRight, right.clone(), high.clone()),
        (UpperLeft, left.clone(), high.clone()),
        (UpperMiddle, middle.clone(), high),
    ];
    let lower = [
        (LowerRight, right, low.clone()),
        (LowerLeft, left, low.clone()),
        (LowerMiddle, middle, low),
    ];
    let places: Vec<_> = if prefer_low {
        lower.into_iter().chain(upper).collect()
    } else {
        upper.into_iter().chain(lower).collect()
    };
    let mut best = (usize::MAX, UpperRight);
    for (pos, cols, rows) in places {
        let count = rows
            .flat_map(|j| cols.clone().map(move |i| j * nx + i))
            .filter(|&c| occupied[c])
            .count();
        if count < best.0 {
            best = (count, pos);
        }
    }
    best.1
}

/// The legend's size as fractions of a plotting area of `dim` pixels, for these labels.
fn legend_fraction(labels: &[&str], dim: (u32, u32)) -> (f64, f64) {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let width = 0.55 * f64::from(LEGEND_SIZE) * chars as f64 + 60.0;
    let height = (f64::from(LEGEND_SIZE) + 7.0) * labels.len() as f64 + 12.0;
    (
        width / f64::from(dim.0.max(1)),
        height / f64::from(dim.1.max(1)),
    )
}

fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(8)
        .legend_area_size(36)
        .label_font((FONT, LEGEND_SIZE).into_font().color(&INK))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .draw()
}

/// The y range of a time panel: every point of ordinary lines, the 0.5 %–99.5 % quantiles of
/// robust ones (a single estimator spike does not flatten the rest).
fn panel_y_range(panel: &TimePanel) -> (f64, f64) {
    let mut values = Vec::new();
    for line in &panel.lines {
        if line.robust {
            let mut v: Vec<f64> = line.points().map(|p| p.1).collect();
            v.sort_by(f64::total_cmp);
            if let (Some(_), Some(_)) = (v.first(), v.last()) {
                let n = v.len() - 1;
                values.push(v[n / 200]);
                values.push(v[n - n / 200]);
            }
        } else {
            values.extend(line.points().map(|p| p.1));
        }
    }
    padded_range(values.into_iter(), panel.include_zero, 0.08)
}

/// A short number for legends.
fn short_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (0.01..1e4).contains(&a) {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

fn draw_time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &TimePanel,
    t_range: (f64, f64),
    target: Target,
) -> DrawResult<DB> {
    let (y0, y1) = panel_y_range(panel);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(12)
        .margin_right(24)
        .margin_top(if panel.caption.is_some() { 6 } else { 2 })
        .margin_bottom(6)
        .x_label_area_size(if panel.x_desc { 62 } else { 34 })
        .y_label_area_size(104);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, (FONT, CAPTION_SIZE).into_font().color(&INK));
    }
    let mut chart = builder.build_cartesian_2d(t_range.0..t_range.1, y0..y1)?;

    let t_dec = decimals(t_range.1 - t_range.0, 10);
    let y_dec = decimals(y1 - y0, 6);
    let t_fmt = move |v: &f64| format!("{v:.t_dec$}");
    let y_fmt = move |v: &f64| format!("{:.y_dec$}", clean_zero(*v, y1 - y0));
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(10)
        .y_labels(6)
        .x_label_formatter(&t_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, TICK_SIZE).into_font().color(&INK))
        .axis_desc_style((FONT, DESC_SIZE).into_font().color(&INK))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .y_desc(panel.y_desc.clone());
    if panel.x_desc {
        mesh.x_desc("t (s)");
    }
    mesh.draw()?;

    let mut shaded = [false, false];
    for span in &panel.spans {
        let (color, slot) = if span.sign > 0 {
            (SHADE_POS, 0)
        } else {
            (SHADE_NEG, 1)
        };
        let fill = color.mix(0.45).filled();
        chart.draw_series(std::iter::once(Rectangle::new(
            [(span.t0, y0), (span.t1.max(span.t0), y1)],
            fill,
        )))?;
        if panel.span_legend && !shaded[slot] {
            shaded[slot] = true;
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                .label(if span.sign > 0 {
                    "force mode (+)"
                } else {
                    "force mode (−)"
                })
                .legend(move |(x, y)| Rectangle::new([(x, y - 8), (x + 30, y + 8)], fill));
        }
    }
    if y0 < 0.0 && y1 > 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t_range.0, 0.0), (t_range.1, 0.0)],
            GREY.stroke_width(1),
        )))?;
    }
    let mut labels: Vec<String> = Vec::new();
    for line in &panel.lines {
        let (lo, hi) = line
            .points()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
        let label = if lo < y0 || hi > y1 {
            let peak = if hi.abs() > lo.abs() { hi } else { lo };
            format!("{} — clipped, peak {}", line.label, short_number(peak))
        } else {
            line.label.clone()
        };
        draw_line(&mut chart, line, &label, target, Some((y0, y1)))?;
        labels.push(label);
    }
    if !panel.lines.is_empty() || shaded.iter().any(|&s| s) {
        labels.extend(
            shaded
                .iter()
                .filter(|&&s| s)
                .map(|_| "force mode (+)".to_string()),
        );
        let refs: Vec<&str> = labels.iter().map(String::as_str).collect();
        let size = legend_fraction(&refs, chart.plotting_area().dim_in_pixel());
        let corner = emptiest_corner(&panel.lines, t_range, (y0, y1), size, false);
        draw_legend(&mut chart, corner)?;
    }
    Ok(())
}

/// Rounds values that are zero up to floating-point noise to zero (no "-0.000" ticks).
fn clean_zero(v: f64, span: f64) -> f64 {
    if v.abs() < 1e-9 * span.abs().max(1e-300) {
        0.0
    } else {
        v
    }
}

/// A view box `(x0, x1, y0, y1)`.
type View = (f64, f64, f64, f64);

/// Left unit normal of the direction `d` (rotated by +90°), or `None` for a zero vector.
fn left_normal(d: (f64, f64)) -> Option<(f64, f64)> {
    let n = d.0.hypot(d.1);
    (n > 1e-15).then(|| (-d.1 / n, d.0 / n))
}

/// A band of width `w` on the left of an open polyline, as a closed polygon.
fn left_band(outline: &[(f64, f64)], w: f64) -> Vec<(f64, f64)> {
    let n = outline.len();
    let mut offset = Vec::with_capacity(n);
    for i in 0..n {
        let prev = if i > 0 { outline[i - 1] } else { outline[i] };
        let next = if i + 1 < n {
            outline[i + 1]
        } else {
            outline[i]
        };
        let nl = left_normal((next.0 - prev.0, next.1 - prev.1)).unwrap_or((0.0, 0.0));
        offset.push((outline[i].0 + w * nl.0, outline[i].1 + w * nl.1));
    }
    let mut band = outline.to_vec();
    band.extend(offset.into_iter().rev());
    band
}

/// Hatch strokes on the left of an open polyline, inside a band of width `w`, one per
/// `spacing`, starting inside the view box.
fn hatch_strokes(outline: &[(f64, f64)], w: f64, spacing: f64, view: View) -> Vec<[(f64, f64); 2]> {
    let mut strokes = Vec::new();
    for pair in outline.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let d = (b.0 - a.0, b.1 - a.1);
        let len = d.0.hypot(d.1);
        let Some(nl) = left_normal(d) else { continue };
        let t = (d.0 / len, d.1 / len);
        let count = (len / spacing).floor() as usize;
        if count > 100_000 {
            continue;
        }
        for k in 0..=count {
            let s = k as f64 * spacing;
            let p = (a.0 + s * t.0, a.1 + s * t.1);
            if p.0 >= view.0 && p.0 <= view.1 && p.1 >= view.2 && p.1 <= view.3 {
                let q = (p.0 + w * (nl.0 + 0.8 * t.0), p.1 + w * (nl.1 + 0.8 * t.1));
                strokes.push([p, q]);
            }
        }
    }
    strokes
}

fn is_closed(outline: &[(f64, f64)]) -> bool {
    match (outline.first(), outline.last()) {
        (Some(a), Some(b)) if outline.len() >= 4 => {
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
        }
        _ => false,
    }
}

/// Clips a polygon to the view box (Sutherland–Hodgman).
fn clip_polygon(polygon: &[(f64, f64)], view: View) -> Vec<(f64, f64)> {
    // Each edge: is a point inside, and where a segment crosses the edge.
    type Inside = fn((f64, f64), View) -> bool;
    type Cross = fn((f64, f64), (f64, f64), View) -> (f64, f64);
    let edges: [(Inside, Cross); 4] = [
        (
            |p, v| p.0 >= v.0,
            |a, b, v| (v.0, a.1 + (b.1 - a.1) * (v.0 - a.0) / (b.0 - a.0)),
        ),
        (
            |p, v| p.0 <= v.1,
            |a, b, v| (v.1, a.1 + (b.1 - a.1) * (v.1 - a.0) / (b.0 - a.0)),
        ),
        (
            |p, v| p.1 >= v.2,
            |a, b, v| (a.0 + (b.0 - a.0) * (v.2 - a.1) / (b.1 - a.1), v.2),
        ),
        (
            |p, v| p.1 <= v.3,
            |a, b, v| (a.0 + (b.0 - a.0) * (v.3 - a.1) / (b.1 - a.1), v.3),
        ),
    ];
    let mut poly = polygon.to_vec();
    for (inside, cross) in edges {
        if poly.is_empty() {
            break;
        }
        let input = std::mem::take(&mut poly);
        let mut prev = input[input.len() - 1];
        for &cur in &input {
            match (inside(cur, view), inside(prev, view)) {
                (true, true) => poly.push(cur),
                (true, false) => {
                    poly.push(cross(prev, cur, view));
                    poly.push(cur);
                }
                (false, true) => poly.push(cross(prev, cur, view)),
                (false, false) => {}
            }
            prev = cur;
        }
    }
    poly
}

/// Clips a segment to the view box (Liang–Barsky), or `None` if it misses it.
fn clip_segment(a: (f64, f64), b: (f64, f64), view: View) -> Option<[(f64, f64); 2]> {
    let d = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-d.0, a.0 - view.0),
        (d.0, view.1 - a.0),
        (-d.1, a.1 - view.2),
        (d.1, view.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some([
        (a.0 + t0 * d.0, a.1 + t0 * d.1),
        (a.0 + t1 * d.0, a.1 + t1 * d.1),
    ])
}

/// Clips a polyline to the view box; the visible pieces.
fn clip_polyline(line: &[(f64, f64)], view: View) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for pair in line.windows(2) {
        match clip_segment(pair[0], pair[1], view) {
            Some([p, q]) => {
                if current.last() != Some(&p) && !current.is_empty() {
                    pieces.push(std::mem::take(&mut current));
                }
                if current.is_empty() {
                    current.push(p);
                }
                current.push(q);
            }
            None => {
                if !current.is_empty() {
                    pieces.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        pieces.push(current);
    }
    pieces
}

fn draw_path_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &PathPanel,
    target: Target,
) -> DrawResult<DB> {
    const MARGIN: u32 = 14;
    const X_LABEL: u32 = 62;
    const Y_LABEL: u32 = 96;
    const CAPTION: u32 = CAPTION_SIZE + 16;

    // Data bounds: the path and the reference, and closed obstacles near them (at most the
    // path's extent again on each side); open outlines (walls) are clipped.
    let xs = panel.lines.iter().flat_map(|l| l.points().map(|p| p.0));
    let ys = panel.lines.iter().flat_map(|l| l.points().map(|p| p.1));
    let (mut x0, mut x1) = padded_range(xs, false, 0.0);
    let (mut y0, mut y1) = padded_range(ys, false, 0.0);
    if panel.lines.is_empty() {
        let xs = panel.obstacles.iter().flatten().map(|p| p.0);
        let ys = panel.obstacles.iter().flatten().map(|p| p.1);
        (x0, x1) = padded_range(xs, false, 0.0);
        (y0, y1) = padded_range(ys, false, 0.0);
    } else {
        let (sx, sy) = (x1 - x0, y1 - y0);
        let reach = sx.max(sy);
        for p in panel.obstacles.iter().filter(|o| is_closed(o)).flatten() {
            x0 = x0.min(p.0.max(x0 - reach));
            x1 = x1.max(p.0.min(x1 + reach));
            y0 = y0.min(p.1.max(y0 - reach));
            y1 = y1.max(p.1.min(y1 + reach));
        }
    }
    let pad = 0.08 * (x1 - x0).max(y1 - y0);
    (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);

    // Equal scales: widen the short side to the plotting area's aspect ratio.
    let (w, h) = area.dim_in_pixel();
    let pw = f64::from(w.saturating_sub(2 * MARGIN + Y_LABEL).max(10));
    let ph = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL + CAPTION).max(10));
    let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
    (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);

    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .caption(&panel.caption, (FONT, CAPTION_SIZE).into_font().color(&INK))
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let x_dec = decimals(x1 - x0, 6);
    let y_dec = decimals(y1 - y0, 10);
    let x_fmt = move |v: &f64| format!("{:.x_dec$}", clean_zero(*v, x1 - x0));
    let y_fmt = move |v: &f64| format!("{:.y_dec$}", clean_zero(*v, y1 - y0));
    chart
        .configure_mesh()
        .x_labels(6)
        .y_labels(10)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, TICK_SIZE).into_font().color(&INK))
        .axis_desc_style((FONT, DESC_SIZE).into_font().color(&INK))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()?;

    // Obstacles first, so the path stays visible on top.
    let view = (x0, x1, y0, y1);
    let band = 0.04 * (y1 - y0).min(x1 - x0);
    let fill = OBSTACLE_FILL.mix(0.8).filled();
    let edge = OBSTACLE_EDGE.stroke_width(3);
    for outline in &panel.obstacles {
        let closed = is_closed(outline);
        let polygon = if closed {
            outline.clone()
        } else {
            left_band(outline, band)
        };
        let polygon = clip_polygon(&polygon, view);
        if polygon.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(polygon, fill)))?;
        }
        if !closed {
            let strokes = hatch_strokes(outline, band, 0.6 * band, view);
            chart.draw_series(strokes.into_iter().filter_map(|[p, q]| {
                clip_segment(p, q, view)
                    .map(|s| PathElement::new(s.to_vec(), OBSTACLE_EDGE.stroke_width(1)))
            }))?;
        }
        let pieces = clip_polyline(outline, view);
        chart.draw_series(pieces.into_iter().map(|p| PathElement::new(p, edge)))?;
    }
    if !panel.obstacles.is_empty() {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label("obstacle")
            .legend(move |(x, y)| Rectangle::new([(x, y - 8), (x + 30, y + 8)], fill));
    }
    for line in &panel.lines {
        draw_line(&mut chart, line, &line.label, target, None)?;
    }
    if let Some(start) = panel
        .lines
        .last()
        .and_then(|l| l.segments.first())
        .and_then(|s| s.first())
    {
        chart
            .draw_series(std::iter::once(Circle::new(*start, 7, BLUE.filled())))?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 15, y), 7, BLUE.filled()));
    }
    let mut labels: Vec<&str> = panel.lines.iter().map(|l| l.label.as_str()).collect();
    labels.extend(["obstacle", "start"]);
    let size = legend_fraction(&labels, chart.plotting_area().dim_in_pixel());
    let corner = emptiest_corner(&panel.lines, (x0, x1), (y0, y1), size, true);
    draw_legend(&mut chart, corner)
}

// ---------------------------------------------------------------------------------------------
// Text for the bitmap backend
// ---------------------------------------------------------------------------------------------

/// A bitmap backend wrapper that rasterizes text itself with ab_glyph.
///
/// plotters 0.3.7's ab_glyph text drops each glyph's left side bearing, so letters drift into
/// each other ("cl" reads "d"). This wrapper lays glyphs out at their true positions (advance,
/// kerning and bearing) and delegates everything else to the inner backend. SVG does not need
/// it: its text is laid out by the viewer.
mod glyph_text {
    use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
    use plotters::prelude::DrawingBackend;
    use plotters_backend::text_anchor::{HPos, VPos};
    use plotters_backend::{
        BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontTransform,
    };

    /// A pixel of a glyph: x, y, coverage in `[0, 1]`.
    type Coverage = (i32, i32, f32);

    /// The inner backend, and the font every text is drawn with.
    pub(super) struct GlyphText<B> {
        inner: B,
        font: FontRef<'static>,
    }

    impl<B> GlyphText<B> {
        /// `None` if the font does not parse.
        pub(super) fn new(inner: B, font_bytes: &'static [u8]) -> Option<Self> {
            let font = FontRef::try_from_slice(font_bytes).ok()?;
            Some(GlyphText { inner, font })
        }

        /// Pixels (x, y, coverage) of `text` at `size` px with the top-left of its box at
        /// (0, 0), and the box's (width, height).
        fn raster(&self, text: &str, size: f64) -> (Vec<Coverage>, (i32, i32)) {
            let font = self.font.as_scaled(PxScale::from(size as f32));
            let ascent = font.ascent();
            let height = (font.ascent() - font.descent()).ceil() as i32;
            let mut caret = 0.0_f32;
            let mut prev = None;
            let mut pixels = Vec::new();
            for c in text.chars() {
                let id = font.glyph_id(c);
                if let Some(p) = prev {
                    caret += font.kern(p, id);
                }
                let glyph = id.with_scale_and_position(font.scale(), point(caret, ascent));
                if let Some(outlined) = font.outline_glyph(glyph) {
                    let b = outlined.px_bounds();
                    let (x0, y0) = (b.min.x as i32, b.min.y as i32);
                    outlined.draw(|x, y, cov| {
                        if cov > 0.0 {
                            pixels.push((x0 + x as i32, y0 + y as i32, cov.min(1.0)));
                        }
                    });
                }
                caret += font.h_advance(id);
                prev = Some(id);
            }
            (pixels, (caret.ceil() as i32, height))
        }
    }

    impl<B: DrawingBackend> DrawingBackend for GlyphText<B> {
        type ErrorType = B::ErrorType;

        fn get_size(&self) -> (u32, u32) {
            self.inner.get_size()
        }

        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.ensure_prepared()
        }

        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.present()
        }

        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.draw_pixel(point, color)
        }

        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.draw_line(from, to, style)
        }

        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.draw_rect(upper_left, bottom_right, style, fill)
        }

        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.draw_path(path, style)
        }

        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.draw_circle(center, radius, style, fill)
        }

        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.fill_polygon(vert, style)
        }

        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.inner.blit_bitmap(pos, size, src)
        }

        fn draw_text<TStyle: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &TStyle,
            pos: BackendCoord,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            let color = style.color();
            if color.alpha == 0.0 {
                return Ok(());
            }
            let (pixels, (width, height)) = self.raster(text, style.size());
            let anchor = style.anchor();
            let dx = match anchor.h_pos {
                HPos::Left => 0,
                HPos::Right => -width,
                HPos::Center => -width / 2,
            };
            let dy = match anchor.v_pos {
                VPos::Top => 0,
                VPos::Center => -height / 2,
                VPos::Bottom => -height,
            };
            let transform: FontTransform = style.transform();
            let (w, h) = self.get_size();
            for (x, y, cov) in pixels {
                let (x, y) = transform.transform(x + dx, y + dy);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                    let c = BackendColor {
                        alpha: color.alpha * f64::from(cov),
                        rgb: color.rgb,
                    };
                    self.inner.draw_pixel((x, y), c)?;
                }
            }
            Ok(())
        }

        fn estimate_text_size<TStyle: BackendTextStyle>(
            &self,
            text: &str,
            style: &TStyle,
        ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
            let font = self.font.as_scaled(PxScale::from(style.size() as f32));
            let mut width = 0.0_f32;
            let mut prev = None;
            for c in text.chars() {
                let id = font.glyph_id(c);
                if let Some(p) = prev {
                    width += font.kern(p, id);
                }
                width += font.h_advance(id);
                prev = Some(id);
            }
            let height = font.ascent() - font.descent();
            Ok((width.ceil() as u32, height.ceil() as u32))
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Output files
// ---------------------------------------------------------------------------------------------

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font(FONT, FontStyle::Normal, ttf_noto_sans::REGULAR).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// `<stem>.<ext>`, keeping any dots already in the stem.
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes the image `path` atomically (`ucm_kinematics::atomic::write_atomic_via_path`):
/// `draw` writes a temporary file beside it, which is flushed to disk and renamed into place.
/// On any error the temporary file is removed and `path` is left as it was, so a failed write
/// (a full disk) never leaves a truncated image that looks like a result.
fn write_image_atomically(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    ucm_kinematics::atomic::write_atomic_via_path(path, |tmp| draw(tmp).map_err(Staged::Plot))
        .map_err(|e| match e {
            Staged::Plot(e) => e,
            Staged::Io(source) => PlotError::Io {
                path: path.to_path_buf(),
                source,
            },
        })
}

/// An error of [`write_image_atomically`]: from drawing, or from moving the file into place.
enum Staged {
    Plot(PlotError),
    Io(std::io::Error),
}

impl From<std::io::Error> for Staged {
    fn from(e: std::io::Error) -> Self {
        Staged::Io(e)
    }
}

/// Writes the figure as `<stem>.png` and `<stem>.svg`, each atomically
/// ([`write_image_atomically`]).
fn render(figure: &impl Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let png = with_suffix(stem, "png");
    write_image_atomically(&png, |tmp| {
        let backend =
            glyph_text::GlyphText::new(BitMapBackend::new(tmp, PNG_SIZE), ttf_noto_sans::REGULAR)
                .ok_or(PlotError::Font)?;
        let root = backend.into_drawing_area();
        figure
            .draw(&root, Target::Bitmap)
            .map_err(|e| draw_error(&png, e))?;
        root.present().map_err(|e| draw_error(&png, e))
    })?;
    let svg = with_suffix(stem, "svg");
    write_image_atomically(&svg, |tmp| {
        let root = SVGBackend::new(tmp, PNG_SIZE).into_drawing_area();
        figure
            .draw(&root, Target::Svg)
            .map_err(|e| draw_error(&svg, e))?;
        root.present().map_err(|e| draw_error(&svg, e))
    })?;
    Ok(vec![png, svg])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimate_keeps_peaks_and_ends() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
        let mut y = vec![0.0; 10_000];
        y[5_003] = 7.0;
        let segs = decimate(&t, &y, 100);
        assert_eq!(segs.len(), 1);
        let s = &segs[0];
        assert!(s.len() < 400);
        assert!(s.contains(&(5_003.0, 7.0)));
        assert_eq!(s.first(), Some(&(0.0, 0.0)));
        assert_eq!(s.last(), Some(&(9_999.0, 0.0)));
    }

    #[test]
    fn decimate_splits_at_nan() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, 2.0, f64::NAN, 3.0, 4.0];
        let segs = decimate(&t, &y, 1);
        assert_eq!(
            segs,
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 3.0), (4.0, 4.0)]]
        );
    }

    #[test]
    fn mode_spans_by_sign() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let m = [0.0, 1.0, 1.0, 0.0, -1.0, -1.0];
        assert_eq!(
            mode_spans(&t, &m, 0.0),
            vec![
                Span {
                    t0: 1.0,
                    t1: 3.0,
                    sign: 1
                },
                Span {
                    t0: 4.0,
                    t1: 5.0,
                    sign: -1
                }
            ]
        );
    }

    #[test]
    fn periodic_reference_drawn_once() {
        let lap = |k: usize| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 400.0;
            (a.cos(), a.sin())
        };
        let two_laps: Vec<(f64, f64)> = (0..800).map(lap).collect();
        let kept: usize = drop_revisits(vec![two_laps]).iter().map(Vec::len).sum();
        assert!((380..=410).contains(&kept), "{kept}");
    }

    #[test]
    fn tick_decimals() {
        assert_eq!(decimals(0.0222, 6), 3);
        assert_eq!(decimals(4.0, 10), 1);
        assert_eq!(decimals(60.0, 6), 0);
        assert_eq!(decimals(0.06, 6), 2);
    }

    #[test]
    fn clipping() {
        let view = (0.0, 1.0, 0.0, 1.0);
        let seg = clip_segment((-1.0, 0.5), (2.0, 0.5), view).unwrap();
        assert_eq!(seg, [(0.0, 0.5), (1.0, 0.5)]);
        assert!(clip_segment((-1.0, 2.0), (2.0, 2.0), view).is_none());
        let square = [(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)];
        let clipped = clip_polygon(&square, view);
        assert!(
            clipped
                .iter()
                .all(|p| (0.0..=1.0).contains(&p.0) && (0.0..=1.0).contains(&p.1))
        );
        assert_eq!(clipped.len(), 4);
    }

    #[test]
    fn legend_avoids_lines() {
        let line = Line {
            label: String::new(),
            pen: Pen::solid(BLUE, 1),
            segments: vec![vec![(0.0, 0.9), (1.0, 0.9)]],
            robust: false,
        };
        let corner = emptiest_corner(&[line], (0.0, 1.0), (0.0, 1.0), (0.4, 0.5), false);
        assert!(matches!(corner, SeriesLabelPosition::LowerRight));
    }

    #[test]
    fn units_from_names() {
        assert_eq!(column_unit("z"), "m");
        assert_eq!(column_unit("x_ref"), "m");
        assert_eq!(column_unit("fz"), "N");
        assert_eq!(column_unit("tau3"), "N·m");
        assert_eq!(column_unit("q2"), "rad");
        assert_eq!(column_unit("mode_x"), "");
    }

    #[test]
    fn suffix_keeps_dots() {
        assert_eq!(
            with_suffix(Path::new("out/run.v2"), "png"),
            PathBuf::from("out/run.v2.png")
        );
    }
}
