//! The identified model allocates nothing per evaluation (a separate test binary: the
//! counting allocator of `ucm-testkit` is the global one; it counts on this thread only).

use nalgebra::DMatrix;
use ucm_core::{NominalInertia, TorqueModel};
use ucm_ident::{ChainSetup, IdentOptions};
use ucm_kinematics::UrdfModel;

#[global_allocator]
static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

#[test]
fn identified_dynamics_evaluation_does_not_allocate() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../ucm-robots/models/panda.urdf");
    let model = UrdfModel::from_file(path).unwrap();
    let setup = ChainSetup::new(
        &model,
        "panda_link0",
        "panda_link8",
        &IdentOptions::default(),
    )
    .unwrap();
    let mut dynm = setup
        .urdf_model()
        .dynamics()
        .unwrap()
        .with_coulomb_smoothing(0.05);
    let (q, qd, qdd) = ([0.1; 7], [0.2; 7], [0.3; 7]);
    let mut tau = [0.0; 7];
    let mut a = DMatrix::zeros(7, 7);
    let mut inertia_scratch = NominalInertia::new_scratch(&dynm);
    let mut torque_scratch = TorqueModel::new_scratch(&dynm);
    let ((), counted) = ucm_testkit::measure(|| {
        for _ in 0..100 {
            dynm.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            dynm.inertia(&mut inertia_scratch, &q, &mut a);
            assert!(dynm.model_torque(&mut torque_scratch, &q, &qd, &mut tau));
            dynm.friction_torque(&qd, &mut tau);
        }
    });
    assert_eq!(counted.calls, 0, "allocations in evaluation");
    assert!(ucm_testkit::is_installed());
}
