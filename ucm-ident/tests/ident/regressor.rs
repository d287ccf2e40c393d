//! The regressor against ucm-kinematics' RNEA/CRBA (independent implementations).

use nalgebra::DMatrix;
use ucm_ident::rng::SplitMix64;
use ucm_ident::{ChainGeometry, ChainRegressor, ChainSetup, IdentOptions, Samples};
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

use crate::common::models_dir;

fn check_chain(file: &str, base: &str, tip: &str) {
    let model = UrdfModel::from_file(models_dir().join(file)).unwrap();
    let chain = SerialChain::new(&model, base, tip).unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let (geometry, pi) = ChainGeometry::from_urdf(&model, base, tip, [0.0, 0.0, -9.81]).unwrap();
    let mut reg = ChainRegressor::new(geometry).unwrap();
    let n = reg.dof();
    let mut rng = SplitMix64::new(42);
    let mut y = DMatrix::zeros(n, reg.inertial_len());
    let (mut tau_ref, mut tau_pass) = (vec![0.0; n], vec![0.0; n]);
    let (mut a_ref, mut a_mine) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        dynamics.inverse_dynamics(&mut dynamics_data, &q, &qd, &qdd, &mut tau_ref);
        reg.regressor(&q, &qd, &qdd, true, &mut y);
        let tau_y = &y * nalgebra::DVector::from_column_slice(&pi);
        reg.torque(&pi, &q, &qd, &qdd, true, &mut tau_pass);
        for i in 0..n {
            let e1 = (tau_y[i] - tau_ref[i]).abs();
            let e2 = (tau_pass[i] - tau_ref[i]).abs();
            worst = worst.max(e1).max(e2);
            assert!(
                e1 < 1e-9,
                "{file} joint {i}: Y·π = {} vs RNEA {}",
                tau_y[i],
                tau_ref[i]
            );
            assert!(
                e2 < 1e-9,
                "{file} joint {i}: NE(π) = {} vs RNEA {}",
                tau_pass[i],
                tau_ref[i]
            );
        }
        dynamics.mass_matrix(&mut dynamics_data, &q, &mut a_ref);
        reg.mass_matrix(&pi, &q, &mut a_mine);
        assert!((&a_ref - &a_mine).amax() < 1e-9, "{file}: A(q) differs");
    }
    eprintln!("{file}: worst |Y π_urdf − RNEA| = {worst:.2e} N·m over 200 random states");
}

#[test]
fn regressor_times_urdf_parameters_equals_rnea_panda() {
    check_chain("panda.urdf", "panda_link0", "panda_link8");
}

#[test]
fn regressor_times_urdf_parameters_equals_rnea_ur5_and_planar2() {
    check_chain("ur5.urdf", "base_link", "tool0");
    check_chain("planar2.urdf", "base", "tool");
    // A sub-chain whose base is not the root.
    check_chain("panda.urdf", "panda_link2", "panda_hand_tcp");
}

#[test]
fn base_regressor_reproduces_full_regressor() {
    // W π = W₁ β for the URDF's π at fresh random states.
    let model = UrdfModel::from_file(models_dir().join("panda.urdf")).unwrap();
    let opts = IdentOptions::default();
    let mut setup = ChainSetup::new(&model, "panda_link0", "panda_link8", &opts).unwrap();
    let n = setup.dof();
    let beta = setup.urdf_base_values();
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let mut rng = SplitMix64::new(7);
    let mut s = Samples::with_capacity(n, 50);
    for _ in 0..50 {
        let q: Vec<f64> = (0..n).map(|_| rng.uniform(-2.5, 2.5)).collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        s.push(&q, &qd, &qdd, None);
    }
    let w1 = setup.base_regressor(&s);
    let pred = w1.mul(&beta);
    let mut tau = vec![0.0; n];
    for k in 0..s.len() {
        let (q, qd, qdd) = s.state(k);
        dynamics.inverse_dynamics(&mut dynamics_data, q, qd, qdd, &mut tau);
        for i in 0..n {
            assert!(
                (pred[k * n + i] - tau[i]).abs() < 1e-8,
                "sample {k} joint {i}"
            );
        }
    }
    eprintln!(
        "panda: {} candidate parameters, {} base parameters",
        setup.candidate_names().len(),
        setup.base().rank()
    );
}

#[test]
fn panda_rank_gap_is_clean() {
    let model = UrdfModel::from_file(models_dir().join("panda.urdf")).unwrap();
    let setup = ChainSetup::new(
        &model,
        "panda_link0",
        "panda_link8",
        &IdentOptions::default(),
    )
    .unwrap();
    let b = setup.base();
    let d = &b.r_diagonal;
    eprintln!(
        "rank {}: |R_kk|/|R_00| around the cut = {:?}",
        b.rank(),
        &d[b.rank() - 3..b.rank() + 3]
    );
    assert!(
        d[b.rank() - 1] > 1e-2 && d[b.rank()] < 1e-12,
        "no clean gap at the rank cut"
    );
    for &j in &b.dependent {
        eprint!("{} ", setup.candidate_names()[j]);
    }
    eprintln!();
}

