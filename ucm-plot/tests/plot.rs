//! Plots and output files from a synthetic run: files exist, the PNG decodes to the right size
//! and has text, the SVG carries the axis labels, the CSV and JSON are well formed.
//!
//! Set `UCM_KEEP_TEST_OUTPUT=1` to keep the files (the path is printed).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use ucm_plot::{PNG_SIZE, PlotError, plot_overlay, plot_planar_run, plot_timeseries};
use ucm_robots::output::{
    markdown_table, metrics_json, summary_table, write_csv, write_metrics_json,
};
use ucm_robots::record::{RunRecord, columns as col};

/// A fresh directory under the system temp dir, removed on drop unless
/// `UCM_KEEP_TEST_OUTPUT` is set.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "ucm-plot-test-{tag}-{}-{nanos}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("UCM_KEEP_TEST_OUTPUT").is_some() {
            eprintln!("kept test output in {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Exp-1-like run: an ellipse reference, a wall at y = 0.27 that stops the response, where the
/// y axis saturates (mode 1) and the force tracks a sine; a noisy "used" force with one spike.
fn synthetic(force_source: &str, lag: f64) -> RunRecord {
    let n = 2_000;
    let dt = 1e-3;
    let wall = 0.27;
    let mut r = RunRecord {
        scenario: "synthetic".into(),
        controller: "umc".into(),
        force_source: force_source.into(),
        obstacle: vec![vec![[-0.1, wall], [0.1, wall]]],
        ..RunRecord::default()
    };
    let w = std::f64::consts::PI;
    for k in 0..n {
        let t = k as f64 * dt;
        r.time.push(t);
        let x_ref = 0.03 * (w * t).sin();
        let y_ref = 0.29 - 0.04 * (w * t).cos();
        let in_contact = y_ref > wall;
        let x = 0.03 * (w * (t - lag)).sin();
        let y = y_ref.min(wall);
        let f_ref = 2.0 + 0.5 * (2.0 * w * t).sin();
        let fy = if in_contact {
            f_ref.min(50.0 * (y_ref - wall))
        } else {
            0.0
        };
        let noise = 0.05 * ((k * 7919 % 101) as f64 / 50.0 - 1.0);
        let spike = if k == 1_234 { 40.0 } else { 0.0 };
        r.push(col::X, x);
        r.push(col::Y, y);
        r.push(col::X_REF, x_ref);
        r.push(col::Y_REF, y_ref);
        r.push(col::FX, 0.0);
        r.push(col::FY, fy);
        r.push(col::FX_USED, noise);
        r.push(col::FY_USED, fy + noise + spike);
        r.push(col::FX_REF_POS, 2.0);
        r.push(col::FX_REF_NEG, -2.0);
        r.push(col::FY_REF_POS, f_ref);
        r.push(col::FY_REF_NEG, -f_ref);
        r.push(col::MODE_X, 0.0);
        r.push(col::MODE_Y, if in_contact { 1.0 } else { 0.0 });
        r.push(col::CONTACT, if in_contact { 1.0 } else { 0.0 });
        r.push("z", 0.1 + 0.01 * t);
        r.push("fz", if t > 1.0 { 5.0 } else { f64::NAN });
    }
    r.metrics.insert("free_rms_position_error_m".into(), 1.5e-4);
    r.metrics.insert("force_rms_error_rel".into(), 0.12);
    r.metrics.insert("peak_force_ratio".into(), 1.3);
    r.metrics.insert("settle_time_s".into(), f64::NAN);
    r.metrics.insert("chatter_tv_per_s".into(), 12.0);
    r.metrics.insert("max_abs_torque_nm".into(), 0.8);
    r.flags.insert("diverged".into(), false);
    r
}

/// Width and height from the PNG's IHDR chunk, after checking the signature.
fn png_header_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// Decodes a PNG fully; returns (width, height, RGB(A) bytes, bytes per pixel).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>, usize) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let bpp = info.color_type.samples();
    (info.width, info.height, buf, bpp)
}

