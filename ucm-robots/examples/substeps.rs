//! The paper's experiments with `N` RK4 substeps per control period against 10 (20 µs): every
//! metric of the summary table and its relative difference, both force sources.
//!
//! ```sh
//! cargo run --release -p ucm-robots --example substeps [-- N ...]   # default: 1 2
//! ```
use ucm_robots::output::SUMMARY_METRICS;
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario};

fn main() {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("substeps: a positive integer"))
        .collect();
    let ns = if ns.is_empty() { vec![1, 2] } else { ns };
    println!("| run | substeps | {} |", SUMMARY_METRICS.join(" | "));
    println!("|---|---:|{}", "---:|".repeat(SUMMARY_METRICS.len()));
    for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        for src in [ForceFeed::Sensor, ForceFeed::Rfob] {
            let run = |substeps: usize| {
                let o = ScenarioOptions {
                    substeps,
                    force_source: src,
                    ..ScenarioOptions::default()
                };
                run_scenario(&s, &o).expect("run").metrics
            };
            let reference = run(10);
            let cell = |m: &std::collections::BTreeMap<String, f64>, k: &str| {
                m.get(k).copied().unwrap_or(f64::NAN)
            };
            let name = format!("{} {}", s.name, src.name());
            let row: Vec<String> = SUMMARY_METRICS
                .iter()
                .map(|k| format!("{:.4e}", cell(&reference, k)))
                .collect();
            println!("| {name} | 10 | {} |", row.join(" | "));
            for &n in &ns {
                let m = run(n);
                let row: Vec<String> = SUMMARY_METRICS
                    .iter()
                    .map(|k| {
                        let (a, b) = (cell(&m, k), cell(&reference, k));
                        format!("{a:.4e} ({:+.2} %)", 100.0 * (a - b) / b)
                    })
                    .collect();
                println!("| {name} | {n} | {} |", row.join(" | "));
            }
        }
    }
}
