//! FK + Jacobian, the tasks, `A(q)`, bias, gravity and forward dynamics allocate nothing:
//! a counting global allocator over 10 000 calls of each.

mod common;

use nalgebra::DMatrix;
use ucm_core::Kinematics;
use ucm_kinematics::{Axes, Axis, ChainDynamics, Pantograph, Pose6, Position3, SerialChain};

#[global_allocator]
static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

/// Bytes and allocation calls made by `f` on this thread (the shared counter of
/// `ucm-testkit` counts only on the measuring thread: the test harness's own threads may
/// allocate at any time).
fn allocated(f: impl FnOnce()) -> (usize, usize) {
    let ((), a) = ucm_testkit::measure(f);
    (a.bytes, a.calls)
}

#[test]
fn hot_paths_allocate_nothing() {
    let model = common::robot("panda");
    let chain = SerialChain::new(&model, "panda_link0", "panda_hand_tcp").unwrap();
    let sub = SerialChain::new(&model, "panda_link2", "panda_link6").unwrap();
    let dynamics = ChainDynamics::new(&model, &chain).unwrap();
    let mut dynamics_data = dynamics.new_data();
    let pose = Pose6::new(chain.clone());
    let panto = Pantograph::default();
    let position = Position3::new(chain.clone());
    let axes = Axes::new(chain.clone(), &[Axis::Z, Axis::Rx, Axis::X]).unwrap();
    let (mut s_pose, mut s_position, mut s_axes) = (
        pose.new_scratch(),
        position.new_scratch(),
        axes.new_scratch(),
    );
    let mut j3 = DMatrix::zeros(3, 7);
    let mut x3 = [0.0; 7];
    let mut jac = DMatrix::zeros(6, 7);
    let mut jsub = DMatrix::zeros(6, 4);
    let mut jp = DMatrix::zeros(2, 2);
    let mut a = DMatrix::zeros(7, 7);
    let (mut x, mut e, mut out, mut qdd) = ([0.0; 7], [0.0; 6], [0.0; 7], [0.0; 7]);
    let mut xp = [0.0; 2];
    let mut sink = 0.0;
    let (bytes, calls) = allocated(|| {
        for i in 0..10_000 {
            let t = i as f64 * 1e-4;
            let q = [t, -0.3, 0.2 + t, -1.5, 0.1, 1.2, -t];
            let qd = [0.1, -0.2, 0.3, 0.1, 0.0, -0.1, 0.2];
            sink += chain.forward(&q, &mut jac).translation.x;
            sink += sub.forward(&q[2..6], &mut jsub).translation.y;
            pose.forward(&mut s_pose, &q, &mut x, &mut jac).unwrap();
            pose.task_error(&x, &x, &mut e);
            position
                .forward(&mut s_position, &q, &mut x3[..3], &mut j3)
                .unwrap();
            axes.forward(&mut s_axes, &q, &mut x3, &mut j3).unwrap();
            axes.task_error(&x3, &x, &mut e[..3]);
            dynamics.mass_matrix(&mut dynamics_data, &q, &mut a);
            dynamics.bias(&mut dynamics_data, &q, &qd, &mut out);
            dynamics.gravity_torque(&mut dynamics_data, &q, &mut out);
            dynamics
                .forward_dynamics(&mut dynamics_data, &q, &qd, &out, &mut qdd)
                .unwrap();
            panto
                .forward(&mut (), &[2.0 + t, 1.0], &mut xp, &mut jp)
                .unwrap();
            sink += a[(0, 0)] + out[0] + qdd[0] + xp[0] + e[0];
        }
    });
    assert!(sink.is_finite());
    // The counter itself works.
    let (probe, _) = allocated(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert!(probe >= 16);
    assert_eq!(
        (bytes, calls),
        (0, 0),
        "hot paths allocated {bytes} bytes in {calls} calls"
    );
}
