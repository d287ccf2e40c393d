//! The safety layer around the controller: period watchdog, contact-force and speed caps, and
//! a latched fault state with a defined safe output and an explicit resume.
//!
//! The controller itself already guarantees a finite torque within `±torque_limit` and the
//! `torque_rate_limit` on every tick, good or bad ([`crate::Umc::step`]). The [`Supervisor`]
//! adds the checks a motor driver wants before it trusts a controller, and turns any of them,
//! and any tick error, into a *latched* fault: from then on, until [`SupervisorState::resume`], the
//! output is the safe torque
//!
//! $$T_{safe} = \operatorname{clamp}\big(g(q) - A_n\, b\, \dot q\big)$$
//!
//! — gravity compensation from the [`crate::TorqueModel`] when there is one (otherwise the last
//! disturbance estimate $\hat T^{dis}$ is held), plus damping `b` = `UmcParams::safe_damping`,
//! clamped to the torque limit and rate-limited. Not zero torque: an arm under gravity would
//! fall.

use alloc::vec;
use alloc::vec::Vec;

use crate::controller::{TickInput, TickOutput, Umc, UmcState};
use crate::error::{ParamError, TickError};
use crate::plugin::{Kinematics, NominalInertia, TorqueModel};

/// Limits checked by the [`Supervisor`]. All default to "off" except the period watchdog.
#[derive(Clone, Debug, PartialEq)]
pub struct SafetyLimits {
    /// Cap on the force references, N (N·m on torque axes): `F⁺_ref` and `−F⁻_ref` are clamped
    /// to it before they reach the controller. Default `+∞`.
    pub force_reference_cap: f64,
    /// Contact force magnitude on any task axis that latches a fault, N. Default `+∞`.
    pub contact_force_fault: f64,
    /// How long the contact force must stay above `contact_force_fault` on an axis, without a
    /// tick below it, before the fault latches, s. Default 0 (the first tick above latches).
    /// An impact on a stiff surface peaks at about `v √(K_e Λ)` for about half a period of the
    /// contact's resonance `√(K_e / Λ)` (1.2 ms at 1 MN/m on the pantograph), whatever the
    /// controller does; a controller that pushes too hard stays above the cap. A few
    /// milliseconds tell the two apart (`docs/robustness.md`, "Stiff contact without being
    /// told").
    pub contact_force_fault_time: f64,
    /// Task speed `|ẋ_i|` on an axis in position mode that latches a fault, m/s (rad/s).
    /// Default `+∞`.
    pub free_speed_fault: f64,
    /// Shortest accepted tick period, as a multiple of `UmcParams::dt`. Default 0.2. A period of
    /// zero (a repeated timestamp) or below this latches a fault.
    pub min_period_ratio: f64,
    /// Longest accepted tick period (a stale loop), as a multiple of `UmcParams::dt`.
    /// Default 5.
    pub max_period_ratio: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            force_reference_cap: f64::INFINITY,
            contact_force_fault: f64::INFINITY,
            contact_force_fault_time: 0.0,
            free_speed_fault: f64::INFINITY,
            min_period_ratio: 0.2,
            max_period_ratio: 5.0,
        }
    }
}

/// Why the supervisor latched a fault. `Copy`, heap-free.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Fault {
    /// The controller rejected a tick.
    #[error("tick rejected: {0}")]
    Tick(TickError),
    /// The tick period was outside the accepted window (or not finite).
    #[error("tick period {dt} s outside the accepted window")]
    Period {
        /// The period given, s.
        dt: f64,
    },
    /// The contact force on an axis exceeded `contact_force_fault`.
    #[error("contact force {force} on task axis {axis} above the fault limit")]
    ContactForce {
        /// Task axis.
        axis: usize,
        /// The force, N.
        force: f64,
    },
    /// The speed on an axis in position mode exceeded `free_speed_fault`.
    #[error("speed {speed} on task axis {axis} above the free-motion limit")]
    Speed {
        /// Task axis.
        axis: usize,
        /// The speed, m/s.
        speed: f64,
    },
}

