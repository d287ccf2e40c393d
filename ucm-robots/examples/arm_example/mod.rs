//! The body shared by the per-robot example programs (`planar2_wall`, `panda_table`,
//! `ur5_wall`): run the scenario with default options (the UMC under its `Supervisor`),
//! write `<out>/<name>.{csv,json,png,svg}` and print the metrics.

use std::path::PathBuf;

use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario};
use ucm_robots::output;
use ucm_robots::sim::Supervision;

/// Runs `scenario`; `args`: `--out DIR` (default `out`), `--no-supervisor` (the bare
/// controller, for comparison).
pub fn example_main(scenario: ArmScenario, args: &[String]) -> std::process::ExitCode {
    match run(scenario, args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(scenario: ArmScenario, args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let mut out = PathBuf::from("out");
    let mut opts = ArmOptions::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().ok_or("--out needs a directory")?.into(),
            "--no-supervisor" => opts.supervisor = Supervision::Off,
            other => {
                return Err(format!(
                    "unknown argument `{other}` (expected --out DIR or --no-supervisor)"
                )
                .into());
            }
        }
    }
    std::fs::create_dir_all(&out)?;
    let start = std::time::Instant::now();
    eprintln!(
        "running {} ({} s simulated)...",
        scenario.name, scenario.duration
    );
    let rec = run_arm_scenario(&scenario, &opts)?;
    let stem = out.join(scenario.name);
    output::write_csv(&rec, &stem.with_extension("csv"))?;
    output::write_metrics_json(&rec, &stem.with_extension("json"))?;
    let axis = ["x", "y", "z"][scenario.force_axis];
    let (f, mode) = (format!("f{axis}"), format!("mode_{axis}"));
    let files = ucm_plot::plot_timeseries(&rec, &["x", "y", "z", &f, &mode, "tau1"], &stem)?;
    eprintln!("done in {:.2} s", start.elapsed().as_secs_f64());
    println!("{}", output::summary_table(&[&rec]));
    for f in &rec.supervisor_faults {
        println!(
            "supervisor fault at {:.4} s: {} ({})",
            f.time_s, f.kind, f.detail
        );
    }
    for f in files {
        println!("wrote {}", f.display());
    }
    println!("wrote {}.csv and {}.json", stem.display(), stem.display());
    Ok(())
}
