//! Sensors and actuators: encoder quantization, velocity estimation, a force/torque sensor,
//! measurement delay, torque saturation, and the deterministic random number generator
//! behind every noise source.

use std::collections::VecDeque;

use ucm_core::VelocityEstimator;

/// PCG32 (XSH-RR, 64-bit state; M. E. O'Neill, "PCG: A Family of Simple Fast Space-Efficient
/// Statistically Good Algorithms for Random Number Generation", 2014). Deterministic for a
/// given seed and stream on every platform.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MUL: u64 = 6364136223846793005;

    /// A generator for `seed` on stream `stream` (different streams are independent
    /// sequences for the same seed).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MUL).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        let hi = (self.next_u32() >> 5) as u64; // 27 bits
        let lo = (self.next_u32() >> 6) as u64; // 26 bits
        ((hi << 26) | lo) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller, one value per call; the second is discarded so that the
    /// sequence does not depend on call parity).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// An incremental quadrature encoder on the motor shaft, read at the joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    /// Lines per motor revolution. Default 10 000 (paper, §III).
    pub lines_per_rev: f64,
    /// Counts per line (4 for quadrature decoding). Default 4.
    pub counts_per_line: f64,
    /// Gear ratio between motor and joint. Default 19 (paper).
    pub gear_ratio: f64,
}

impl Default for Encoder {
    /// The paper's: 10 000 lines/rev, quadrature, 1:19: 0.000473° at the output.
    fn default() -> Self {
        Self {
            lines_per_rev: 10_000.0,
            counts_per_line: 4.0,
            gear_ratio: 19.0,
        }
    }
}

impl Encoder {
    /// One count at the joint, rad: `2π / (lines · 4 · N)` (8.27 µrad = 0.000473° by default).
    pub fn quantum(&self) -> f64 {
        2.0 * core::f64::consts::PI / (self.lines_per_rev * self.counts_per_line * self.gear_ratio)
    }

    /// The position the encoder reports for the true joint angle `q` (rad): the count
    /// `floor(q/δ)` times `δ` (an incremental encoder counts edges: it reports the last edge
    /// passed).
    pub fn read(&self, q: f64) -> f64 {
        let d = self.quantum();
        (q / d).floor() * d
    }
}

/// A fixed delay of `ticks` samples on a vector signal (`ticks = 0`: pass-through).
#[derive(Clone, Debug)]
pub struct Delay {
    ticks: usize,
    buf: VecDeque<Vec<f64>>,
}

impl Delay {
    /// A delay of `ticks` control periods.
    pub fn new(ticks: usize) -> Self {
        Self {
            ticks,
            buf: VecDeque::with_capacity(ticks + 1),
        }
    }

    /// Pushes `x` and writes the sample of `ticks` periods ago into `out` (the oldest available
    /// until the line is full).
    #[inline]
    pub fn apply(&mut self, x: &[f64], out: &mut [f64]) {
        if self.ticks == 0 {
            out.copy_from_slice(x);
        } else {
            self.shift(x, out);
        }
    }

    /// [`apply`](Self::apply) through the delay line (`ticks > 0`), out of line so that the
    /// pass-through inlines into its callers.
    #[inline(never)]
    fn shift(&mut self, x: &[f64], out: &mut [f64]) {
        let mut slot = if self.buf.len() > self.ticks {
            self.buf.pop_front().unwrap_or_default()
        } else {
            Vec::with_capacity(x.len())
        };
        slot.clear();
        slot.extend_from_slice(x);
        self.buf.push_back(slot);
        out.copy_from_slice(&self.buf[0]);
    }
}

/// Force/torque sensor parameters. Defaults: [`ForceSensorParams::default`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceSensorParams {
    /// Standard deviation of the white Gaussian noise added to each axis, N. Default 0.05
    /// (umc-notes §3; about the resolution of a small 6-axis F/T sensor such as an ATI Nano17).
    pub noise_sigma: f64,
    /// Bandwidth of the first-order low-pass in front of the noise, rad/s. Default
    /// 2π · 500 Hz ≈ 3142 (a typical DAQ anti-alias filter at 5 kHz sampling). `INFINITY`:
    /// none.
    pub bandwidth: f64,
    /// Delay of the output, control periods. Default 0.
    pub delay_ticks: usize,
}

impl Default for ForceSensorParams {
    fn default() -> Self {
        Self {
            noise_sigma: 0.05,
            bandwidth: 2.0 * core::f64::consts::PI * 500.0,
            delay_ticks: 0,
        }
    }
}

/// A force/torque sensor model: first-order low-pass, additive Gaussian noise, delay.
#[derive(Clone, Debug)]
pub struct ForceSensor {
    params: ForceSensorParams,
    filtered: Vec<f64>,
    noisy: Vec<f64>,
    started: bool,
    delay: Delay,
    rng: Pcg32,
    /// The last period (s) and its filter pole `exp(−ω dt)`.
    pole: Option<(f64, f64)>,
}

