//! The pantograph: closed-form FK/IK round trip, Jacobian and passive-joint Jacobian against
//! finite differences, infeasible targets and un-assemblable configurations.

mod common;

use common::Rng;
use nalgebra::{DMatrix, Matrix2};
use ucm_core::{Kinematics, KinematicsFault};
use ucm_kinematics::pantograph::{FAULT_ELBOWS_COINCIDE, FAULT_NON_FINITE, FAULT_TOO_FAR};
use ucm_kinematics::{IkError, ModelError, Pantograph};

/// Random reachable targets: IK of points in the usual working area above the base.
fn workspace_points(rng: &mut Rng, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|_| [rng.uniform(-0.12, 0.12), rng.uniform(0.12, 0.30)])
        .collect()
}

#[test]
fn paper_geometry_is_the_default() {
    let p = Pantograph::default();
    assert_eq!((p.h(), p.l1(), p.l2()), (0.09, 0.15, 0.20));
}

#[test]
fn ik_then_fk_round_trips() {
    let p = Pantograph::default();
    let mut rng = Rng::new(1);
    let mut worst: f64 = 0.0;
    for t in workspace_points(&mut rng, 500) {
        let q = p.inverse(t).unwrap_or_else(|e| panic!("{t:?}: {e}"));
        let back = p.position(q).unwrap();
        worst = worst.max((back.x - t[0]).abs()).max((back.y - t[1]).abs());
        // Elbows out: left elbow left of A1->P, right elbow right of A2->P.
        let [e1, e2] = p.elbows(q);
        let [a1, a2] = p.base_joints();
        let side = |a: nalgebra::Vector2<f64>, e: nalgebra::Vector2<f64>| {
            let (d, w) = (e - a, nalgebra::Vector2::new(t[0], t[1]) - a);
            w.x * d.y - w.y * d.x
        };
        assert!(
            side(a1, e1) > 0.0 && side(a2, e2) < 0.0,
            "{t:?}: not elbows out"
        );
    }
    println!("pantograph IK∘FK max error {worst:.2e} m");
    assert!(worst < 1e-14);
}

#[test]
fn fk_then_ik_round_trips_in_the_elbows_out_mode() {
    let p = Pantograph::default();
    let q = [2.2, 0.9];
    let x = p.position(q).unwrap();
    let back = p.inverse([x.x, x.y]).unwrap();
    assert!((back[0] - q[0]).abs() < 1e-12 && (back[1] - q[1]).abs() < 1e-12);
}

#[test]
fn infeasible_targets_give_typed_errors() {
    let p = Pantograph::default();
    assert!(matches!(
        p.inverse([0.0, 0.5]),
        Err(IkError::OutOfReach { arm: 1, .. })
    ));
    assert!(matches!(
        p.inverse([0.4, 0.0]),
        Err(IkError::OutOfReach { arm: 1, .. })
    ));
    // Too close to the right base joint (inside |l1 - l2| = 0.05).
    assert!(matches!(
        p.inverse([0.05, 0.01]),
        Err(IkError::OutOfReach { arm: 2, .. })
    ));
    assert_eq!(p.inverse([f64::NAN, 0.2]), Err(IkError::NonFinite));
    assert_eq!(p.inverse([0.0, f64::INFINITY]), Err(IkError::NonFinite));
}

#[test]
fn unassemblable_configurations_are_faults() {
    let p = Pantograph::default();
    // The paper's geometry always assembles for |E2 - E1| (at most h + 2 l1 = 0.39 < 2 l2);
    // with l2 = 0.1, elbows pointing apart are 0.39 > 2 l2 apart.
    let short = Pantograph::new(0.09, 0.15, 0.1).unwrap();
    assert_eq!(
        short.position([std::f64::consts::PI, 0.0]),
        Err(KinematicsFault::NotAssemblable(FAULT_TOO_FAR))
    );
    // Elbows meeting at (0, y): q1 = acos(0.045/0.15) from A1, mirrored for A2.
    let a = (0.045f64 / 0.15).acos();
    assert_eq!(
        p.position([a, std::f64::consts::PI - a]),
        Err(KinematicsFault::NotAssemblable(FAULT_ELBOWS_COINCIDE))
    );
    assert_eq!(
        p.position([f64::NAN, 0.0]),
        Err(KinematicsFault::NotAssemblable(FAULT_NON_FINITE))
    );
    let mut x = [0.0; 2];
    let mut j = DMatrix::zeros(2, 2);
    assert_eq!(
        p.forward(&mut (), &[a, std::f64::consts::PI - a], &mut x, &mut j),
        Err(KinematicsFault::NotAssemblable(FAULT_ELBOWS_COINCIDE))
    );
    assert!(matches!(
        Pantograph::new(0.09, -1.0, 0.2),
        Err(ModelError::InvalidGeometry { field: "l1", .. })
    ));
}

