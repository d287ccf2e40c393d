//! Validated controller parameters.
//!
//! Every field states its unit and default. Vectors are per task axis (length `m`) or per joint
//! (length `n`), as each field says. [`UmcParams::validate`] (called by
//! [`crate::Umc::new`]) rejects anything that is not finite, not positive where it must be,
//! of the wrong length, or that makes the discrete-time implementation unstable.

use alloc::vec;
use alloc::vec::Vec;

use crate::error::ParamError;
use crate::plugin::KinematicsDims;

/// The convergence law `Ψ(σ)` of (23)-(25): the desired first-order dynamics `σ̇ + Ψ(σ) = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConvergenceLaw {
    /// (24): $\Psi(\sigma) = K\sigma$, exponential convergence with rate `K` (1/s).
    Exponential,
    /// (25) with $0 < \beta < 1$: $\Psi_i = K_i |\sigma_i|^\beta \operatorname{sign}\sigma_i$,
    /// finite-time convergence with a continuous control signal. `K` then has the unit
    /// `[σ]^(1-β)/s`.
    FiniteTime {
        /// Exponent β, strictly between 0 and 1.
        beta: f64,
    },
    /// (25) with β = 0: $\Psi_i = K_i \operatorname{sign}\sigma_i$, sliding mode (`K` in units
    /// of `σ̇`). In discrete time this chatters in a band of width about `K·Δt` around `σ = 0`.
    SlidingMode,
}

/// How the loop gain `α` is chosen for a task-space controller. See the crate docs,
/// "α in task space".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskAlpha {
    /// Default. The σ-observer (21) and the law (22) run per task axis with the diagonal
    /// `α^x` of (15); the desired task acceleration is mapped to the joints by the
    /// inertia-weighted pseudo-inverse of `J`. The loop gain from `q̈_des` to `σ̇^x` is then
    /// exactly `α^x`, whatever `J(q)` is.
    Consistent,
    /// The paper read literally: `σ^q = Jᵀσ^x` (29), then the configuration-space observer and
    /// law of §II-C on `σ^q`, with the configuration-space loop gain `α^q = Jᵀ diag(α^x) J`
    /// (the α of (15) per task axis, mapped like σ). Before issue 12 this mode used
    /// `α^q = ᾱ I` and diverged in contact on the pantograph, where `JᵀJ ≈ 0.022 I`
    /// (`docs/simulation.md`, "The paper's algorithm"). The observer's pole is `g_σ ᾱ`, `ᾱ = 1`
    /// while no task axis is saturated and the largest `ρ D_en` otherwise. `K` and `L_σ` are
    /// used per joint, so this mode needs `n = m`.
    PaperLiteral,
}

/// Discretisation of the first-order observers (3) and (21).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretization {
    /// Default. Each observer is the first-order low-pass it is equivalent to, discretised with
    /// its exact pole `a = exp(−g Δt)` and fed the measured disturbance over the last period.
    /// Stable for every `g·Δt > 0`; validation still requires `g·Δt ≤ π` (bandwidth below the
    /// Nyquist frequency), since beyond it the estimate is meaningless.
    Exact,
    /// Forward Euler of (3) and (21) as written: `a = 1 − g Δt`. Stable only for `g·Δt < 2`
    /// (monotone for `g·Δt ≤ 1`); validation rejects `g·Δt ≥ 2`.
    ForwardEuler,
}

/// Where the contact force `F_e` in (28) comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceSource {
    /// Measured by the caller (a force/torque sensor mapped to task axes) and passed in
    /// [`crate::TickInput::force`] every tick.
    Measured,
    /// Reaction force observer: `T̂_e = LPF(T − A_n q̈ − T_model(q, q̇))`, mapped to the task
    /// space by the pseudo-inverse of `Jᵀ`. `T_model` comes from the [`crate::TorqueModel`]
    /// given to the controller (none: only inertia is removed).
    ReactionObserver {
        /// Bandwidth of the RFOB's low-pass, rad/s. Typical: the DOB bandwidth (2500).
        bandwidth: f64,
    },
}

/// What the joint velocity `q̇` given to the tick is, so that the DOB and the RFOB compare it
/// with a torque filtered the same way (an estimate that lags, compared with an unfiltered
/// torque, reads the lag as a disturbance and can drive the loop into a limit cycle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocitySource {
    /// The velocity at the sampling instant (a tachometer, a simulation's exact state, or an
    /// estimate whose lag is negligible against `1/g_d`). The DOB compares `A_n (q̇_k −
    /// q̇_{k−1})/Δt` with the torque `T_{k−1}` held over that period.
    Exact,
    /// A first-order filtered backward difference of the measured positions with this
    /// bandwidth (rad/s), as [`crate::VelocityEstimator`] computes it. Its difference quotient
    /// is the low-passed mean acceleration over the last two periods, so the DOB and RFOB
    /// compare it with `LPF((T_{k−1} + T_{k−2})/2)` through the same low-pass.
    FilteredDifference {
        /// Bandwidth of the estimator, rad/s.
        bandwidth: f64,
    },
}

