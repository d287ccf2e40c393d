//! Serial-chain kinematics and dynamics: Jacobians against central finite differences and
//! against `k` (the oracle, from the root only), tasks, mimic and prismatic joints, internal
//! consistency of RNEA and CRBA, and no panics on arbitrary input.

mod common;

use common::{Rng, robot, robot_path};
use nalgebra::{DMatrix, Rotation3, Translation3, Vector3};
use ucm_core::Kinematics;
use ucm_kinematics::{
    Axes, Axis, ChainDynamics, Frame, ModelError, Pose6, Position3, SerialChain, UrdfModel,
};

/// (robot, base, tip) of every chain checked.
const CHAINS: &[(&str, &str, &str)] = &[
    ("planar2", "base", "tool"),
    ("panda", "panda_link0", "panda_link8"),
    ("panda", "panda_link0", "panda_hand_tcp"),
    ("panda", "panda_link2", "panda_link6"),
    ("panda", "panda_link3", "panda_hand"),
    ("ur5", "base_link", "tool0"),
    ("ur5", "shoulder_link", "wrist_2_link"),
    ("ur5", "upper_arm_link", "tool0"),
];

fn random_q(chain: &SerialChain, rng: &mut Rng) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .map(|l| rng.uniform(l.lower.max(-3.0), l.upper.min(3.0)))
        .collect()
}

/// Central finite-difference Jacobian of `chain.pose` (linear rows from positions, angular
/// rows from `log(R(q+h) R(q−h)ᵀ) / 2h`).
fn fd_jacobian(chain: &SerialChain, q: &[f64], h: f64) -> DMatrix<f64> {
    let n = q.len();
    let mut j = DMatrix::zeros(6, n);
    for c in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[c] += h;
        qm[c] -= h;
        let (fp, fm) = (chain.pose(&qp), chain.pose(&qm));
        let dp = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
        // vee(R − Rᵀ)/2 = sin θ · axis: precise for the tiny angles here (acos is not).
        let d = (fp.rotation * fm.rotation.inverse()).into_inner();
        let dr = Vector3::new(
            d[(2, 1)] - d[(1, 2)],
            d[(0, 2)] - d[(2, 0)],
            d[(1, 0)] - d[(0, 1)],
        ) / (4.0 * h);
        for k in 0..3 {
            j[(k, c)] = dp[k];
            j[(3 + k, c)] = dr[k];
        }
    }
    j
}

fn max_fd_error(chain: &SerialChain, rng: &mut Rng, samples: usize) -> f64 {
    let mut jac = DMatrix::zeros(6, chain.dof());
    let mut worst: f64 = 0.0;
    for _ in 0..samples {
        let q = random_q(chain, rng);
        chain.forward(&q, &mut jac);
        let fd = fd_jacobian(chain, &q, 1e-6);
        worst = worst.max((&jac - fd).amax());
    }
    worst
}

#[test]
fn jacobian_matches_finite_differences_on_every_shipped_chain() {
    let mut rng = Rng::new(7);
    for &(name, base, tip) in CHAINS {
        let model = robot(name);
        let chain = SerialChain::new(&model, base, tip).unwrap();
        let e = max_fd_error(&chain, &mut rng, 50);
        println!("FD Jacobian {name} {base}->{tip}: max error {e:.2e}");
        assert!(e < 1e-8, "{name} {base}->{tip}: FD error {e:e}");
    }
}

#[test]
fn jacobian_with_tool_offset_matches_finite_differences() {
    let mut rng = Rng::new(8);
    let model = robot("panda");
    let mut chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    chain.set_tool(Frame::from_parts(
        Translation3::new(0.03, -0.02, 0.15),
        Rotation3::from_euler_angles(0.3, -0.2, 0.9),
    ));
    let e = max_fd_error(&chain, &mut rng, 50);
    assert!(e < 1e-8, "FD error {e:e}");
}