/// Fraction of dark pixels (text, axes) in a band of rows.
fn dark_fraction(rgb: &[u8], width: u32, bpp: usize, rows: std::ops::Range<u32>) -> f64 {
    let mut dark = 0usize;
    let mut total = 0usize;
    for y in rows {
        for x in 0..width {
            let i = (y as usize * width as usize + x as usize) * bpp;
            let lum = (u32::from(rgb[i]) + u32::from(rgb[i + 1]) + u32::from(rgb[i + 2])) / 3;
            dark += usize::from(lum < 100);
            total += 1;
        }
    }
    dark as f64 / total as f64
}

fn assert_png_and_svg(files: &[PathBuf], svg_texts: &[&str]) {
    assert_eq!(files.len(), 2);
    let (png, svg) = (&files[0], &files[1]);
    assert_eq!(png.extension().unwrap(), "png");
    assert_eq!(svg.extension().unwrap(), "svg");
    let bytes = std::fs::read(png).unwrap();
    assert_eq!(png_header_size(&bytes), PNG_SIZE);
    let (w, h, rgb, bpp) = decode_png(png);
    assert_eq!((w, h), PNG_SIZE);
    // The title is text drawn with the embedded font: the top rows are not blank.
    let title = dark_fraction(&rgb, w, bpp, 0..40);
    assert!(title > 0.005, "no title text drawn (dark fraction {title})");
    let text = std::fs::read_to_string(svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..40.min(text.len())]);
    for needle in svg_texts {
        assert!(text.contains(needle), "SVG lacks {needle:?}");
    }
}

#[test]
fn planar_run_png_and_svg() {
    let dir = TempDir::new("planar");
    let record = synthetic("sensor", 0.0);
    let stem = dir.path().join("nested").join("synthetic_sensor");
    let files = plot_planar_run(&record, &stem).unwrap();
    assert_eq!(
        files,
        vec![stem.with_extension("png"), stem.with_extension("svg")]
    );
    assert_png_and_svg(
        &files,
        &[
            "x (m)",
            "y (m)",
            "Fx (N)",
            "Fy (N)",
            "t (s)",
            "force mode (+)",
            "synthetic — controller: umc — force source: sensor",
            "clipped, peak",
        ],
    );
}

#[test]
fn overlay_and_timeseries() {
    let dir = TempDir::new("overlay");
    let a = synthetic("sensor", 0.0);
    let b = synthetic("rfob", 0.05);
    let files = plot_overlay(&[&a, &b], &dir.path().join("overlay")).unwrap();
    assert_png_and_svg(&files, &["umc / sensor", "umc / rfob", "Fy (N)", "t (s)"]);

    let files = plot_timeseries(&a, &["z", "fz"], &dir.path().join("arm")).unwrap();
    assert_png_and_svg(&files, &["z (m)", "fz (N)", "t (s)"]);
}

#[test]
fn plot_errors() {
    let dir = TempDir::new("errors");
    let mut record = synthetic("sensor", 0.0);
    record.columns.remove(col::FY);
    match plot_planar_run(&record, &dir.path().join("bad")) {
        Err(PlotError::MissingColumn { name, .. }) => assert_eq!(name, col::FY),
        other => panic!("expected MissingColumn, got {other:?}"),
    }
    record.push(col::FY, 1.0);
    assert!(matches!(
        plot_planar_run(&record, &dir.path().join("bad")),
        Err(PlotError::ColumnLength { len: 1, .. })
    ));
    assert!(matches!(
        plot_planar_run(&RunRecord::default(), &dir.path().join("empty")),
        Err(PlotError::Empty { .. })
    ));
    assert!(matches!(
        plot_overlay(&[], &dir.path().join("none")),
        Err(PlotError::Empty { .. })
    ));
    assert!(matches!(
        plot_timeseries(&synthetic("sensor", 0.0), &[], &dir.path().join("none")),
        Err(PlotError::Empty { .. })
    ));
    assert!(!dir.path().join("bad.png").exists());
}

