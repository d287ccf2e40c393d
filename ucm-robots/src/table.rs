//! The table task of `ucm simulate table` (issue 13), the pieces that do not depend on the
//! simulation loop: the reference ([`table_reference`]), the surface ([`table_obstacle`]) and
//! the default start configuration ([`default_q0`]).
//!
//! Timeline (tool point, base frame, m and s):
//!
//! | phase | time | reference |
//! |---|---|---|
//! | lower | 0–1 | down 3 cm (quintic); the table is 1 cm below the start, so the last 2 cm are inside it and the normal axis saturates |
//! | circle | 1–3 | one turn of a 2 cm circle in x-y (quintic angle), pressing `F⁺_z` |
//! | lift | 3–4 | up 3 cm (quintic), leaving the table |
//! | free | 4–5 | hold |
//!
//! The force reference is `F⁺ = force` and `F⁻ = −force` on the position axes (the robot presses
//! the table in −z, so the `F⁻` side is the one that acts) and [`TORQUE_REFERENCE`] on the
//! rotation axes of a pose task.

use ucm_kinematics::{ChainIkError, IkOptions, SerialChain};

use crate::environment::{ContactParams, Obstacle, Shape};
use crate::sim::RefSample;

/// Duration of the table task, s.
pub const TABLE_DURATION: f64 = 5.0;
/// Depth of the table below the tool point at the start, m.
pub const TABLE_BELOW: f64 = 0.01;
/// Default contact stiffness of the table, N/m.
pub const TABLE_STIFFNESS: f64 = 10_000.0;
/// Default contact damping of the table, N·s/m.
pub const TABLE_DAMPING: f64 = 100.0;
/// Default pressing force `F⁺_z`, N.
pub const TABLE_FORCE: f64 = 5.0;
/// `F^±_ref` on the rotation axes of a pose task, N·m.
pub const TORQUE_REFERENCE: f64 = 5.0;
/// How far the reference lowers (and later lifts) the tool, m.
pub const TABLE_STROKE: f64 = 0.03;
/// Radius of the circle, m.
pub const TABLE_CIRCLE_RADIUS: f64 = 0.02;

/// Smooth 0 → 1 step over `[t0, t0 + d]` (quintic), with its first and second derivative.
fn blend(t: f64, t0: f64, d: f64) -> (f64, f64, f64) {
    let s = ((t - t0) / d).clamp(0.0, 1.0);
    if s <= 0.0 || s >= 1.0 {
        return (s, 0.0, 0.0);
    }
    let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let dp = 30.0 * s * s * (1.0 - s) * (1.0 - s) / d;
    let ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (d * d);
    (p, dp, ddp)
}

/// The tool-point reference at time `t` (s) from the start position `p0` (m): position,
/// velocity (m/s) and acceleration (m/s²).
pub fn table_path(t: f64, p0: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (b1, d1, a1) = blend(t, 0.0, 1.0);
    let (b2, d2, a2) = blend(t, 3.0, 1.0);
    let z = p0[2] - TABLE_STROKE * b1 + TABLE_STROKE * b2;
    let zd = -TABLE_STROKE * d1 + TABLE_STROKE * d2;
    let zdd = -TABLE_STROKE * a1 + TABLE_STROKE * a2;
    let (s, ds, dds) = blend(t, 1.0, 2.0);
    let tau = core::f64::consts::TAU;
    let (th, thd, thdd) = (tau * s, tau * ds, tau * dds);
    let (sn, cs) = th.sin_cos();
    let r = TABLE_CIRCLE_RADIUS;
    let x = p0[0] + r * sn;
    let y = p0[1] + r * (1.0 - cs);
    let xd = r * cs * thd;
    let yd = r * sn * thd;
    let xdd = r * (-sn * thd * thd + cs * thdd);
    let ydd = r * (cs * thd * thd + sn * thdd);
    ([x, y, z], [xd, yd, zd], [xdd, ydd, zdd])
}

/// The reference of the table task, written in place into `r` (sized for the task by
/// [`RefSample::new`]): the first three task coordinates are the tool position, the others (a
/// pose task's orientation quaternion) are held at `x0`; pressing force `force` N. Allocates
/// nothing.
pub fn table_reference(t: f64, x0: &[f64], force: f64, r: &mut RefSample) {
    let (p, v, a) = table_path(t, [x0[0], x0[1], x0[2]]);
    r.x.copy_from_slice(x0);
    r.x[..3].copy_from_slice(&p);
    r.position = p;
    r.xd.fill(0.0);
    r.xdd.fill(0.0);
    r.xd[..3].copy_from_slice(&v);
    r.xdd[..3].copy_from_slice(&a);
    for (i, (fp, fnn)) in r.f_pos.iter_mut().zip(r.f_neg.iter_mut()).enumerate() {
        *fp = if i < 3 { force } else { TORQUE_REFERENCE };
        *fnn = -*fp;
    }
}