/// `k` from the root (its sub-chain Jacobian is wrong, so only root chains are compared).
#[test]
fn forward_kinematics_and_jacobian_match_k_from_the_root() {
    let mut rng = Rng::new(9);
    for &(name, base, tip) in CHAINS {
        let model = robot(name);
        if model.links()[model.root()].name != base {
            continue;
        }
        let chain = SerialChain::new(&model, base, tip).unwrap();
        let kc = k::Chain::<f64>::from_urdf_file(robot_path(name)).unwrap();
        let end = kc.find_link(tip).expect("tip in k chain");
        let arm = k::SerialChain::from_end(end);
        assert_eq!(arm.dof(), chain.dof());
        let mut jac = DMatrix::zeros(6, chain.dof());
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = random_q(&chain, &mut rng);
            arm.set_joint_positions_unchecked(&q);
            arm.update_transforms();
            let kt = arm.end_transform();
            let kj = k::jacobian(&arm);
            let f = chain.forward(&q, &mut jac);
            // Convert by value: k uses nalgebra 0.30.
            let kp = kt.translation.vector;
            let km = kt.rotation.to_rotation_matrix();
            for r in 0..3 {
                worst = worst.max((f.translation.vector[r] - kp[r]).abs());
                for c in 0..3 {
                    worst = worst.max((f.rotation.matrix()[(r, c)] - km[(r, c)]).abs());
                }
            }
            for r in 0..6 {
                for c in 0..chain.dof() {
                    worst = worst.max((jac[(r, c)] - kj[(r, c)]).abs());
                }
            }
        }
        println!("vs k {name} {base}->{tip}: max error {worst:.2e}");
        assert!(
            worst < 1e-12,
            "{name} {base}->{tip}: differs from k by {worst:e}"
        );
    }
}

/// Synthetic robot with continuous, prismatic, mimic (on and off the chain) and fixed joints
/// and an off-chain branch.
const MIXED: &str = r#"<robot name="mixed">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0.05"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0.1 0" rpy="0.2 0.1 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.015"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.007"/></inertial></link>
  <link name="d"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <link name="side"><inertial><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <dynamics damping="0.5" friction="0.2"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0" rpy="0.4 0 0"/><axis xyz="1 1 0"/>
    <limit lower="-0.2" upper="0.4" effort="100" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0.2 0" rpy="0 0.5 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.25"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
    <mimic joint="j3" multiplier="-0.5" offset="0.1"/></joint>
  <joint name="side_j" type="revolute"><parent link="b"/><child link="side"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="2" offset="0.3"/></joint>
  <joint name="tip_j" type="fixed"><parent link="d"/><child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0.2"/></joint>
</robot>"#;

fn mixed() -> (UrdfModel, SerialChain) {
    let model = UrdfModel::from_str(MIXED).unwrap();
    let chain = SerialChain::new(&model, "base", "tip").unwrap();
    (model, chain)
}

#[test]
fn mimic_prismatic_continuous_chain_matches_finite_differences() {
    let (model, chain) = mixed();
    assert_eq!(chain.joint_names(), ["j1", "j2", "j3"]);
    assert_eq!(
        model.warnings().len(),
        1,
        "the prismatic axis is normalised"
    );
    let mut rng = Rng::new(10);
    let e = max_fd_error(&chain, &mut rng, 50);
    assert!(e < 1e-8, "FD error {e:e}");
}