/// A [`Umc`] behind a safety layer: the model half (limits and controller), immutable while
/// the robot runs, like the controller itself. The latched fault and the buffers live in a
/// [`SupervisorState`] from [`Supervisor::new_state`], which owns the controller's
/// [`UmcState`]. See the module docs.
pub struct Supervisor<K, I, M = ()> {
    umc: Umc<K, I, M>,
    limits: SafetyLimits,
}

/// The mutable half of a [`Supervisor`]: the controller's state, the latched fault, the capped
/// force references and the last torque output.
pub struct SupervisorState<K: Kinematics, I: NominalInertia, M: TorqueModel> {
    umc: UmcState<K, I, M>,
    fault: Option<Fault>,
    f_pos: Vec<f64>,
    f_neg: Vec<f64>,
    /// Per task axis, how long the contact force has been above `contact_force_fault`, s.
    over_time: Vec<f64>,
    /// The torque output last tick (the rate limit is measured from it).
    last: Vec<f64>,
}

impl<K: Kinematics, I: NominalInertia, M: TorqueModel> SupervisorState<K, I, M> {
    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Clears a latched fault and resets the controller's observers, so that the next tick
    /// starts as the first one did (the torque-rate limit still applies from the last output).
    /// Returns the fault that was cleared.
    pub fn resume(&mut self) -> Option<Fault> {
        self.umc.reset();
        self.over_time.fill(0.0);
        self.fault.take()
    }

    /// Tells the state which torque was applied before the next tick (N·m, N): the
    /// supervisor's last output and the controller's [`UmcState::set_previous_torque`], the
    /// reference of the torque-rate limit. For an arm that starts at rest held by its gravity
    /// torque, that torque. Ignored if `torque` has the wrong length or a non-finite entry.
    pub fn set_previous_torque(&mut self, torque: &[f64]) {
        if torque.len() == self.last.len() && torque.iter().all(|t| t.is_finite()) {
            self.last.copy_from_slice(torque);
            self.umc.set_previous_torque(torque);
        }
    }

    /// The controller's state.
    pub fn controller_state(&self) -> &UmcState<K, I, M> {
        &self.umc
    }

    fn remember(&mut self, out: &TickOutput) {
        if out.torque.len() == self.last.len() {
            self.last.copy_from_slice(&out.torque);
        }
    }
}

