//! Example application: `cargo run --release -p ucm-robots --example panda_table [-- --out DIR]`
//! (`--no-supervisor`: without the safety layer, for comparison).
//! See `ucm_robots::arm::ArmScenario::panda_table`.

mod arm_example;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    arm_example::example_main(ucm_robots::arm::ArmScenario::panda_table(), &args)
}