/// Anti-windup settings. The paper's algorithm winds up whenever `η` saturates without a
/// contact force that reacts to the motion (large initial errors, reference jumps, loss of
/// contact): `σ` is then constant, the σ-observer reads the commanded acceleration as a
/// disturbance, and `q̈_des` grows without bound. See the crate docs, "Anti-windup".
#[derive(Clone, Debug, PartialEq)]
pub struct AntiWindup {
    /// Speed limit on saturated axes, per task axis, in the task unit per second (m/s for
    /// positions, rad/s for orientation). While axis `i` is saturated, the task acceleration
    /// that would push `|ẋ_i|` beyond it, in the direction the saturated axis pushes, is cut.
    /// `f64::INFINITY` disables it on that axis. Default 0.25 (ISO 10218-1 "reduced speed",
    /// 250 mm/s).
    pub saturated_speed_limit: Vec<f64>,
    /// Bandwidth of that speed limit, rad/s: the cut acceleration is
    /// `g_v (v_max − d ẋ_i)`. Default 1000. Must satisfy `g_v Δt < 2`.
    pub governor_bandwidth: f64,
    /// Drive the observers with the acceleration the saturated torque actually produces
    /// (`A_n⁻¹(T_sat − T̂_dis)`), not the one commanded. Default `true`.
    pub observe_applied_acceleration: bool,
}

/// Null-space (posture) task for redundant robots (`n > m`).
///
/// `q̈_0 = −k_p (q − q_posture) − k_d q̇`, projected with `N = I − J^# J` so that it does not
/// disturb the task.
#[derive(Clone, Debug, PartialEq)]
pub struct NullSpace {
    /// Posture stiffness `k_p`, 1/s². Default 25.
    pub stiffness: f64,
    /// Posture damping `k_d`, 1/s. Default 10.
    pub damping: f64,
    /// Posture `q_posture` (length `n`, rad or m). `None` (default): the configuration at the
    /// first tick after construction or [`crate::UmcState::reset`].
    pub posture: Option<Vec<f64>>,
}

/// Contact-stiffness scheduling: the force loop made independent of the environment's
/// stiffness `K_e`, without being told it (derivation and measurements: `docs/robustness.md`, "Stiff contact without being told").
///
/// On an axis in force mode the loop gain α of (15) is `ρ D_en`: the paper's force loop assumes
/// the contact behaves like the damper `D_en` around the loop's crossover, i.e. that the
/// environment's corner frequency `K_e / D_e` is Table 1's `K_en / D_en` (294 rad/s) or lower.
/// A stiffer contact raises the gain from the commanded acceleration to the force by
/// `K_e / K_en` and adds a lightly damped mass-spring mode; the loop then rings. With this
/// scheduling the controller estimates `K̂_e` online from the contact it measures and, on a
/// force-mode axis, (a) divides the force loop's gain by `f⁻¹ = max(1, K̂_e / K_en)` (it runs the
/// law (22) and the σ-observer with `α / f`, the observer's bandwidth unchanged) and (b) adds the
/// virtual damping `D_v = D_en (1/f − 1)` on the high-passed task velocity to the attraction
/// force, so that the contact seen by the loop has Table 1's corner frequency again. At
/// `K̂_e ≤ K_en` it changes nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct StiffnessScheduling {
    /// On or off (default `false`: the paper's fixed α; the pantograph scenarios of
    /// `ucm-robots` turn it on).
    pub enabled: bool,
    /// `K_en`, the stiffness the gains are tuned for, N/m (N·m/rad on rotation axes), per task
    /// axis. Default 5000 (Table 1).
    pub nominal: Vec<f64>,
    /// Bandwidth of the stiffness estimate, rad/s: `K̂_e = LPF(F̃ x̃) / LPF(x̃²)`, `x̃`, `F̃` the
    /// task position and contact force high-passed at this bandwidth, accumulated while the
    /// axis is in force mode and the force exceeds a quarter of its reference. Default 100
    /// (measured on Exp-1 at 50 kN/m with the F/T sensor model, `docs/robustness.md`: 20 gives
    /// force error 0.71, 100 gives 0.060, 300 gives 0.044 and 1000 gives 0.034, but with impact
    /// peaks of 2.7, 1.7, 2.6 and 3.0 × the reference).
    pub estimate_bandwidth: f64,
    /// Corner of the high-pass on the task velocity that the virtual damping acts on, rad/s
    /// (slow motion along a surface is not damped). Default 50.
    pub damping_highpass: f64,
    /// Largest `K̂_e / K_en`. Default 1000.
    pub max_ratio: f64,
    /// Bandwidth of the velocity the virtual damping acts on, rad/s: `None` (default) uses the
    /// controller's velocity input `ẋ = J q̇`; `Some(ω)` the task-space difference of the joint
    /// positions, `J (q_k − q_{k−1}) / Δt`, through a first-order low-pass of bandwidth `ω`
    /// (`INFINITY`: unfiltered). A velocity estimate filtered at 2000 rad/s lags 0.5 ms,
    /// 30 ° at the 1 140 rad/s resonance of a 200 kN/m contact on the pantograph.
    pub damping_velocity_bandwidth: Option<f64>,
    /// How fast the estimate returns to `K_en` while a force-mode axis does not press (its force
    /// below a quarter of the reference: contact lost), rad/s: `K̂_e − K_en` decays as
    /// `e^{−ω t}`. A stiff estimate held after the contact is lost would leave the loop gain
    /// `K_en / K̂_e` times too small to find the surface again. Bounces shorter than `1/ω`
    /// keep the estimate. Default 0 (held).
    pub release_bandwidth: f64,
    /// The regression of the estimate. Default [`StiffnessRegression::ForceOnPosition`].
    pub regression: StiffnessRegression,
    /// Scale of the virtual damping, 1 (dimensionless): `D_v = s D_en (K̂_e / K_en − 1)`.
    /// Default 1.
    pub damping_scale: f64,
}

