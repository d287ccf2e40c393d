//! `Umc::step` with arbitrary parameters and inputs: a joint-space UMC of 1-3 DOF with a
//! diagonal constant inertia, parameters perturbed from `UmcParams::new` (the law, force
//! source, discretisation, gains, limits), then up to 64 ticks whose every input (`q`, `qd`,
//! references, force bounds, measured force, `dt`, slice lengths) comes from the fuzzer,
//! NaN and infinity included. Asserted: no panic, and the torque is finite after every
//! tick, whether it returned `Ok` or an error (a NaN never leaves the controller).
#![no_main]

use libfuzzer_sys::fuzz_target;
use ucm_core::{
    ConstantInertia, ConvergenceLaw, Discretization, ForceSource, JointSpace, TaskAlpha, TickInput,
    Umc, UmcParams,
};

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }
    /// A number: mostly in a physical range, sometimes an edge case or raw bits.
    fn num(&mut self, scale: f64) -> f64 {
        let tag = self.byte();
        match tag % 16 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => 1e300,
            5 => -1e-300,
            6 => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.byte();
                }
                f64::from_le_bytes(b)
            }
            _ => {
                let v = u16::from_le_bytes([self.byte(), self.byte()]) as f64 / 65535.0;
                (2.0 * v - 1.0) * scale
            }
        }
    }
    fn pos(&mut self, typical: f64) -> f64 {
        let v = self.num(typical);
        if self.byte() % 8 == 0 {
            v
        } else {
            v.abs().max(1e-3 * typical)
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let n = 1 + (b.byte() % 3) as usize;
    let mass: Vec<f64> = (0..n).map(|_| b.pos(1.0)).collect();
    let mut p = UmcParams::new(n, n);
    p.dt = b.pos(1e-3);
    for i in 0..n {
        p.c[i] = b.pos(40.0);
        p.k[i] = b.pos(5000.0);
        p.rho[i] = b.pos(0.1);
        p.d_en[i] = b.pos(20.0);
        p.dob_bandwidth[i] = b.pos(2500.0);
        p.sigma_bandwidth[i] = b.pos(2500.0);
        if b.byte() % 2 == 0 {
            p.torque_limit[i] = b.pos(100.0);
        }
        if b.byte() % 4 == 0 {
            p.torque_rate_limit[i] = b.pos(1000.0);
        }
    }
    p.law = match b.byte() % 3 {
        0 => ConvergenceLaw::Exponential,
        1 => ConvergenceLaw::FiniteTime { beta: b.pos(0.5) },
        _ => ConvergenceLaw::SlidingMode,
    };
    p.task_alpha = if b.byte() % 4 == 0 {
        TaskAlpha::PaperLiteral
    } else {
        TaskAlpha::Consistent
    };
    p.discretization = if b.byte() % 2 == 0 {
        Discretization::Exact
    } else {
        Discretization::ForwardEuler
    };
    let observer = b.byte() % 3 == 0;
    if observer {
        p.force_source = ForceSource::ReactionObserver {
            bandwidth: b.pos(500.0),
        };
        // The arm RFOB route's options: the filter order (1-4; 5 is refused) and the
        // exogenous inertial force.
        p.rfob_filter_order = 1 + (b.byte() % 5) as usize;
        p.rfob_exogenous_acceleration = b.byte() % 2 == 0;
    }
    let Ok(umc) = Umc::new(JointSpace { dof: n }, ConstantInertia::diagonal(&mass), p) else {
        return;
    };
    let mut state = umc.new_state();
    let mut out = umc.new_output();
    let ticks = 1 + (b.byte() % 64) as usize;
    for _ in 0..ticks {
        if b.0.is_empty() {
            break;
        }
        // Usually the right lengths; sometimes one slice is one short or one long.
        let len = |b: &mut Bytes, n: usize| match b.byte() % 32 {
            0 => n.saturating_sub(1),
            1 => n + 1,
            _ => n,
        };
        let vec = |b: &mut Bytes, scale: f64| {
            let l = len(b, n);
            (0..l).map(|_| b.num(scale)).collect::<Vec<f64>>()
        };
        let q = vec(&mut b, 1.0);
        let qd = vec(&mut b, 10.0);
        let x_ref = vec(&mut b, 1.0);
        let xd_ref = vec(&mut b, 1.0);
        let xdd_ref = vec(&mut b, 10.0);
        let f_pos: Vec<f64> = vec(&mut b, 10.0).iter().map(|v| v.abs()).collect();
        let f_neg: Vec<f64> = vec(&mut b, 10.0).iter().map(|v| -v.abs()).collect();
        let force = vec(&mut b, 10.0);
        let give_force = (b.byte() % 4 != 0) ^ observer;
        let dt = if b.byte() % 8 == 0 {
            b.num(1e-3)
        } else {
            umc.params().dt
        };
        let input = TickInput {
            q: &q,
            qd: &qd,
            x_ref: &x_ref,
            xd_ref: &xd_ref,
            xdd_ref: &xdd_ref,
            f_pos: &f_pos,
            f_neg: &f_neg,
            force: give_force.then_some(&force[..]),
            dt,
        };
        let _ = umc.step(&mut state, &input, &mut out);
        assert!(
            out.torque.iter().all(|t| t.is_finite()),
            "non-finite torque {:?}",
            out.torque
        );
    }
});
