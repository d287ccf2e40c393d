//! Runs one tick workload of `ucm_bench` a given number of times and prints nothing else: for
//! callgrind instruction counts per tick (`scripts/tick_callgrind.sh`; instructions per tick
//! are `(Ir(N₂) − Ir(N₁)) / (N₂ − N₁)`, so set-up cancels).
//!
//! `cargo run --release -p ucm-bench --example tick_ir -- WORKLOAD N`, with `WORKLOAD` one of
//! `pantograph` (inputs from a table), `pantograph_synth` (inputs computed in the loop from
//! `t`, the measurement until Dec 20 2026), `panda_const`, `panda_model` (one kinematic pass for `x`, `J` and `A_n(q)`),
//! `panda_model_2pass` (the same with the inertia's own pass).

use std::process::ExitCode;

use ucm_bench::{PandaTick, PantographTick, Workload};

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let (Some(name), Some(n)) = (args.next(), args.next()) else {
        eprintln!(
            "usage: tick_ir pantograph|pantograph_synth|panda_const|panda_model|panda_model_2pass N"
        );
        return ExitCode::from(2);
    };
    let Ok(n) = n.parse::<usize>() else {
        eprintln!("N must be a count, got {n}");
        return ExitCode::from(2);
    };
    let mut w: Box<dyn Workload> = match name.as_str() {
        "pantograph" => Box::new(PantographTick::new()),
        "pantograph_synth" => Box::new(PantographTick::synthesized()),
        "panda_const" => Box::new(PandaTick::constant()),
        "panda_model" => Box::new(PandaTick::model()),
        "panda_model_2pass" => Box::new(PandaTick::model_two_passes()),
        _ => {
            eprintln!("unknown workload {name}");
            return ExitCode::from(2);
        }
    };
    for k in 0..n {
        w.run(k);
    }
    ExitCode::SUCCESS
}
