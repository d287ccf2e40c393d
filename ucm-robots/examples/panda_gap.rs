//! Why the UMC's free-motion error on the Panda table task is larger than the DOB-PD
//! baselines' (`docs/results.md`, "The Panda free-motion gap"): the UMC with one parameter
//! changed at a time, and the switching baseline, with the free-motion error split by phase
//! of the task and what each change costs in force error, peak, torque chatter and torque.
//!
//! ```text
//! cargo run --release -p ucm-robots --example panda_gap
//! ```
//!
//! Phases of `panda_table` (free-motion ticks only, as `free_rms_position_error_m`): the
//! descent and first contact are before 0.5 s and 1 s; 3–3.5 s the lift off the table; 3.5–5 s
//! the circle in the air; 5–7 s the descent and the second contact.

use ucm_core::UmcParams;
use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario, run_arm_with};
use ucm_robots::baselines::{BaselineKind, arm_baseline};
use ucm_robots::record::RunRecord;

fn base(n: usize, m: usize) -> UmcParams {
    (ArmScenario::panda_table().params)(n, m)
}
fn c40(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.c = vec![40.0; m];
    p
}
fn c80(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.c = vec![80.0; m];
    p
}
fn k800(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.k = vec![800.0; m];
    p
}
fn rho02(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.rho = vec![0.02; m];
    p.d_en = vec![50.0; m];
    p
}
fn rho05(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.rho = vec![0.05; m];
    p.d_en = vec![20.0; m];
    p
}
fn rho02_c40(n: usize, m: usize) -> UmcParams {
    let mut p = rho02(n, m);
    p.c = vec![40.0; m];
    p
}
fn dob1200(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.dob_bandwidth = vec![1200.0; n];
    p
}
fn no_governor(n: usize, m: usize) -> UmcParams {
    let mut p = base(n, m);
    p.anti_windup.saturated_speed_limit = vec![f64::INFINITY; m];
    p
}

/// Free-motion RMS position error (m) over the free ticks with `t` in `[t0, t1)`.
fn window_rms(r: &RunRecord, t0: f64, t1: f64) -> f64 {
    let col = |n: &str| r.column(n).unwrap_or(&[]);
    let (contact, mx, my, mz) = (col("contact"), col("mode_x"), col("mode_y"), col("mode_z"));
    let mut ss = 0.0;
    let mut cnt = 0usize;
    for (k, &t) in r.time.iter().enumerate() {
        let free = contact[k] == 0.0 && mx[k] == 0.0 && my[k] == 0.0 && mz[k] == 0.0;
        if free && t >= t0 && t < t1 && t >= 0.5 {
            for a in ["x", "y", "z"] {
                let e = col(a)[k] - col(&format!("{a}_ref"))[k];
                ss += e * e;
            }
            cnt += 1;
        }
    }
    if cnt == 0 {
        f64::NAN
    } else {
        (ss / cnt as f64).sqrt()
    }
}

/// Ticks with some axis in force mode while not in contact (η saturated in free space).
fn saturated_free_ticks(r: &RunRecord) -> usize {
    let col = |n: &str| r.column(n).unwrap_or(&[]);
    let (contact, mx, my, mz) = (col("contact"), col("mode_x"), col("mode_y"), col("mode_z"));
    (0..r.time.len())
        .filter(|&k| contact[k] == 0.0 && (mx[k] != 0.0 || my[k] != 0.0 || mz[k] != 0.0))
        .count()
}

