//! `ucm bench [--json]`: a quick run of the benchmark measurements (a few seconds).

use crate::CliError;

/// Arguments of `ucm bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `ucm bench`.
pub fn run(a: &Args) -> Result<(), CliError> {
    if !a.json {
        eprintln!("measuring (a few seconds)...");
    }
    let r = ucm_bench::quick();
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        let rows = [
            (
                "pantograph tick (2-DOF)",
                r.pantograph_tick_ns,
                "ns",
                "<= 500",
            ),
            (
                "Panda tick, constant inertia",
                r.panda_tick_const_inertia_ns,
                "ns",
                "<= 2000",
            ),
            (
                "Panda tick, A_n(q) from URDF",
                r.panda_tick_model_inertia_ns,
                "ns",
                "<= 4000",
            ),
            (
                "URDF FK + Jacobian (Panda)",
                r.urdf_fk_jacobian_ns,
                "ns",
                "",
            ),
            ("k FK + Jacobian (Panda)", r.k_fk_jacobian_ns, "ns", ""),
            ("Panda CRBA A(q), random q", r.panda_crba_ns, "ns", ""),
            ("Panda RNEA tau, random state", r.panda_rnea_ns, "ns", ""),
            ("Panda FK + J, random q", r.panda_fk_jacobian_ns, "ns", ""),
            (
                "speed-up over k",
                r.k_fk_jacobian_ns / r.urdf_fk_jacobian_ns,
                "x",
                ">= 3",
            ),
            (
                "Exp-1 real-time factor",
                r.exp1_realtime_factor,
                "x",
                ">= 100",
            ),
            (
                "Exp-1, its controller alone",
                r.exp1_controller_realtime_factor,
                "x",
                "",
            ),
            (
                "allocations per tick (max)",
                r.allocations_per_tick.unwrap_or(f64::NAN),
                "",
                "== 0",
            ),
        ];
        println!("{:<32} {:>12} {:<4} budget", "measurement", "median", "");
        for (name, v, unit, budget) in rows {
            println!("{name:<32} {v:>12.1} {unit:<4} {budget}");
        }
    }
    Ok(())
}