/// Which regression the contact-stiffness estimate of [`StiffnessScheduling`] uses, on the
/// high-passed task position `x̃` and contact force `F̃` (averages `LPF(·)` at the estimate's
/// bandwidth).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StiffnessRegression {
    /// `K̂_e = LPF(F̃ x̃) / LPF(x̃²)`: force on position. Biased low when `x̃` is mostly noise
    /// (encoder quantization against a contact that deforms less than a count).
    ForceOnPosition,
    /// `K̂_e = LPF(F̃²) / LPF(F̃ x̃)`: position on force. Biased high by the force noise instead
    /// (the safe side: a lower loop gain, more damping).
    PositionOnForce,
    /// The geometric mean of the two, `√(LPF(F̃²) / LPF(x̃²))` with the sign of `LPF(F̃ x̃)`.
    Geometric,
}

/// Online correction of the reaction force observer's Coulomb friction model (issue 12,
/// item 1; derivation and measurements: `docs/robustness.md`, "The reaction force observer
/// with a wrong model").
///
/// A friction model that is wrong by `Δf_c` enters the RFOB's estimate directly as the joint
/// torque bias `Δf_c tanh(q̇ / ε)`: the force loop then regulates the *estimate* to the
/// reference and the true force is off by that bias mapped to the task (no loop gain or
/// integral action can remove an error of the measurement itself). In free motion the
/// contact torque is zero, so the RFOB's output there is the model error; this adaptation
/// learns a Coulomb amplitude `ĉ_i` per joint from it (least mean squares on the regressor
/// `φ_i = tanh(q̇_i / ε)`),
///
/// $$\hat c_{i,k+1} = \hat c_{i,k} + \gamma\,\Delta t\,\hat T^e_{i,k}\,arphi_i,\qquad
/// \hat T^e_i \leftarrow \hat T^e_i - \hat c_i arphi_i,$$
///
/// while every task axis has been in position mode for at least `hold`, last tick's force
/// estimate is below a quarter of the smaller force reference on every axis, and only on joints
/// with `|q̇_i| ≥ 3ε` (where `φ = ±1`: near zero speed `φ` would follow the velocity noise,
/// which the residual also carries). It holds `ĉ` (and keeps subtracting `ĉ_i φ_i`) while any
/// axis is in force mode, and when an axis enters force mode it rolls `ĉ` back to a snapshot
/// taken `hold`…2 `hold` earlier, forgetting an impact that began in position mode. Used only
/// with [`ForceSource::ReactionObserver`].
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionAdaptation {
    /// On or off (default `false`, the paper's RFOB; the pantograph scenarios of
    /// `ucm-robots` turn it on).
    pub enabled: bool,
    /// Adaptation gain `γ`, 1/s: the error of `ĉ` decays as `e^{-γ φ² t}` in free motion.
    /// Default 30 (a 33 ms time constant at full speed).
    pub rate: f64,
    /// Velocity scale `ε` of the regressor `tanh(q̇ / ε)`, rad/s (m/s on prismatic joints).
    /// Default 0.05 (about 2.5 × the velocity noise of an encoder estimate).
    pub smoothing: f64,
    /// Time every task axis must have spent in position mode before `ĉ` adapts, s (a contact
    /// being released is not free motion yet). Default 0.05.
    pub hold: f64,
}

/// Largest [`UmcParams::rfob_filter_order`].
pub const RFOB_MAX_ORDER: usize = 4;

