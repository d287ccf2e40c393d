//! Run options checked once, before anything is allocated (issue 13, item 7): a duration that
//! is not finite or not positive, a period so small or a substep count so large that the run
//! would never end, or a tick count whose record would not fit in memory is a typed error
//! naming the field, never an abort, a hang or a silently empty run.

use crate::arm::{ArmOptions, ArmScenario};
use crate::scenario::{ScenarioOptions, SimError};

/// Longest simulated duration accepted, s (one hour).
pub const MAX_DURATION: f64 = 3600.0;
/// Shortest control period accepted, s (1 µs; 1 MHz).
pub const MIN_DT: f64 = 1e-6;
/// Longest control period accepted, s (0.1 s; 10 Hz).
pub const MAX_DT: f64 = 0.1;
/// Most plant substeps per control period accepted.
pub const MAX_SUBSTEPS: usize = 1000;
/// Most control ticks in one run (10⁷: 2000 s at 5 kHz).
pub const MAX_TICKS: f64 = 1e7;
/// Most plant integration steps in one run (ticks × substeps).
pub const MAX_PLANT_STEPS: f64 = 1e9;

/// Checks `duration` (s), `dt` (s) and `substeps` against the bounds of this module; the
/// `(field, value)` of the first violation.
pub fn check_timing(duration: f64, dt: f64, substeps: usize) -> Result<(), (&'static str, f64)> {
    if !(duration.is_finite() && duration > 0.0 && duration <= MAX_DURATION) {
        return Err(("duration", duration));
    }
    if !(dt.is_finite() && (MIN_DT..=MAX_DT).contains(&dt)) {
        return Err(("dt", dt));
    }
    if substeps == 0 || substeps > MAX_SUBSTEPS {
        return Err(("substeps", substeps as f64));
    }
    let ticks = (duration / dt).round();
    if !(1.0..=MAX_TICKS).contains(&ticks) {
        return Err(("duration / dt (ticks)", ticks));
    }
    if ticks * substeps as f64 > MAX_PLANT_STEPS {
        return Err(("substeps", substeps as f64));
    }
    Ok(())
}

impl ScenarioOptions {
    /// Checks the options for a scenario whose default duration is `scenario_duration` s:
    /// `duration` (if given, else the scenario's), `dt`, `substeps` against [`check_timing`],
    /// then the rest as [`crate::scenario::run_with`] does.
    pub fn validate(&self, scenario_duration: f64) -> Result<(), SimError> {
        let duration = self.duration.unwrap_or(scenario_duration);
        check_timing(duration, self.dt, self.substeps)
            .map_err(|(field, value)| SimError::Option { field, value })
    }
}

/// Errors of [`ArmOptions::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
#[error("arm option `{field}` out of range: {value}")]
pub struct ArmOptionError {
    /// The field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
}

impl ArmOptions {
    /// Checks the options for `scenario` (its duration and period too).
    pub fn validate(&self, scenario: &ArmScenario) -> Result<(), ArmOptionError> {
        let bad = |field, value| Err(ArmOptionError { field, value });
        check_timing(scenario.duration, scenario.dt, self.substeps)
            .or_else(|(field, value)| bad(field, value))?;
        if self.decimate == 0 {
            return bad("decimate", 0.0);
        }
        if !(self.encoder_counts.is_finite() && self.encoder_counts >= 4.0) {
            return bad("encoder_counts", self.encoder_counts);
        }
        if !(self.velocity_bandwidth.is_finite() && self.velocity_bandwidth > 0.0) {
            return bad("velocity_bandwidth", self.velocity_bandwidth);
        }
        if !(self.sensor.noise_sigma.is_finite() && self.sensor.noise_sigma >= 0.0) {
            return bad("sensor.noise_sigma", self.sensor.noise_sigma);
        }
        if self.sensor.bandwidth.is_nan() || self.sensor.bandwidth <= 0.0 {
            return bad("sensor.bandwidth", self.sensor.bandwidth);
        }
        if !(self.inertia_scale.is_finite() && self.inertia_scale > 0.0) {
            return bad("inertia_scale", self.inertia_scale);
        }
        if scenario.q0.iter().any(|v| !v.is_finite()) {
            let v = scenario.q0.iter().copied().find(|v| !v.is_finite());
            return bad("q0", v.unwrap_or(f64::NAN));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_13_options_are_refused() {
        let s = 4.0;
        let with = |f: fn(&mut ScenarioOptions)| {
            let mut o = ScenarioOptions::default();
            f(&mut o);
            o.validate(s)
        };
        let field = |r: Result<(), SimError>| match r {
            Err(SimError::Option { field, .. }) => field,
            other => panic!("expected an option error, got {other:?}"),
        };
        assert!(with(|_| {}).is_ok());
        assert_eq!(field(with(|o| o.duration = Some(1e12))), "duration");
        assert_eq!(field(with(|o| o.duration = Some(f64::NAN))), "duration");
        assert_eq!(field(with(|o| o.duration = Some(-1.0))), "duration");
        assert_eq!(field(with(|o| o.dt = 1e-300)), "dt");
        assert_eq!(field(with(|o| o.substeps = 1_000_000_000_000)), "substeps");
        assert_eq!(field(with(|o| o.substeps = 0)), "substeps");
        // 1 h at 1 µs is 3.6e9 ticks.
        assert_eq!(
            field(with(|o| {
                o.duration = Some(3600.0);
                o.dt = 1e-6
            })),
            "duration / dt (ticks)"
        );
    }

    #[test]
    fn arm_options_are_checked() {
        let s = ArmScenario::ur5_wall();
        assert_eq!(ArmOptions::default().validate(&s), Ok(()));
        let o = ArmOptions {
            substeps: 0,
            ..ArmOptions::default()
        };
        assert_eq!(o.validate(&s).unwrap_err().field, "substeps");
        let o = ArmOptions {
            velocity_bandwidth: f64::NAN,
            ..ArmOptions::default()
        };
        assert_eq!(o.validate(&s).unwrap_err().field, "velocity_bandwidth");
        let mut bad = ArmScenario::ur5_wall();
        bad.duration = f64::INFINITY;
        assert_eq!(
            ArmOptions::default().validate(&bad).unwrap_err().field,
            "duration"
        );
    }
}