/// `A(q) q̈ + bias = RNEA(q, q̇, q̈)`, `A` symmetric positive definite, and the Coriolis part
/// of `bias` equals `Ȧ q̇ − ½ ∂(q̇ᵀ A q̇)/∂q` (finite differences of the CRBA), and gravity
/// equals the gradient of the potential `−M gᵀ c(q)`: RNEA and CRBA agree on every chain,
/// including mimic and prismatic joints.
#[test]
fn rnea_and_crba_are_consistent() {
    let mut rng = Rng::new(11);
    let mut cases: Vec<(UrdfModel, SerialChain)> = CHAINS
        .iter()
        .map(|&(name, base, tip)| {
            let m = robot(name);
            let c = SerialChain::new(&m, base, tip).unwrap();
            (m, c)
        })
        .collect();
    cases.push(mixed());
    for (model, chain) in &cases {
        let n = chain.dof();
        let dynamics = ChainDynamics::new(model, chain).unwrap();
        let mut dynamics_data = dynamics.new_data();
        let mut a = DMatrix::zeros(n, n);
        let mut ap = DMatrix::zeros(n, n);
        let mut am = DMatrix::zeros(n, n);
        let (mut tau, mut bias, mut grav) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for _ in 0..10 {
            let q = random_q(chain, &mut rng);
            let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            dynamics.mass_matrix(&mut dynamics_data, &q, &mut a);
            assert_eq!(a, a.transpose());
            assert!(a.clone().cholesky().is_some(), "A not positive definite");
            dynamics.inverse_dynamics(&mut dynamics_data, &q, &qd, &qdd, &mut tau);
            dynamics.bias(&mut dynamics_data, &q, &qd, &mut bias);
            dynamics.gravity_torque(&mut dynamics_data, &q, &mut grav);
            let aq = &a * nalgebra::DVector::from_column_slice(&qdd);
            for i in 0..n {
                assert!((tau[i] - bias[i] - aq[i]).abs() < 1e-9, "RNEA vs CRBA");
            }
            // Coriolis from the mass matrix.
            let h = 1e-6;
            let qdv = nalgebra::DVector::from_column_slice(&qd);
            // Ȧ q̇ = Σ_k ∂A/∂q_k q̇_k q̇.
            let mut adot = DMatrix::zeros(n, n);
            let mut grad = vec![0.0; n];
            let mut gpot = vec![0.0; n];
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                dynamics.mass_matrix(&mut dynamics_data, &qp, &mut ap);
                dynamics.mass_matrix(&mut dynamics_data, &qm, &mut am);
                let da = (&ap - &am) / (2.0 * h);
                adot += &da * qd[k];
                grad[k] = 0.5 * (qdv.transpose() * &da * &qdv)[0];
                let g = dynamics.gravity();
                let mass = dynamics.moving_mass();
                let vp = -mass * g.dot(&dynamics.center_of_mass(&mut dynamics_data, &qp));
                let vm = -mass * g.dot(&dynamics.center_of_mass(&mut dynamics_data, &qm));
                gpot[k] = (vp - vm) / (2.0 * h);
            }
            let cor = &adot * &qdv;
            for i in 0..n {
                let c = bias[i] - grav[i];
                let expect = cor[i] - grad[i];
                assert!((c - expect).abs() < 1e-6, "Coriolis {c} vs {expect}");
                assert!(
                    (grav[i] - gpot[i]).abs() < 1e-6,
                    "gravity {} vs {}",
                    grav[i],
                    gpot[i]
                );
            }
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let (model, chain) = mixed();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let (q, qd, qdd) = ([0.3, 0.1, -0.4], [0.5, -0.2, 0.3], [1.0, -2.0, 0.5]);
    let mut tau = [0.0; 3];
    dynamics.inverse_dynamics(&mut dynamics_data, &q, &qd, &qdd, &mut tau);
    let mut back = [0.0; 3];
    dynamics
        .forward_dynamics(&mut dynamics_data, &q, &qd, &tau, &mut back)
        .unwrap();
    for i in 0..3 {
        assert!((back[i] - qdd[i]).abs() < 1e-9);
    }
    // With a contact force F (robot on environment): τ = A q̈ + bias + Jᵀ F.
    let mut jac = DMatrix::zeros(6, 3);
    chain.forward(&q, &mut jac);
    let f = [1.0, -2.0, 3.0, 0.1, 0.2, -0.3];
    let jtf = jac.transpose() * nalgebra::DVector::from_column_slice(&f);
    let tau_c: Vec<f64> = (0..3).map(|i| tau[i] + jtf[i]).collect();
    dynamics
        .forward_dynamics_with_contact(&mut dynamics_data, &q, &qd, &tau_c, &jac, &f, &mut back)
        .unwrap();
    for i in 0..3 {
        assert!((back[i] - qdd[i]).abs() < 1e-9);
    }
}

#[test]
fn torque_model_adds_urdf_friction() {
    use ucm_core::TorqueModel;
    let (model, chain) = mixed();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    assert_eq!(dynamics.joint_dynamics()[0].damping, 0.5);
    let d2 = dynamics.clone();
    let mut d2_data = d2.new_data();
    let tm = ucm_kinematics::ModelTorque::new(dynamics);
    let (q, qd) = ([0.1, 0.0, 0.2], [2.0, 0.0, 0.0]);
    let mut out = [0.0; 3];
    assert!(tm.model_torque(&mut TorqueModel::new_scratch(&tm), &q, &qd, &mut out));
    let mut bias = [0.0; 3];
    d2.bias(&mut d2_data, &q, &qd, &mut bias);
    assert!((out[0] - bias[0] - (0.5 * 2.0 + 0.2)).abs() < 1e-12);
    assert_eq!(out[1], bias[1]);
}

#[test]
fn nominal_inertia_is_the_mass_matrix() {
    use ucm_core::NominalInertia;
    let (model, chain) = mixed();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let ni = ucm_kinematics::ModelInertia(dynamics.clone());
    assert!(!ni.is_constant());
    let (mut a, mut b) = (DMatrix::zeros(3, 3), DMatrix::zeros(3, 3));
    ni.inertia(
        &mut NominalInertia::new_scratch(&ni),
        &[0.1, 0.2, 0.3],
        &mut a,
    );
    dynamics.mass_matrix(&mut dynamics_data, &[0.1, 0.2, 0.3], &mut b);
    assert_eq!(a, b);
}

/// One pass for both: `Pose6Dynamics` gives bitwise the `x`, `J`, `e` of `Pose6` and the
/// `A(q)` of `ChainDynamics::mass_matrix`, on the Panda (with a tool offset: the TCP) and on
/// the chain with a mimic, a prismatic and a continuous joint (not "direct").
#[test]
fn pose6_dynamics_is_bitwise_pose6_and_the_mass_matrix() {
    use ucm_kinematics::Pose6Dynamics;
    let panda = robot("panda");
    let panda_chain = SerialChain::new(&panda, "panda_link0", "panda_hand_tcp").unwrap();
    for (model, chain) in [(panda, panda_chain), mixed()] {
        let n = chain.dof();
        let dynamics = ChainDynamics::new(&model, &chain).unwrap();
        let mut data = dynamics.new_data();
        let pose = Pose6::new(chain.clone());
        let both = Pose6Dynamics::new(&model, chain.clone()).unwrap();
        assert_eq!(both.dims(), pose.dims());
        let (mut s_pose, mut s_both) = (pose.new_scratch(), both.new_scratch());
        let (mut x1, mut x2) = (vec![0.0; 7], vec![0.0; 7]);
        let (mut j1, mut j2) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
        let (mut a1, mut a2) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let (mut e1, mut e2) = (vec![0.0; 6], vec![0.0; 6]);
        let mut rng = Rng::new(5);
        let x_ref = [0.3, 0.1, 0.5, 0.0, 0.0, 0.0, 1.0];
        for _ in 0..50 {
            let q = random_q(&chain, &mut rng);
            pose.forward(&mut s_pose, &q, &mut x1, &mut j1).unwrap();
            both.forward(&mut s_both, &q, &mut x2, &mut j2).unwrap();
            dynamics.mass_matrix(&mut data, &q, &mut a1);
            assert!(both.inertia_after_forward(&mut s_both, &mut a2));
            pose.task_error(&x1, &x_ref, &mut e1);
            both.task_error(&x2, &x_ref, &mut e2);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&x1), bits(&x2));
            assert_eq!(bits(j1.as_slice()), bits(j2.as_slice()));
            assert_eq!(bits(a1.as_slice()), bits(a2.as_slice()));
            assert_eq!(bits(&e1), bits(&e2));
        }
        // A wrongly sized matrix is refused, not indexed out of bounds.
        assert!(!both.inertia_after_forward(&mut s_both, &mut DMatrix::zeros(n + 1, n + 1)));
    }
}