/// All controller parameters. Build with [`UmcParams::new`] or [`UmcParams::paper_table1`],
/// change fields, and hand to [`crate::Umc::new`], which validates them.
#[derive(Clone, Debug, PartialEq)]
pub struct UmcParams {
    /// Nominal control period Δt, s. Default 200 µs (the paper's 5 kHz). Each tick passes its
    /// own measured period ([`crate::TickInput::dt`]); this one is used for validating the
    /// gain × period products.
    pub dt: f64,
    /// `C^x` of (27) (`C^q` of (9) in configuration space), per task axis, 1/s. Default 40.
    pub c: Vec<f64>,
    /// `K` of (24)/(25), per task axis. Exponential law: 1/s, default 5000; `K·Δt < 2` is
    /// required (the discrete `σ_{k+1} = (1 − KΔt) σ_k`).
    pub k: Vec<f64>,
    /// `ρ` of (27)-(28), per task axis, (m/s)/N for force axes ((rad/s)/(N·m) for torque
    /// axes). Default 0.06. Smaller for stiffer environments (paper §II-C).
    pub rho: Vec<f64>,
    /// `D_en`, nominal environment damping of (15), per task axis, N·s/m. Default 17. Only
    /// the product `ρ D_en` (the saturated loop gain) is used.
    pub d_en: Vec<f64>,
    /// DOB bandwidth `g_d` per joint, rad/s (`L_d = A_n g_d` in (3)). Default 2500.
    pub dob_bandwidth: Vec<f64>,
    /// σ-observer bandwidth `g_σ` (`L_σ` of (21)), per task axis (per joint in
    /// [`TaskAlpha::PaperLiteral`]), rad/s. Default 2500. The effective bandwidth is `g_σ α_i`.
    pub sigma_bandwidth: Vec<f64>,
    /// Convergence law. Default [`ConvergenceLaw::Exponential`].
    pub law: ConvergenceLaw,
    /// Loop gain handling in task space. Default [`TaskAlpha::Consistent`].
    pub task_alpha: TaskAlpha,
    /// Observer discretisation. Default [`Discretization::Exact`].
    pub discretization: Discretization,
    /// Force source. Default [`ForceSource::Measured`].
    pub force_source: ForceSource,
    /// What the velocity input is. Default [`VelocitySource::Exact`].
    pub velocity_source: VelocitySource,
    /// Per-joint torque limit, N·m (N for prismatic joints); the output is clamped to `±limit`.
    /// Default `+∞` (no limit). Must be positive.
    pub torque_limit: Vec<f64>,
    /// Per-joint torque-rate limit, N·m/s (N/s): `|T_k − T_{k−1}| ≤ r Δt`. Default `+∞`.
    /// The observers see the rate-limited torque, so limiting causes no windup.
    pub torque_rate_limit: Vec<f64>,
    /// Anti-windup settings.
    pub anti_windup: AntiWindup,
    /// Null-space posture task (used only when `n > m`).
    pub null_space: NullSpace,
    /// Soft start, per task axis, in the task unit per second: on the first tick (and after
    /// [`crate::UmcState::reset`]) the controller's internal reference `x_ref + δ` starts where
    /// the robot is (`δ = e`) and `δ` returns to zero as a critically damped second-order
    /// system of bandwidth `soft_start_bandwidth`, from rest, never faster than this speed.
    /// Without it, an initial error beyond the saturation band is approached with `η`
    /// saturated ("force mode" with no contact) at the saturated-axis speed limit.
    /// `f64::INFINITY` disables it on that axis. Default 0.15.
    pub soft_start_speed: Vec<f64>,
    /// Bandwidth ω of the soft start, rad/s (`δ̈ = −2ωδ̇ − ω²δ`). Default 30: a 3 cm offset is
    /// gone to 0.2 µm after 0.5 s.
    pub soft_start_bandwidth: f64,
    /// Damping `λ` of the pseudo-inverse `A⁻¹Jᵀ(J A⁻¹ Jᵀ + λ² I)⁻¹`, in the units of
    /// `J A⁻¹ Jᵀ`'s square root. Default 1e-6 (numerical guard only).
    pub singularity_damping: f64,
    /// Damping of the safe output on a faulty tick, 1/s: `T_safe = T̂_dis − A_n (b q̇)`.
    /// Default 20.
    pub safe_damping: f64,
    /// Fraction `β` of the inertial torque `A_n q̈` that the reaction force observer removes,
    /// dimensionless, in `(0, 1]`. Default 0.8. With a nominal inertia `A_n = S A`, the RFOB's
    /// estimate contains `(1 − βS)` times the commanded inertial force, a direct path from the
    /// law's output back into the force it regulates; for `βS > 1` that path is positive
    /// feedback and the loop breaks at `βS ≈ 1.11` on the pantograph (`docs/robustness.md`, "The reaction
    /// force observer with a wrong model"). `β = 0.8` keeps `βS < 1` up to `S = 1.25`.
    pub rfob_inertia_fraction: f64,
    /// Order `N` of the reaction force observer's low-pass, 1 to [`RFOB_MAX_ORDER`]:
    /// `T̂_e = Q_N(s) (T_ref − β A_n q̈ − T_model)` with
    /// $Q_N(s) = \left(\frac{g}{s + g}\right)^N$, `N` identical first-order sections at the
    /// bandwidth `g` of [`ForceSource::ReactionObserver`], each discretised like the DOB
    /// ([`Discretization`]). Default 1 (the paper's first-order RFOB, `Q_1` of (3)).
    /// `A_n q̈` is the difference of a velocity estimate, so its noise rises with frequency
    /// (encoder quantization differenced twice); `Q_1` passes it as `g A_n q̇_noise`, `Q_N`
    /// rolls it off as `g^N / ω^{N−1}` above `g`. The group delay at low frequency is `N/g`.
    pub rfob_filter_order: usize,
    /// Remove from the RFOB all of the inertial force that the loop did not command, not
    /// only the fraction `β` ([`TaskAlpha::Consistent`] only; ignored in
    /// [`TaskAlpha::PaperLiteral`]). Default `false`. With `β < 1` the estimate keeps
    /// `(1 − β) A_n q̈`. Two parts of that acceleration do not come from the law's output and
    /// so carry no feedback path; with this on they are removed in full:
    /// - the reference's own acceleration, $(1-\beta) J^T \Lambda \ddot x^{ff}$ with
    ///   `ẍ^ff_i = ẍ_ref,i` on the axes that were in position mode last tick (0 on force-mode
    ///   axes, where (16) does not feed it forward) and
    ///   $\Lambda = (J A_n^{-1} J^T + \lambda^2 I)^{-1}$ of last tick;
    /// - what the torque and torque-rate limits took away, $(1-\beta)(T - T^{cmd})$, `T` the
    ///   applied and `T^cmd = A_n q̈_des + T̂_dis` the unlimited command, through the same
    ///   velocity-consistent filter as `T_ref` ([`VelocitySource`]).
    ///
    /// $\hat T^e = Q(T_{ref} - \beta A_n \ddot q - (1-\beta)(J^T\Lambda\ddot x^{ff} + T_{ref} -
    /// T^{cmd}_{ref}) - T_{model})$. What stays is `(1 − β)` of the loop's own commanded
    /// acceleration, the feedthrough `β` exists for, and `(1 − S)` of the rest for
    /// `A_n = S A`. On a moving contact (the table task's circle) the reference's tangential
    /// acceleration otherwise leaks into the normal force through the map of
    /// [`stages::task_force`]; under a torque-rate limit the arm's sag while the torque ramps
    /// up to gravity otherwise reads as a contact.
    ///
    /// [`stages::task_force`]: crate::stages::task_force
    pub rfob_exogenous_acceleration: bool,
    /// Contact-stiffness scheduling. Default: off, `K_en = 5000 N/m`.
    pub stiffness: StiffnessScheduling,
    /// Online correction of the RFOB's Coulomb friction model. Default: off.
    pub rfob_friction: FrictionAdaptation,
}