/// The table: a horizontal plane (normal +z of the base frame) `below` m under the start tool
/// point `p0`, with the spring-damper contact (8) of `stiffness` N/m and `damping` N·s/m.
pub fn table_obstacle(p0: [f64; 3], below: f64, stiffness: f64, damping: f64) -> Obstacle {
    Obstacle::new(
        Shape::Plane {
            point: [0.0, 0.0, p0[2] - below],
            normal: [0.0, 0.0, 1.0],
        },
        ContactParams {
            stiffness,
            damping,
            ..ContactParams::paper()
        },
    )
}

/// The default start configuration, a documented choice: from the middle of every joint's
/// range (0 for unlimited joints), IK ([`SerialChain::inverse_position`], within the joint
/// limits) to the point in front of the base at `(0.5 r, 0, 0.4 r)`, `r` the chain's reach
/// estimated by [`chain_reach`].
pub fn default_q0(chain: &SerialChain) -> Result<Vec<f64>, ChainIkError> {
    let q_mid: Vec<f64> = chain
        .limits()
        .iter()
        .map(|l| {
            if l.lower.is_finite() && l.upper.is_finite() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            }
        })
        .collect();
    let r = chain_reach(chain);
    chain.inverse_position([0.5 * r, 0.0, 0.4 * r], &q_mid, &IkOptions::default())
}

/// An estimate of the chain's reach, m, at `q = 0`: the largest of the tool point's distance
/// from the base origin and its lever arm about each joint axis (the norm of the Jacobian's
/// linear column, for revolute joints the distance of the tool point from the axis).
pub fn chain_reach(chain: &SerialChain) -> f64 {
    let n = chain.dof();
    let (f, j) = chain.forward_alloc(&vec![0.0; n]);
    (0..n)
        .map(|c| (j[(0, c)].powi(2) + j[(1, c)].powi(2) + j[(2, c)].powi(2)).sqrt())
        .fold(f.translation.vector.norm(), f64::max)
}

/// RMS of the tangential (x-y) tool error while in contact, after `after` s, m, from the record
/// columns `x, y, x_ref, y_ref, contact`; `None` when a column is missing or the tool never
/// touched after `after`.
pub fn contact_rms_tangential_error(rec: &crate::record::RunRecord, after: f64) -> Option<f64> {
    let (x, xr, y, yr, c) = (
        rec.column("x")?,
        rec.column("x_ref")?,
        rec.column("y")?,
        rec.column("y_ref")?,
        rec.column("contact")?,
    );
    let e2: Vec<f64> = (0..x.len())
        .filter(|&k| c[k] > 0.5 && rec.time[k] >= after)
        .map(|k| (x[k] - xr[k]).powi(2) + (y[k] - yr[k]).powi(2))
        .collect();
    if e2.is_empty() {
        return None;
    }
    Some((e2.iter().sum::<f64>() / e2.len() as f64).sqrt())
}

/// The largest and the 99th-percentile torque rate `|τ_k − τ_{k−1}| / Δt` over all joints and
/// ticks, N·m/s, from the record columns `tau1..n` (every tick must be recorded: decimation 1).
/// `None` without torque columns or with fewer than two ticks.
pub fn torque_rate_stats(rec: &crate::record::RunRecord) -> Option<(f64, f64)> {
    let t = &rec.time;
    if t.len() < 2 {
        return None;
    }
    let mut rates = Vec::new();
    let mut i = 1;
    while let Some(tau) = rec.column(&format!("tau{i}")) {
        for k in 1..tau.len() {
            let dt = t[k] - t[k - 1];
            if dt > 0.0 {
                rates.push(((tau[k] - tau[k - 1]) / dt).abs());
            }
        }
        i += 1;
    }
    if rates.is_empty() {
        return None;
    }
    rates.sort_by(f64::total_cmp);
    let max = *rates.last()?;
    let p99 = rates[((rates.len() - 1) as f64 * 0.99).round() as usize];
    Some((max, p99))
}

/// Adds the table task's metrics to `rec` (`docs/metrics.md`): `contact_rms_tangential_error_m`
/// ([`contact_rms_tangential_error`] after 1 s, the end of the lowering phase), and
/// `torque_rate_max_nm_s`, `torque_rate_p99_nm_s` ([`torque_rate_stats`]). A metric that does
/// not apply (no contact after 1 s, fewer than two ticks) is left out.
pub fn table_metrics(rec: &mut crate::record::RunRecord) {
    if let Some(e) = contact_rms_tangential_error(rec, 1.0) {
        rec.metrics
            .insert("contact_rms_tangential_error_m".into(), e);
    }
    if let Some((max, p99)) = torque_rate_stats(rec) {
        rec.metrics.insert("torque_rate_max_nm_s".into(), max);
        rec.metrics.insert("torque_rate_p99_nm_s".into(), p99);
    }
}