/// `log(R R_refᵀ)` is consistent with the angular rows: `e(q + δ) − e(q) ≈ J δ`.
#[test]
fn pose_task_error_is_consistent_with_the_jacobian() {
    let model = robot("panda");
    let chain = SerialChain::new(&model, "panda_link0", "panda_hand_tcp").unwrap();
    let task = Pose6::new(chain);
    let dims = task.dims();
    assert_eq!((dims.dof, dims.task, dims.coords), (7, 6, 7));
    let mut rng = Rng::new(12);
    let mut x = vec![0.0; 7];
    let mut x2 = vec![0.0; 7];
    let mut jac = DMatrix::zeros(6, 7);
    let mut j2 = DMatrix::zeros(6, 7);
    let mut e = vec![0.0; 6];
    for _ in 0..20 {
        let q = random_q(task.chain(), &mut rng);
        task.forward(
            &mut ucm_core::Kinematics::new_scratch(&task),
            &q,
            &mut x,
            &mut jac,
        )
        .unwrap();
        let quat_norm = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]).sqrt();
        assert!((quat_norm - 1.0).abs() < 1e-12 && x[6] >= 0.0);
        task.task_error(&x, &x, &mut e);
        assert!(e.iter().all(|v| v.abs() < 1e-12));
        let dq: Vec<f64> = (0..7).map(|_| rng.uniform(-1e-6, 1e-6)).collect();
        let q2: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        task.forward(
            &mut ucm_core::Kinematics::new_scratch(&task),
            &q2,
            &mut x2,
            &mut j2,
        )
        .unwrap();
        task.task_error(&x2, &x, &mut e);
        let pred = &jac * nalgebra::DVector::from_column_slice(&dq);
        for k in 0..6 {
            assert!(
                (e[k] - pred[k]).abs() < 1e-11,
                "row {k}: {} vs {}",
                e[k],
                pred[k]
            );
        }
    }
    // A large rotation: angle π/2 about base z.
    let xr = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let xq = [1.0, 2.0, 3.0, 0.0, 0.0, s, s];
    task.task_error(&xq, &xr, &mut e);
    let expect = [1.0, 2.0, 3.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
    for k in 0..6 {
        assert!((e[k] - expect[k]).abs() < 1e-12);
    }
}

