//! `ucm kinematics ROBOT.urdf --base LINK --tip LINK --q v1,v2,... [--qd ...] --json`:
//! one JSON object with the tip pose, Jacobian, mass matrix, gravity and bias torques.

use std::path::PathBuf;

use nalgebra::DMatrix;
use serde_json::{Value, json};
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

use crate::CliError;

/// Arguments of `ucm kinematics`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Base link (default: the URDF root).
    #[arg(long)]
    pub base: Option<String>,
    /// Tip link (default: the only leaf below the base, if there is exactly one).
    #[arg(long)]
    pub tip: Option<String>,
    /// Joint positions, comma-separated, in chain order (rad or m).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities, comma-separated (rad/s or m/s). Default: zeros.
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Print JSON (the only output format; accepted for clarity).
    #[arg(long)]
    pub json: bool,
    /// Omit the dynamics (for URDFs without inertials).
    #[arg(long)]
    pub no_dynamics: bool,
    /// Refuse a URDF that loads only with warnings.
    #[arg(long)]
    pub strict: bool,
}

fn matrix_rows(m: &DMatrix<f64>) -> Value {
    Value::from(
        (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

fn pick_tip(model: &UrdfModel, base: &str) -> Result<String, CliError> {
    let b = model
        .link_index(base)
        .ok_or_else(|| CliError(format!("unknown base link '{base}'")))?;
    let below: Vec<&str> = model
        .leaves()
        .into_iter()
        .filter(|&l| l != b && model.path(b, l).is_some())
        .map(|l| model.links()[l].name.as_str())
        .collect();
    match below.as_slice() {
        [one] => Ok((*one).to_owned()),
        [] => Err(CliError(format!("no link below base '{base}'; give --tip"))),
        many => {
            let names: Vec<String> = many.iter().map(|s| (*s).to_owned()).collect();
            Err(CliError(format!(
                "{} leaves below '{base}' ({}); give --tip",
                many.len(),
                first_names(&names)
            )))
        }
    }
}

/// The first five names, then how many more.
fn first_names(names: &[String]) -> String {
    let mut s = names.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > 5 {
        s.push_str(&format!(", ... ({} more)", names.len() - 5));
    }
    s
}

/// Runs `ucm kinematics`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let file = args.urdf.display().to_string();
    let model = crate::args::load(&args.urdf, args.strict)?;
    let base = match &args.base {
        Some(b) => b.clone(),
        None => model.links()[model.root()].name.clone(),
    };
    let tip = match &args.tip {
        Some(t) => t.clone(),
        None => pick_tip(&model, &base)?,
    };
    let chain =
        SerialChain::new(&model, &base, &tip).map_err(|e| CliError(format!("{file}: {e}")))?;
    let n = chain.dof();
    let q = crate::args::parse_list("q", &args.q)?;
    let qd = match &args.qd {
        Some(s) => crate::args::parse_list("qd", s)?,
        None => vec![0.0; n],
    };
    // Lengths, finiteness and the ranges that keep the results finite.
    chain
        .check_coordinates(&q, Some(&qd))
        .map_err(|e| match e {
            ucm_kinematics::ModelError::WrongLength {
                what,
                len,
                dof,
                joints,
            } => CliError(format!(
                "--{what} has {len} values, chain '{base}' -> '{tip}' has {dof} joints ({joints})"
            )),
            e => CliError(format!("chain '{base}' -> '{tip}': {e}")),
        })?;
    let mut jac = DMatrix::zeros(6, n);
    let pose = chain.forward(&q, &mut jac);
    let r = pose.rotation.matrix();
    // Fields in the documented order (serde_json's map would sort them).
    let mut fields: Vec<(&str, Value)> = vec![
        ("joints", json!(chain.joint_names())),
        ("position", json!(pose.translation.vector.as_slice())),
        (
            "rotation",
            json!(
                (0..3)
                    .map(|i| vec![r[(i, 0)], r[(i, 1)], r[(i, 2)]])
                    .collect::<Vec<_>>()
            ),
        ),
        ("jacobian", matrix_rows(&jac)),
    ];
    if !args.no_dynamics {
        let mut dynamics = ChainDynamics::new(&model, &chain).map_err(|e| {
            CliError(format!(
                "{file}: {e}; use --no-dynamics for kinematics only"
            ))
        })?;
        let mut a = DMatrix::zeros(n, n);
        dynamics.mass_matrix(&q, &mut a);
        let mut g = vec![0.0; n];
        dynamics.gravity_torque(&q, &mut g);
        let mut b = vec![0.0; n];
        dynamics.bias(&q, &qd, &mut b);
        fields.push(("mass_matrix", matrix_rows(&a)));
        fields.push(("gravity", json!(g)));
        fields.push(("bias", json!(b)));
    }
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("{}:{v}", Value::from(*k)))
        .collect();
    println!("{{{}}}", body.join(","));
    Ok(())
}