impl UmcParams {
    /// Defaults for `dof` joints and `task` task axes (Table 1's values broadcast:
    /// `C = 40`, `K = 5000`, `ρ = 0.06`, `D_en = 17`, `g_d = g_σ = 2500`, 200 µs).
    pub fn new(dof: usize, task: usize) -> Self {
        Self {
            dt: 200e-6,
            c: vec![40.0; task],
            k: vec![5000.0; task],
            rho: vec![0.06; task],
            d_en: vec![17.0; task],
            dob_bandwidth: vec![2500.0; dof],
            sigma_bandwidth: vec![2500.0; task],
            law: ConvergenceLaw::Exponential,
            task_alpha: TaskAlpha::Consistent,
            discretization: Discretization::Exact,
            force_source: ForceSource::Measured,
            velocity_source: VelocitySource::Exact,
            torque_limit: vec![f64::INFINITY; dof],
            torque_rate_limit: vec![f64::INFINITY; dof],
            anti_windup: AntiWindup {
                saturated_speed_limit: vec![0.25; task],
                governor_bandwidth: 1000.0,
                observe_applied_acceleration: true,
            },
            null_space: NullSpace {
                stiffness: 25.0,
                damping: 10.0,
                posture: None,
            },
            soft_start_speed: vec![0.15; task],
            soft_start_bandwidth: 30.0,
            singularity_damping: 1e-6,
            safe_damping: 20.0,
            rfob_inertia_fraction: 0.8,
            rfob_filter_order: 1,
            rfob_exogenous_acceleration: false,
            stiffness: StiffnessScheduling {
                enabled: false,
                nominal: vec![5000.0; task],
                estimate_bandwidth: 100.0,
                damping_highpass: 50.0,
                max_ratio: 1000.0,
                damping_velocity_bandwidth: None,
                regression: StiffnessRegression::ForceOnPosition,
                release_bandwidth: 0.0,
                damping_scale: 1.0,
            },
            rfob_friction: FrictionAdaptation {
                enabled: false,
                rate: 30.0,
                smoothing: 0.05,
                hold: 0.05,
            },
        }
    }

