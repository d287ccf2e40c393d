//! Argument helpers shared by subcommands.

use std::path::Path;

use ucm_kinematics::UrdfModel;

use crate::CliError;

/// Most values a list option (`--q`, `--qd`) takes: the largest chain's DOF.
pub const MAX_LIST_VALUES: usize = ucm_kinematics::MAX_CHAIN_DOF;

/// Loads a URDF, prefixing errors with the file name. With `strict`, a model with warnings
/// is an error too ([`UrdfModel::check_strict`]).
pub fn load(path: &Path, strict: bool) -> Result<UrdfModel, CliError> {
    let at = |e: ucm_kinematics::ModelError| CliError(format!("{}: {e}", path.display()));
    let model = UrdfModel::from_file(path).map_err(at)?;
    if strict {
        model.check_strict().map_err(at)?;
    }
    Ok(model)
}

/// Parses a comma-separated list of finite numbers for option `--{name}`.
pub fn parse_list(name: &str, text: &str) -> Result<Vec<f64>, CliError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let count = text.split(',').count();
    if count > MAX_LIST_VALUES {
        return Err(CliError(format!(
            "--{name}: {count} values, more than the limit of {MAX_LIST_VALUES}"
        )));
    }
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(CliError(format!(
                    "--{name}: value {} ('{}') is not finite",
                    i + 1,
                    clip(s)
                ))),
                Err(_) => Err(CliError(format!(
                    "--{name}: value {} ('{}') is not a number",
                    i + 1,
                    clip(s)
                ))),
            }
        })
        .collect()
}

/// At most 40 characters of a user's text, for error messages.
fn clip(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_owned()
    } else {
        format!("{}…", s.chars().take(40).collect::<String>())
    }
}
