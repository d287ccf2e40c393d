//! Your own arm on the table task, through the library API (issue 13, item 6): load a URDF given
//! on the command line, build the scenario with `ArmScenario::builder` (start at rest at `q0`, a
//! table 1 cm below the tool, press 5 N, the gains of the URDF rule), run it, print the
//! metrics, and write the CSV and the plots (3-D tool path, force) into `out/`.
//!
//! ```text
//! cargo run --release --example custom_arm -- ARM.urdf BASE_LINK TIP_LINK [q1,q2,...] [--position]
//! cargo run --release --example custom_arm -- ucm-robots/models/panda.urdf panda_link0 panda_link8
//! ```
//!
//! Without a `q0` the start is `ucm::robots::table::default_q0` (IK to a point in front of the
//! base). `--position` runs the 3-D position task (orientation free) instead of the pose task.
//! The one-command route is `ucm simulate table --urdf ARM.urdf --base BASE --tip TIP`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ucm::prelude::*;
use ucm::robots::output::{summary_table, write_csv};

fn run(args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let positional: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let [urdf, base, tip, rest @ ..] = positional.as_slice() else {
        return Err(
            "usage: custom_arm ARM.urdf BASE_LINK TIP_LINK [q1,q2,...] [--position]".into(),
        );
    };
    let task = if args.iter().any(|a| a == "--position") {
        Task::Position
    } else {
        Task::Pose
    };
    let mut builder = ArmScenario::builder(Path::new(urdf.as_str()), base.as_str(), tip.as_str())
        .table_below(0.01)
        .press(5.0)
        .task(task);
    if let Some(q0) = rest.first() {
        let q0: Vec<f64> = q0
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("q0 '{q0}': {e}"))?;
        builder = builder.q0(q0);
    }
    // Every error names what was wrong: the file, the link, `q0[i]` and the joint's limits.
    let scenario = builder.build()?;
    println!("q0 = {:.4?} rad", scenario.q0);

    let mut rec: RunRecord = run_arm_scenario(&scenario, &ArmOptions::default())?;
    table_metrics(&mut rec);
    println!("{}", summary_table(&[&rec]));
    for key in [
        "force_rms_error_rel",
        "peak_force_ratio",
        "free_rms_position_error_m",
        "contact_rms_tangential_error_m",
        "torque_rate_p99_nm_s",
    ] {
        match rec.metrics.get(key) {
            Some(v) => println!("{key:32} {v:.4e}"),
            None => println!("{key:32} (does not apply)"),
        }
    }

    let out = PathBuf::from("out");
    std::fs::create_dir_all(&out)?;
    let stem = out.join(format!("custom_arm_{}", task.name()));
    write_csv(&rec, &stem.with_extension("csv"))?;
    ucm::plot::plot_timeseries(&rec, &["z", "fz", "mode_z"], &stem)?;
    let mut path = stem.clone().into_os_string();
    path.push("_path");
    ucm::plot::plot_path_3d(&rec, Path::new(&path))?;
    println!(
        "wrote {0}.csv, {0}.{{png,svg}} (z, force) and {0}_path.{{png,svg}} (3-D path)",
        stem.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("custom_arm: {e}");
            ExitCode::FAILURE
        }
    }
}
