//! The table task ([`ucm_robots::table`]) built with `ArmScenario::builder`, the URDF gain rule
//! ([`ucm_kinematics::for_chain`]) and the default start configuration (IK), on the Panda and
//! the UR5 shipped in the repo and on arms from the pip package `example-robot-data` (skipped,
//! with a printed reason, when the package is not found). The planar arm has no z axis; its
//! rule-gain run is in `gain_rule.rs`.
//!
//! Bounds (issue 13, item 2), each with the true nominal inertia and with `A_n = 0.8 A`: no
//! divergence, force RMS ≤ 5 %, peak ≤ 2, free-motion RMS ≤ 1 mm, tangential RMS in contact
//! ≤ 1 mm, on every arm (the Unitree Z1 and the xArm7, whose URDFs declare joint Coulomb
//! friction, through the rule's friction-raised σ-observer bandwidth). Item 8: the Panda's torque rate (p99 over
//! joints and ticks) ≤ 1000 N·m/s without a rate limit, and the bounds with libfranka's
//! 1000 N·m/s limit.

use std::path::PathBuf;

use ucm_robots::arm::{ArmOptions, ArmScenario, ArmTask, UrdfSource, run_arm_scenario};
use ucm_robots::sim::ForceFeed;
use ucm_robots::table::table_metrics;

struct Outcome {
    free: f64,
    force: f64,
    peak: f64,
    tangential: f64,
    rate_max: f64,
    rate_p99: f64,
    diverged: bool,
}

#[derive(Clone, Copy)]
struct Case {
    task: ArmTask,
    inertia_scale: f64,
    rate_limit: Option<f64>,
    force: ForceFeed,
}

const POSE: Case = Case {
    task: ArmTask::Pose,
    inertia_scale: 1.0,
    rate_limit: None,
    force: ForceFeed::Sensor,
};

