//! Every file of `tests/malformed/` (see its MANIFEST.md) gives its specific error: one test
//! and one assertion per file, matched on the error variant.

use std::path::PathBuf;

use nalgebra::DMatrix;
use ucm_kinematics::{ChainDynamics, Element, JointKind, ModelError, SerialChain, UrdfModel};

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/malformed")
        .join(name)
}

/// Load, compile `base -> tip`, build the dynamics: the whole set-up a user goes through.
fn pipeline_str(text: &str) -> Result<(UrdfModel, SerialChain), ModelError> {
    let model = UrdfModel::from_str(text)?;
    let chain = SerialChain::new(&model, "base", "tip")?;
    ChainDynamics::new(&model, &chain)?;
    Ok((model, chain))
}

fn pipeline(name: &str) -> Result<(UrdfModel, SerialChain), ModelError> {
    let p = path(name);
    assert!(p.exists(), "corpus file {} is missing", p.display());
    let model = UrdfModel::from_file(&p)?;
    let chain = SerialChain::new(&model, "base", "tip")?;
    ChainDynamics::new(&model, &chain)?;
    Ok((model, chain))
}

fn err(name: &str) -> ModelError {
    match pipeline(name) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => e,
    }
}

fn joint(name: &str) -> Element {
    Element::Joint(name.into())
}

macro_rules! rejects {
    ($test:ident, $file:literal, $pat:pat) => {
        #[test]
        fn $test() {
            let e = err($file);
            assert!(matches!(e, $pat), "{}: unexpected error {e:?} ({e})", $file);
        }
    };
    ($test:ident, $file:literal, $pat:pat if $cond:expr) => {
        #[test]
        fn $test() {
            let e = err($file);
            assert!(matches!(&e, $pat if $cond), "{}: unexpected error {e:?} ({e})", $file);
        }
    };
}

