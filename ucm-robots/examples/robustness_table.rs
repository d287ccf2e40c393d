//! The robustness table of `docs/results.md` (`ucm_robots::robust_table`): the UMC with the
//! F/T sensor and with its RFOB, and the four tuned baselines, each under the same faults
//! (inertia, friction model, contact stiffness, delay), on one of the paper's experiments.
//!
//! ```text
//! cargo run --release -p ucm-robots --example robustness_table [-- --scenario exp1|exp2|exp3]
//! ```

use ucm_robots::robust_table::markdown;
use ucm_robots::scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = Scenario::exp1();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--scenario" => {
                scenario = match args.next().as_deref() {
                    Some("exp1") => Scenario::exp1(),
                    Some("exp2") => Scenario::exp2(),
                    Some("exp3") => Scenario::exp3(),
                    other => return Err(format!("--scenario exp1|exp2|exp3, got {other:?}").into()),
                }
            }
            other => return Err(format!("unknown argument `{other}` (expected --scenario)").into()),
        }
    }
    println!(
        "{}: force RMS error / peak ratio / diverged\n",
        scenario.name
    );
    print!("{}", markdown(&scenario)?);
    Ok(())
}
