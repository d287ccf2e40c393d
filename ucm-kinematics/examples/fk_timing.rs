//! Rough timing of FK + Jacobian (Panda, 7 DOF) against `k`, and of the dynamics.
//! Not a benchmark: run `cargo run --release -p ucm-kinematics --example fk_timing`.
//! Each figure is the best of 30 batches (the machine may be shared).

use std::hint::black_box;
use std::time::Instant;

use nalgebra::DMatrix;
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

/// Best per-call time in ns over 30 batches of `n` calls.
fn best(n: usize, mut f: impl FnMut(usize)) -> f64 {
    (0..30)
        .map(|b| {
            let t = Instant::now();
            for i in 0..n {
                f(b * n + i);
            }
            t.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../ucm-robots/models/panda.urdf"
    );
    let model = UrdfModel::from_file(path).expect("panda.urdf");
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").expect("chain");
    let dynamics = ChainDynamics::new(&model, &chain).expect("dynamics");
    let mut dynamics_data = dynamics.new_data();
    let q0 = [0.1, -0.5, 0.3, -1.8, 0.2, 1.4, -0.6];
    let qd = [0.1; 7];
    let mut jac = DMatrix::zeros(6, 7);
    let mut a = DMatrix::zeros(7, 7);
    let mut b = [0.0; 7];
    let mut sink = 0.0;
    let at = |i: usize| {
        let mut q = q0;
        q[0] += (i % 1000) as f64 * 1e-4;
        q
    };

    let ours = best(10_000, |i| {
        sink += chain.forward(black_box(&at(i)), &mut jac).translation.x + jac[(0, 0)];
    });
    let kc = k::Chain::<f64>::from_urdf_file(path).expect("k chain");
    let arm = k::SerialChain::from_end(kc.find_link("panda_link8").expect("tip"));
    let theirs = best(2_000, |i| {
        arm.set_joint_positions_unchecked(black_box(&at(i)));
        arm.update_transforms();
        let j = k::jacobian(&arm);
        sink += arm.end_transform().translation.x + j[(0, 0)];
    });
    let crba = best(5_000, |i| {
        dynamics.mass_matrix(&mut dynamics_data, black_box(&at(i)), &mut a);
        sink += a[(0, 0)];
    });
    let rnea = best(5_000, |i| {
        dynamics.bias(&mut dynamics_data, black_box(&at(i)), &qd, &mut b);
        sink += b[0];
    });

    println!(
        "FK + J (7 DOF): ucm-kinematics {ours:.0} ns, k {theirs:.0} ns ({:.1}x)",
        theirs / ours
    );
    println!("A(q) CRBA {crba:.0} ns, bias RNEA {rnea:.0} ns");
    black_box(sink);
}
