//! Velocity from quantised positions, for robots that only have encoders.

use alloc::vec;
use alloc::vec::Vec;

/// Filtered backward difference: `v ← a v + (1 − a)(q_k − q_{k−1})/Δt`, `a = exp(−ω Δt)`.
///
/// A first-order low-pass of bandwidth `ω` (rad/s) on the finite difference. With an encoder of
/// resolution `δ` (rad) the raw difference has noise of order `δ/Δt`; the filter divides it by
/// about `√(2/(ωΔt))` at the cost of a lag of about `1/ω`. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct VelocityEstimator {
    bandwidth: f64,
    /// The period `pole` was computed for (s; NaN before the first).
    pole_dt: f64,
    /// `exp(−ω Δt)` for `pole_dt`.
    pole: f64,
    prev: Vec<f64>,
    v: Vec<f64>,
    started: bool,
}

impl VelocityEstimator {
    /// An estimator for `n` joints with bandwidth `bandwidth` rad/s (must be positive and
    /// finite; a non-positive or non-finite value is replaced by no filtering, `a = 0`).
    pub fn new(n: usize, bandwidth: f64) -> Self {
        Self {
            bandwidth,
            pole_dt: f64::NAN,
            pole: 0.0,
            prev: vec![0.0; n],
            v: vec![0.0; n],
            started: false,
        }
    }

    /// Feeds the positions `q` measured `dt` seconds after the previous call and returns the
    /// velocity estimate (zero on the first call). Non-finite samples or `dt ≤ 0` leave the
    /// estimate unchanged. Entries beyond `min(q.len(), n)` are ignored.
    pub fn update(&mut self, q: &[f64], dt: f64) -> &[f64] {
        let ok = dt > 0.0 && dt.is_finite() && q.iter().all(|x| x.is_finite());
        if !ok {
            return &self.v;
        }
        if !self.started {
            for (p, &x) in self.prev.iter_mut().zip(q) {
                *p = x;
            }
            self.started = true;
            return &self.v;
        }
        // The pole is kept for the last period (a new one only when `dt` changes).
        if dt != self.pole_dt {
            self.pole_dt = dt;
            self.pole = if self.bandwidth > 0.0 && self.bandwidth.is_finite() {
                libm::exp(-self.bandwidth * dt)
            } else {
                0.0
            };
        }
        let a = self.pole;
        for ((v, p), &x) in self.v.iter_mut().zip(self.prev.iter_mut()).zip(q) {
            let raw = (x - *p) / dt;
            *v = a * *v + (1.0 - a) * raw;
            *p = x;
        }
        &self.v
    }

    /// The current estimate.
    pub fn velocity(&self) -> &[f64] {
        &self.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_a_ramp_after_the_lag() {
        let mut est = VelocityEstimator::new(1, 500.0);
        let dt = 1e-3;
        for k in 0..200 {
            est.update(&[0.3 * k as f64 * dt], dt);
        }
        assert!((est.velocity()[0] - 0.3).abs() < 1e-9);
    }

    #[test]
    fn a_new_period_gets_its_own_pole() {
        // The same samples at a changing period: the kept pole must follow `dt`.
        let (w, q) = (200.0, [0.0, 1e-3, 3e-3, 4e-3]);
        let dts = [1e-3, 1e-3, 2e-3, 1e-3];
        let mut est = VelocityEstimator::new(1, w);
        let mut v = 0.0;
        for k in 0..q.len() {
            est.update(&[q[k]], dts[k]);
            if k > 0 {
                let a = libm::exp(-w * dts[k]);
                v = a * v + (1.0 - a) * (q[k] - q[k - 1]) / dts[k];
            }
            assert_eq!(est.velocity()[0].to_bits(), f64::to_bits(v), "sample {k}");
        }
    }
}
