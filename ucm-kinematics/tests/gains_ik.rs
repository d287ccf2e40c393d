//! The gain rule ([`ucm_kinematics::for_chain`]) and the damped-least-squares IK on the
//! robots shipped in `ucm-robots/models`.

mod common;

use ucm_core::{KinematicsDims, UmcParams};
use ucm_kinematics::{
    Axis, ChainDynamics, ChainIkError, ForChain, GainError, GainWarning, IkOptions, SerialChain,
    for_chain,
};

const XYZ: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
const POSE: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

fn chain(name: &str, base: &str, tip: &str) -> (SerialChain, ChainDynamics) {
    let model = common::robot(name);
    let chain = SerialChain::new(&model, base, tip).unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    (chain, dynamics)
}

const PANDA_Q0: [f64; 7] = [0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785];
const UR5_Q0: [f64; 6] = [0.0, -1.9, 1.9, -1.571, -1.571, 0.0];

#[test]
fn panda_gains_follow_the_rule_at_1khz_and_5khz() {
    let (c, d) = chain("panda", "panda_link0", "panda_link8");
    let g = UmcParams::for_chain(&d, &c, &PANDA_Q0, 1e-3, &POSE).unwrap();
    let p = &g.params;
    eprintln!(
        "panda pose: Λ diag {:?}, capacity {:?}, K {:?}",
        g.task_inertia, g.acceleration_capacity, p.k
    );
    assert_eq!(p.validate(KinematicsDims::vector(7, 6)), Ok(()));
    assert_eq!(
        p.torque_limit,
        vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
    assert!(p.dob_bandwidth.iter().all(|&x| (x - 50.0).abs() < 1e-9));
    for i in 0..6 {
        assert!(p.k[i] > 0.0 && p.k[i] <= 100.0 + 1e-9, "k = {:?}", p.k);
        assert!((p.c[i] - f64::min(20.0, p.k[i] / 2.0)).abs() < 1e-12);
        assert!((p.rho[i] * p.d_en[i] - 1.0).abs() < 1e-12);
        assert!(g.task_inertia[i] > 0.0 && g.task_inertia[i].is_finite());
        assert!(g.acceleration_capacity[i] > 0.0);
        // The cap: K ≤ a / (2 v_max).
        assert!(p.k[i] <= g.acceleration_capacity[i] / 0.5 + 1e-9);
    }
    // Every Panda joint has an effort limit: no warning about it.
    assert!(
        !g.warnings
            .iter()
            .any(|w| matches!(w, GainWarning::NoEffortLimit { .. }))
    );
    let g5 = for_chain(&d, &c, &PANDA_Q0, 200e-6, &POSE).unwrap();
    // 0.05 / 200 µs = 250 rad/s.
    assert!(
        g5.params
            .dob_bandwidth
            .iter()
            .all(|&x| (x - 250.0).abs() < 1e-9)
    );
    assert_eq!(g5.params.validate(KinematicsDims::vector(7, 6)), Ok(()));
}

#[test]
fn ur5_and_planar2_gains_are_valid() {
    let (c, d) = chain("ur5", "base_link", "tool0");
    let g = for_chain(&d, &c, &UR5_Q0, 1e-3, &XYZ).unwrap();
    eprintln!(
        "ur5 xyz: Λ diag {:?}, capacity {:?}, K {:?}",
        g.task_inertia, g.acceleration_capacity, g.params.k
    );
    assert_eq!(g.params.validate(KinematicsDims::vector(6, 3)), Ok(()));
    assert_eq!(
        g.params.torque_limit,
        vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    );
    let (c, d) = chain("planar2", "base", "tool");
    let g = for_chain(&d, &c, &[-0.6, 1.6], 1e-3, &[Axis::X, Axis::Y]).unwrap();
    assert_eq!(g.params.validate(KinematicsDims::vector(2, 2)), Ok(()));
}

#[test]
fn gain_rule_refuses_bad_inputs_and_singular_configurations() {
    let (c, d) = chain("ur5", "base_link", "tool0");
    assert_eq!(
        for_chain(&d, &c, &[0.0; 5], 1e-3, &XYZ),
        Err(GainError::WrongLength {
            expected: 6,
            got: 5
        })
    );
    let mut q = UR5_Q0;
    q[2] = f64::NAN;
    assert!(matches!(
        for_chain(&d, &c, &q, 1e-3, &XYZ),
        Err(GainError::NotFinite { index: 2, .. })
    ));
    assert_eq!(
        for_chain(&d, &c, &UR5_Q0, -1.0, &XYZ),
        Err(GainError::BadPeriod(-1.0))
    );
    assert_eq!(
        for_chain(&d, &c, &UR5_Q0, 1e-3, &[Axis::X, Axis::X]),
        Err(GainError::BadAxes)
    );
    // Elbow straight (q3 = 0) with the arm stretched up: the position task is singular.
    let h = std::f64::consts::FRAC_PI_2;
    let stretched = [0.0, -h, 0.0, -h, 0.0, 0.0];
    assert_eq!(
        for_chain(&d, &c, &stretched, 1e-3, &POSE).map(|_| ()),
        Err(GainError::Singular)
    );
    // The planar arm cannot have a 3-D position task.
    let (c, d) = chain("planar2", "base", "tool");
    assert_eq!(
        for_chain(&d, &c, &[-0.6, 1.6], 1e-3, &XYZ).map(|_| ()),
        Err(GainError::Singular)
    );
}

#[test]
fn ik_reaches_positions_and_poses_within_limits() {
    for (name, base, tip, q0) in [
        ("panda", "panda_link0", "panda_link8", PANDA_Q0.to_vec()),
        ("ur5", "base_link", "tool0", UR5_Q0.to_vec()),
    ] {
        let (c, _) = chain(name, base, tip);
        let start = c.pose(&q0);
        // 5 cm forward and 3 cm down from the start, same orientation.
        let mut target = start;
        target.translation.vector.x += 0.05;
        target.translation.vector.z -= 0.03;
        let p = target.translation.vector;
        let q = c
            .inverse_position([p.x, p.y, p.z], &q0, &IkOptions::default())
            .unwrap();
        let got = c.pose(&q).translation.vector;
        assert!((got - p).norm() < 1e-6, "{name}: {}", (got - p).norm());
        let q = c.inverse_pose(&target, &q0, &IkOptions::default()).unwrap();
        let f = c.pose(&q);
        assert!((f.translation.vector - p).norm() < 1e-6, "{name}");
        assert!(
            (f.rotation * target.rotation.inverse()).angle() < 1e-5,
            "{name}"
        );
        for (x, l) in q.iter().zip(c.limits()) {
            assert!(*x >= l.lower && *x <= l.upper, "{name}: {x} outside limits");
        }
    }
}

#[test]
fn ik_reports_unreachable_targets_and_bad_input() {
    let (c, _) = chain("panda", "panda_link0", "panda_link8");
    let err = c
        .inverse_position([3.0, 0.0, 0.5], &PANDA_Q0, &IkOptions::default())
        .unwrap_err();
    let ChainIkError::NotConverged {
        position_error, q, ..
    } = err
    else {
        panic!("expected NotConverged, got {err:?}");
    };
    // The Panda reaches about 0.86 m: the best try is still about 2 m short, within limits.
    assert!(position_error > 1.5, "{position_error}");
    for (x, l) in q.iter().zip(c.limits()) {
        assert!(*x >= l.lower && *x <= l.upper);
    }
    assert!(matches!(
        c.inverse_position([f64::NAN, 0.0, 0.5], &PANDA_Q0, &IkOptions::default()),
        Err(ChainIkError::NotFinite { .. })
    ));
    assert!(matches!(
        c.inverse_position([0.5, 0.0, 0.5], &[0.0; 6], &IkOptions::default()),
        Err(ChainIkError::WrongLength {
            expected: 7,
            got: 6
        })
    ));
}

/// The σ-observer bandwidth rises with the joints' Coulomb friction seen at the tool,
/// `g_σ,i = g_0 (1 + F_fr,i / F_s)` up to `0.2/Δt`, and is `g_0` without friction.
#[test]
fn sigma_bandwidth_rises_with_the_urdf_friction() {
    use ucm_kinematics::{FRICTION_FORCE_SCALE, UrdfModel};
    let text = std::fs::read_to_string(common::robot_path("planar2")).unwrap();
    let q0 = [-0.6, 1.6];
    let xy = [Axis::X, Axis::Y];
    let run = |friction: f64| {
        let t = text.replace(
            "velocity=\"3.0\"/>",
            &format!("velocity=\"3.0\"/><dynamics friction=\"{friction}\"/>"),
        );
        let model = UrdfModel::from_str(&t).unwrap();
        let c = SerialChain::new(&model, "base", "tool").unwrap();
        let d = ChainDynamics::new(&model, &c).unwrap();
        for_chain(&d, &c, &q0, 1e-3, &xy).unwrap()
    };
    let g0 = run(0.0);
    assert_eq!(g0.friction_force, vec![0.0, 0.0]);
    assert_eq!(g0.params.sigma_bandwidth, vec![50.0, 50.0]);
    for f in [0.05, 0.2, 50.0] {
        let g = run(f);
        for i in 0..2 {
            let ff = g.friction_force[i];
            assert!(ff > 0.0 && ff.is_finite(), "{ff}");
            let want = (50.0 * (1.0 + ff / FRICTION_FORCE_SCALE)).min(200.0);
            assert!(
                (g.params.sigma_bandwidth[i] - want).abs() < 1e-9,
                "f {f}: {:?} vs {want}",
                g.params.sigma_bandwidth
            );
            assert_eq!(g.params.dob_bandwidth, vec![50.0, 50.0]);
            assert_eq!(g.params.k, g0.params.k);
        }
        assert_eq!(g.params.validate(KinematicsDims::vector(2, 2)), Ok(()));
    }
    // A large friction hits the 0.2/Δt ceiling.
    assert_eq!(run(50.0).params.sigma_bandwidth, vec![200.0, 200.0]);
    // The friction force is the map's row sums: doubling the friction doubles it.
    let (a, b) = (run(0.1), run(0.2));
    for i in 0..2 {
        assert!((b.friction_force[i] - 2.0 * a.friction_force[i]).abs() < 1e-12);
    }
}