#[test]
fn position_and_axes_tasks_select_rows() {
    let model = robot("planar2");
    let chain = SerialChain::new(&model, "base", "tool").unwrap();
    let mut full = DMatrix::zeros(6, 2);
    let q = [0.4, -0.9];
    let pose = chain.forward(&q, &mut full);
    let p3 = Position3::new(chain.clone());
    let (mut x, mut j) = (vec![0.0; 3], DMatrix::zeros(3, 2));
    p3.forward(
        &mut ucm_core::Kinematics::new_scratch(&p3),
        &q,
        &mut x,
        &mut j,
    )
    .unwrap();
    assert_eq!(x.as_slice(), pose.translation.vector.as_slice());
    assert_eq!(j, full.rows(0, 3));

    let xy = Axes::new(chain.clone(), &[Axis::X, Axis::Y]).unwrap();
    assert_eq!(xy.dims(), ucm_core::KinematicsDims::vector(2, 2));
    let (mut x, mut j) = (vec![0.0; 2], DMatrix::zeros(2, 2));
    xy.forward(
        &mut ucm_core::Kinematics::new_scratch(&xy),
        &q,
        &mut x,
        &mut j,
    )
    .unwrap();
    assert_eq!(x, [pose.translation.x, pose.translation.y]);
    assert_eq!(j, full.rows(0, 2));

    let xrz = Axes::new(chain.clone(), &[Axis::Rz, Axis::X]).unwrap();
    let dims = xrz.dims();
    assert_eq!((dims.task, dims.coords), (2, 7));
    let (mut x, mut j) = (vec![0.0; 7], DMatrix::zeros(2, 2));
    xrz.forward(
        &mut ucm_core::Kinematics::new_scratch(&xrz),
        &q,
        &mut x,
        &mut j,
    )
    .unwrap();
    assert_eq!(j.row(0), full.row(5));
    assert_eq!(j.row(1), full.row(0));
    let mut e = [0.0; 2];
    let mut x_ref = x.clone();
    x_ref[0] -= 0.01;
    xrz.task_error(&x, &x_ref, &mut e);
    assert!(e[0].abs() < 1e-15 && (e[1] - 0.01).abs() < 1e-15);

    assert!(matches!(
        Axes::new(chain.clone(), &[]),
        Err(ModelError::InvalidTask(_))
    ));
    assert!(matches!(
        Axes::new(chain, &[Axis::X, Axis::X]),
        Err(ModelError::InvalidTask(_))
    ));
}

