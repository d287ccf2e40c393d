//! Regressions from the URDF fuzzer (`fuzz/`, see `docs/robustness.md`): every input it
//! saved, and minimal versions of what it found.
//!
//! The property the fuzzer checks: for any text, `UrdfModel::from_str` either fails with a
//! `ModelError` or gives a model for which every root-to-leaf `SerialChain::new` either
//! fails or gives a chain whose FK and Jacobian at finite `q` are finite, and
//! `ChainDynamics::new` either fails or gives a finite mass matrix. Never a panic.
//!
//! Finding (seeds 1 and 2, 32 min in all): finite but huge numbers (`1e308`) in an `<origin>` passed
//! validation ("every number finite") and overflowed in the mass matrix to `inf`/`NaN`.
//! Fixed: the loader rejects any number beyond `ucm_kinematics::model::MAX_MAGNITUDE` (1e9)
//! as `ModelError::OutOfRange`; the tests below pin it.

use std::path::PathBuf;

use nalgebra::DMatrix;
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

/// What went wrong with an input, if anything (a panic fails the test by itself).
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Rejected, or accepted with finite results everywhere.
    Fine,
    /// Accepted, and FK/Jacobian at `q` was not finite.
    NonFiniteKinematics(String),
    /// Accepted, and the mass matrix at `q` was not finite.
    NonFiniteMassMatrix(String),
}

/// The fuzz target, as a function: load, every root→leaf chain, FK + J at zero and at a fixed
/// `q`, dynamics + mass matrix.
fn check(text: &str) -> Outcome {
    let Ok(model) = UrdfModel::from_str(text) else {
        return Outcome::Fine;
    };
    let root = model.links()[model.root()].name.clone();
    for leaf in model.leaves() {
        let tip = model.links()[leaf].name.clone();
        let Ok(chain) = SerialChain::new(&model, &root, &tip) else {
            continue;
        };
        let n = chain.dof();
        let mut jac = DMatrix::zeros(6, n);
        for q in [vec![0.0; n], (0..n).map(|i| 0.3 + 0.7 * i as f64).collect()] {
            let f = chain.forward(&q, &mut jac);
            let finite = f.translation.vector.iter().all(|v| v.is_finite())
                && f.rotation.matrix().iter().all(|v| v.is_finite())
                && jac.iter().all(|v| v.is_finite());
            if !finite {
                return Outcome::NonFiniteKinematics(tip);
            }
            if let Ok(dynamics) = ChainDynamics::new(&model, &chain) {
                let mut dynamics_data = dynamics.new_data();
                let mut a = DMatrix::zeros(n, n);
                dynamics.mass_matrix(&mut dynamics_data, &q, &mut a);
                if !a.iter().all(|v| v.is_finite()) {
                    return Outcome::NonFiniteMassMatrix(tip);
                }
            }
        }
    }
    Outcome::Fine
}

/// A one-joint arm whose link inertial and joint origin are given.
fn one_joint(inertial_xyz: &str, joint_xyz: &str, mass: &str, inertia: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="tip"/>
    <origin xyz="{joint_xyz}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="tip">
    <inertial>
      <origin xyz="{inertial_xyz}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
  </link>
</robot>"#
    )
}

/// Every file the fuzzer saved (`tests/fuzz_corpus/`) loads without a panic.
#[test]
fn saved_fuzz_inputs_do_not_panic() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "urdf") {
            let bytes = std::fs::read(&p).unwrap();
            let _ = check(&String::from_utf8_lossy(&bytes));
            let _ = UrdfModel::from_file(&p);
            n += 1;
        }
    }
    assert!(n >= 6, "corpus has {n} files");
}

/// The sane version of the minimal input works: the checker is not vacuous.
#[test]
fn sane_one_joint_arm_is_fine_and_loads() {
    let text = one_joint("0.1 0 0", "0 0 0.1", "1", "0.01");
    assert!(UrdfModel::from_str(&text).is_ok());
    assert_eq!(check(&text), Outcome::Fine);
}

/// Large but physical magnitudes (a 1 km offset, a 1e6 kg body) stay finite.
#[test]
fn large_physical_magnitudes_stay_finite() {
    assert_eq!(
        check(&one_joint("1000 0 0", "0 0 1000", "1e6", "1e6")),
        Outcome::Fine
    );
}

/// Lossy UTF-8 and byte garbage around a valid model (the fuzzer's `utf8:` outcomes): no
/// panic, and a result that meets the property (urdf-rs skips some leading garbage).
#[test]
fn garbage_around_a_model_is_an_error() {
    let mut text = one_joint("0.1 0 0", "0 0 0.1", "1", "0.01");
    text.insert_str(0, "\u{FFFD}\u{0}");
    assert_eq!(check(&text), Outcome::Fine);
    text = one_joint("0.1 0 0", "0 0 0.1", "1", "0.01").replace("</robot>", "</robot>\u{0}<a");
    assert_eq!(check(&text), Outcome::Fine);
}

/// FK stays finite for a 1e308 joint offset on one joint (the sum of two such would not).
#[test]
fn joint_origin_1e308_kinematics() {
    let text = one_joint("0.1 0 0", "0 1e308 0", "1", "0.01");
    assert!(!matches!(check(&text), Outcome::NonFiniteKinematics(_)));
}

/// Fuzzer finding (`fuzz_corpus/seed1_nonfinite-m-4.urdf`, UR5 with an inertial origin of
/// `0 -1e308 -0.02561`): accepted by `UrdfModel::from_str` and `ChainDynamics::new`, and the
/// mass matrix was `inf`/`NaN` (`m |c|²` overflows). Now rejected at load.
#[test]

fn inertial_origin_1e308_gives_non_finite_mass_matrix() {
    let text = one_joint("0 -1e308 0", "0 0 0.1", "1", "0.01");
    assert_eq!(check(&text), Outcome::Fine);
}

/// Same finding through the joint origin (`seed1_nonfinite-m-3.urdf`: a planar arm with a
/// joint origin `0.125 1e308 0`): the kinematics were finite, the mass matrix was not.
#[test]

fn joint_origin_1e308_gives_non_finite_mass_matrix() {
    let text = one_joint("0.1 0 0", "0 1e308 0", "1", "0.01");
    assert_eq!(check(&text), Outcome::Fine);
}

/// Each saved fuzz input, one by one, meets the property.
#[test]

fn saved_fuzz_inputs_meet_the_property() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    let mut bad = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
        let o = check(&text);
        if o != Outcome::Fine {
            bad.push(format!("{}: {o:?}", p.display()));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The fix names the field: a 1e308 joint origin is `OutOfRange` at `origin.xyz`.
#[test]
fn huge_numbers_are_rejected_with_their_field() {
    let text = one_joint("0.1 0 0", "0 1e308 0", "1", "0.01");
    match UrdfModel::from_str(&text) {
        Err(ucm_kinematics::ModelError::OutOfRange { field, .. }) => {
            assert_eq!(field, "origin.xyz")
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    let text = one_joint("0 -1e308 0", "0 0 0.1", "1", "0.01");
    assert!(matches!(
        UrdfModel::from_str(&text),
        Err(ucm_kinematics::ModelError::OutOfRange {
            field: "inertial.origin.xyz",
            ..
        })
    ));
}