impl<K: Kinematics, I: NominalInertia, M: TorqueModel> Supervisor<K, I, M> {
    /// Wraps a controller. Rejects NaN limits, non-positive caps and an empty period window.
    pub fn new(umc: Umc<K, I, M>, limits: SafetyLimits) -> Result<Self, ParamError> {
        let checks: [(&'static str, f64); 5] = [
            ("force_reference_cap", limits.force_reference_cap),
            ("contact_force_fault", limits.contact_force_fault),
            ("free_speed_fault", limits.free_speed_fault),
            ("min_period_ratio", limits.min_period_ratio),
            ("max_period_ratio", limits.max_period_ratio),
        ];
        for (field, value) in checks {
            if value.is_nan() || value <= 0.0 {
                return Err(ParamError::NotPositive {
                    field,
                    index: 0,
                    value,
                });
            }
        }
        let t = limits.contact_force_fault_time;
        if !t.is_finite() {
            return Err(ParamError::NotFinite {
                field: "contact_force_fault_time",
                index: 0,
                value: t,
            });
        }
        if t < 0.0 {
            return Err(ParamError::Negative {
                field: "contact_force_fault_time",
                index: 0,
                value: t,
            });
        }
        if limits.min_period_ratio >= limits.max_period_ratio
            || limits.min_period_ratio.is_infinite()
        {
            return Err(ParamError::NotPositive {
                field: "max_period_ratio - min_period_ratio",
                index: 0,
                value: limits.max_period_ratio - limits.min_period_ratio,
            });
        }
        Ok(Self { umc, limits })
    }

    /// Allocates a state (the controller's [`UmcState`] and the supervisor's buffers), no
    /// fault latched.
    #[must_use]
    pub fn new_state(&self) -> SupervisorState<K, I, M> {
        let m = self.umc.dims().task;
        let n = self.umc.dims().dof;
        SupervisorState {
            umc: self.umc.new_state(),
            fault: None,
            f_pos: vec![0.0; m],
            f_neg: vec![0.0; m],
            over_time: vec![0.0; m],
            last: vec![0.0; n],
        }
    }

    /// The controller.
    pub fn controller(&self) -> &Umc<K, I, M> {
        &self.umc
    }

    /// The controller, mutably (e.g. to change a tool offset between ticks).
    pub fn controller_mut(&mut self) -> &mut Umc<K, I, M> {
        &mut self.umc
    }

    /// The limits.
    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// One period. While a fault is latched, writes the safe torque and returns it.
    pub fn step(
        &self,
        state: &mut SupervisorState<K, I, M>,
        input: &TickInput<'_>,
        out: &mut TickOutput,
    ) -> Result<(), Fault> {
        if let Some(f) = state.fault {
            self.umc.safe_torque(&mut state.umc, input.q, input.qd, out);
            state.remember(out);
            return Err(f);
        }
        let nominal = self.umc.params().dt;
        let dt = input.dt;
        if !(dt.is_finite()
            && dt >= self.limits.min_period_ratio * nominal
            && dt <= self.limits.max_period_ratio * nominal)
        {
            return self.latch(state, Fault::Period { dt }, input, out);
        }
        let cap = self.limits.force_reference_cap;
        let m = state.f_pos.len();
        if input.f_pos.len() != m || input.f_neg.len() != m {
            let (field, got) = if input.f_pos.len() != m {
                (crate::InputField::ForcePositive, input.f_pos.len())
            } else {
                (crate::InputField::ForceNegative, input.f_neg.len())
            };
            let e = TickError::WrongLength {
                field,
                expected: m,
                got,
            };
            return self.latch(state, Fault::Tick(e), input, out);
        }
        for i in 0..m {
            // NaN passes through min/max unchanged only if both are NaN; keep it so the
            // controller reports it.
            state.f_pos[i] = if input.f_pos[i].is_nan() {
                f64::NAN
            } else {
                input.f_pos[i].min(cap)
            };
            state.f_neg[i] = if input.f_neg[i].is_nan() {
                f64::NAN
            } else {
                input.f_neg[i].max(-cap)
            };
        }
        let capped = TickInput {
            f_pos: &state.f_pos,
            f_neg: &state.f_neg,
            ..*input
        };
        if let Err(e) = self.umc.step(&mut state.umc, &capped, out) {
            // The controller already wrote its safe torque.
            state.fault = Some(Fault::Tick(e));
            state.remember(out);
            return Err(Fault::Tick(e));
        }
        // The first fault in axis order, as zipped slices (no bounds checks); the latch after
        // the loop, which needs the whole state.
        let mut fault = None;
        let axes = out.force.iter().zip(&out.xd).zip(&out.mode);
        for (i, (((&f, &v), mode), over)) in axes.zip(&mut state.over_time).enumerate().take(m) {
            if f.abs() > self.limits.contact_force_fault {
                *over += dt;
                if *over >= self.limits.contact_force_fault_time {
                    fault = Some(Fault::ContactForce { axis: i, force: f });
                    break;
                }
            } else {
                *over = 0.0;
            }
            if !mode.is_force() && v.abs() > self.limits.free_speed_fault {
                fault = Some(Fault::Speed { axis: i, speed: v });
                break;
            }
        }
        if let Some(f) = fault {
            return self.latch(state, f, input, out);
        }
        state.remember(out);
        Ok(())
    }

    fn latch(
        &self,
        state: &mut SupervisorState<K, I, M>,
        f: Fault,
        input: &TickInput<'_>,
        out: &mut TickOutput,
    ) -> Result<(), Fault> {
        state.fault = Some(f);
        // Rate-limit the safe torque from what was applied last tick, not from what the
        // controller computed this tick.
        state.umc.set_previous_torque(&state.last);
        self.umc.safe_torque(&mut state.umc, input.q, input.qd, out);
        state.remember(out);
        Err(f)
    }
}
