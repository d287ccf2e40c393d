//! The loading policy of `docs/kinematics.md` on real files (`tests/real/`, three URDFs of
//! example-robot-data under Apache-2.0, meshes stripped by `scripts/make_real_fixtures.py`)
//! and the hostile inputs of issue 11, each pinned by a regression test.

use std::path::PathBuf;

use nalgebra::DMatrix;
use ucm_kinematics::{
    ChainDynamics, Element, MAX_MIMIC_GAIN, ModelError, SerialChain, UrdfModel, Warning,
};

fn real(name: &str) -> UrdfModel {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/real")
        .join(name);
    UrdfModel::from_file(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Dynamics of `base -> tip` at `q` (mass matrix, gravity, bias), all finite.
fn evaluate(model: &UrdfModel, base: &str, tip: &str) -> Result<DMatrix<f64>, ModelError> {
    let chain = SerialChain::new(model, base, tip)?;
    let n = chain.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.2).collect();
    chain.check_coordinates(&q, Some(&q))?;
    let (_, jac) = chain.forward_alloc(&q);
    assert!(finite(&jac));
    let mut dynamics = ChainDynamics::new(model, &chain)?;
    let mut a = DMatrix::zeros(n, n);
    dynamics.mass_matrix(&q, &mut a);
    let mut g = vec![0.0; n];
    dynamics.gravity_torque(&q, &mut g);
    let mut b = vec![0.0; n];
    dynamics.bias(&q, &q, &mut b);
    assert!(finite(&a) && g.iter().chain(&b).all(|v| v.is_finite()));
    Ok(a)
}

#[test]
fn tiago_arm_works_despite_the_antennas() {
    // base_antenna_{left,right}_link: ixy larger than ixx, iyy (eigenvalue about -4e-8 for a
    // trace of 9e-8): impossible, but they are fixed to the base, off the arm.
    let m = real("tiago_no_hand.urdf");
    let bad: Vec<_> = m
        .warnings()
        .iter()
        .filter_map(|w| match w {
            Warning::InvalidInertial { link, .. } => Some(link.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(bad, ["base_antenna_left_link", "base_antenna_right_link"]);
    assert!(matches!(
        m.links()[m.link_index("base_antenna_left_link").unwrap()].defect,
        Some(ModelError::InvalidInertia { .. })
    ));
    let a = evaluate(&m, "torso_lift_link", "arm_7_link").unwrap();
    assert_eq!(a.nrows(), 7);
    assert!(a.clone().cholesky().is_some());
    // A chain whose dynamics would use the antenna is refused, naming it.
    let e = evaluate(&m, "base_footprint", "base_antenna_left_link").unwrap_err();
    assert!(
        matches!(&e, ModelError::NoJoints { .. }),
        "the antenna is fixed: no joint, {e}"
    );
    assert!(matches!(m.check_strict(), Err(ModelError::Strict { .. })));
}

#[test]
fn talos_left_arm_mimics_on_fixed_joints_are_ignored() {
    let m = real("talos_left_arm.urdf");
    let ignored = m
        .warnings()
        .iter()
        .filter(|w| matches!(w, Warning::MimicIgnored { .. }))
        .count();
    assert_eq!(ignored, 6, "{:?}", m.warnings());
    // The point mass wrist_left_ft_link (mass > 0, zero tensor) loads silently.
    let ft = &m.links()[m.link_index("wrist_left_ft_link").unwrap()];
    assert!(ft.inertial.mass > 0.0 && ft.inertial.inertia == nalgebra::Matrix3::zeros());
    assert!(ft.defect.is_none());
    let a = evaluate(&m, "arm_left_1_link", "arm_left_7_link").unwrap();
    assert_eq!(a.nrows(), 6);
}

#[test]
fn so101_point_mass_loads_silently() {
    let m = real("so101.urdf");
    let g = &m.links()[m.link_index("gripper_frame_link").unwrap()];
    assert_eq!(g.inertial.mass, 1e-9);
    assert!(
        m.warnings()
            .iter()
            .all(|w| !matches!(w.element(), Element::Link(l) if l == "gripper_frame_link")),
        "{:?}",
        m.warnings()
    );
    evaluate(&m, "base_link", "gripper_frame_link").unwrap();
}

const OK: &str = r#"<robot name="r">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"><inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1e16" upper="1e16" effort="1e10" velocity="2"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="tip"/><origin xyz="ORIGIN"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>"#;

fn ok_with(origin: &str) -> String {
    OK.replace("ORIGIN", origin)
}

#[test]
fn huge_limits_mean_unlimited() {
    let m = UrdfModel::from_str(&ok_with("0.1 0 0")).unwrap();
    assert!(m.warnings().is_empty());
    let l = m.joints()[0].limits;
    assert_eq!(
        (l.lower, l.upper, l.effort, l.velocity),
        (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY, 2.0)
    );
}

/// Hostile case 6: origins up to 1e9 m were accepted, but the mass matrix was wrong beyond
/// about 1e6 m. Now lengths are bounded by `MAX_LENGTH` (1 km).
#[test]
fn joint_origins_beyond_a_kilometre_are_refused() {
    assert!(UrdfModel::from_str(&ok_with("1000 0 0")).is_ok());
    let e = UrdfModel::from_str(&ok_with("1000.001 0 0")).unwrap_err();
    assert!(
        matches!(&e, ModelError::OutOfRange { element: Element::Joint(j), field: "origin.xyz", max } if j == "j2" && *max == 1e3),
        "{e:?}"
    );
    let e = UrdfModel::from_str(&ok_with("1e8 0 0")).unwrap_err();
    assert!(matches!(e, ModelError::OutOfRange { .. }));
}

/// Hostile case 2: a chain of 40 mimics, each multiplier within the old bound of 1e9,
/// multiplied to infinity and `ucm kinematics` printed `null`s.
#[test]
fn mimic_products_are_bounded() {
    let chain = |n: usize, mul: f64| {
        let mut s = String::from(r#"<robot name="m"><link name="l0"/>"#);
        for i in 1..=n {
            s += &format!(
                r#"<link name="l{i}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
                <joint name="j{i}" type="continuous"><parent link="l{}"/><child link="l{i}"/><axis xyz="0 0 1"/>{}</joint>"#,
                i - 1,
                if i > 1 {
                    format!(r#"<mimic joint="j{}" multiplier="{mul}"/>"#, i - 1)
                } else {
                    String::new()
                }
            );
        }
        s + "</robot>"
    };
    // One multiplier beyond MAX_MIMIC_GAIN.
    let e = UrdfModel::from_str(&chain(2, 1e9)).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::OutOfRange {
                field: "mimic.multiplier",
                ..
            }
        ),
        "{e:?}"
    );
    // Each within, the product beyond: 2^10 = 1024 > 1000 at the 11th joint.
    let e = UrdfModel::from_str(&chain(40, 2.0)).unwrap_err();
    assert!(
        matches!(&e, ModelError::MimicChainOutOfRange { joint, field: "mimic.multiplier", max, .. } if joint == "j11" && *max == MAX_MIMIC_GAIN),
        "{e:?}"
    );
    assert!(e.to_string().lines().count() == 1);
    // Within the bound: loads, evaluates to finite numbers at the largest accepted angle.
    let m = UrdfModel::from_str(&chain(10, 2.0)).unwrap();
    let c = SerialChain::new(&m, "l0", "l10").unwrap();
    assert_eq!(c.dof(), 1);
    let q = [ucm_kinematics::MAX_JOINT_ANGLE / 512.0];
    c.check_coordinates(&q, Some(&[1.0])).unwrap();
    let (f, j) = c.forward_alloc(&q);
    assert!(finite(&j) && f.translation.vector.iter().all(|v| v.is_finite()));
}

/// Hostile case 2 (coordinates): `--q 1e300` with a mimic, `--q 1e160` on a prismatic
/// joint, `--qd 1e200` gave non-finite output. `check_coordinates` refuses them.
#[test]
fn coordinates_are_bounded() {
    let m = UrdfModel::from_str(&ok_with("0.1 0 0")).unwrap();
    let c = SerialChain::new(&m, "base", "tip").unwrap();
    assert!(c.check_coordinates(&[1e6, 1e3], Some(&[1e4, -1e4])).is_ok());
    let bad = |q: [f64; 2], qd: [f64; 2]| c.check_coordinates(&q, Some(&qd)).unwrap_err();
    for (q, qd, joint, what) in [
        ([1e300, 0.0], [0.0; 2], "j1", "position"),
        ([0.0, 1e160], [0.0; 2], "j2", "position"),
        ([0.0, 1000.5], [0.0; 2], "j2", "position"),
        ([0.0, 0.0], [1e200, 0.0], "j1", "velocity"),
        ([f64::NAN, 0.0], [0.0; 2], "j1", "position"),
        ([0.0, 0.0], [0.0, f64::INFINITY], "j2", "velocity"),
    ] {
        let e = bad(q, qd);
        assert!(
            matches!(&e, ModelError::InvalidCoordinate { joint: j, what: w, .. } if j == joint && *w == what),
            "{q:?} {qd:?}: {e:?}"
        );
    }
    let e = c.check_coordinates(&[0.0], None).unwrap_err();
    assert!(matches!(e, ModelError::WrongLength { len: 1, dof: 2, .. }));
}

/// Hostile case 3 (message size): a wrong-length `q` for a long chain lists at most five
/// joint names; several thousand roots are counted, not listed.
#[test]
fn error_messages_stay_short() {
    let mut s = String::from(r#"<robot name="r"><link name="base"/>"#);
    for i in 1..=500 {
        s += &format!(
            r#"<link name="l{i}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><joint name="joint_with_a_long_name_{i}" type="revolute"><parent link="{}"/><child link="l{i}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            if i == 1 {
                "base".to_owned()
            } else {
                format!("l{}", i - 1)
            }
        );
    }
    s += "</robot>";
    let m = UrdfModel::from_str(&s).unwrap();
    let c = SerialChain::new(&m, "base", "l500").unwrap();
    let e = c
        .check_coordinates(&[0.0; 3], None)
        .unwrap_err()
        .to_string();
    assert!(e.len() < 300 && e.contains("(495 more)"), "{e}");
    let roots: String = (0..5000)
        .map(|i| format!(r#"<link name="r{i}"/>"#))
        .collect();
    let e = UrdfModel::from_str(&format!(r#"<robot name="r">{roots}</robot>"#))
        .unwrap_err()
        .to_string();
    assert!(e.len() < 300 && e.contains("5000 root links"), "{e}");
}

/// Hostile case 1: nesting hidden in an attribute value (`<a x="/>">`) aborted with a stack
/// overflow after 22 s at 100 000 levels. Now a depth error.
#[test]
fn nesting_inside_attribute_values_is_counted() {
    for n in [30_000, 100_000] {
        let text = format!(
            r#"<robot name="r"><link name="base"/>{}{}</robot>"#,
            r#"<a x="/>">"#.repeat(n),
            "</a>".repeat(n)
        );
        assert!(matches!(
            UrdfModel::from_str(&text),
            Err(ModelError::TooDeep { .. })
        ));
    }
}

/// urdf-rs 0.9 fails on an empty `<texture/>` (icub, icub_reduced and romeo_laas_small of
/// example-robot-data); the pre-scan blanks it out, so the file loads.
#[test]
fn empty_texture_is_ignored() {
    let text = ok_with("0.1 0 0").replace(
        r#"<link name="base"/>"#,
        r#"<link name="base"><visual><geometry><box size="1 1 1"/></geometry><material name="m"><texture /></material></visual></link>"#,
    );
    assert!(urdf_rs::read_from_string(&text).is_err());
    assert!(UrdfModel::from_str(&text).is_ok());
}

/// A joint that moves only massless links followed by massive ones (the virtual links of a
/// spherical joint built from three revolute joints, as in example-robot-data's human.urdf)
/// has dynamics; only a joint that moves no mass at all is refused.
#[test]
fn massless_intermediate_links_are_fine() {
    let text = ok_with("0.1 0 0").replace(
        r#"<link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#,
        r#"<link name="l1"/>"#,
    );
    let m = UrdfModel::from_str(&text).unwrap();
    let a = evaluate(&m, "base", "tip").unwrap();
    assert!(a.cholesky().is_some());
}

/// A rotational inertia without mass is kept (Pinocchio does the same; it used to be
/// dropped silently by the dynamics).
#[test]
fn inertia_without_mass_is_kept() {
    let with = |izz: f64| {
        let half = izz / 2.0;
        ok_with("0.1 0 0").replace(
            r#"<link name="base"/>"#,
            &format!(r#"<link name="base"/><link name="disc"><inertial><mass value="0"/><inertia ixx="{half}" ixy="0" ixz="0" iyy="{half}" iyz="0" izz="{izz}"/></inertial></link><joint name="jd" type="fixed"><parent link="l1"/><child link="disc"/></joint>"#),
        )
    };
    let m0 = UrdfModel::from_str(&with(0.0)).unwrap();
    let m1 = UrdfModel::from_str(&with(0.25)).unwrap();
    assert!(matches!(m1.warnings(), [Warning::InertiaWithoutMass { link }] if link == "disc"));
    let (a0, a1) = (
        evaluate(&m0, "base", "tip").unwrap(),
        evaluate(&m1, "base", "tip").unwrap(),
    );
    assert!((a1[(0, 0)] - a0[(0, 0)] - 0.25).abs() < 1e-12, "{a0} {a1}");
}
