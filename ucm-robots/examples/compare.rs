//! UMC against the conventional baselines of `ucm_robots::baselines` on Exp-1..3 (F/T sensor;
//! UMC also with its RFOB) and on the Panda table task: prints the metric tables (Markdown)
//! and writes overlay plots of position and force.
//!
//! ```text
//! cargo run --release -p ucm-robots --example compare -- --out docs/img
//! ```

use std::path::PathBuf;

use ucm_plot::plot_overlay;
use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario, run_arm_with};
use ucm_robots::baselines::{BaselineKind, arm_baseline, pantograph_baseline};
use ucm_robots::output::markdown_table;
use ucm_robots::record::RunRecord;
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario, run_with};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(args.next().ok_or("--out needs a directory")?.into()),
            other => return Err(format!("unknown argument `{other}` (expected --out DIR)").into()),
        }
    }
    for scenario in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        let mut runs: Vec<RunRecord> = Vec::new();
        for feed in [ForceFeed::Sensor, ForceFeed::Rfob] {
            let opts = ScenarioOptions {
                force_source: feed,
                ..ScenarioOptions::default()
            };
            runs.push(run_scenario(&scenario, &opts)?);
        }
        let opts = ScenarioOptions::default();
        for kind in BaselineKind::all() {
            let (mut ctrl, limit) = pantograph_baseline(kind, &scenario);
            runs.push(run_with(&scenario, &opts, &mut ctrl, &limit)?);
        }
        print_table(&scenario.name, &runs);
        if let Some(dir) = &out {
            // The plot: UMC (sensor) and the baselines (the RFOB run is in the table).
            let recs: Vec<&RunRecord> = runs.iter().filter(|r| r.force_source != "rfob").collect();
            let stem = dir.join(format!("compare_{}", scenario.name));
            plot_overlay(&recs, &stem)?;
            finish_png(&stem)?;
        }
    }
    let panda = ArmScenario::panda_table();
    let opts = ArmOptions::default();
    let mut runs = vec![run_arm_scenario(&panda, &opts)?];
    for kind in BaselineKind::all() {
        let mut ctrl = arm_baseline(kind, &panda)?;
        runs.push(run_arm_with(&panda, &opts, ctrl.as_mut())?);
    }
    // The Franka example's own gains: 150 N/m, 10 N·m/rad, damping 2√K.
    let mut franka =
        ucm_robots::baselines::arm_baseline_with(BaselineKind::Impedance, &panda, |p| {
            p.stiffness = Some(vec![150.0, 150.0, 150.0, 10.0, 10.0, 10.0]);
        })?;
    runs.push(run_arm_with(&panda, &opts, franka.as_mut())?);
    print_table(panda.name, &runs);
    if let Some(dir) = &out {
        // plot_overlay draws x, y, fx, fy: show the circle's x and the force axis z as "y".
        let remapped: Vec<RunRecord> = runs.iter().map(panda_as_planar).collect();
        let recs: Vec<&RunRecord> = remapped.iter().collect();
        let stem = dir.join("compare_panda_table");
        plot_overlay(&recs, &stem)?;
        finish_png(&stem)?;
    }
    Ok(())
}

fn print_table(name: &str, runs: &[RunRecord]) {
    let recs: Vec<&RunRecord> = runs.iter().collect();
    println!("### {name}\n");
    println!("{}", markdown_table(&recs));
    if !runs.iter().any(|r| r.metrics.contains_key("max_depth_m")) {
        return;
    }
    let extra = [
        "free_rms_position_error_settled_m",
        "force_rms_error_rel_contact",
        "max_depth_m",
    ];
    println!(
        "| controller | force source | {} |",
        extra.map(|e| format!("`{e}`")).join(" | ")
    );
    println!("|---|---|{}", "---:|".repeat(extra.len()));
    for r in runs {
        let cells: Vec<String> = extra
            .iter()
            .map(|e| {
                r.metrics
                    .get(*e)
                    .map_or("n/a".into(), |v| format!("{v:.4}"))
            })
            .collect();
        println!(
            "| {} | {} | {} |",
            r.controller,
            r.force_source,
            cells.join(" | ")
        );
    }
    println!();
}

/// The Panda record with the z columns (`z`, `z_ref`, `fz`, `fz_used`, `fz_ref_*`, `mode_z`)
/// in the y columns so that `plot_overlay` can draw it.
fn panda_as_planar(r: &RunRecord) -> RunRecord {
    let mut p = r.clone();
    for (to, from) in [
        ("y", "z"),
        ("y_ref", "z_ref"),
        ("fy", "fz"),
        ("fy_used", "fz_used"),
        ("fy_meas", "fz_meas"),
        ("fy_ref_pos", "fz_ref_pos"),
        ("fy_ref_neg", "fz_ref_neg"),
        ("mode_y", "mode_z"),
    ] {
        if let Some(c) = r.column(from) {
            p.columns.insert(to.into(), c.to_vec());
        }
    }
    p.obstacle.clear();
    p
}

/// Drops the SVG and re-encodes the PNG with the best deflate level and adaptive filtering
/// (the docs keep PNGs under 300 KB).
fn finish_png(stem: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let _ = std::fs::remove_file(stem.with_extension("svg"));
    let path = stem.with_extension("png");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path)?));
    let mut reader = decoder.read_info()?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf)?;
    let data = &buf[..info.buffer_size()];
    let file = std::io::BufWriter::new(std::fs::File::create(&path)?);
    let mut enc = png::Encoder::new(file, info.width, info.height);
    enc.set_color(info.color_type);
    enc.set_depth(info.bit_depth);
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    enc.write_header()?.write_image_data(data)?;
    println!(
        "wrote {} ({} KB)",
        path.display(),
        std::fs::metadata(&path)?.len() / 1024
    );
    Ok(())
}
