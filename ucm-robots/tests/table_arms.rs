//! The table task ([`ucm_robots::table`]) with the URDF gain rule
//! ([`ucm_kinematics::for_chain`]) and the default start configuration (IK), on the Panda and
//! the UR5 shipped in the repo and on arms from the pip package `example-robot-data` (skipped,
//! with a printed reason, when the package is not found). Bounds (issue 13, item 2): no
//! divergence, force RMS ≤ 5 %, peak ≤ 2, free-motion RMS ≤ 1 mm, tangential RMS in contact
//! ≤ 1 mm. The nominal inertia ×0.8 case is not covered (the arm controller has no inertia
//! scale yet).

use std::cell::RefCell;
use std::path::PathBuf;

use ucm_core::UmcParams;
use ucm_kinematics::{Axis, ChainDynamics, SerialChain, UrdfModel, for_chain};
use ucm_robots::arm::{ArmOptions, ArmScenario, ArmTask, run_arm_scenario};
use ucm_robots::sim::RefSample;
use ucm_robots::table::{
    TABLE_BELOW, TABLE_DAMPING, TABLE_DURATION, TABLE_FORCE, TABLE_STIFFNESS,
    contact_rms_tangential_error, default_q0, table_obstacle, table_reference, torque_rate_stats,
};

const POSE: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

thread_local! {
    // ArmScenario takes a `fn` pointer for its parameters; the rule's output is handed over
    // through this (one run per thread at a time).
    static RULE: RefCell<Option<UmcParams>> = const { RefCell::new(None) };
}

fn rule_params(_: usize, _: usize) -> UmcParams {
    RULE.with(|r| r.borrow().clone().expect("rule params set"))
}

fn reference(t: f64, x0: &[f64], r: &mut RefSample) {
    table_reference(t, x0, TABLE_FORCE, r)
}

struct Outcome {
    free: f64,
    force: f64,
    peak: f64,
    tangential: f64,
    rate_max: f64,
    rate_p99: f64,
    diverged: bool,
}

fn run_table(name: &str, urdf: String, base: &str, tip: &str, rate_limit: f64) -> Outcome {
    let model = UrdfModel::from_str(&urdf).unwrap();
    let chain = SerialChain::new(&model, base, tip).unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let q0 = default_q0(&chain).unwrap_or_else(|e| panic!("{name}: default q0: {e}"));
    let g = for_chain(&dynamics, &chain, &q0, 1e-3, &POSE)
        .unwrap_or_else(|e| panic!("{name}: gain rule: {e}"));
    for w in &g.warnings {
        println!("{name}: {w}");
    }
    let mut params = g.params;
    params.torque_rate_limit = vec![rate_limit; chain.dof()];
    RULE.with(|r| *r.borrow_mut() = Some(params));
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let s = ArmScenario {
        name: leak(name.to_owned()),
        urdf: leak(urdf),
        base: leak(base.to_owned()),
        tip: leak(tip.to_owned()),
        tool_z: 0.0,
        q0: q0.clone(),
        task: ArmTask::Pose,
        obstacle: |p| table_obstacle(p, TABLE_BELOW, TABLE_STIFFNESS, TABLE_DAMPING),
        reference,
        duration: TABLE_DURATION,
        dt: 1e-3,
        params: rule_params,
        force_axis: 2,
    };
    let rec = run_arm_scenario(&s, &ArmOptions::default()).unwrap();
    let m = &rec.metrics;
    let (rate_max, rate_p99) = torque_rate_stats(&rec).unwrap();
    let o = Outcome {
        free: m["free_rms_position_error_m"],
        force: m["force_rms_error_rel"],
        peak: m["peak_force_ratio"],
        tangential: contact_rms_tangential_error(&rec, 1.0).unwrap_or(f64::NAN),
        rate_max,
        rate_p99,
        diverged: rec.flags["diverged"],
    };
    println!(
        "{name} table (rule gains, q0 {q0:.3?}): free {:.3e} m, force err {:.4}, peak {:.3}, tangential {:.3e} m, torque rate max {:.0} p99 {:.0} N·m/s, diverged {}",
        o.free, o.force, o.peak, o.tangential, o.rate_max, o.rate_p99, o.diverged
    );
    o
}

fn assert_bounds(name: &str, o: &Outcome) {
    assert!(!o.diverged, "{name} diverged");
    assert!(o.force <= 0.05, "{name}: force RMS {}", o.force);
    assert!(o.peak <= 2.0, "{name}: peak {}", o.peak);
    assert!(o.free <= 1e-3, "{name}: free RMS {}", o.free);
    assert!(
        o.tangential <= 1e-3,
        "{name}: tangential RMS {}",
        o.tangential
    );
}

#[test]
fn shipped_arms_on_the_table() {
    for (name, urdf, base, tip) in [
        (
            "panda",
            ucm_robots::arm::PANDA_URDF,
            "panda_link0",
            "panda_link8",
        ),
        ("ur5", ucm_robots::arm::UR5_URDF, "base_link", "tool0"),
    ] {
        let o = run_table(name, urdf.to_owned(), base, tip, f64::INFINITY);
        assert_bounds(name, &o);
    }
}

/// Issue 13, item 8: with libfranka's 1 000 N·m/s per joint as the controller's torque-rate
/// limit (the observers see the limited torque), the Panda still meets the bounds, and the
/// commanded torque never changes faster than the limit.
#[test]
fn panda_table_with_the_franka_torque_rate_limit() {
    let urdf = ucm_robots::arm::PANDA_URDF.to_owned();
    let o = run_table(
        "panda (1000 N·m/s)",
        urdf,
        "panda_link0",
        "panda_link8",
        1000.0,
    );
    assert_bounds("panda (1000 N·m/s)", &o);
    assert!(o.rate_max <= 1000.0 * (1.0 + 1e-9), "{}", o.rate_max);
}

/// `$EXAMPLE_ROBOT_DATA_DIR`, or `<purelib>/cmeel.prefix/share/example-robot-data/robots` of
/// `$PYTHON` (default `python3`).
fn example_robot_data() -> Result<PathBuf, String> {
    if let Ok(d) = std::env::var("EXAMPLE_ROBOT_DATA_DIR") {
        return Ok(PathBuf::from(d));
    }
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let out = std::process::Command::new(&py)
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ])
        .output()
        .map_err(|e| format!("{py} not runnable: {e}"))?;
    let lib = String::from_utf8_lossy(&out.stdout).trim().to_owned();
    let dir = PathBuf::from(lib).join("cmeel.prefix/share/example-robot-data/robots");
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(format!(
            "{} not found (pip install example-robot-data, or set EXAMPLE_ROBOT_DATA_DIR)",
            dir.display()
        ))
    }
}

#[test]
fn example_robot_data_arms_on_the_table() {
    let dir = match example_robot_data() {
        Ok(d) => d,
        Err(why) => {
            println!("skipped: {why}");
            return;
        }
    };
    for (name, file, base, tip) in [
        (
            "kinova_jaco2",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_base",
            "j2s6s200_end_effector",
        ),
        ("z1", "z1_description/urdf/z1.urdf", "link00", "link06"),
        (
            "ur3",
            "ur_description/urdf/ur3_robot.urdf",
            "base_link",
            "tool0",
        ),
        (
            "xarm7",
            "xarm_description/urdf/xarm7.urdf",
            "link_base",
            "link7",
        ),
    ] {
        let urdf = std::fs::read_to_string(dir.join(file)).unwrap();
        let o = run_table(name, urdf, base, tip, f64::INFINITY);
        assert_bounds(name, &o);
    }
}