    /// The paper's Table 1 for its 2-DOF pantograph in task space: `C^x = diag(40, 40)`,
    /// `K = diag(8000, 5000)`, `ρ = 0.06`, `D_en = 17 N·s/m`, `L_d = L_σ = diag(2500, 2500)`
    /// (read as bandwidths in rad/s), Δt = 200 µs. (`K_en = 5000 N/m` is listed in Table 1 but
    /// used by none of (3)-(29).)
    pub fn paper_table1() -> Self {
        let mut p = Self::new(2, 2);
        p.k = vec![8000.0, 5000.0];
        p
    }

    /// The paper's algorithm as written, for reproduction: Table 1 ([`UmcParams::paper_table1`]),
    /// [`TaskAlpha::PaperLiteral`] (σ-observer and law on `σ^q = Jᵀσ^x`),
    /// [`Discretization::ForwardEuler`], no anti-windup (no speed limit, the observers see the
    /// commanded acceleration), no soft start, no stiffness scheduling, and an RFOB that removes
    /// all of `A_n q̈` (`β = 1`). No torque limit (set one for a real drive).
    pub fn paper_literal() -> Self {
        let mut p = Self::paper_table1();
        p.task_alpha = TaskAlpha::PaperLiteral;
        p.discretization = Discretization::ForwardEuler;
        p.anti_windup.saturated_speed_limit = vec![f64::INFINITY; 2];
        p.anti_windup.observe_applied_acceleration = false;
        p.soft_start_speed = vec![f64::INFINITY; 2];
        p.stiffness.enabled = false;
        p.rfob_friction.enabled = false;
        p.rfob_inertia_fraction = 1.0;
        p
    }

