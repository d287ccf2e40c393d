//! # ucm-core: the universal motion controller
//!
//! One control structure that tracks a trajectory in free motion and regulates the contact
//! force once the robot touches something, switching by itself through a saturation, with no
//! contact detection (Uzunović et al., "Toward a Smart Actuating System for Service Robots",
//! §II; equation numbers below are the paper's).
//!
//! ## The algorithm, per tick
//!
//! Plant (1)-(2): $A(q)\ddot q + b + g + T_e = T$, written $A_n \ddot q = T - T^{dis}$.
//!
//! 1. **Disturbance observer (3)** with $L_d = A_n g_d$ ($g_d$ in rad/s):
//!    $\hat T^{dis}$ is $T^{dis} = T - A_n\ddot q$ through a first-order low-pass of
//!    bandwidth $g_d$.
//! 2. **Attraction force, task space (26)-(28)**: $e = x - x^{ref}$,
//!    $s_i = \dot e_i + c_i e_i$,
//!    $\eta_i = \operatorname{clamp}(s_i, -\rho F^+_{ref,i}, -\rho F^-_{ref,i})$,
//!    $\sigma^x = \eta + \rho F_e$; and **(29)** $\sigma^q = J^T \sigma^x$. Configuration
//!    space (7)-(10) is the special case [`JointSpace`] ($x = q$, $J = I$).
//! 3. **Loop gain (15)**: $\alpha_i = 1$ while $\eta_i$ is inside its limits, $\rho D_{en}$ when
//!    saturated.
//! 4. **σ-observer (21)**: $\hat\sigma^{dis}$ is $\ddot q^{des} - \alpha^{-1}\dot\sigma$ through a
//!    first-order low-pass of bandwidth $g_\sigma \alpha$ (the paper's (21) reads
//!    $\dot q^{des}$; by dimensions and (20) it is $\ddot q^{des}$).
//! 5. **Control (22)-(25)**: $\ddot q^{des} = \hat\sigma^{dis} - \alpha^{-1}\Psi(\sigma)$ with
//!    $\Psi = K\sigma$, $K|\sigma|^\beta\operatorname{sign}\sigma$ or $K\operatorname{sign}\sigma$
//!    ([`ConvergenceLaw`]), then **(4)** $T = A_n \ddot q^{des} + \hat T^{dis}$.
//!
//! ## Sign convention
//!
//! `F_e` (and `T_e`) is the force the robot exerts on the environment, positive when the robot
//! presses in the positive axis direction, as in (1) and (8). `F⁺_ref > 0` is regulated when
//! pressing in the positive direction, `F⁻_ref < 0` in the negative one.
//!
//! ## α in task space
//!
//! With $\sigma^q = J^T\sigma^x$, the loop gain from $\ddot q$ to $\dot\sigma^q$ is
//! $J^T \alpha^x J$, not a diagonal; the paper leaves the configuration-space $\alpha$ of a
//! task-space controller undefined. [`TaskAlpha::Consistent`] (default) runs the σ-observer and
//! the law per task axis with the diagonal $\alpha^x$ and maps the desired task acceleration
//! to the joints with $J^\# = A_n^{-1}J^T(JA_n^{-1}J^T + \lambda^2 I)^{-1}$: the loop gain is then
//! $\alpha^x$ exactly. $\sigma^q = J^T\sigma^x$ is still computed and reported.
//! [`TaskAlpha::PaperLiteral`] runs (21)-(22) on $\sigma^q$ with
//! $\alpha^q = J^T \alpha^x J$ (square robots only). The tests compare the two.
//!
//! For redundant robots ($n > m$) the null space of $J$ carries a posture task ([`NullSpace`]).
//!
//! ## Discrete time
//!
//! Both observers are implemented as the first-order low-pass filters they are equivalent to,
//! $\hat d_k = a\,\hat d_{k-1} + (1-a)\,d_k$, where $d_k$ is the disturbance measured over the
//! last period (`T_{k−1} − A_n (q̇_k − q̇_{k−1})/Δt` for the DOB,
//! `u_{k−1} − (σ_k − σ_{k−1})/(αΔt)` for the σ-observer). With
//! [`Discretization::Exact`] (default) $a = e^{-g\Delta t}$, the exact pole: stable for every
//! $g\Delta t > 0$; validation still requires $g\Delta t \le \pi$. With
//! [`Discretization::ForwardEuler`], (3) and (21) as written, $a = 1 - g\Delta t$: stable only
//! for $g\Delta t < 2$ (validated). The law (24) discretised is
//! $\sigma_{k+1} = (1 - K\Delta t)\sigma_k$: $K\Delta t < 2$ is validated (Table 1:
//! $8000 \cdot 200\,\mu s = 1.6$).
//!
//! Known parts of $\dot\sigma^{dis}$ (16) on position axes, $\ddot x^{ref} - C\dot e$, are fed
//! forward, so the observer estimates only the unknown rest.
//!
//! ## Anti-windup
//!
//! When $\eta_i$ saturates without a contact force that reacts to the motion (a large initial
//! error, a reference jump, loss of contact), $\sigma_i = -\rho F^+$ is constant whatever the
//! robot does, the σ-observer reads the whole commanded acceleration as disturbance, and
//! $\ddot q^{des}$ grows without bound: the literal algorithm diverges. Two measures
//! ([`AntiWindup`]):
//!
//! * the observers are fed the acceleration the *saturated* torque produces,
//!   $A_n^{-1}(T_{sat} - \hat T^{dis})$;
//! * on a saturated axis the task acceleration in the pushing direction is cut to
//!   $g_v(v_{max} - d\,\dot x_i)$, so the axis cannot exceed `saturated_speed_limit` while it
//!   pushes. In contact the axis barely moves and the cut is inactive; in free space it turns
//!   the runaway into a bounded-speed approach.
//!
//! ## Soft start
//!
//! On the first tick (and after [`UmcState::reset`]) the internal reference is
//! $x^{ref} + \delta$ with $\delta = e(0)$, and $\delta$ returns to zero as a critically damped
//! second-order system from rest, no faster than `soft_start_speed`
//! ([`UmcParams::soft_start_speed`]): a robot that starts away from its reference approaches
//! it in position mode, at bounded speed, instead of with $\eta$ saturated.
//!
//! ## Velocity from encoders
//!
//! If `q̇` is an encoder-derived estimate (e.g. [`VelocityEstimator`]), say so with
//! [`VelocitySource::FilteredDifference`]: the DOB and the reaction force observer then compare
//! the measured acceleration with the torque passed through the same filter. Comparing a lagged
//! acceleration with an unfiltered torque reads the lag as a disturbance; in the pantograph
//! simulation that turned the paper's gains into a limit cycle and made the RFOB useless.
//!
//! ## Real time
//!
//! The controller is split as Pinocchio splits `Model` and `Data`: a [`Umc`] (parameters,
//! dimensions, the plug-in providers) is immutable during a tick, and everything a tick writes
//! is in a [`UmcState`] from [`Umc::new_state`] (with the providers' scratch, see
//! [`Kinematics::Scratch`]) and a [`TickOutput`] from [`Umc::new_output`]. Those two calls
//! allocate every buffer; [`Umc::step`]`(&self, &mut UmcState, &TickInput, &mut TickOutput)`
//! allocates nothing, takes no lock, makes no system call and never panics on any input (tests
//! prove the allocation and the NaN properties). Bad input returns a [`TickError`] and writes
//! a safe torque. The tick is a list of stage functions, one per equation group
//! ([`stages`]), each public and unit-tested on its own.
//!
//! ```
//! use ucm_core::{ConstantInertia, JointSpace, TickInput, Umc, UmcParams};
//!
//! // A 1-DOF configuration-space UMC on a unit mass, 1 mm from its reference.
//! let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[1.0]),
//!     UmcParams::new(1, 1)).unwrap();
//! let mut state = umc.new_state();
//! let mut out = umc.new_output();
//! let (mut q, mut qd, dt) = (0.0_f64, 0.0_f64, 200e-6);
//! for _ in 0..5000 {
//!     let input = TickInput {
//!         q: &[q], qd: &[qd],
//!         x_ref: &[0.001], xd_ref: &[0.0], xdd_ref: &[0.0],
//!         f_pos: &[2.0], f_neg: &[-2.0],
//!         force: Some(&[0.0]),
//!         dt,
//!     };
//!     umc.step(&mut state, &input, &mut out).unwrap();
//!     qd += dt * out.torque[0];
//!     q += dt * qd;
//! }
//! assert!((q - 0.001).abs() < 1e-6);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

mod controller;
mod error;
pub(crate) mod linalg;
mod params;
mod plugin;
pub mod safety;
pub mod stages;
mod velocity;

pub use controller::{AxisMode, TickInput, TickOutput, Umc, UmcState};
pub use error::{InputField, ParamError, TickError};
pub use params::{
    AntiWindup, ConvergenceLaw, Discretization, ForceSource, FrictionAdaptation, NullSpace,
    RFOB_MAX_ORDER, StiffnessRegression, StiffnessScheduling, TaskAlpha, UmcParams, VelocitySource,
};
pub use plugin::{
    ConstantInertia, JointSpace, Kinematics, KinematicsDims, KinematicsFault, KinematicsInertia,
    NominalInertia, TorqueModel,
};
pub use safety::{Fault, SafetyLimits, Supervisor, SupervisorState};
pub use velocity::VelocityEstimator;

/// Re-export of the nalgebra version the traits use (`DMatrix` in [`Kinematics::forward`]).
pub use nalgebra;