rejects!(not_xml, "not_xml.urdf", ModelError::Parse(_));
rejects!(empty, "empty.urdf", ModelError::Parse(_));
rejects!(truncated, "truncated.urdf", ModelError::Parse(_));
rejects!(wrong_root, "wrong_root.urdf", ModelError::WrongRootElement(r) if r == "model");
rejects!(empty_robot, "empty_robot.urdf", ModelError::NoLinks);
rejects!(duplicate_link, "duplicate_link.urdf", ModelError::DuplicateLink(l) if l == "l1");
rejects!(duplicate_joint, "duplicate_joint.urdf", ModelError::DuplicateJoint(j) if j == "j2");
rejects!(
    missing_parent_link,
    "missing_parent_link.urdf",
    ModelError::MissingLink { joint, role: "parent", link } if joint == "j1" && link == "base"
);
rejects!(
    missing_child_link,
    "missing_child_link.urdf",
    ModelError::MissingLink { joint, role: "child", link } if joint == "j3" && link == "tip"
);
rejects!(
    cycle,
    "cycle.urdf",
    ModelError::MultipleParents { link, second, .. } if link == "l1" && second == "j4"
);
rejects!(
    two_parents,
    "two_parents.urdf",
    ModelError::MultipleParents { link, second, .. } if link == "l2" && second == "j4"
);
rejects!(
    two_roots,
    "two_roots.urdf",
    ModelError::MultipleRoots { roots } if roots.contains(&"orphan".to_owned())
);
rejects!(
    nan_origin_xyz,
    "nan_origin_xyz.urdf",
    ModelError::NonFinite { element, field: "origin.xyz" } if *element == joint("j2")
);
rejects!(
    inf_origin_rpy,
    "inf_origin_rpy.urdf",
    ModelError::NonFinite { element, field: "origin.rpy" } if *element == joint("j1")
);
rejects!(
    nan_limit,
    "nan_limit.urdf",
    ModelError::NonFinite { element, field: "limit.upper" } if *element == joint("j1")
);
rejects!(
    lower_gt_upper,
    "lower_gt_upper.urdf",
    ModelError::InvertedLimits { joint, .. } if joint == "j1"
);
rejects!(zero_axis, "zero_axis.urdf", ModelError::ZeroAxis { joint } if joint == "j2");
rejects!(
    limit_no_velocity,
    "limit_no_velocity.urdf",
    ModelError::Parse(_)
);
rejects!(
    negative_mass,
    "negative_mass.urdf",
    ModelError::NegativeMass { link, .. } if link == "l1"
);
rejects!(
    zero_mass_moving,
    "zero_mass_moving.urdf",
    ModelError::MasslessBody { link } if link == "l2"
);
rejects!(
    no_inertial_moving,
    "no_inertial_moving.urdf",
    ModelError::MasslessBody { link } if link == "l2"
);
rejects!(
    inertia_not_pd,
    "inertia_not_pd.urdf",
    ModelError::InvalidInertia { link, reason } if link == "l1" && reason.contains("negative eigenvalue")
);
rejects!(
    inertia_negative_diagonal,
    "inertia_negative_diagonal.urdf",
    ModelError::InvalidInertia { link, reason } if link == "l1" && reason.contains("negative eigenvalue")
);
rejects!(
    mimic_nan_multiplier,
    "mimic_nan_multiplier.urdf",
    ModelError::NonFinite { element, field: "mimic.multiplier" } if *element == joint("j2")
);
rejects!(mimic_self, "mimic_self.urdf", ModelError::MimicCycle { joint } if joint == "j2");
rejects!(
    unknown_joint_type,
    "unknown_joint_type.urdf",
    ModelError::Parse(_)
);
rejects!(
    planar_in_chain,
    "planar_in_chain.urdf",
    ModelError::UnsupportedJoint { joint, kind: JointKind::Planar } if joint == "j2"
);
rejects!(
    floating_in_chain,
    "floating_in_chain.urdf",
    ModelError::UnsupportedJoint { joint, kind: JointKind::Floating } if joint == "j2"
);
rejects!(bad_number, "bad_number.urdf", ModelError::Parse(_));
rejects!(short_vector, "short_vector.urdf", ModelError::Parse(_));
rejects!(billion_laughs, "billion_laughs.urdf", ModelError::Doctype);
rejects!(external_entity, "external_entity.urdf", ModelError::Doctype);

