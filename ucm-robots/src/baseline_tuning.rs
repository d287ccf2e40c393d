//! Fair tuning of the conventional baselines ([`crate::baselines`]): for each baseline a
//! stated grid of its gains, every point run on the nominal case, the best admissible point
//! chosen by one stated rule. The chosen gains are then held fixed under every fault (the
//! robustness table, [`crate::robust_table`]).
//!
//! Run it: `cargo run --release -p ucm-robots --example tune_baselines` (prints every grid
//! point and the choice; `docs/results.md`, "Fair tuning").
//!
//! # The rule
//!
//! Objective: `force_rms_error_rel` (`docs/metrics.md`) on the nominal case: for the
//! pantograph the worst of Exp-1, Exp-2 and Exp-3 with the F/T sensor model ([`Score::worst`]:
//! gains tuned on Exp-1 alone chattered and lost the free motion on Exp-2 and Exp-3); for the
//! Panda the `panda_table` task. A point is **admissible** when no run diverged, no tick
//! faulted, the force error is finite, `free_rms_position_error_m` ≤ [`Criteria::max_free_m`]
//! (1 mm: a force controller that gives up position tracking to win on force is not what a
//! user wants) and `chatter_tv_per_s` ≤ [`Criteria::max_chatter`] (twice the UMC's own, the
//! largest over the same runs with the same sensor: gains that a real drive would not tolerate
//! are not a fair win). Among the admissible
//! points the one with the smallest force error wins; points within 1 % of it
//! ([`TIE_FRACTION`]) are tied, and the tie goes to the smallest free-motion error. Every grid
//! contains the current default, so the choice can only improve on it.
//!
//! The position loop of admittance, switching and parallel control keeps the UMC's free-motion
//! poles (`K_p = C K`, `K_d = C + K`, [`crate::baselines`]): it is not part of the grids. The
//! impedance controller has no other loop, so its grid is over its stiffness and damping:
//! `K_p,i = ω_i²`, `K_d,i = 2 ζ ω_i` per task axis, i.e. the task stiffness `Λ_ii(q_0) ω_i²`
//! (N/m) and damping `2 ζ Λ_ii(q_0) ω_i` (N·s/m) from the task-space inertia at the start, with
//! its own `ω` on the force axis.

use crate::baselines::{BaselineKind, BaselineParams};
use crate::record::RunRecord;

/// Two scores within this fraction of the best force error are tied (the free-motion error
/// decides), dimensionless.
pub const TIE_FRACTION: f64 = 0.01;

/// One grid point: a label and the edit it makes to the default parameters.
pub struct Candidate {
    /// What the point sets, e.g. `"ω_f=200 on=0.25"`.
    pub label: String,
    /// The edit of the default [`BaselineParams`].
    pub edit: Box<dyn Fn(&mut BaselineParams)>,
}

impl Candidate {
    fn new(label: String, edit: impl Fn(&mut BaselineParams) + 'static) -> Self {
        Self {
            label,
            edit: Box::new(edit),
        }
    }
}

/// The metrics of one tuning run that the rule reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// `force_rms_error_rel`, dimensionless.
    pub force: f64,
    /// `peak_force_ratio`, dimensionless.
    pub peak: f64,
    /// `free_rms_position_error_m`, m.
    pub free: f64,
    /// `chatter_tv_per_s`, N·m/s.
    pub chatter: f64,
    /// The run diverged.
    pub diverged: bool,
    /// Some tick faulted.
    pub faulted: bool,
}

impl Score {
    /// The score of a finished run (missing metrics read as NaN, missing flags as `true`).
    pub fn of(rec: &RunRecord) -> Self {
        let m = |k: &str| rec.metrics.get(k).copied().unwrap_or(f64::NAN);
        let f = |k: &str| rec.flags.get(k).copied().unwrap_or(true);
        Self {
            force: m("force_rms_error_rel"),
            peak: m("peak_force_ratio"),
            free: m("free_rms_position_error_m"),
            chatter: m("chatter_tv_per_s"),
            diverged: f("diverged"),
            faulted: f("faulted"),
        }
    }

    /// The worst of several runs of one point (Exp-1..3): the largest force error, peak,
    /// free-motion error and chatter, diverged or faulted if any run was. `NaN` if `runs` is
    /// empty.
    pub fn worst(runs: &[Score]) -> Self {
        let max = |f: fn(&Score) -> f64| {
            runs.iter()
                .map(f)
                .fold(None, |a: Option<f64>, v| {
                    Some(match a {
                        None => v,
                        Some(a) if v.is_nan() || a.is_nan() => f64::NAN,
                        Some(a) => a.max(v),
                    })
                })
                .unwrap_or(f64::NAN)
        };
        Self {
            force: max(|s| s.force),
            peak: max(|s| s.peak),
            free: max(|s| s.free),
            chatter: max(|s| s.chatter),
            diverged: runs.is_empty() || runs.iter().any(|s| s.diverged),
            faulted: runs.iter().any(|s| s.faulted),
        }
    }

