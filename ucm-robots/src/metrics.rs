//! Metrics of a run, computed from the [`RunRecord`] columns. The definitions are written once,
//! in `docs/metrics.md`; this module implements them and nothing else.
//!
//! Metric names (keys of [`RunRecord::metrics`]): `free_rms_position_error_m`,
//! `free_rms_position_error_settled_m`,
//! `force_rms_error_rel_x`, `force_rms_error_rel_y`, (`force_rms_error_rel_z` on 3-D force
//! tasks), `force_rms_error_rel`,
//! `force_rms_error_rel_contact`,
//! `peak_force_ratio_x`, `peak_force_ratio_y`, (`_z`), `peak_force_ratio`, `settle_time_s`,
//! `chatter_tv_per_s`, `max_abs_torque_nm`; flag `diverged`.

use crate::record::{RunRecord, columns as col};

/// Samples before this time are excluded from `free_rms_position_error_m`, s.
pub const FREE_RMS_START_S: f64 = 0.5;
/// An axis must have been in force mode this long before its samples count in
/// `force_rms_error_rel`, s.
pub const FORCE_MODE_MIN_S: f64 = 0.05;
/// `free_rms_position_error_settled_m` skips this long after each tick in contact or in force
/// mode, s (6/C with C = 40 1/s: the release transient).
pub const RELEASE_SKIP_S: f64 = 0.15;
/// Relative band of `settle_time_s`.
pub const SETTLE_BAND: f64 = 0.05;
/// The force must stay in the band this long to count as settled, s.
pub const SETTLE_HOLD_S: f64 = 0.1;
/// A loss of contact longer than this ends a contact episode, s.
pub const EPISODE_GAP_S: f64 = 0.05;

struct Axis<'a> {
    f: &'a [f64],
    f_pos: &'a [f64],
    f_neg: &'a [f64],
    mode: &'a [f64],
}

impl Axis<'_> {
    /// The reference in force mode: `F⁺` for mode +1, `F⁻` for −1.
    fn reference(&self, k: usize) -> Option<f64> {
        match self.mode[k] {
            m if m > 0.5 => Some(self.f_pos[k]),
            m if m < -0.5 => Some(self.f_neg[k]),
            _ => None,
        }
    }
}

fn rms(sum_sq: f64, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        (sum_sq / n as f64).sqrt()
    }
}

/// Computes every metric of `docs/metrics.md` into `rec.metrics` and `rec.flags`;
/// `diverged` is the simulation's verdict (a state left its sane bounds).
pub fn fill(rec: &mut RunRecord, diverged: bool) {
    let m = compute(rec);
    for (k, v) in m {
        rec.metrics.insert(k.to_string(), v);
    }
    rec.flags.insert("diverged".into(), diverged);
}