#[test]
fn chain_errors_name_the_links() {
    let model = robot("panda");
    assert_eq!(
        SerialChain::new(&model, "panda_link0", "nope").unwrap_err(),
        ModelError::UnknownLink("nope".into())
    );
    assert!(matches!(
        SerialChain::new(&model, "panda_link5", "panda_link2"),
        Err(ModelError::TipNotBelowBase { .. })
    ));
    assert!(matches!(
        SerialChain::new(&model, "panda_link8", "panda_hand_tcp"),
        Err(ModelError::NoJoints { .. })
    ));
}

#[test]
fn sub_chain_pose_is_relative_to_its_base() {
    // T_0_tip = T_0_base(q_above) · T_base_tip(q_below).
    let model = robot("panda");
    let full = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let upper = SerialChain::new(&model, "panda_link0", "panda_link3").unwrap();
    let lower = SerialChain::new(&model, "panda_link3", "panda_link8").unwrap();
    let q = [0.1, -0.5, 0.7, -1.9, 0.3, 1.2, -0.4];
    let composed = upper.pose(&q[..3]) * lower.pose(&q[3..]);
    assert!((composed.to_homogeneous() - full.pose(&q).to_homogeneous()).amax() < 1e-14);
    // Jacobian of the sub-chain in its base axes = rotated columns of the full one.
    let (_, jf) = full.forward_alloc(&q);
    let (_, jl) = lower.forward_alloc(&q[3..]);
    let r = upper.pose(&q[..3]).rotation;
    for c in 0..4 {
        let v = r * Vector3::new(jl[(0, c)], jl[(1, c)], jl[(2, c)]);
        let w = r * Vector3::new(jl[(3, c)], jl[(4, c)], jl[(5, c)]);
        for k in 0..3 {
            assert!((v[k] - jf[(k, 3 + c)]).abs() < 1e-14);
            assert!((w[k] - jf[(3 + k, 3 + c)]).abs() < 1e-14);
        }
    }
}