fn run_table(name: &str, urdf: UrdfSource, base: &str, tip: &str, c: Case) -> Outcome {
    let mut b = ArmScenario::builder(urdf, base, tip)
        .name(name)
        .task(c.task);
    if let Some(r) = c.rate_limit {
        b = b.torque_rate_limit(r);
    }
    let s = b.build().unwrap_or_else(|e| panic!("{name}: {e}"));
    let o = ArmOptions {
        inertia_scale: c.inertia_scale,
        force_source: c.force,
        ..ArmOptions::default()
    };
    let mut rec = run_arm_scenario(&s, &o).unwrap();
    table_metrics(&mut rec);
    let m = &rec.metrics;
    let get = |k: &str| m.get(k).copied().unwrap_or(f64::NAN);
    let o = Outcome {
        free: get("free_rms_position_error_m"),
        force: get("force_rms_error_rel"),
        peak: get("peak_force_ratio"),
        tangential: get("contact_rms_tangential_error_m"),
        rate_max: get("torque_rate_max_nm_s"),
        rate_p99: get("torque_rate_p99_nm_s"),
        diverged: rec.flags["diverged"],
    };
    println!(
        "{name} table ({}, ×{}, rate limit {:?}, {}; q0 {:.3?}): free {:.3e} m, force err {:.4}, peak {:.3}, tangential {:.3e} m, torque rate max {:.0} p99 {:.0} N·m/s, diverged {}",
        c.task.name(),
        c.inertia_scale,
        c.rate_limit,
        c.force.name(),
        s.q0,
        o.free,
        o.force,
        o.peak,
        o.tangential,
        o.rate_max,
        o.rate_p99,
        o.diverged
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

fn shipped() -> [(&'static str, &'static str, &'static str, &'static str); 2] {
    [
        (
            "panda",
            ucm_robots::arm::PANDA_URDF,
            "panda_link0",
            "panda_link8",
        ),
        ("ur5", ucm_robots::arm::UR5_URDF, "base_link", "tool0"),
    ]
}

#[test]
fn shipped_arms_on_the_table() {
    for (name, urdf, base, tip) in shipped() {
        for task in [ArmTask::Pose, ArmTask::Position] {
            let c = Case { task, ..POSE };
            let o = run_table(name, UrdfSource::Text(urdf.into()), base, tip, c);
            assert_bounds(name, &o);
        }
    }
}

/// Issue 13, item 8: without a rate limit, the 99th percentile of the Panda's torque rate over
/// joints and ticks is within libfranka's 1000 N·m/s (0.93 kN·m/s measured; 15 kN·m/s with
/// the earlier rule).
#[test]
fn panda_torque_rate_without_a_limit() {
    let urdf = UrdfSource::Text(ucm_robots::arm::PANDA_URDF.into());
    let o = run_table("panda", urdf, "panda_link0", "panda_link8", POSE);
    assert!(o.rate_p99 <= 1000.0, "p99 {}", o.rate_p99);
}

#[test]
fn shipped_arms_on_the_table_with_nominal_inertia_0_8() {
    for (name, urdf, base, tip) in shipped() {
        let c = Case {
            inertia_scale: 0.8,
            ..POSE
        };
        let o = run_table(name, UrdfSource::Text(urdf.into()), base, tip, c);
        assert_bounds(&format!("{name} ×0.8"), &o);
    }
}

/// Issue 13, item 8: with libfranka's 1 000 N·m/s per joint as the controller's torque-rate
/// limit (the observers see the limited torque), the Panda still meets the bounds, and the
/// commanded torque never changes faster than the limit.
#[test]
fn panda_table_with_the_franka_torque_rate_limit() {
    let c = Case {
        rate_limit: Some(1000.0),
        ..POSE
    };
    let urdf = UrdfSource::Text(ucm_robots::arm::PANDA_URDF.into());
    let o = run_table("panda (1000 N·m/s)", urdf, "panda_link0", "panda_link8", c);
    assert_bounds("panda (1000 N·m/s)", &o);
    assert!(o.rate_max <= 1000.0 * (1.0 + 1e-9), "{}", o.rate_max);
}

/// Issue 13, item 2 with the RFOB (no F/T sensor; `ucm_kinematics::rfob_route`: second order
/// at 0.2/Δt, the exogenous inertial force removed, the rotation axes' band widened): the
/// Panda and the UR5, pose and position tasks, ×1 and ×0.8.
#[test]
fn shipped_arms_on_the_table_with_the_rfob() {
    for (name, urdf, base, tip) in shipped() {
        for task in [ArmTask::Pose, ArmTask::Position] {
            for inertia_scale in [1.0, 0.8] {
                let c = Case {
                    task,
                    inertia_scale,
                    force: ForceFeed::Rfob,
                    ..POSE
                };
                let o = run_table(name, UrdfSource::Text(urdf.into()), base, tip, c);
                assert_bounds(&format!("{name} rfob {} ×{inertia_scale}", task.name()), &o);
            }
        }
    }
}

/// Issue 13, item 8 with the RFOB: with libfranka's 1 000 N·m/s limit the Panda (and the UR5)
/// still meet the force and position bounds, pose and position tasks, ×1 and ×0.8, and the
/// torque never changes faster than the limit. The limiter starts from the holding torque
/// `g(q0)` of the arm at rest (`ArmUmcController::from_robot`); from 0 the Panda missed
/// (pose 8.13 % / 12.6 %) while the limiter ramped the torque up to gravity and the arm sagged.
#[test]
fn shipped_arms_with_the_rfob_and_the_franka_torque_rate_limit() {
    for (name, urdf, base, tip) in shipped() {
        for task in [ArmTask::Pose, ArmTask::Position] {
            for inertia_scale in [1.0, 0.8] {
                let c = Case {
                    task,
                    inertia_scale,
                    force: ForceFeed::Rfob,
                    rate_limit: Some(1000.0),
                };
                let label = format!("{name} rfob 1000 N·m/s {} ×{inertia_scale}", task.name());
                let o = run_table(&label, UrdfSource::Text(urdf.into()), base, tip, c);
                assert_bounds(&label, &o);
                assert!(
                    o.rate_max <= 1000.0 * (1.0 + 1e-9),
                    "{label}: {}",
                    o.rate_max
                );
            }
        }
    }
}

/// Issue 13, item 8 with the RFOB: the Panda's torque-rate p99 without a limit is within
/// libfranka's 1000 N·m/s (565 N·m/s measured, 543 before the route's `C` of issue 13's UR10 step; 918 with the first-order RFOB at `g_d`, which
/// missed the force bound).
#[test]
fn panda_rfob_torque_rate_without_a_limit() {
    let urdf = UrdfSource::Text(ucm_robots::arm::PANDA_URDF.into());
    let c = Case {
        force: ForceFeed::Rfob,
        ..POSE
    };
    let o = run_table("panda rfob", urdf, "panda_link0", "panda_link8", c);
    assert!(o.rate_p99 <= 1000.0, "p99 {}", o.rate_p99);
}

/// `$EXAMPLE_ROBOT_DATA_DIR`, or `<site>/cmeel.prefix/share/example-robot-data/robots` of
/// `$PYTHON` (default `python3`), for its purelib and its user site (`pip install --user`).
fn example_robot_data() -> Result<PathBuf, String> {
    if let Ok(d) = std::env::var("EXAMPLE_ROBOT_DATA_DIR") {
        return Ok(PathBuf::from(d));
    }
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let out = std::process::Command::new(&py)
        .args([
            "-c",
            "import site, sysconfig; print(sysconfig.get_paths()['purelib']); print(site.getusersitepackages())",
        ])
        .output()
        .map_err(|e| format!("{py} not runnable: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let dirs: Vec<PathBuf> = text
        .lines()
        .map(|l| PathBuf::from(l.trim()).join("cmeel.prefix/share/example-robot-data/robots"))
        .collect();
    dirs.iter().find(|d| d.is_dir()).cloned().ok_or_else(|| {
        format!(
            "{dirs:?} not found (pip install example-robot-data, or set EXAMPLE_ROBOT_DATA_DIR)"
        )
    })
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
        (
            "ur10",
            "ur_description/urdf/ur10_robot.urdf",
            "base_link",
            "tool0",
        ),
        (
            "panda_erd",
            "panda_description/urdf/panda.urdf",
            "panda_link0",
            "panda_hand_tcp",
        ),
        // Five joints: no pose task (the rule refuses six rows), the position task.
        (
            "so100",
            "so_arm_description/urdf/so100.urdf",
            "base",
            "gripper",
        ),
    ] {
        let path = dir.join(file);
        let task = if name == "so100" {
            ArmTask::Position
        } else {
            ArmTask::Pose
        };
        for inertia_scale in [1.0, 0.8] {
            let c = Case {
                inertia_scale,
                task,
                ..POSE
            };
            let o = run_table(name, path.as_path().into(), base, tip, c);
            let label = format!("{name} ×{inertia_scale}");
            assert_bounds(&label, &o);
        }
    }
}

/// The RFOB on the example-robot-data arms where the bounds are met (×1 and ×0.8): the pose
/// and the position task on the Kinova Jaco 2, the UR3 and the package's Panda, the position
/// task on the SO-100, both tasks on the UR10. Missed, with numbers in
/// docs/bring-your-own-robot.md: the Z1 and the xArm7 (URDF Coulomb friction) on both tasks.
#[test]
fn example_robot_data_arms_on_the_table_with_the_rfob() {
    let dir = match example_robot_data() {
        Ok(d) => d,
        Err(why) => {
            println!("skipped: {why}");
            return;
        }
    };
    for (name, file, base, tip, task) in [
        (
            "kinova_jaco2",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_base",
            "j2s6s200_end_effector",
            ArmTask::Pose,
        ),
        (
            "ur3",
            "ur_description/urdf/ur3_robot.urdf",
            "base_link",
            "tool0",
            ArmTask::Pose,
        ),
        (
            "kinova_jaco2",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_base",
            "j2s6s200_end_effector",
            ArmTask::Position,
        ),
        (
            "ur3",
            "ur_description/urdf/ur3_robot.urdf",
            "base_link",
            "tool0",
            ArmTask::Position,
        ),
        (
            "panda_erd",
            "panda_description/urdf/panda.urdf",
            "panda_link0",
            "panda_hand_tcp",
            ArmTask::Position,
        ),
        (
            "panda_erd",
            "panda_description/urdf/panda.urdf",
            "panda_link0",
            "panda_hand_tcp",
            ArmTask::Pose,
        ),
        (
            "so100",
            "so_arm_description/urdf/so100.urdf",
            "base",
            "gripper",
            ArmTask::Position,
        ),
        (
            "ur10",
            "ur_description/urdf/ur10_robot.urdf",
            "base_link",
            "tool0",
            ArmTask::Pose,
        ),
        (
            "ur10",
            "ur_description/urdf/ur10_robot.urdf",
            "base_link",
            "tool0",
            ArmTask::Position,
        ),
    ] {
        let path = dir.join(file);
        for inertia_scale in [1.0, 0.8] {
            let c = Case {
                inertia_scale,
                task,
                force: ForceFeed::Rfob,
                ..POSE
            };
            let o = run_table(name, path.as_path().into(), base, tip, c);
            assert_bounds(&format!("{name} rfob {} ×{inertia_scale}", task.name()), &o);
        }
    }
}

/// The URDF with every `friction="…"` attribute set to 0 (as `rule_sweep --no-friction`).
fn strip_friction(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("friction=\"") {
        let (head, tail) = rest.split_at(i + "friction=\"".len());
        out.push_str(head);
        out.push('0');
        rest = &tail[tail.find('"').unwrap_or(0)..];
    }
    out.push_str(rest);
    out
}

/// The Unitree Z1 and the xArm7 miss the bounds with the RFOB (docs/bring-your-own-robot.md,
/// "The RFOB on arms with joint Coulomb friction"). With their URDFs' Coulomb friction set to
/// 0 (plant, torque model and rule alike) they meet them: the Z1 at both scales and both tasks,
/// the xArm7 at ×1 (at ×0.8 it misses without friction too, 5.23 % / 6.35 %, like the UR10).
/// So everything but the friction is within the bounds, and the friction is the miss.
#[test]
fn the_friction_arms_meet_the_rfob_bounds_without_their_friction() {
    let dir = match example_robot_data() {
        Ok(d) => d,
        Err(why) => {
            println!("skipped: {why}");
            return;
        }
    };
    for (name, file, base, tip, scales) in [
        (
            "unitree_z1",
            "z1_description/urdf/z1.urdf",
            "link00",
            "link06",
            &[1.0, 0.8][..],
        ),
        (
            "xarm7",
            "xarm_description/urdf/xarm7.urdf",
            "link_base",
            "link7",
            &[1.0][..],
        ),
    ] {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        let text = strip_friction(&text);
        assert!(!text.contains("friction=\"1"), "{name}: friction left");
        for task in [ArmTask::Pose, ArmTask::Position] {
            for &inertia_scale in scales {
                let c = Case {
                    inertia_scale,
                    task,
                    force: ForceFeed::Rfob,
                    ..POSE
                };
                let o = run_table(name, UrdfSource::Text(text.clone()), base, tip, c);
                assert_bounds(
                    &format!(
                        "{name} without friction, rfob {} ×{inertia_scale}",
                        task.name()
                    ),
                    &o,
                );
            }
        }
    }
}