    /// Checks every field against the robot's dimensions. Called by [`crate::Umc::new`].
    pub fn validate(&self, dims: KinematicsDims) -> Result<(), ParamError> {
        let (n, m) = (dims.dof, dims.task);
        if n == 0 {
            return Err(ParamError::NoJoints);
        }
        if m == 0 || m > n {
            return Err(ParamError::TaskDimension { task: m, dof: n });
        }
        if self.task_alpha == TaskAlpha::PaperLiteral && m != n {
            return Err(ParamError::LiteralNeedsSquare { task: m, dof: n });
        }
        positive("dt", 0, self.dt)?;
        length("soft_start_speed", &self.soft_start_speed, m)?;
        for (i, &x) in self.soft_start_speed.iter().enumerate() {
            positive_or_inf("soft_start_speed", i, x)?;
        }
        positive("soft_start_bandwidth", 0, self.soft_start_bandwidth)?;
        stable(
            "soft_start_bandwidth",
            0,
            self.soft_start_bandwidth * self.dt,
            1.0,
        )?;
        let per_axis: [(&'static str, &Vec<f64>); 6] = [
            ("c", &self.c),
            ("k", &self.k),
            ("rho", &self.rho),
            ("d_en", &self.d_en),
            ("sigma_bandwidth", &self.sigma_bandwidth),
            (
                "anti_windup.saturated_speed_limit",
                &self.anti_windup.saturated_speed_limit,
            ),
        ];
        for (field, v) in per_axis {
            length(field, v, m)?;
        }
        length("dob_bandwidth", &self.dob_bandwidth, n)?;
        length("torque_limit", &self.torque_limit, n)?;
        length("torque_rate_limit", &self.torque_rate_limit, n)?;
        for (field, v) in [
            ("c", &self.c),
            ("k", &self.k),
            ("rho", &self.rho),
            ("d_en", &self.d_en),
            ("sigma_bandwidth", &self.sigma_bandwidth),
            ("dob_bandwidth", &self.dob_bandwidth),
        ] {
            for (i, &x) in v.iter().enumerate() {
                positive(field, i, x)?;
            }
        }
        for (i, &x) in self.torque_limit.iter().enumerate() {
            positive_or_inf("torque_limit", i, x)?;
        }
        for (i, &x) in self.torque_rate_limit.iter().enumerate() {
            positive_or_inf("torque_rate_limit", i, x)?;
        }
        for (i, &x) in self.anti_windup.saturated_speed_limit.iter().enumerate() {
            positive_or_inf("anti_windup.saturated_speed_limit", i, x)?;
        }
        positive(
            "anti_windup.governor_bandwidth",
            0,
            self.anti_windup.governor_bandwidth,
        )?;
        stable(
            "anti_windup.governor_bandwidth",
            0,
            self.anti_windup.governor_bandwidth * self.dt,
            2.0,
        )?;
        nonnegative("null_space.stiffness", 0, self.null_space.stiffness)?;
        nonnegative("null_space.damping", 0, self.null_space.damping)?;
        if let Some(p) = &self.null_space.posture {
            length("null_space.posture", p, n)?;
            for (i, &x) in p.iter().enumerate() {
                finite("null_space.posture", i, x)?;
            }
        }
        nonnegative("singularity_damping", 0, self.singularity_damping)?;
        positive("rfob_inertia_fraction", 0, self.rfob_inertia_fraction)?;
        if self.rfob_inertia_fraction > 1.0 {
            return Err(ParamError::OutOfRange {
                field: "rfob_inertia_fraction",
                index: 0,
                value: self.rfob_inertia_fraction,
            });
        }
        if !(1..=RFOB_MAX_ORDER).contains(&self.rfob_filter_order) {
            return Err(ParamError::OutOfRange {
                field: "rfob_filter_order",
                index: 0,
                value: self.rfob_filter_order as f64,
            });
        }
        length("stiffness.nominal", &self.stiffness.nominal, m)?;
        for (i, &x) in self.stiffness.nominal.iter().enumerate() {
            positive("stiffness.nominal", i, x)?;
        }
        positive(
            "stiffness.estimate_bandwidth",
            0,
            self.stiffness.estimate_bandwidth,
        )?;
        stable(
            "stiffness.estimate_bandwidth",
            0,
            self.stiffness.estimate_bandwidth * self.dt,
            1.0,
        )?;
        positive(
            "stiffness.damping_highpass",
            0,
            self.stiffness.damping_highpass,
        )?;
        stable(
            "stiffness.damping_highpass",
            0,
            self.stiffness.damping_highpass * self.dt,
            1.0,
        )?;
        positive("stiffness.max_ratio", 0, self.stiffness.max_ratio)?;
        if let Some(w) = self.stiffness.damping_velocity_bandwidth {
            positive_or_inf("stiffness.damping_velocity_bandwidth", 0, w)?;
        }
        nonnegative("stiffness.damping_scale", 0, self.stiffness.damping_scale)?;
        nonnegative(
            "stiffness.release_bandwidth",
            0,
            self.stiffness.release_bandwidth,
        )?;
        stable(
            "stiffness.release_bandwidth",
            0,
            self.stiffness.release_bandwidth * self.dt,
            1.0,
        )?;
        if self.stiffness.max_ratio < 1.0 {
            return Err(ParamError::OutOfRange {
                field: "stiffness.max_ratio",
                index: 0,
                value: self.stiffness.max_ratio,
            });
        }
        nonnegative("rfob_friction.rate", 0, self.rfob_friction.rate)?;
        stable(
            "rfob_friction.rate",
            0,
            self.rfob_friction.rate * self.dt,
            1.0,
        )?;
        positive("rfob_friction.smoothing", 0, self.rfob_friction.smoothing)?;
        nonnegative("rfob_friction.hold", 0, self.rfob_friction.hold)?;
        nonnegative("safe_damping", 0, self.safe_damping)?;
        match self.law {
            ConvergenceLaw::Exponential => {
                for (i, &k) in self.k.iter().enumerate() {
                    stable("k", i, k * self.dt, 2.0)?;
                }
            }
            ConvergenceLaw::FiniteTime { beta } => {
                if !(beta > 0.0 && beta < 1.0) {
                    return Err(ParamError::Beta { value: beta });
                }
            }
            ConvergenceLaw::SlidingMode => {}
        }
        if let VelocitySource::FilteredDifference { bandwidth } = self.velocity_source {
            positive("velocity_source.bandwidth", 0, bandwidth)?;
        }
        if let ForceSource::ReactionObserver { bandwidth } = self.force_source {
            positive("force_source.bandwidth", 0, bandwidth)?;
            self.observer_stable("force_source.bandwidth", 0, bandwidth, 1.0)?;
        }
        for (i, &g) in self.dob_bandwidth.iter().enumerate() {
            self.observer_stable("dob_bandwidth", i, g, 1.0)?;
        }
        for (i, &g) in self.sigma_bandwidth.iter().enumerate() {
            // The σ-observer's bandwidth is g_σ α with α ∈ {1, ρ D_en}.
            let alpha_max = if self.task_alpha == TaskAlpha::PaperLiteral {
                self.rho
                    .iter()
                    .zip(&self.d_en)
                    .map(|(r, d)| r * d)
                    .fold(1.0, f64::max)
            } else {
                f64::max(1.0, self.rho[i] * self.d_en[i])
            };
            self.observer_stable("sigma_bandwidth", i, g, alpha_max)?;
        }
        Ok(())
    }

    fn observer_stable(
        &self,
        field: &'static str,
        index: usize,
        g: f64,
        gain: f64,
    ) -> Result<(), ParamError> {
        let product = g * gain * self.dt;
        match self.discretization {
            Discretization::Exact => stable(field, index, product, core::f64::consts::PI),
            Discretization::ForwardEuler => stable(field, index, product, 2.0),
        }
    }
}

fn length(field: &'static str, v: &[f64], expected: usize) -> Result<(), ParamError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(ParamError::WrongLength {
            field,
            expected,
            got: v.len(),
        })
    }
}