/// Every image is drawn into a temporary file beside its target and renamed into place: no
/// temporary file is left after a plot, and when the image cannot be put in place (here the
/// target `<stem>.svg` is a non-empty directory, so the rename fails, as a full disk fails a
/// write) the error names the file, the earlier image is complete, and nothing else is left.
#[test]
fn images_are_written_atomically() {
    let dir = TempDir::new("atomic");
    let record = synthetic("sensor", 0.0);
    let stem = dir.path().join("run");
    plot_planar_run(&record, &stem).unwrap();
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(dir.path()), ["run.png", "run.svg"]);

    let blocked = dir.path().join("blocked.svg");
    std::fs::create_dir_all(blocked.join("inside")).unwrap();
    match plot_planar_run(&record, &dir.path().join("blocked")) {
        Err(PlotError::Io { path, .. }) => assert_eq!(path, blocked),
        other => panic!("expected Io on blocked.svg, got {other:?}"),
    }
    assert_eq!(
        names(dir.path()),
        ["blocked.png", "blocked.svg", "run.png", "run.svg"]
    );
    assert!(
        blocked.join("inside").is_dir(),
        "the blocking directory is untouched"
    );
    let (w, h, _, _) = decode_png(&dir.path().join("blocked.png"));
    assert_eq!((w, h), PNG_SIZE);
}

#[test]
fn csv_header_and_rows() {
    let dir = TempDir::new("csv");
    let record = synthetic("sensor", 0.0);
    let path = dir.path().join("run.csv");
    write_csv(&record, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let mut names: Vec<&str> = record.columns.keys().map(String::as_str).collect();
    names.sort_unstable();
    assert_eq!(header, format!("t,{}", names.join(",")));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), record.time.len());
    let fields = names.len() + 1;
    assert!(rows.iter().all(|r| r.split(',').count() == fields));
    // Values round-trip; NaN is written as NaN.
    let fz = 1 + names.iter().position(|n| *n == "fz").unwrap();
    let y = 1 + names.iter().position(|n| *n == col::Y).unwrap();
    let row: Vec<&str> = rows[500].split(',').collect();
    assert_eq!(row[0].parse::<f64>().unwrap(), record.time[500]);
    assert_eq!(
        row[y].parse::<f64>().unwrap(),
        record.column(col::Y).unwrap()[500]
    );
    assert_eq!(row[fz], "NaN");
}

#[test]
fn csv_rejects_ragged_columns() {
    let dir = TempDir::new("ragged");
    let mut record = synthetic("sensor", 0.0);
    record.push("extra", 1.0);
    let path = dir.path().join("run.csv");
    assert!(write_csv(&record, &path).is_err());
    assert!(!path.exists());
}

#[test]
fn metrics_json_with_null_for_nan() {
    let dir = TempDir::new("json");
    let mut record = synthetic("rfob", 0.0);
    record
        .metrics
        .insert("peak_force_ratio".into(), f64::INFINITY);
    let path = dir.path().join("run.json");
    write_metrics_json(&record, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, metrics_json(&record).unwrap() + "\n");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["scenario"], "synthetic");
    assert_eq!(v["controller"], "umc");
    assert_eq!(v["force_source"], "rfob");
    assert!(v["metrics"]["settle_time_s"].is_null());
    assert!(v["metrics"]["peak_force_ratio"].is_null());
    assert_eq!(v["metrics"]["force_rms_error_rel"], 0.12);
    assert_eq!(v["flags"]["diverged"], false);
    // Keys in the documented order.
    let at = |key: &str| text.find(&format!("\"{key}\":")).unwrap();
    let order = ["scenario", "controller", "force_source", "metrics", "flags"].map(at);
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{text}");
}

#[test]
fn summary_tables() {
    let a = synthetic("sensor", 0.0);
    let mut b = synthetic("rfob", 0.0);
    b.metrics.clear();
    b.flags.insert("diverged".into(), true);
    let text = summary_table(&[&a, &b]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    for name in [
        "scenario",
        "force source",
        "free_rms_position_error_m",
        "max_abs_torque_nm",
        "diverged",
    ] {
        assert!(lines[0].contains(name), "{name}");
    }
    assert!(
        lines[2].contains("1.500e-4") && lines[2].contains("0.1200"),
        "{text}"
    );
    assert!(lines[2].trim_end().ends_with("no"));
    assert!(lines[3].contains("n/a") && lines[3].trim_end().ends_with("yes"));
    assert_eq!(lines[2].len(), lines[3].len());

    let md = markdown_table(&[&a, &b]);
    let rows: Vec<&str> = md.lines().collect();
    assert_eq!(rows.len(), 4, "{md}");
    assert!(rows.iter().all(|r| r.starts_with('|') && r.ends_with('|')));
    assert_eq!(rows[0].matches('|').count(), rows[2].matches('|').count());
}