fn fd<const N: usize>(f: impl Fn([f64; 2]) -> [f64; N], q: [f64; 2], h: f64) -> [[f64; 2]; N] {
    let mut out = [[0.0; 2]; N];
    for c in 0..2 {
        let (mut qp, mut qm) = (q, q);
        qp[c] += h;
        qm[c] -= h;
        let (fp, fm) = (f(qp), f(qm));
        for r in 0..N {
            out[r][c] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    out
}

#[test]
fn jacobians_match_finite_differences() {
    let p = Pantograph::default();
    let mut rng = Rng::new(2);
    let (mut worst_j, mut worst_p): (f64, f64) = (0.0, 0.0);
    let mut x = [0.0; 2];
    let mut jd = DMatrix::zeros(2, 2);
    for t in workspace_points(&mut rng, 200) {
        let q = p.inverse(t).unwrap();
        let j: Matrix2<f64> = p.jacobian(q).unwrap();
        p.forward(&mut (), &q, &mut x, &mut jd).unwrap();
        let jfd = fd(
            |q| {
                let v = p.position(q).unwrap();
                [v.x, v.y]
            },
            q,
            1e-6,
        );
        let pj = p.passive_jacobian(q).unwrap();
        let pfd = fd(|q| p.passive_angles(q).unwrap(), q, 1e-6);
        for r in 0..2 {
            for c in 0..2 {
                assert_eq!(jd[(r, c)], j[(r, c)]);
                worst_j = worst_j.max((j[(r, c)] - jfd[r][c]).abs());
                worst_p = worst_p.max((pj[(r, c)] - pfd[r][c]).abs());
            }
        }
    }
    println!("pantograph FD: J {worst_j:.2e}, passive J {worst_p:.2e}");
    assert!(worst_j < 1e-8 && worst_p < 1e-7);
}

#[test]
fn passive_angles_close_the_loop() {
    let p = Pantograph::default();
    let q = p.inverse([0.02, 0.22]).unwrap();
    let th = p.passive_angles(q).unwrap();
    let [e1, e2] = p.elbows(q);
    let tip1 = e1 + nalgebra::Vector2::new(th[0].cos(), th[0].sin()) * p.l2();
    let tip2 = e2 + nalgebra::Vector2::new(th[1].cos(), th[1].sin()) * p.l2();
    assert!((tip1 - tip2).norm() < 1e-15);
}

#[test]
fn singularity_measures() {
    let p = Pantograph::default();
    let q = p.inverse([0.0, 0.25]).unwrap();
    let s = p.singularity(q).unwrap();
    assert!(s.inverse_condition > 0.1 && s.distal_alignment > 0.1);
    // Near the outer boundary the arms stretch: arm alignment -> 0.
    let q = p.inverse([0.0, 0.347]).unwrap();
    let s = p.singularity(q).unwrap();
    assert!(
        s.arm_alignment[0] < 0.1 && s.arm_alignment[1] < 0.1,
        "{s:?}"
    );
    // Elbows (almost) 2 l2 apart: distal links (almost) aligned, type-2 singularity.
    let p2 = Pantograph::new(0.2, 0.2, 0.1).unwrap();
    let pi = std::f64::consts::PI;
    assert!(matches!(
        p2.jacobian([0.0, pi]),
        Err(KinematicsFault::Singular) | Err(KinematicsFault::NotAssemblable(FAULT_TOO_FAR))
    ));
    let near = p2.singularity([0.05, pi - 0.05]).unwrap();
    assert!(
        near.distal_alignment < 0.2 && near.inverse_condition < 0.2,
        "{near:?}"
    );
}