/// The metrics of a record (without the `diverged` flag), by name: the one metrics function
/// of every run, pantograph or arm. It reads the columns of [`crate::record::columns`]:
/// position axes are those of x, y, z with both `a` and `a_ref`; force axes those with `fa`,
/// `fa_ref_pos`, `fa_ref_neg` and `mode_a`; joints `tau1, tau2, …` while they exist. To add a
/// metric, push another `(name, value)` pair at the end.
pub fn compute(rec: &RunRecord) -> Vec<(&'static str, f64)> {
    let t = &rec.time;
    let n = t.len();
    let full = |name: &str| rec.column(name).filter(|c| c.len() == n);
    let mut out = Vec::new();
    let Some(contact) = full(col::CONTACT) else {
        return out;
    };
    let positions: Vec<(&[f64], &[f64])> = col::AXES
        .iter()
        .filter_map(|a| Some((full(a)?, full(&col::reference(a))?)))
        .collect();
    let mut names = Vec::new();
    let axes: Vec<Axis<'_>> = col::AXES
        .iter()
        .zip([
            ("force_rms_error_rel_x", "peak_force_ratio_x"),
            ("force_rms_error_rel_y", "peak_force_ratio_y"),
            ("force_rms_error_rel_z", "peak_force_ratio_z"),
        ])
        .filter_map(|(a, nm)| {
            let axis = Axis {
                f: full(&col::force(a))?,
                f_pos: full(&col::force_ref_pos(a))?,
                f_neg: full(&col::force_ref_neg(a))?,
                mode: full(&col::mode(a))?,
            };
            names.push(nm);
            Some(axis)
        })
        .collect();
    if positions.is_empty() || n < 2 {
        return out;
    }
    let err2 = |k: usize| {
        positions
            .iter()
            .fold(0.0, |s, (x, xr)| s + (x[k] - xr[k]).powi(2))
    };

    // Free-motion position error.
    let (mut ss, mut cnt) = (0.0, 0);
    for k in 0..n {
        let free = contact[k] == 0.0 && axes.iter().all(|a| a.mode[k] == 0.0);
        if t[k] >= FREE_RMS_START_S && free {
            ss += err2(k);
            cnt += 1;
        }
    }
    out.push(("free_rms_position_error_m", rms(ss, cnt)));
    let (mut ss, mut cnt) = (0.0, 0);
    let mut last_engaged = f64::NEG_INFINITY;
    for k in 0..n {
        let free = contact[k] == 0.0 && axes.iter().all(|a| a.mode[k] == 0.0);
        if !free {
            last_engaged = t[k];
        } else if t[k] >= FREE_RMS_START_S && t[k] - last_engaged > RELEASE_SKIP_S {
            ss += err2(k);
            cnt += 1;
        }
    }
    out.push(("free_rms_position_error_settled_m", rms(ss, cnt)));

    // Force tracking error and peak ratio, per axis.
    let mut worst_err = f64::NAN;
    let mut worst_peak = f64::NAN;
    let mut worst_contact = f64::NAN;
    for (a, &(ename, pname)) in axes.iter().zip(&names) {
        let (mut se, mut sr, mut cnt) = (0.0, 0.0, 0);
        let (mut sec, mut src) = (0.0, 0.0);
        let mut since: Option<f64> = None;
        for k in 0..n {
            match a.reference(k) {
                Some(r) => {
                    let start = *since.get_or_insert(t[k]);
                    if t[k] - start >= FORCE_MODE_MIN_S {
                        se += (a.f[k] - r).powi(2);
                        sr += r * r;
                        cnt += 1;
                        if contact[k] > 0.5 {
                            sec += (a.f[k] - r).powi(2);
                            src += r * r;
                        }
                    }
                }
                None => since = None,
            }
        }
        let err = if cnt == 0 || sr == 0.0 {
            f64::NAN
        } else {
            (se / sr).sqrt()
        };
        let err_contact = if src == 0.0 {
            f64::NAN
        } else {
            (sec / src).sqrt()
        };
        worst_contact = nan_max(worst_contact, err_contact);
        let fmax = a.f.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        let rmax = a
            .f_pos
            .iter()
            .chain(a.f_neg)
            .fold(0.0f64, |m, f| m.max(f.abs()));
        let peak = if rmax > 0.0 { fmax / rmax } else { f64::NAN };
        out.push((ename, err));
        out.push((pname, peak));
        worst_err = nan_max(worst_err, err);
        worst_peak = nan_max(worst_peak, peak);
    }
    out.push(("force_rms_error_rel", worst_err));
    out.push(("force_rms_error_rel_contact", worst_contact));
    out.push(("peak_force_ratio", worst_peak));

    out.push(("settle_time_s", settle_time(t, contact, &axes)));

    // Torque chatter and peak, over every joint.
    let taus: Vec<&[f64]> = (0..)
        .map_while(|i| rec.column(&col::tau(i)))
        .filter(|c| c.len() == n)
        .collect();
    if !taus.is_empty() {
        let mut tv = 0.0;
        let mut tmax: f64 = 0.0;
        for k in 0..n {
            let mut step = 0.0;
            for tau in &taus {
                tmax = tmax.max(tau[k].abs());
                if k > 0 {
                    step += (tau[k] - tau[k - 1]).abs();
                }
            }
            tv += step;
        }
        let span = t[n - 1] - t[0];
        out.push((
            "chatter_tv_per_s",
            if span > 0.0 { tv / span } else { f64::NAN },
        ));
        out.push(("max_abs_torque_nm", tmax));
    }
    out
}

fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() {
        b
    } else if b.is_nan() {
        a
    } else {
        a.max(b)
    }
}

/// `settle_time_s` (docs/metrics.md): first contact episode, the axis with the most force-mode
/// samples in it; time from first contact until the force enters the 5 % band of its
/// reference and stays in it for [`SETTLE_HOLD_S`]. `NaN` without contact, `INFINITY` if it
/// never settles within the episode.
fn settle_time(t: &[f64], contact: &[f64], axes: &[Axis<'_>]) -> f64 {
    let n = t.len();
    let Some(k0) = contact.iter().position(|&c| c > 0.5) else {
        return f64::NAN;
    };
    // End of the first episode: contact lost for more than EPISODE_GAP_S.
    let mut k_end = n - 1;
    let mut lost: Option<usize> = None;
    for k in k0..n {
        if contact[k] > 0.5 {
            lost = None;
        } else {
            let l = *lost.get_or_insert(k);
            if t[k] - t[l] > EPISODE_GAP_S {
                k_end = l;
                break;
            }
        }
    }
    let Some(axis) = axes
        .iter()
        .max_by_key(|a| (k0..=k_end).filter(|&k| a.mode[k] != 0.0).count())
    else {
        return f64::NAN;
    };
    let Some(last_force) = (k0..=k_end).rev().find(|&k| axis.mode[k] != 0.0) else {
        return f64::INFINITY;
    };
    // The first sample from which the force stays in the band for SETTLE_HOLD_S (or until the
    // end of the force-mode run, if that comes first and is at least SETTLE_HOLD_S away).
    let in_band = |k: usize| {
        axis.reference(k)
            .is_some_and(|r| (axis.f[k] - r).abs() <= SETTLE_BAND * r.abs())
    };
    let mut start: Option<usize> = None;
    for k in k0..=last_force {
        if in_band(k) {
            let s = *start.get_or_insert(k);
            if t[k] - t[s] >= SETTLE_HOLD_S {
                return t[s] - t[k0];
            }
        } else {
            start = None;
        }
    }
    f64::INFINITY
}