    /// Whether the point may be chosen under `c` (module docs).
    pub fn admissible(&self, c: &Criteria) -> bool {
        !self.diverged
            && !self.faulted
            && self.force.is_finite()
            && self.free <= c.max_free_m
            && self.chatter <= c.max_chatter
    }
}

/// The admissibility limits of the rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criteria {
    /// Largest `free_rms_position_error_m`, m. Default 1e-3.
    pub max_free_m: f64,
    /// Largest `chatter_tv_per_s`, N·m/s: twice the UMC's on the same case.
    pub max_chatter: f64,
}

impl Criteria {
    /// The rule's limits given the UMC's chatter on the same case (N·m/s).
    pub fn with_umc_chatter(umc_chatter: f64) -> Self {
        Self {
            max_free_m: 1e-3,
            max_chatter: 2.0 * umc_chatter,
        }
    }
}

/// The index of the chosen point (module docs), `None` if no point is admissible.
pub fn select(scores: &[Score], c: &Criteria) -> Option<usize> {
    let best = scores
        .iter()
        .filter(|s| s.admissible(c))
        .map(|s| s.force)
        .fold(f64::INFINITY, f64::min);
    if !best.is_finite() {
        return None;
    }
    scores
        .iter()
        .enumerate()
        .filter(|(_, s)| s.admissible(c) && s.force <= best * (1.0 + TIE_FRACTION))
        .min_by(|a, b| a.1.free.total_cmp(&b.1.free))
        .map(|(i, _)| i)
}

/// Which robot a grid is for: the pantograph (Exp-1, 5 kHz, `K_e` = 5 000 N/m, force axis y,
/// task axes x, y) or the Panda table task (1 kHz, `K_e` = 10 000 N/m, force axis z, six task
/// axes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Robot {
    /// The pantograph of Exp-1..3.
    Pantograph,
    /// The Panda table task.
    Panda,
}

impl Robot {
    /// Task axes and the force axis.
    fn axes(self) -> (usize, usize) {
        match self {
            Robot::Pantograph => (2, 1),
            Robot::Panda => (6, 2),
        }
    }

    /// The environment stiffness the force loops are placed for, N/m.
    pub fn k_e(self) -> f64 {
        match self {
            Robot::Pantograph => 5_000.0,
            Robot::Panda => 10_000.0,
        }
    }
}

/// The switching scheme's force loop with a triple pole at `w` rad/s on
/// `s³ + k_v s² + k_fp K_e s + k_fi K_e` ([`BaselineParams::pantograph`]).
pub fn switching_gains(p: &mut BaselineParams, w: f64, k_e: f64) {
    p.kf_v = 3.0 * w;
    p.kf_p = 3.0 * w * w / k_e;
    p.kf_i = w * w * w / k_e;
}

/// The impedance stiffness of `ω` rad/s on every axis but the force axis, `ω_f` on it, and
/// damping ratio `ζ`: `K_p,i = ω_i²`, `K_d,i = 2 ζ ω_i` (scaled by `Λ_ii(q_0)` in the law).
pub fn impedance_gains(p: &mut BaselineParams, w: f64, w_f: f64, zeta: f64, force_axis: usize) {
    for i in 0..p.kp.len() {
        let wi = if i == force_axis { w_f } else { w };
        p.kp[i] = wi * wi;
        p.kd[i] = 2.0 * zeta * wi;
    }
}