/// Loads (the policy of docs/kinematics.md) with exactly one warning, about `element`, and
/// `check_strict` refuses it.
fn loads_with_warning(name: &str, element: Element) -> (UrdfModel, SerialChain) {
    let (model, chain) = pipeline(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(model.warnings().len(), 1, "{name}: {:?}", model.warnings());
    assert_eq!(model.warnings()[0].element(), element, "{name}");
    assert!(matches!(
        model.check_strict(),
        Err(ModelError::Strict { more: 0, .. })
    ));
    (model, chain)
}

#[test]
fn revolute_no_limit_loads_unlimited_with_a_warning() {
    let (model, chain) = loads_with_warning("revolute_no_limit.urdf", joint("j1"));
    assert!(matches!(
        &model.warnings()[0],
        ucm_kinematics::Warning::MissingLimit { joint } if joint == "j1"
    ));
    let l = chain.limits()[0];
    assert_eq!((l.lower, l.upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!((l.effort, l.velocity), (f64::INFINITY, f64::INFINITY));
}

#[test]
fn inertia_triangle_loads_with_a_warning() {
    // ixx = iyy = 1, izz = 5: izz exceeds ixx + iyy by 3, that is 3/7 of the trace.
    let (model, _) = loads_with_warning("inertia_triangle.urdf", Element::Link("l1".into()));
    match &model.warnings()[0] {
        ucm_kinematics::Warning::TriangleInequality { excess, .. } => {
            assert!((excess - 3.0 / 7.0).abs() < 1e-12, "{excess}")
        }
        w => panic!("{w:?}"),
    }
}

#[test]
fn mimic_missing_joint_is_ignored_with_a_warning() {
    let (model, chain) = loads_with_warning("mimic_missing_joint.urdf", joint("j2"));
    assert!(
        model.warnings()[0]
            .to_string()
            .contains("'j9' does not exist")
    );
    // j2 moves on its own.
    assert_eq!(chain.joint_names(), ["j1", "j2"]);
}

#[test]
fn ok_loads() {
    let (model, chain) = pipeline("ok.urdf").unwrap();
    assert_eq!(chain.joint_names(), ["j1", "j2"]);
    assert!(model.warnings().is_empty());
}

#[test]
fn nonunit_axis_is_normalised_and_matches_ok() {
    let (model, chain) = pipeline("nonunit_axis.urdf").unwrap();
    assert_eq!(model.warnings().len(), 1, "{:?}", model.warnings());
    let (_, ok) = pipeline("ok.urdf").unwrap();
    let q = [0.3, -0.7];
    let (mut j1, mut j2) = (DMatrix::zeros(6, 2), DMatrix::zeros(6, 2));
    let (f1, f2) = (chain.forward(&q, &mut j1), ok.forward(&q, &mut j2));
    assert!((f1.to_homogeneous() - f2.to_homogeneous()).amax() < 1e-15);
    assert!((j1 - j2).amax() < 1e-15);
}

/// Every `.urdf` in the corpus has a test above (a new file must get one).
#[test]
fn every_corpus_file_is_covered() {
    let src = include_str!("malformed.rs");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("tests/malformed is missing") {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".urdf") {
            n += 1;
            assert!(src.contains(&format!("\"{name}\"")), "{name} has no test");
        }
    }
    assert!(n >= 30, "corpus has only {n} files");
}

// Generated stress files (scripts/gen_malformed.py), built here in memory.

fn ok_text() -> String {
    std::fs::read_to_string(path("ok.urdf")).unwrap()
}

#[test]
fn deep_nesting_is_rejected_without_stack_overflow() {
    let depth = 100_000;
    let text = ok_text().replace(
        "</robot>",
        &format!(
            "{}{}</robot>",
            "<nest>".repeat(depth),
            "</nest>".repeat(depth)
        ),
    );
    assert!(matches!(
        pipeline_str(&text),
        Err(ModelError::TooDeep { .. })
    ));
}

#[test]
fn chain_of_20000_links_is_rejected_by_size_limit() {
    let mut text = String::from("<robot name=\"big\"><link name=\"base\"/>");
    let mut parent = "base".to_owned();
    for i in 1..20_000 {
        text += &format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"l{i}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        );
        parent = format!("l{i}");
    }
    text += "</robot>";
    // Refused by the link count right after the (linear-time) parse of at most
    // MAX_URDF_BYTES, before any per-link work; how long that takes is a benchmark question,
    // not asserted here.
    let e = pipeline_str(&text).err();
    assert!(
        matches!(
            e,
            Some(ModelError::TooMany {
                what: "links",
                count: 20_000,
                ..
            })
        ),
        "{e:?}"
    );
}

#[test]
fn huge_attribute_and_number_load() {
    let text = ok_text().replacen("name=\"", &format!("name=\"{}", "x".repeat(1 << 20)), 1);
    assert!(pipeline_str(&text).is_ok());
    let tiny = format!("0.{}1", "0".repeat(1 << 20));
    let text = ok_text();
    // First xyz of the file belongs to an origin; make one component a 1 MiB number.
    let text = text.replacen("xyz=\"0 0 ", &format!("xyz=\"0 {tiny} "), 1);
    assert!(pipeline_str(&text).is_ok());
}

#[test]
fn oversized_text_is_rejected() {
    let text = " ".repeat(ucm_kinematics::MAX_URDF_BYTES as usize + 1);
    assert!(matches!(
        UrdfModel::from_str(&text),
        Err(ModelError::TooLarge { .. })
    ));
}