fn finite(field: &'static str, index: usize, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::NotFinite {
            field,
            index,
            value,
        })
    }
}

fn positive(field: &'static str, index: usize, value: f64) -> Result<(), ParamError> {
    finite(field, index, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::NotPositive {
            field,
            index,
            value,
        })
    }
}

fn nonnegative(field: &'static str, index: usize, value: f64) -> Result<(), ParamError> {
    finite(field, index, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::Negative {
            field,
            index,
            value,
        })
    }
}

fn positive_or_inf(field: &'static str, index: usize, value: f64) -> Result<(), ParamError> {
    if value == f64::INFINITY || (value.is_finite() && value > 0.0) {
        Ok(())
    } else {
        Err(ParamError::NotPositive {
            field,
            index,
            value,
        })
    }
}

fn stable(field: &'static str, index: usize, product: f64, limit: f64) -> Result<(), ParamError> {
    if product < limit {
        Ok(())
    } else {
        Err(ParamError::UnstableDiscretization {
            field,
            index,
            product,
            limit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dims() -> KinematicsDims {
        KinematicsDims::vector(2, 2)
    }

    #[test]
    fn table1_is_valid() {
        assert_eq!(UmcParams::paper_table1().validate(dims()), Ok(()));
    }

    #[test]
    fn rfob_filter_order_must_be_one_to_four() {
        for (order, ok) in [(0, false), (1, true), (4, true), (5, false)] {
            let mut p = UmcParams::paper_table1();
            p.rfob_filter_order = order;
            let r = p.validate(dims());
            assert_eq!(r.is_ok(), ok, "order {order}: {r:?}");
            if !ok {
                assert!(matches!(
                    r,
                    Err(ParamError::OutOfRange {
                        field: "rfob_filter_order",
                        ..
                    })
                ));
            }
        }
    }

    #[test]
    fn rejects_each_kind_of_bad_value() {
        let mut p = UmcParams::paper_table1();
        p.c[1] = -1.0;
        assert_eq!(
            p.validate(dims()),
            Err(ParamError::NotPositive {
                field: "c",
                index: 1,
                value: -1.0
            })
        );
        let mut p = UmcParams::paper_table1();
        p.rho[0] = f64::NAN;
        assert!(matches!(
            p.validate(dims()),
            Err(ParamError::NotFinite {
                field: "rho",
                index: 0,
                ..
            })
        ));
        let mut p = UmcParams::paper_table1();
        p.k.push(1.0);
        assert_eq!(
            p.validate(dims()),
            Err(ParamError::WrongLength {
                field: "k",
                expected: 2,
                got: 3
            })
        );
        // K = 8000 at Δt = 200 µs gives K·Δt = 1.6 < 2; at 300 µs it is 2.4.
        let mut p = UmcParams::paper_table1();
        p.dt = 300e-6;
        assert!(matches!(
            p.validate(dims()),
            Err(ParamError::UnstableDiscretization {
                field: "k",
                index: 0,
                ..
            })
        ));
        // Forward Euler: g·Δt = 2500·1e-3 = 2.5 ≥ 2 is unstable (exact: below π but K fails
        // first, so use the sliding-mode law to isolate the observer check).
        let mut p = UmcParams::paper_table1();
        p.law = ConvergenceLaw::SlidingMode;
        p.anti_windup.governor_bandwidth = 100.0;
        p.dt = 1e-3;
        p.discretization = Discretization::ForwardEuler;
        assert!(matches!(
            p.validate(dims()),
            Err(ParamError::UnstableDiscretization {
                field: "dob_bandwidth",
                ..
            })
        ));
        p.discretization = Discretization::Exact;
        assert_eq!(p.validate(dims()), Ok(()));
        let mut p = UmcParams::paper_table1();
        p.law = ConvergenceLaw::FiniteTime { beta: 1.0 };
        assert_eq!(p.validate(dims()), Err(ParamError::Beta { value: 1.0 }));
        let mut p = UmcParams::paper_table1();
        p.torque_limit[1] = 0.0;
        assert!(matches!(
            p.validate(dims()),
            Err(ParamError::NotPositive {
                field: "torque_limit",
                index: 1,
                ..
            })
        ));
        let p = UmcParams::new(2, 3);
        assert_eq!(
            p.validate(KinematicsDims::vector(2, 3)),
            Err(ParamError::TaskDimension { task: 3, dof: 2 })
        );
        let mut p = UmcParams::new(3, 2);
        p.task_alpha = TaskAlpha::PaperLiteral;
        assert_eq!(
            p.validate(KinematicsDims::vector(3, 2)),
            Err(ParamError::LiteralNeedsSquare { task: 2, dof: 3 })
        );
    }
}