/// The stated grid of `kind` on `robot`. The first point is always the current default
/// (`"current default"`, no edit).
pub fn grid(kind: BaselineKind, robot: Robot) -> Vec<Candidate> {
    let mut g = vec![Candidate::new("current default".into(), |_| {})];
    let (_, fa) = robot.axes();
    let k_e = robot.k_e();
    match (kind, robot) {
        (BaselineKind::Impedance, r) => {
            let (ws, wfs): (&[f64], &[f64]) = match r {
                Robot::Pantograph => (
                    &[100.0, 200.0, 274.0],
                    &[5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0, 274.0],
                ),
                Robot::Panda => (
                    &[20.0, 40.0, 89.0],
                    &[5.0, 8.0, 10.0, 13.0, 16.0, 20.0, 30.0, 89.0],
                ),
            };
            for &w in ws {
                for &w_f in wfs {
                    for zeta in [0.7, 1.0] {
                        g.push(Candidate::new(
                            format!("ω={w} ω_f={w_f} ζ={zeta}"),
                            move |p| impedance_gains(p, w, w_f, zeta, fa),
                        ));
                    }
                }
            }
        }
        (BaselineKind::Admittance, r) => {
            let (ms, ds, ks): (&[f64], &[f64], &[f64]) = match r {
                Robot::Pantograph => (
                    &[0.02, 0.05, 0.1, 0.2, 0.5],
                    &[1.0, 2.0, 5.0, 10.0, 20.0],
                    &[0.0, 1.0, 5.0, 10.0],
                ),
                Robot::Panda => (
                    &[0.2, 0.56, 1.0, 2.0],
                    &[2.0, 5.0, 10.0, 20.0],
                    &[0.0, 5.0, 20.0],
                ),
            };
            for &m in ms {
                for &d in ds {
                    for &k in ks {
                        g.push(Candidate::new(format!("M={m} D={d} K={k}"), move |p| {
                            p.adm_mass = m;
                            p.adm_damping = d;
                            p.adm_stiffness = k;
                        }));
                    }
                }
            }
        }
        (BaselineKind::Switching, r) => {
            let ws: &[f64] = match r {
                Robot::Pantograph => {
                    &[60.0, 100.0, 150.0, 200.0, 250.0, 300.0, 400.0, 500.0, 600.0]
                }
                Robot::Panda => &[20.0, 40.0, 80.0, 120.0, 160.0],
            };
            for &w in ws {
                for on in [0.1, 0.25, 0.5] {
                    g.push(Candidate::new(format!("ω_f={w} on={on}"), move |p| {
                        switching_gains(p, w, k_e);
                        p.on_fraction = on;
                        p.off_fraction = 0.4 * on;
                    }));
                }
            }
        }
        (BaselineKind::Parallel, r) => {
            let (kps, kis): (&[f64], &[f64]) = match r {
                Robot::Pantograph => (
                    &[0.0, 1.0, 5.0, 10.0, 20.0],
                    &[10_000.0, 20_000.0, 50_000.0, 100_000.0, 150_000.0],
                ),
                Robot::Panda => (
                    &[0.0, 1.0, 2.0, 5.0],
                    &[1_000.0, 2_000.0, 5_000.0, 10_000.0],
                ),
            };
            for &kp in kps {
                for &ki in kis {
                    g.push(Candidate::new(format!("k_fp={kp} k_fi={ki}"), move |p| {
                        p.kf_p = kp;
                        p.kf_i = ki;
                    }));
                }
            }
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(force: f64, free: f64) -> Score {
        Score {
            force,
            peak: 1.0,
            free,
            chatter: 100.0,
            diverged: false,
            faulted: false,
        }
    }

    #[test]
    fn select_takes_the_smallest_force_error_and_breaks_ties_on_free_motion() {
        let c = Criteria::with_umc_chatter(100.0);
        // 0.1005 is within 1 % of 0.1 and has the smaller free error: it wins.
        let scores = [s(0.2, 1e-5), s(0.1, 5e-4), s(0.1005, 1e-4), s(0.05, 2e-3)];
        assert_eq!(select(&scores, &c), Some(2));
        // The 0.05 point is inadmissible (free error 2 mm > 1 mm); so is a diverged one.
        let mut d = s(0.01, 1e-5);
        d.diverged = true;
        assert!(!d.admissible(&c));
        assert_eq!(select(&[d, s(0.3, 1e-5)], &c), Some(1));
        let mut noisy = s(0.01, 1e-5);
        noisy.chatter = 201.0;
        assert_eq!(select(&[noisy], &c), None);
    }

    #[test]
    fn worst_takes_the_largest_of_each_metric_and_any_flag() {
        let mut b = s(0.05, 1e-5);
        b.faulted = true;
        let w = Score::worst(&[s(0.1, 1e-5), b, s(0.02, 3e-4)]);
        assert_eq!((w.force, w.free), (0.1, 3e-4));
        assert!(w.faulted && !w.diverged);
        assert!(
            Score::worst(&[s(f64::NAN, 1e-5), s(0.1, 1e-5)])
                .force
                .is_nan()
        );
        assert!(Score::worst(&[]).diverged);
    }

    #[test]
    fn every_grid_starts_with_the_current_default() {
        for robot in [Robot::Pantograph, Robot::Panda] {
            for kind in BaselineKind::all() {
                let g = grid(kind, robot);
                assert!(g.len() > 4, "{kind:?} {robot:?}");
                assert_eq!(g[0].label, "current default");
            }
        }
    }
}