impl ForceSensor {
    /// A sensor on `n` axes with its own random stream from `seed`.
    pub fn new(n: usize, params: ForceSensorParams, seed: u64) -> Self {
        Self {
            params,
            filtered: vec![0.0; n],
            noisy: vec![0.0; n],
            started: false,
            delay: Delay::new(params.delay_ticks),
            rng: Pcg32::new(seed, 0xF0_75E5),
            pole: None,
        }
    }

    /// Samples the true force `f` (N) after `dt` s and writes the reading into `out`.
    pub fn read(&mut self, f: &[f64], dt: f64, out: &mut [f64]) {
        let a = if !self.params.bandwidth.is_finite() {
            0.0
        } else {
            match self.pole {
                // The period rarely changes (only with jitter or a dropped tick): the filter
                // pole of the last period, the same number `exp` would give again.
                Some((d, a)) if d.to_bits() == dt.to_bits() => a,
                _ => {
                    let a = (-self.params.bandwidth * dt).exp();
                    self.pole = Some((dt, a));
                    a
                }
            }
        };
        for i in 0..f.len() {
            self.filtered[i] = if self.started {
                a * self.filtered[i] + (1.0 - a) * f[i]
            } else {
                f[i]
            };
            self.noisy[i] = self.filtered[i] + self.params.noise_sigma * self.rng.normal();
        }
        self.started = true;
        self.delay.apply(&self.noisy, out);
    }
}

/// Joint sensing: encoder, optional delay, velocity estimation.
#[derive(Clone, Debug)]
pub struct JointSensors {
    /// The encoder model.
    pub encoder: Encoder,
    delay: Delay,
    velocity: VelocityEstimator,
    raw: Vec<f64>,
}

/// Default bandwidth of the encoder velocity estimate, rad/s: 2000.
///
/// Justification: the quantum `δ` = 8.27 µrad at 200 µs gives raw finite-difference noise of
/// order `δ/Δt` = 0.041 rad/s; a first-order filter of bandwidth ω divides it by about
/// `√(2/(ωΔt))` (≈ 2.2 at 2000 rad/s), so about 0.02 rad/s, i.e. 3 mm/s at the end effector.
/// The lag `1/ω` = 0.5 ms is well below the position loop's time constant `1/C` = 25 ms.
/// Measured with the scenario gains (`scenario::tuned_params`), Exp-2, ideal force: force
/// error 3.2 % at 1000 rad/s, 0.2 % at 2000, 0.3 % at 5000; torque total variation 1 910,
/// 490 and 1 100 N·m/s (see `docs/simulation.md`).
pub const DEFAULT_VELOCITY_BANDWIDTH: f64 = 2000.0;

impl JointSensors {
    /// Sensors for `n` joints.
    pub fn new(n: usize, encoder: Encoder, velocity_bandwidth: f64, delay_ticks: usize) -> Self {
        Self {
            encoder,
            delay: Delay::new(delay_ticks),
            velocity: VelocityEstimator::new(n, velocity_bandwidth),
            raw: vec![0.0; n],
        }
    }

    /// Reads the true joint angles `q` (rad) `dt` s after the previous read; writes the
    /// measured (quantized, delayed) angles into `q_meas` and returns the velocity estimate.
    pub fn read(&mut self, q: &[f64], dt: f64, q_meas: &mut [f64]) -> &[f64] {
        for (r, &x) in self.raw.iter_mut().zip(q) {
            *r = self.encoder.read(x);
        }
        self.delay.apply(&self.raw, q_meas);
        self.velocity.update(q_meas, dt)
    }
}

/// Symmetric torque saturation of the drive: clamps each entry of `tau` to `±limit[i]` (N·m)
/// and returns `true` if any entry was clamped.
pub fn saturate(tau: &mut [f64], limit: &[f64]) -> bool {
    let mut hit = false;
    for (t, &l) in tau.iter_mut().zip(limit) {
        if *t > l {
            *t = l;
            hit = true;
        } else if *t < -l {
            *t = -l;
            hit = true;
        } else if t.is_nan() {
            *t = 0.0;
            hit = true;
        }
    }
    hit
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg_is_deterministic_and_normal_has_unit_variance() {
        let mut a = Pcg32::new(42, 1);
        let mut b = Pcg32::new(42, 1);
        assert_eq!(a.next_u32(), b.next_u32());
        let n = 20000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = a.normal();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }

    #[test]
    fn delay_shifts_by_ticks() {
        let mut d = Delay::new(2);
        let mut out = [0.0];
        let got: Vec<f64> = (0..5)
            .map(|k| {
                d.apply(&[k as f64], &mut out);
                out[0]
            })
            .collect();
        assert_eq!(got, vec![0.0, 0.0, 0.0, 1.0, 2.0]);
    }
}