/// The lift off the table (3 s ≤ t < 3.6 s): the time the z axis leaves force mode and the
/// time contact is lost, each with `e_z = z − z_ref` (m), and the largest free-motion `|e|`
/// (m) in 3–3.5 s.
fn lift(r: &RunRecord) -> (f64, f64, f64, f64, f64) {
    let col = |n: &str| r.column(n).unwrap_or(&[]);
    let (contact, mz, z, zr) = (col("contact"), col("mode_z"), col("z"), col("z_ref"));
    let ks: Vec<usize> = (0..r.time.len())
        .filter(|&k| (3.0..3.6).contains(&r.time[k]))
        .collect();
    let first = |f: &dyn Fn(usize) -> bool| ks.iter().copied().find(|&k| f(k));
    let off = first(&|k| mz[k] == 0.0);
    let lost = first(&|k| contact[k] == 0.0);
    let at = |k: Option<usize>| k.map_or((f64::NAN, f64::NAN), |k| (r.time[k], z[k] - zr[k]));
    let (t_off, e_off) = at(off);
    let (t_lost, e_lost) = at(lost);
    let mut emax: f64 = 0.0;
    for &k in ks
        .iter()
        .filter(|&&k| r.time[k] < 3.5 && contact[k] == 0.0 && mz[k] == 0.0)
    {
        let e: f64 = ["x", "y", "z"]
            .iter()
            .map(|a| (col(a)[k] - col(&format!("{a}_ref"))[k]).powi(2))
            .sum();
        emax = emax.max(e.sqrt());
    }
    (t_off, e_off, t_lost, e_lost, emax)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    type Variant = (&'static str, fn(usize, usize) -> UmcParams, ArmOptions);
    let d = ArmOptions::default;
    let clean = ArmOptions {
        encoder_counts: 16_777_216.0,
        velocity_bandwidth: 4000.0,
        ..d()
    };
    let variants: [Variant; 11] = [
        ("umc (default: C 20, K 400, ρ 0.01, DOB 600)", base, d()),
        ("umc C = 40", c40, d()),
        ("umc C = 80", c80, d()),
        ("umc K = 800", k800, d()),
        ("umc ρ = 0.02 (D_en 50)", rho02, d()),
        ("umc ρ = 0.05 (D_en 20)", rho05, d()),
        ("umc ρ = 0.02, C = 40", rho02_c40, d()),
        ("umc DOB 1200 rad/s", dob1200, d()),
        ("umc no speed governor", no_governor, d()),
        ("umc 24-bit encoder, 4000 rad/s velocity", base, clean),
        ("umc C = 40, no F/T noise", c40, {
            let mut o = d();
            o.sensor.noise_sigma = 0.0;
            o
        }),
    ];
    println!(
        "| run | free (m) | 0.5–3 s | 3–3.5 s | 3.5–5 s | 5–7 s | η saturated off contact (ticks) \
         | force | peak | chatter (N·m/s) | max torque (N·m) | diverged | lift: force mode off at t (s), e_z (m) \
         | contact lost at t (s), e_z (m) | max free \\|e\\| 3–3.5 s (m) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---:|");
    let print = |name: &str, r: &RunRecord| {
        let m = |k: &str| r.metrics.get(k).copied().unwrap_or(f64::NAN);
        let (t_off, e_off, t_lost, e_lost, emax) = lift(r);
        println!(
            "| {name} | {:.3e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} | {:.4} | {:.3} | {:.0} | {:.1} | {} \
             | {t_off:.3}, {e_off:.2e} | {t_lost:.3}, {e_lost:.2e} | {emax:.2e} |",
            m("free_rms_position_error_m"),
            window_rms(r, 0.5, 3.0),
            window_rms(r, 3.0, 3.5),
            window_rms(r, 3.5, 5.0),
            window_rms(r, 5.0, 7.0),
            saturated_free_ticks(r),
            m("force_rms_error_rel"),
            m("peak_force_ratio"),
            m("chatter_tv_per_s"),
            m("max_abs_torque_nm"),
            if r.flags.get("diverged") == Some(&false) {
                "no"
            } else {
                "yes"
            },
        );
    };
    for (name, params, opts) in variants {
        let s = ArmScenario {
            params,
            ..ArmScenario::panda_table()
        };
        print(name, &run_arm_scenario(&s, &opts)?);
    }
    let panda = ArmScenario::panda_table();
    for kind in [BaselineKind::Switching, BaselineKind::Parallel] {
        let mut ctrl = arm_baseline(kind, &panda)?;
        print(kind.name(), &run_arm_with(&panda, &d(), ctrl.as_mut())?);
    }
    Ok(())
}