#[test]
fn urdf_model_in_identified_form_matches_chain_dynamics() {
    // The runtime path (IdentifiedDynamics from base parameters, through JSON) against
    // ucm-kinematics: inverse dynamics, A(q) and the torque model b + g + friction.
    use ucm_core::{NominalInertia, TorqueModel};
    for (file, base, tip) in [
        ("panda.urdf", "panda_link0", "panda_link8"),
        ("ur5.urdf", "base_link", "tool0"),
    ] {
        let model = UrdfModel::from_file(models_dir().join(file)).unwrap();
        let opts = IdentOptions {
            coulomb_threshold: 0.0,
            ..IdentOptions::default()
        };
        let setup = ChainSetup::new(&model, base, tip, &opts).unwrap();
        let json = setup.urdf_model().to_json();
        let mut dynm = ucm_ident::IdentifiedModel::from_json(&json)
            .unwrap()
            .dynamics()
            .unwrap();
        let chain = SerialChain::new(&model, base, tip).unwrap();
        let dynamics = ChainDynamics::new(&model, &chain).unwrap();
        let mut dynamics_data = dynamics.new_data();
        let n = chain.dof();
        let mut rng = SplitMix64::new(11);
        let (mut t1, mut t2, mut f) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut a1, mut a2) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for _ in 0..50 {
            let q: Vec<f64> = (0..n).map(|_| rng.uniform(-2.5, 2.5)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
            dynamics.inverse_dynamics(&mut dynamics_data, &q, &qd, &qdd, &mut t1);
            dynamics.friction_torque(&qd, &mut f);
            dynm.inverse_dynamics(&q, &qd, &qdd, &mut t2);
            for i in 0..n {
                assert!((t1[i] + f[i] - t2[i]).abs() < 1e-8, "{file}: τ joint {i}");
            }
            dynamics.bias(&mut dynamics_data, &q, &qd, &mut t1);
            assert!(dynm.model_torque(&mut TorqueModel::new_scratch(&dynm), &q, &qd, &mut t2));
            for i in 0..n {
                assert!(
                    (t1[i] + f[i] - t2[i]).abs() < 1e-8,
                    "{file}: b + g joint {i}"
                );
            }
            dynamics.mass_matrix(&mut dynamics_data, &q, &mut a1);
            dynm.inertia(&mut NominalInertia::new_scratch(&dynm), &q, &mut a2);
            assert!((&a1 - &a2).amax() < 1e-8, "{file}: A(q)");
        }
    }
}

/// Prismatic and mimic joints, a massive link behind a fixed joint, an off-chain (locked)
/// subtree, rotated origins and a skew axis: the regressor still equals the RNEA.
const ODD_URDF: &str = r#"<?xml version="1.0"?>
<robot name="odd">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.05 0.01 0.02" rpy="0.1 0.2 0.3"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.002" izz="0.025"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0" rpy="0 0.4 0"/><axis xyz="1 1 0"/>
    <limit lower="-0.2" upper="0.2" effort="50" velocity="0.5"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.0 0.02 0.05"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="bracket" type="fixed">
    <parent link="l2"/><child link="l2b"/><origin xyz="0.1 0 0.05" rpy="0 0 0.5"/>
  </joint>
  <link name="l2b">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="side" type="revolute">
    <parent link="l2b"/><child link="side_link"/><origin xyz="0 0.1 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="side_link">
    <inertial><origin xyz="0 0.05 0"/><mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2b"/><child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 -0.3 0.2"/><axis xyz="0.6 0 0.8"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0003" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="l4"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="5" velocity="2"/>
    <mimic joint="j3" multiplier="-0.5" offset="0.2"/>
  </joint>
  <link name="l4">
    <inertial><origin xyz="0.05 0.01 0"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>
"#;

#[test]
fn regressor_handles_prismatic_mimic_fixed_and_off_chain_bodies() {
    let model = UrdfModel::from_str(ODD_URDF).unwrap();
    let chain = SerialChain::new(&model, "base", "l4").unwrap();
    assert_eq!(chain.dof(), 3, "j1, slide, j3 (j4 mimics j3)");
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let (geometry, pi) = ChainGeometry::from_urdf(&model, "base", "l4", [0.0, 0.0, -9.81]).unwrap();
    assert_eq!(geometry.elements.len(), 4);
    let mut reg = ChainRegressor::new(geometry).unwrap();
    let n = 3;
    let mut y = DMatrix::zeros(n, reg.inertial_len());
    let (mut t_ref, mut t_mine) = (vec![0.0; n], vec![0.0; n]);
    let (mut a_ref, mut a_mine) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let mut rng = SplitMix64::new(5);
    for _ in 0..200 {
        let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        dynamics.inverse_dynamics(&mut dynamics_data, &q, &qd, &qdd, &mut t_ref);
        reg.regressor(&q, &qd, &qdd, true, &mut y);
        let t_y = &y * nalgebra::DVector::from_column_slice(&pi);
        reg.torque(&pi, &q, &qd, &qdd, true, &mut t_mine);
        for i in 0..n {
            assert!(
                (t_y[i] - t_ref[i]).abs() < 1e-9,
                "joint {i}: Y·π {} vs RNEA {}",
                t_y[i],
                t_ref[i]
            );
            assert!((t_mine[i] - t_ref[i]).abs() < 1e-9, "joint {i}");
        }
        dynamics.mass_matrix(&mut dynamics_data, &q, &mut a_ref);
        reg.mass_matrix(&pi, &q, &mut a_mine);
        assert!((&a_ref - &a_mine).amax() < 1e-9);
    }
    // The URDF <dynamics> become the URDF values of the friction base parameters.
    let setup = ChainSetup::new(&model, "base", "l4", &IdentOptions::default()).unwrap();
    let names = setup.candidate_names();
    let beta = setup.urdf_base_values();
    for (r, &c) in setup.base().independent.iter().enumerate() {
        if names[c] == "j1.viscous" {
            assert_eq!(beta[r], 0.2);
        }
        if names[c] == "j1.coulomb" {
            assert_eq!(beta[r], 0.1);
        }
    }
}
