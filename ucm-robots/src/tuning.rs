//! Tuning rules: how to adapt the gains to the nominal environment stiffness `K_en`
//! ([`apply_stiffness_rule`], [`ScenarioOptions::nominal_stiffness`]).
//!
//! # The stiffness rule
//!
//! The paper says only that "ρ should have a small value for hard contacts" (§II-C), and its
//! Table 1 lists a nominal stiffness `K_en = 5000 N/m` that the algorithm never uses. This
//! module gives `K_en` a use.
//!
//! **Derivation.** On an axis in force mode the attraction force is
//! $\sigma = \rho\,(F_e - F_{ref})$ and the controller, with loop gain $\alpha = \rho D_{en}$
//! (15), commands $\alpha \ddot x = \hat\sigma^{dis} - K \sigma$ (22)-(24). Leaving the
//! σ-observer aside, this is
//!
//! $$D_{en}\,\ddot x = -K\,(F_e - F_{ref}):$$
//!
//! `ρ` cancels. With the contact $F_e \approx K_e d$ (8), the penetration `d` obeys
//! $\ddot d + (K K_e / D_{en})\, d = K F_{ref} / D_{en}$: an oscillator of natural frequency
//!
//! $$\omega_f = \sqrt{K K_e / D_{en}},$$
//!
//! damped only by the contact damping `D_e` and by whatever the σ-observer, the velocity
//! estimate and the F/T sensor's anti-alias filter achieve within their bandwidths. The tuned
//! set (`K = 500`, `D_en = 17`) has $\omega_f$ = 383 rad/s at 5000 N/m, just below those
//! bandwidths (`g_σ` = 500 rad/s, velocity estimate, 500 Hz sensor filter). At 50 kN/m it
//! is 1 213 rad/s, beyond all of them, and the force loop rings: measured on Exp-1, force
//! error 1.05 and peak 2.7 × the reference.
//!
//! The rule keeps $\omega_f$ where the tuned set has it, for harder contacts:
//!
//! $$K = K_0\,\frac{K_{0,e}}{K_{en}} \quad (K_{en} > K_{0,e}),$$
//!
//! `K_0` the tuned gain, `K_{0,e}` = [`TUNED_STIFFNESS`]. The same $\omega_f$ can be had
//! from `D_en ∝ K_en` (with `ρ ∝ 1/K_en` to keep `ρ D_en = 1`) or from `ρ` alone with
//! `D_en` fixed (then `α = ρ D_en < 1` lowers the observer's effective bandwidth `g_σ α`;
//! this is the paper's "small ρ"). Measured, both are worse on the impact: in position mode,
//! before the axis saturates, the robot yields to a contact force at the speed
//! `ė + C e = −ρ F_e`, so a small `ρ` makes the approach stiffer and raises the impact peak
//! (Exp-1 at 50 kN/m: `ρ ×0.1, D_en ×10` gives force error 0.010 but peak 2.77; `K ×0.1`
//! gives 0.026 and peak 1.60). Scaling `K` leaves `ρ`, and so the approach compliance,
//! unchanged. Its cost is a slower convergence of `σ` in free motion (free-motion RMS error
//! 3.0e-5 → 6.7e-5 m at 50 kN/m).
//!
//! Soft contacts (`K_en ≤ K_{0,e}`) are left alone: at 500 N/m the tuned gains already meet
//! the bounds (force error 0.010), and applying the rule the other way there (`K` × 10 =
//! 5000) measured worse: force error 0.034 and chatter 4 115 against 593 N·m/s.
//!
//! **Other experiments** at 50 kN/m: Exp-2 (the disk) goes from force error 0.47 and peak
//! 2.95 to 0.019 and 1.47; Exp-3 (the wedge, within the bounds either way) from 0.071 to
//! 0.088.
//!
//! **Limits (measured, `docs/robustness.md`).** The rule holds the bounds (peak ≤ 2, force
//! error ≤ 0.10) up to about 60 kN/m; at 70 kN/m the force error is 0.13 and at 100 kN/m the
//! force rings again (error 1.20, peak 5.1). With a measurement delay on top of 50 kN/m it
//! does not hold: 1 tick gives force error 1.77 and peak 12.4, 2 ticks diverge (the default
//! gains fail there too). A stiff contact with a delayed force signal is outside what the
//! UMC with these observers holds here; why the smaller `K` tolerates the delay worse was
//! not analysed.
//!
//! [`ScenarioOptions::nominal_stiffness`]: crate::scenario::ScenarioOptions::nominal_stiffness

