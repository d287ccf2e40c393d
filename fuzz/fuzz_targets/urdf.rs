//! URDF loading with kinematics and dynamics: `UrdfModel::from_str`; if it loads, a
//! `SerialChain` from the root to each leaf (the first 8), `check_coordinates` at a `q` and
//! `qd` drawn from the input's hash, FK + Jacobian, `ChainDynamics` (mass matrix, gravity,
//! bias). Asserted: no panic, and on a model that loaded, with coordinates that passed the
//! check, every output is finite (the loader's bounds are meant to guarantee it).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::DMatrix;
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

fn hash(data: &[u8]) -> u64 {
    // FNV-1a
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = UrdfModel::from_str(text) else {
        return;
    };
    let _ = model.check_strict();
    for w in model.warnings() {
        let _ = w.to_string();
    }
    let root = model.links()[model.root()].name.clone();
    let mut h = hash(data);
    let mut next = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for leaf in model.leaves().into_iter().take(8) {
        let tip = model.links()[leaf].name.clone();
        let Ok(chain) = SerialChain::new(&model, &root, &tip) else {
            continue;
        };
        let n = chain.dof();
        let q: Vec<f64> = (0..n).map(|_| 3.0 * next()).collect();
        let qd: Vec<f64> = (0..n).map(|_| 10.0 * next()).collect();
        if chain.check_coordinates(&q, Some(&qd)).is_err() {
            continue;
        }
        let mut jac = DMatrix::zeros(6, n);
        let pose = chain.forward(&q, &mut jac);
        assert!(
            pose.translation.vector.iter().all(|v| v.is_finite())
                && pose.rotation.matrix().iter().all(|v| v.is_finite()),
            "non-finite pose"
        );
        assert!(jac.iter().all(|v| v.is_finite()), "non-finite Jacobian");
        let Ok(mut dynamics) = ChainDynamics::new(&model, &chain) else {
            continue;
        };
        let mut a = DMatrix::zeros(n, n);
        dynamics.mass_matrix(&q, &mut a);
        assert!(a.iter().all(|v| v.is_finite()), "non-finite mass matrix");
        let mut g = vec![0.0; n];
        dynamics.gravity_torque(&q, &mut g);
        assert!(g.iter().all(|v| v.is_finite()), "non-finite gravity");
        let mut b = vec![0.0; n];
        dynamics.bias(&q, &qd, &mut b);
        assert!(b.iter().all(|v| v.is_finite()), "non-finite bias");
    }
});
