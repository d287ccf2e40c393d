//! The shipped arm scenarios with the gains of the URDF rule (`ucm_kinematics::for_chain`)
//! instead of their hand-set presets: no divergence, force RMS ≤ 5 %, peak ≤ 2, free-motion
//! RMS ≤ 1 mm (issue 13, item 2). The nominal inertia ×0.8 case is not covered here.

use ucm_core::UmcParams;
use ucm_kinematics::{Axis, ChainDynamics, Frame, SerialChain, UrdfModel, for_chain};
use ucm_robots::arm::{ArmOptions, ArmScenario, ArmTask, run_arm_scenario};

const POSE: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

fn rule(s: &ArmScenario) -> UmcParams {
    let model = UrdfModel::from_str(s.urdf).unwrap();
    let mut chain = SerialChain::new(&model, s.base, s.tip).unwrap();
    let mut tool = Frame::identity();
    tool.translation.vector.z = s.tool_z;
    chain.set_tool(tool);
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let axes: &[Axis] = match s.task {
        ArmTask::PlanarXY => &[Axis::X, Axis::Y],
        ArmTask::Pose => &POSE,
    };
    let g = for_chain(&dynamics, &chain, &s.q0, s.dt, axes).unwrap();
    for w in &g.warnings {
        println!("{}: {w}", s.name);
    }
    g.params
}

fn panda_rule(_: usize, _: usize) -> UmcParams {
    rule(&ArmScenario::panda_table())
}
fn ur5_rule(_: usize, _: usize) -> UmcParams {
    rule(&ArmScenario::ur5_wall())
}
fn planar_rule(_: usize, _: usize) -> UmcParams {
    rule(&ArmScenario::planar2_wall())
}

fn check(mut s: ArmScenario, params: fn(usize, usize) -> UmcParams) {
    s.params = params;
    let rec = run_arm_scenario(&s, &ArmOptions::default()).unwrap();
    let m = &rec.metrics;
    println!(
        "{} (rule gains): free {:.3e} m, force err {:.4}, peak {:.3}, tv {:.0} N·m/s, max|τ| {:.1} N·m, diverged {}",
        s.name,
        m["free_rms_position_error_m"],
        m["force_rms_error_rel"],
        m["peak_force_ratio"],
        m["chatter_tv_per_s"],
        m["max_abs_torque_nm"],
        rec.flags["diverged"]
    );
    assert!(!rec.flags["diverged"], "{} diverged", s.name);
    assert!(m["force_rms_error_rel"] <= 0.05, "{}", s.name);
    assert!(m["peak_force_ratio"] <= 2.0, "{}", s.name);
    assert!(m["free_rms_position_error_m"] <= 1e-3, "{}", s.name);
}

#[test]
fn panda_table_with_rule_gains() {
    check(ArmScenario::panda_table(), panda_rule);
}

#[test]
fn ur5_wall_with_rule_gains() {
    check(ArmScenario::ur5_wall(), ur5_rule);
}

#[test]
fn planar2_wall_with_rule_gains() {
    check(ArmScenario::planar2_wall(), planar_rule);
}