use ucm_core::UmcParams;

/// The environment stiffness the scenario gains ([`crate::scenario::tuned_params`]) and the
/// paper's Table 1 were tuned at (Table 1's `K_en`), N/m.
pub const TUNED_STIFFNESS: f64 = 5000.0;

/// The factor `K_{0,e} / K_en` the rule multiplies `K` by: below 1 for harder contacts than
/// [`TUNED_STIFFNESS`], 1 for softer ones and for a non-finite or non-positive `K_en`.
pub fn stiffness_factor(nominal_stiffness: f64) -> f64 {
    if nominal_stiffness.is_finite() && nominal_stiffness > TUNED_STIFFNESS {
        TUNED_STIFFNESS / nominal_stiffness
    } else {
        1.0
    }
}

/// Applies the stiffness rule of the module docs to `params` (tuned at
/// [`TUNED_STIFFNESS`]) for an environment of nominal stiffness `nominal_stiffness` N/m:
/// `K_i ← K_i · stiffness_factor(K_en)` on every task axis, which keeps
/// $\omega_f = \sqrt{K K_{en} / D_{en}}$ constant. `ρ` and `D_en` are unchanged. The
/// contact-stiffness scheduling's `K_en` (`stiffness.nominal`) is raised to `K_en`, so that it
/// acts only on contacts stiffer than the one the gains are now tuned for.
pub fn apply_stiffness_rule(params: &mut UmcParams, nominal_stiffness: f64) {
    let f = stiffness_factor(nominal_stiffness);
    for k in &mut params.k {
        *k *= f;
    }
    // The gains are now tuned for `K_en`: the contact-stiffness scheduling acts only above it
    // (without this it divided the already reduced gain again: 50 kN/m told 0.116).
    if f < 1.0 {
        for n in &mut params.stiffness.nominal {
            *n = n.max(nominal_stiffness);
        }
    }
}

/// The alternative of the module docs, for comparison: the same $\omega_f$ from
/// `D_en ← D_en / f` and `ρ ← ρ f` (`ρ D_en` unchanged), `f` = [`stiffness_factor`].
pub fn apply_damping_rule(params: &mut UmcParams, nominal_stiffness: f64) {
    let f = stiffness_factor(nominal_stiffness);
    for r in &mut params.rho {
        *r *= f;
    }
    for d in &mut params.d_en {
        *d /= f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_scales_k_for_hard_contacts_only() {
        let mut p = crate::scenario::tuned_params();
        apply_stiffness_rule(&mut p, 50_000.0);
        assert!(p.k.iter().all(|&k| (k - 50.0).abs() < 1e-9));
        assert_eq!(p.stiffness.nominal, vec![50_000.0; 2]);
        assert_eq!(p.rho, crate::scenario::tuned_params().rho);
        for k_en in [500.0, 5000.0, f64::NAN, -1.0, f64::INFINITY] {
            let mut q = crate::scenario::tuned_params();
            apply_stiffness_rule(&mut q, k_en);
            assert_eq!(q, crate::scenario::tuned_params(), "K_en = {k_en}");
        }
        let mut d = crate::scenario::tuned_params();
        apply_damping_rule(&mut d, 50_000.0);
        let t = crate::scenario::tuned_params();
        for i in 0..2 {
            assert!((d.rho[i] * d.d_en[i] - t.rho[i] * t.d_en[i]).abs() < 1e-9);
        }
    }
}
