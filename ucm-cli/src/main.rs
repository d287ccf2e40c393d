//! The `ucm` command: one subcommand per module.
//!
//! Every failure is one line on standard error, `ucm: error: ...`, naming the file, link,
//! joint or argument at fault, and a non-zero exit status (1; 2 for command-line syntax
//! errors reported by clap). No panics are expected; should one happen anyway, a hook prints
//! a one-line message instead of a backtrace and the exit status is 101.

mod args;
mod bench;
mod identify;
mod inspect;
mod kinematics;
mod simulate;
mod table;

use std::process::ExitCode;

/// Counts allocations for `ucm bench` (forwards to the system allocator).
#[global_allocator]
static ALLOCATOR: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;

use clap::{Parser, Subcommand};

/// Universal motion controller tools.
#[derive(Debug, Parser)]
#[command(name = "ucm", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a URDF's links, joints, masses and the chains it offers.
    Inspect(inspect::Args),
    /// Evaluate FK, Jacobian, mass matrix, gravity and bias torques of a chain at q (JSON).
    Kinematics(kinematics::Args),
    /// Simulate a scenario (the paper's experiments, the arm examples), with fault injection.
    Simulate(Box<simulate::Args>),
    /// Measure tick, kinematics and simulation speed and allocations (a few seconds).
    Bench(bench::Args),
    /// Identify nominal inertia and friction (or a URDF chain's dynamics) from a CSV log.
    Identify(identify::Args),
}

/// An error for the user: printed as one line.
#[derive(Debug)]
pub struct CliError(pub String);

impl<E: std::fmt::Display> From<E> for CliError {
    fn from(e: E) -> Self {
        Self(e.to_string())
    }
}

/// A number in an error message: Rust's shortest round-trip form where that is short
/// (`0.5`, `1000`), scientific notation for very small or very large magnitudes, so that
/// `--inertia-scale 1e-300` is echoed as `1e-300`, not as 300 zeros.
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e15).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// A clap error message on one line: the lines before the usage, joined.
fn one_line(msg: &str) -> String {
    msg.lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
        .trim_start_matches("error: ")
        .to_owned()
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".to_owned());
        let msg = msg.lines().next().unwrap_or("").to_owned();
        eprintln!("ucm: internal error (please report): {msg}");
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            eprintln!("ucm: error: {}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(&a),
        Command::Kinematics(a) => kinematics::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Identify(a) => identify::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError(msg)) => {
            let mut line = msg.replace('\n', " ");
            // One short line whatever the input held (names, numbers).
            if line.len() > 1000 {
                let cut = (0..=1000)
                    .rev()
                    .find(|&i| line.is_char_boundary(i))
                    .unwrap_or(0);
                let rest = line.len() - cut;
                line.truncate(cut);
                line.push_str(&format!("... ({rest} more bytes)"));
            }
            eprintln!("ucm: error: {line}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod num_tests {
    use super::Num;

    #[test]
    fn numbers_in_errors_stay_short() {
        assert_eq!(Num(0.5).to_string(), "0.5");
        assert_eq!(Num(1000.0).to_string(), "1000");
        assert_eq!(Num(0.0).to_string(), "0");
        assert_eq!(Num(1e-300).to_string(), "1e-300");
        assert_eq!(Num(-1e308).to_string(), "-1e308");
        assert_eq!(Num(f64::NAN).to_string(), "NaN");
        assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    }
}