mod no_panic {
    use super::*;
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -10.0..10.0f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            any::<f64>(),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn arbitrary_q_never_panics(q in proptest::collection::vec(any_f64(), 7),
                                    qd in proptest::collection::vec(any_f64(), 7)) {
            let model = robot("panda");
            let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
            let mut jac = DMatrix::zeros(6, 7);
            let _ = chain.forward(&q, &mut jac);
            let pose = Pose6::new(chain.clone());
            let mut x = [0.0; 7];
            let _ = pose.forward(&mut ucm_core::Kinematics::new_scratch(&pose), &q, &mut x, &mut jac);
            let mut e = [0.0; 6];
            pose.task_error(&x, &[f64::NAN; 7], &mut e);
            pose.task_error(&[0.0; 7], &[0.0; 7], &mut e);
            let dynamics = ChainDynamics::new(&model, &chain).unwrap();
            let mut dynamics_data = dynamics.new_data();
            let mut a = DMatrix::zeros(7, 7);
            dynamics.mass_matrix(&mut dynamics_data, &q, &mut a);
            let mut out = [0.0; 7];
            dynamics.bias(&mut dynamics_data, &q, &qd, &mut out);
            let mut qdd = [0.0; 7];
            let _ = dynamics.forward_dynamics(&mut dynamics_data, &q, &qd, &qd, &mut qdd);
            let p = ucm_kinematics::Pantograph::default();
            let _ = p.position([q[0], q[1]]);
            let _ = p.jacobian([q[0], q[1]]);
            let _ = p.passive_jacobian([q[0], q[1]]);
            let _ = p.singularity([q[0], q[1]]);
            let _ = p.inverse([q[2], q[3]]);
        }
    }
}

/// The largest accepted model (a chain of `MAX_LINKS` links) loads without recursion; a
/// chain of all its 9,999 joints is refused (`MAX_CHAIN_DOF`: issue 11, hostile case 3, took
/// 6.7 GB), and the longest accepted chain compiles and evaluates.
#[test]
fn largest_accepted_chain_is_usable() {
    let n = ucm_kinematics::MAX_LINKS - 1;
    let mut text = String::from("<robot name=\"big\"><link name=\"base\"/>");
    let mut parent = "base".to_owned();
    for i in 1..=n {
        text += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"0.1\"/><inertia ixx=\"1e-4\" ixy=\"0\" \
             ixz=\"0\" iyy=\"1e-4\" iyz=\"0\" izz=\"1e-4\"/></inertial></link>\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"l{i}\"/><origin xyz=\"0 0 0.001\"/><axis xyz=\"0 1 0\"/>\
             <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        );
        parent = format!("l{i}");
    }
    text += "</robot>";
    let start = std::time::Instant::now();
    let model = UrdfModel::from_str(&text).unwrap();
    assert!(matches!(
        SerialChain::new(&model, "base", &parent),
        Err(ucm_kinematics::ModelError::TooMany {
            count: 9999,
            max: 512,
            ..
        })
    ));
    let n = ucm_kinematics::MAX_CHAIN_DOF;
    let base = format!("l{}", ucm_kinematics::MAX_LINKS - 1 - n);
    let chain = SerialChain::new(&model, &base, &parent).unwrap();
    assert_eq!(chain.dof(), n);
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let q = vec![0.001; n];
    let (f, _) = chain.forward_alloc(&q);
    assert!(f.translation.vector.iter().all(|v| v.is_finite()));
    let mut g = vec![0.0; n];
    dynamics.gravity_torque(&mut dynamics_data, &q, &mut g);
    assert!(g.iter().all(|v| v.is_finite()));
    let secs = start.elapsed().as_secs_f64();
    println!("load + {n}-joint chain + FK + g in {secs:.2} s");
}

