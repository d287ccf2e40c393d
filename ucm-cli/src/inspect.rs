//! `ucm inspect ROBOT.urdf`: links, joints (type, axis, limits), masses, and the chains from
//! the root to each leaf.

use std::fmt::Write as _;
use std::path::PathBuf;

use ucm_kinematics::{JointKind, SerialChain, UrdfModel};

use crate::CliError;

/// Arguments of `ucm inspect`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Refuse a URDF that loads only with warnings (missing limits, inertia remarks,
    /// normalised axes).
    #[arg(long)]
    pub strict: bool,
}

/// Runs `ucm inspect`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let model = crate::args::load(&args.urdf, args.strict)?;
    print!("{}", report(&model));
    Ok(())
}

fn limit(v: f64) -> String {
    if v.is_infinite() {
        "-".to_owned()
    } else {
        format!("{v}")
    }
}

fn report(model: &UrdfModel) -> String {
    let mut s = String::new();
    // Warnings first, one per line, naming the link or joint.
    for w in model.warnings() {
        let _ = writeln!(s, "warning: {w}");
    }
    let links = model.links();
    let joints = model.joints();
    let total: f64 = links.iter().map(|l| l.inertial.mass).sum();
    let _ = writeln!(
        s,
        "robot '{}': {} links, {} joints, total mass {total} kg, root '{}'",
        model.name(),
        links.len(),
        joints.len(),
        links[model.root()].name
    );
    let _ = writeln!(s, "\nlinks (mass kg, centre of mass m in link frame):");
    for l in links {
        let c = l.inertial.com;
        let _ = writeln!(
            s,
            "  {:<24} {:>10}  com [{}, {}, {}]",
            l.name, l.inertial.mass, c.x, c.y, c.z
        );
    }
    let _ = writeln!(
        s,
        "\njoints (type, parent -> child, axis, limits lower/upper rad|m, velocity rad/s|m/s, effort N·m|N):"
    );
    for j in joints {
        let a = j.axis;
        let mut line = format!(
            "  {:<24} {:<10} {} -> {}",
            j.name,
            j.kind.as_str(),
            links[j.parent].name,
            links[j.child].name
        );
        if j.kind != JointKind::Fixed {
            let l = j.limits;
            let _ = write!(
                line,
                "  axis [{}, {}, {}]  limits [{}, {}] vel {} effort {}",
                a.x,
                a.y,
                a.z,
                limit(l.lower),
                limit(l.upper),
                limit(l.velocity),
                limit(l.effort)
            );
            if j.dynamics.damping != 0.0 || j.dynamics.friction != 0.0 {
                let _ = write!(
                    line,
                    " damping {} friction {}",
                    j.dynamics.damping, j.dynamics.friction
                );
            }
            if let Some(m) = j.mimic {
                let _ = write!(
                    line,
                    "  mimic {} x{} {:+}",
                    joints[m.joint].name, m.multiplier, m.offset
                );
            }
        }
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s, "\nchains (root -> leaf: actuated joints):");
    let root = &links[model.root()].name;
    for leaf in model.leaves() {
        let tip = &links[leaf].name;
        match SerialChain::new(model, root, tip) {
            Ok(c) => {
                let _ = writeln!(
                    s,
                    "  {root} -> {tip}: {} DOF ({})",
                    c.dof(),
                    c.joint_names().join(", ")
                );
            }
            Err(e) => {
                let _ = writeln!(s, "  {root} -> {tip}: no chain ({e})");
            }
        }
    }
    s
}