/// Model and data apart: one immutable model, two data values used in turn, the same results
/// as a fresh data; the model is shared by reference.
#[test]
fn one_dynamics_model_serves_two_data() {
    let model = common::robot("panda");
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let (mut d1, mut d2) = (dynamics.new_data(), dynamics.new_data());
    let qa = [0.1, -0.5, 0.3, -1.8, 0.2, 1.4, -0.6];
    let qb = [-0.4, 0.2, -0.1, -2.2, 0.5, 0.9, 0.3];
    let qd = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
    let (mut a1, mut a2) = (DMatrix::zeros(7, 7), DMatrix::zeros(7, 7));
    let (mut t1, mut t2) = ([0.0; 7], [0.0; 7]);
    dynamics.mass_matrix(&mut d1, &qa, &mut a1);
    dynamics.mass_matrix(&mut d2, &qb, &mut a2);
    dynamics.bias(&mut d1, &qa, &qd, &mut t1);
    dynamics.bias(&mut d2, &qb, &qd, &mut t2);
    let mut fresh = dynamics.new_data();
    let (mut a, mut t) = (DMatrix::zeros(7, 7), [0.0; 7]);
    dynamics.mass_matrix(&mut fresh, &qa, &mut a);
    dynamics.bias(&mut fresh, &qa, &qd, &mut t);
    assert_eq!((&a, t), (&a1, t1));
    dynamics.mass_matrix(&mut fresh, &qb, &mut a);
    dynamics.bias(&mut fresh, &qb, &qd, &mut t);
    assert_eq!((&a, t), (&a2, t2));
    assert_ne!(t1, t2);
}

#[test]
#[should_panic(expected = "DynamicsData made for another model")]
fn dynamics_data_of_another_model_is_refused() {
    let model = common::robot("panda");
    let long = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let short = SerialChain::new(&model, "panda_link0", "panda_link4").unwrap();
    let d_long = ChainDynamics::new(&model, &long).unwrap();
    let d_short = ChainDynamics::new(&model, &short).unwrap();
    let mut wrong = d_short.new_data();
    let mut a = DMatrix::zeros(7, 7);
    d_long.mass_matrix(&mut wrong, &[0.0; 7], &mut a);
}

/// The controller with `Pose6Dynamics` + `KinematicsInertia` (one pass) ticks bitwise like
/// `Pose6` + `ModelInertia` (two passes); a kinematics without inertia is refused.
#[test]
fn controller_with_one_pass_ticks_like_two_passes() {
    use ucm_core::{KinematicsInertia, ParamError, TickInput, Umc, UmcParams};
    use ucm_kinematics::{ModelInertia, Pose6Dynamics};
    let model = robot("panda");
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let mut p = UmcParams::new(7, 6);
    p.torque_limit = vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    let two = Umc::new(
        Pose6::new(chain.clone()),
        ModelInertia::new(ChainDynamics::new(&model, &chain).unwrap()),
        p.clone(),
    )
    .unwrap();
    let one = Umc::new(
        Pose6Dynamics::new(&model, chain.clone()).unwrap(),
        KinematicsInertia,
        p.clone(),
    )
    .unwrap();
    let (mut s2, mut s1) = (two.new_state(), one.new_state());
    let (mut o2, mut o1) = (two.new_output(), one.new_output());
    let q0 = [0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7];
    let x_ref = [0.4, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0];
    for k in 0..200 {
        let d = 1e-3 * (k as f64 * 0.05).sin();
        let q: Vec<f64> = q0
            .iter()
            .enumerate()
            .map(|(i, q)| q + d * i as f64)
            .collect();
        let input = TickInput {
            q: &q,
            qd: &[0.01; 7],
            x_ref: &x_ref,
            xd_ref: &[0.0; 6],
            xdd_ref: &[0.0; 6],
            f_pos: &[10.0; 6],
            f_neg: &[-10.0; 6],
            force: Some(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            dt: 1e-3,
        };
        let r2 = two.step(&mut s2, &input, &mut o2);
        let r1 = one.step(&mut s1, &input, &mut o1);
        assert_eq!(r1, r2);
        assert_eq!(format!("{o1:?}"), format!("{o2:?}"), "tick {k}");
    }
    assert!(o1.torque.iter().any(|t| *t != 0.0));
    assert!(matches!(
        Umc::new(Pose6::new(chain), KinematicsInertia, p),
        Err(ParamError::InertiaUnavailable)
    ));
}
