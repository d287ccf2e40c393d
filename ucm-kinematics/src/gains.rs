//! Controller gains from a URDF alone: [`for_chain`] (also callable as
//! `UmcParams::for_chain` through the [`ForChain`] extension trait).
//!
//! # The rule
//!
//! Four inputs, nothing tuned per robot:
//!
//! 1. **The control rate** `1/Δt` sets every bandwidth as a fixed fraction of it, so that each
//!    gain × period product sits well inside its discrete-time stability limit
//!    ([`UmcParams::validate`]):
//!
//!    | gain | rule | at 1 kHz | limit |
//!    |---|---|---|---|
//!    | DOB `g_d` (3), and `g_0` | `min(0.05/Δt, 2500)` rad/s | 50 | `gΔt < π` |
//!    | σ-observer `g_σ,i` (21) | `g_0 (1 + F^fr_i / F_s)`, at most `min(0.2/Δt, 2500)`, see 4. | 50 (no friction) … 200 | `gΔt < π` |
//!    | `K` of (24) | `min(0.1/Δt, 5000)` 1/s, then capped by 3. | 100 | `KΔt < 2` |
//!    | `C^x` of (27) | `min(0.02/Δt, K/2)` 1/s (`K` after the cap of 3.) | 20 | |
//!    | anti-windup governor | `0.2/Δt` rad/s | 200 | `g_vΔt < 2` |
//!
//!    The observers and `K` are low on purpose: encoder quantization enters the torque through
//!    the velocity estimate times `A_n g_d` (the DOB) and `Λ K` (the law), the F/T noise
//!    through `g_σ` and `K`. With the earlier `g_d = g_σ = 0.6/Δt`, `K = 0.4/Δt` (600 rad/s
//!    and 400 1/s, the shipped scenarios' presets) the Panda's commanded torque changed at
//!    15 kN·m/s (99th percentile, table task), fifteen times libfranka's 1000 N·m/s; with these
//!    and the arm simulation's 500 rad/s velocity estimate it is 0.93 kN·m/s. `g_σ = 0.2/Δt`
//!    on every arm would put the Panda at 1.7 kN·m/s and make it unstable under libfranka's
//!    rate limit, so `g_σ` is raised only where the URDF says it is needed (4.). Measurements:
//!    docs/bring-your-own-robot.md, "Torque rate". At the paper's 5 kHz the observers get
//!    250 rad/s, not Table 1's 2500.
//! 2. **The effort limits**: the torque limit of joint `j` is its URDF `<limit effort>`. A joint
//!    whose effort is missing, zero or not finite gets no limit (`+∞`) and a
//!    [`GainWarning::NoEffortLimit`].
//! 3. **The task-space inertia** at `q0`, $\Lambda(q_0) = (J A_n^{-1} J^T)^{-1}$ over the
//!    task's rows of the Jacobian. With the inertia-weighted pseudo-inverse the controller
//!    uses ([`ucm_core::TaskAlpha::Consistent`]), a task acceleration $\ddot x$ costs the joint
//!    torques $\tau = J^T \Lambda \ddot x$ (gravity aside, which the torque model
//!    compensates). Axis `i` can therefore be accelerated by at most
//!
//!    $$a_i = \min_j \frac{\tau_{max,j}}{|(J^T \Lambda)_{ji}|}$$
//!
//!    before some joint saturates. The convergence law commands about $K_i |\sigma_i|$, and the
//!    anti-windup keeps $|\sigma_i|$ near the saturated-axis speed limit $v_{max}$ (0.25 m/s
//!    or rad/s), so the rule caps $K_i \le a_i / (2 v_{max})$: half the capacity is left for
//!    the reference's own acceleration and the disturbance estimate. `C^x_i` keeps its rate
//!    value unless that would exceed `K_i/2` (the error dynamics `ė + Ce` must stay slower
//!    than the convergence of σ). Measured on the shipped arms with the earlier `K = 0.4/Δt`
//!    (`ucm-robots/tests/gain_rule.rs`):
//!    letting `C` follow `K/20` instead lowers the position bandwidth with the cap and misses
//!    the 1 mm free-motion bound on the Panda (3.3 mm) and the UR5 (3.0 mm).
//! 4. **The joint friction**: the URDF's `<dynamics friction>` (Coulomb) `f_j`, seen at the
//!    tool through the dynamically consistent map the controller uses,
//!
//!    $$F^{fr}_i = \sum_j |(\Lambda J A_n^{-1})_{ij}|\, f_j$$
//!
//!    (N, N·m on rotation axes; [`ChainGains::friction_force`]), raises the σ-observer
//!    bandwidth of axis `i`: $g_{\sigma,i} = g_0 (1 + F^{fr}_i / F_s)$, at most `0.2/Δt`
//!    ([`SIGMA_BANDWIDTH_MAX_RATE`]), `F_s` = [`FRICTION_FORCE_SCALE`] (5 N). Why: a Coulomb
//!    term flips by `2 f_j` whenever joint `j` reverses (the table's circle reverses joints in
//!    contact); the DOB at `g_0` absorbs the step over `1/g_0` = 20 ms, and the σ-observer
//!    (21) sees the rest as a disturbance of σ, which it removes over `1/g_σ`. The force error
//!    left behind grows with `F^{fr}_i / g_σ`, and with this `g_σ`
//!    $F^{fr}_i / g_{\sigma,i} = (F_s / g_0)\, F^{fr}_i / (F_s + F^{fr}_i) < F_s / g_0$:
//!    whatever the friction, no more than a friction of `F_s` would leave at `g_0` (until the
//!    `0.2/Δt` ceiling). A URDF without friction keeps `g_σ = g_0` (and the torque rate
//!    above). `F_s` is the one constant of this term; at 10 N instead of 5 the two arms below
//!    end at 3.0–4.4 % (`rule_sweep -- DIR --arms z1,xarm7 --fs 10`). Measured on the table task (`ucm-robots/examples/rule_sweep.rs`): the
//!    two example-robot-data arms that declare friction were the two that missed the 5 %
//!    force bound with `g_σ = g_0` (Unitree Z1 5.8 % / 6.3 % at ×1 / ×0.8, `F^{fr}` 9–17 N;
//!    xArm7 5.7 % / 5.3 %, 7–9 N); with the URDF's Coulomb friction set to 0 and `g_σ = g_0`
//!    they are at 0.5 % and 1.0–1.5 %, and with this rule at 2.8–2.9 % and 2.7 %, with
//!    p99 torque rates of 0.37 and 0.57 kN·m/s. Raising `g_σ` on every axis of the Panda and
//!    the UR5 instead ([`SIGMA_BANDWIDTH_MAX_RATE`] on the translation axes) puts their p99 at
//!    1.6 kN·m/s (`rule_sweep -- DIR --gsax 0=200,1=200,2=200`). Tried and dropped (not in the
//!    tree): feeding the URDF friction model forward (the DOB on the model's residual, `sign`
//!    or `tanh` Coulomb term) left both arms above their `g_0` force error in every variant,
//!    the xArm7 losing the table with the viscous term included: the plant's friction
//!    switches with the true velocity, the model with the lagging, noisy estimate, and a
//!    viscous term fed forward through that lag removes damping from the loop.
//!
//! 5. **Without an F/T sensor** (the reaction force observer), [`rfob_route`] on top of these
//!    parameters: the RFOB at `g_r = 0.2/Δt` ([`RFOB_BANDWIDTH_RATE`]) with a second-order
//!    low-pass ([`RFOB_FILTER_ORDER`], `UmcParams::rfob_filter_order`) and the exogenous
//!    inertial force removed in full (`UmcParams::rfob_exogenous_acceleration`). The RFOB at
//!    the DOB's `g_0` lags the contact by 20 ms and the contact rings (Panda, table task:
//!    force RMS 28.9 %, unchanged with the encoder quantization off, so lag and not noise); a
//!    first-order RFOB fast enough (2.5 % at 200 rad/s) passes the twice-differenced encoder
//!    noise as `g_r A_n q̇_noise` (torque-rate p99 4.6 kN·m/s), the second order rolls it off
//!    (0.51 kN·m/s). The reference's acceleration, which `β = 0.8` would leave in the
//!    estimate as `(1 − β) Jᵀ Λ ẍ_ref` and which leaks into the normal force on the circle,
//!    has no path from the law's output and is removed (Panda 3.27 % → 2.52 %, ×0.8 5.19 % →
//!    3.92 %). On rotation axes the route widens the position band ten times
//!    ([`RFOB_ROTATION_RHO_SCALE`]): a free rotation axis the impact jolts into force mode is
//!    otherwise held there by the RFOB's `(1 − β) A_n q̈` (UR5 pose 11.2 % → 1.49 %). The
//!    error loops' rates are set apart from the sensor route's: rotation axes
//!    `C = min(0.15/Δt, 1.5 K)` ([`RFOB_ROTATION_C_RATE`], damps the wrist's ring after the
//!    impact) and translation axes `C ≤ 0.015/Δt` ([`RFOB_TRANSLATION_C_RATE`]). Met on the
//!    Panda and the UR5 (pose and position, ×1 and ×0.8, with and without a 1 000 N·m/s
//!    torque-rate limit) and on the package's Jaco 2, UR3, UR10, Panda and SO-100
//!    (`ucm-robots/tests/table_arms.rs`); not met on the arms whose URDFs declare joint
//!    Coulomb friction (Z1, xArm7: a sticking joint's friction is not a function of its
//!    signals): the tables of docs/bring-your-own-robot.md, "The RFOB on the table task"
//!    (`rule_sweep -- DIR --rfob`).
//!
//! The contact side is fixed, not derived: `ρ D_en = 1` (α = 1 in both modes, (15)) with
//! `D_en` = [`DEFAULT_ENVIRONMENT_DAMPING`] (100 N·s/m, the table of `ucm simulate table`),
//! and the stiffness rule of `ucm_robots::tuning` is applied on top by callers that know the
//! nominal stiffness. Everything else keeps the [`UmcParams::new`] defaults.
//!
//! `q0` must be well conditioned: if $J A_n^{-1} J^T$ is not positive definite or the ratio of
//! its extreme eigenvalues is below [`MIN_CONDITION`] (the task is singular at `q0`, or has
//! more rows than the chain has joints) the rule refuses
//! ([`GainError::Singular`]).

use nalgebra::DMatrix;
use ucm_core::UmcParams;

use crate::chain::SerialChain;
use crate::dynamics::ChainDynamics;
use crate::task::Axis;

/// `D_en` of the rule, N·s/m (the default damping of the `ucm simulate table` surface).
pub const DEFAULT_ENVIRONMENT_DAMPING: f64 = 100.0;
/// The saturated-axis speed limit the rule assumes (the [`UmcParams::new`] default), m/s or
/// rad/s.
pub const RULE_SPEED_LIMIT: f64 = 0.25;

/// The force scale `F_s` against which the rule compares the joint friction seen at the tool,
/// N (N·m on rotation axes): `g_σ,i = g_0 (1 + F^fr_i / F_s)`. 5 N, the table task's default
/// pressing force (`ucm_robots::table::TABLE_FORCE`), the force the bounds are stated for.
pub const FRICTION_FORCE_SCALE: f64 = 5.0;
/// Upper end of the friction-raised σ-observer bandwidth, as a fraction of the control rate:
/// `g_σ ≤ 0.2/Δt` (200 rad/s at 1 kHz, `g_σΔt = 0.2`, far inside `π`).
pub const SIGMA_BANDWIDTH_MAX_RATE: f64 = 0.2;

/// Smallest ratio of the extreme eigenvalues of `J A_n⁻¹ Jᵀ` at `q0` the rule accepts.
pub const MIN_CONDITION: f64 = 1e-9;

/// Something the rule did that the user should know.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GainWarning {
    /// The URDF gives joint `joint` no usable `<limit effort>`: no torque limit is applied.
    NoEffortLimit {
        /// Joint name.
        joint: String,
        /// The value found (`+∞` when absent, or 0).
        effort: f64,
    },
    /// `K` on task axis `axis` was lowered from the rate rule's value to respect the
    /// acceleration capacity.
    GainCappedByEffort {
        /// Task axis.
        axis: Axis,
        /// The rate rule's `K`, 1/s.
        from: f64,
        /// The value used, 1/s.
        to: f64,
    },
}

impl core::fmt::Display for GainWarning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NoEffortLimit { joint, effort } => write!(
                f,
                "joint '{joint}': no usable <limit effort> (found {effort}); no torque limit applied"
            ),
            Self::GainCappedByEffort { axis, from, to } => write!(
                f,
                "task axis {axis:?}: K lowered from {from} to {to} 1/s by the effort limits"
            ),
        }
    }
}

/// Why the rule refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GainError {
    /// `q0` has the wrong length.
    #[error("q0 has length {got}, the chain has {expected} joints")]
    WrongLength {
        /// The chain's DOF.
        expected: usize,
        /// `q0.len()`.
        got: usize,
    },
    /// `q0[index]` is not finite.
    #[error("q0[{index}] = {value} is not finite")]
    NotFinite {
        /// Joint index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// `dt` is not finite and positive.
    #[error("dt = {0} s must be finite and positive")]
    BadPeriod(f64),
    /// No task axes, or an axis given twice.
    #[error("the task axes must be non-empty and distinct")]
    BadAxes,
    /// `J A_n⁻¹ Jᵀ` is not positive definite at `q0` (singular configuration, or more task
    /// rows than joints).
    #[error("the task is singular at q0 (J A⁻¹ Jᵀ not positive definite); choose another q0")]
    Singular,
    /// The chain and the dynamics do not have the same DOF.
    #[error("the dynamics have {dynamics} joints, the chain {chain}")]
    Mismatch {
        /// `dynamics.dof()`.
        dynamics: usize,
        /// `chain.dof()`.
        chain: usize,
    },
}

/// What [`for_chain`] derived, for reports and logs.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainGains {
    /// The parameters (sized `n` joints, `m` = number of task axes).
    pub params: UmcParams,
    /// Diagonal of `Λ(q0)`, kg (kg·m² on rotation axes).
    pub task_inertia: Vec<f64>,
    /// Acceleration capacity `a_i` per task axis, m/s² (rad/s²); `+∞` without effort limits.
    pub acceleration_capacity: Vec<f64>,
    /// Joint Coulomb friction seen at the tool per task axis,
    /// $F^{fr}_i = \sum_j |(\Lambda J A_n^{-1})_{ij}|\, f_j$, N (N·m on rotation axes);
    /// 0 when the URDF declares no `<dynamics friction>`.
    pub friction_force: Vec<f64>,
    /// Warnings (missing effort limits, capped gains).
    pub warnings: Vec<GainWarning>,
}

/// The gain rule of the module docs for `chain` (with its tool frame) at `q0`, control period
/// `dt` (s), on the task rows `axes` (e.g. `[X, Y, Z]` for a position task, all six for a
/// pose task).
pub fn for_chain(
    dynamics: &ChainDynamics,
    chain: &SerialChain,
    q0: &[f64],
    dt: f64,
    axes: &[Axis],
) -> Result<ChainGains, GainError> {
    let n = chain.dof();
    if dynamics.dof() != n {
        return Err(GainError::Mismatch {
            dynamics: dynamics.dof(),
            chain: n,
        });
    }
    if q0.len() != n {
        return Err(GainError::WrongLength {
            expected: n,
            got: q0.len(),
        });
    }
    if let Some((index, &value)) = q0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(GainError::NotFinite { index, value });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(GainError::BadPeriod(dt));
    }
    let m = axes.len();
    let distinct = axes.iter().enumerate().all(|(i, a)| !axes[..i].contains(a));
    if m == 0 || !distinct {
        return Err(GainError::BadAxes);
    }
    if m > n {
        return Err(GainError::Singular);
    }

    let mut warnings = Vec::new();
    let mut tau_max = vec![f64::INFINITY; n];
    for (j, lim) in chain.limits().iter().enumerate() {
        if lim.effort.is_finite() && lim.effort > 0.0 {
            tau_max[j] = lim.effort;
        } else {
            warnings.push(GainWarning::NoEffortLimit {
                joint: chain.joint_names()[j].clone(),
                effort: lim.effort,
            });
        }
    }

    // Λ(q0) = (J A⁻¹ Jᵀ)⁻¹ on the task rows.
    let mut data = dynamics.new_data();
    let mut a = DMatrix::zeros(n, n);
    dynamics.mass_matrix(&mut data, q0, &mut a);
    let (_, j6) = chain.forward_alloc(q0);
    let mut jt = DMatrix::zeros(m, n);
    for (r, ax) in axes.iter().enumerate() {
        jt.set_row(r, &j6.row(ax.row()));
    }
    let a_chol = a.cholesky().ok_or(GainError::Singular)?;
    let ainv_jt = a_chol.solve(&jt.transpose());
    let inv_lambda = &jt * &ainv_jt;
    // Conditioning: an exactly singular task can still pass a Cholesky factorisation by
    // rounding; refuse when the eigenvalues of J A⁻¹ Jᵀ span more than 1e9.
    let eig = inv_lambda.clone().symmetric_eigenvalues();
    let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
        (lo.min(e), hi.max(e))
    });
    if !(lo > 0.0 && hi.is_finite() && lo >= hi * MIN_CONDITION) {
        return Err(GainError::Singular);
    }
    let lambda = inv_lambda.cholesky().ok_or(GainError::Singular)?.inverse();
    if lambda.iter().any(|v| !v.is_finite()) {
        return Err(GainError::Singular);
    }
    // Torques per unit task acceleration: Jᵀ Λ (n × m).
    let per_acc = jt.transpose() * &lambda;
    let capacity: Vec<f64> = (0..m)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let c = per_acc[(j, i)].abs();
                    if c > 0.0 {
                        tau_max[j] / c
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();

    // Joint friction seen at the tool: the task force (torque on rotation axes) that Coulomb
    // steps f_j produce through the dynamically consistent map Λ J A⁻¹, summed over the joints.
    let consistent = &ainv_jt * &lambda; // A⁻¹ Jᵀ Λ (n × m) = (Λ J A⁻¹)ᵀ
    let friction_force: Vec<f64> = (0..m)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let f = dynamics.joint_dynamics()[j].friction.abs();
                    if f.is_finite() {
                        consistent[(j, i)].abs() * f
                    } else {
                        0.0
                    }
                })
                .sum()
        })
        .collect();

    let mut p = UmcParams::new(n, m);
    p.dt = dt;
    let g = (0.05 / dt).min(2500.0);
    let k_rate = (0.1 / dt).min(5000.0);
    p.dob_bandwidth = vec![g; n];
    let g_sigma_max = (SIGMA_BANDWIDTH_MAX_RATE / dt).min(2500.0).max(g);
    p.sigma_bandwidth = friction_force
        .iter()
        .map(|f| (g * (1.0 + f / FRICTION_FORCE_SCALE)).min(g_sigma_max))
        .collect();
    p.anti_windup.governor_bandwidth = 0.2 / dt;
    p.anti_windup.saturated_speed_limit = vec![RULE_SPEED_LIMIT; m];
    p.d_en = vec![DEFAULT_ENVIRONMENT_DAMPING; m];
    p.rho = vec![1.0 / DEFAULT_ENVIRONMENT_DAMPING; m];
    p.torque_limit = tau_max;
    for i in 0..m {
        let cap = capacity[i] / (2.0 * RULE_SPEED_LIMIT);
        let k = k_rate.min(cap);
        if k < k_rate {
            warnings.push(GainWarning::GainCappedByEffort {
                axis: axes[i],
                from: k_rate,
                to: k,
            });
        }
        p.k[i] = k;
        p.c[i] = (0.02 / dt).min(k / 2.0);
    }
    p.soft_start_bandwidth = p.soft_start_bandwidth.min(0.2 / dt);
    Ok(ChainGains {
        params: p,
        task_inertia: (0..m).map(|i| lambda[(i, i)]).collect(),
        acceleration_capacity: capacity,
        friction_force,
        warnings,
    })
}

/// The RFOB bandwidth of the rule as a fraction of the control rate: `g_r = 0.2/Δt`
/// (200 rad/s at 1 kHz), at most 2500 rad/s ([`rfob_route`]).
pub const RFOB_BANDWIDTH_RATE: f64 = 0.2;
/// The order of the rule's RFOB low-pass ([`ucm_core::UmcParams::rfob_filter_order`],
/// [`rfob_route`]).
pub const RFOB_FILTER_ORDER: usize = 2;

/// The rule's RFOB route widens the position band of rotation axes by this factor:
/// `ρ_rot = 10 ρ`, `D_en,rot = D_en / 10` (so `α = ρ D_en = 1` is kept) ([`rfob_route`]).
pub const RFOB_ROTATION_RHO_SCALE: f64 = 10.0;

/// The rule's RFOB route sets `C^x` of rotation axes to this fraction of the control rate,
/// `C_rot = min(0.15/Δt, 1.5 K)` (150 /s at 1 kHz, against the rule's `min(0.02/Δt, K/2)`)
/// ([`rfob_route`]).
pub const RFOB_ROTATION_C_RATE: f64 = 0.15;

/// The rule's RFOB route lowers `C^x` of translation axes to this fraction of the control
/// rate, `C_tr = min(0.015/Δt, C)` (15 /s at 1 kHz, against the rule's `min(0.02/Δt, K/2)`)
/// ([`rfob_route`]).
pub const RFOB_TRANSLATION_C_RATE: f64 = 0.015;

/// The rule's reaction-force-observer route (no F/T sensor), applied on top of
/// [`for_chain`]'s parameters (made for the task rows `axes`) by a caller that selects the
/// RFOB (`ucm simulate table --force-source rfob`): [`ucm_core::ForceSource::ReactionObserver`]
/// at `g_r = min(0.2/Δt, 2500)` rad/s ([`RFOB_BANDWIDTH_RATE`]) with a second-order low-pass
/// ([`RFOB_FILTER_ORDER`]), the exogenous inertial force removed in full
/// ([`ucm_core::UmcParams::rfob_exogenous_acceleration`]), and on rotation axes `ρ` times
/// [`RFOB_ROTATION_RHO_SCALE`] and `D_en` divided by it, and `C^x` of rotation axes raised to
/// `min(0.15/Δt, 1.5 K)` ([`RFOB_ROTATION_C_RATE`]), and `C^x` of translation axes lowered to at
/// most `0.015/Δt` ([`RFOB_TRANSLATION_C_RATE`]); `β` and everything else unchanged.
///
/// The translation axes' `C`: on the UR10's position task at ×0.8 the force error was 5.18 %
/// (the velocity estimate's lag: 2.46 % with a 5 000 rad/s estimate instead of 500); a slower
/// translation error loop lowers it, `C_tr` 25 / 20 / 15 / 10 /s: 5.78 / 5.18 / 4.12 / 2.63 %,
/// and pays in free-motion tracking (0.20 / 0.30 / 0.50 / 0.97 mm, bound 1 mm): 15 keeps half
/// the free-motion budget on every arm (at most 0.51 mm).
///
/// The rotation axes' `C`: the impact rings the tool's rotation axes (the UR10 at ×0.8: a
/// 3.8 Hz ring, mostly `R_x`, `Λ = 0.167 kg·m²`, the RFOB's estimate about 20 ms behind the
/// true force; force RMS 11.1 %). A faster rotation error loop `ė + C e` damps it without the
/// torque-rate cost of a larger `K` (rotation `K` 400: 5.90 %, p99 8 927 N·m/s): `C_rot` 100 /
/// 150 / 200 /s give 5.40 / 4.60 / 4.38 % (translation `C` 20; p99 3 011 / 3 038 / 3 381 N·m/s). It exceeds the
/// rule's `C ≤ K/2` (σ's convergence is no longer faster than the error's), which is why it is
/// kept at 150: 200 breaks the UR5 under libfranka's 1 000 N·m/s limit (100 % at ×1), and
/// `K` 200 with `C` 100 breaks it too (`rule_sweep -- DIR --rfob --cax 3=C,4=C,5=C [--limit
/// 1000]`, docs/bring-your-own-robot.md, "The UR10 at ×0.8").
///
/// The rotation axes: their position band is `|s_i| < ρ_i F_ref,i`, ±0.05 rad/s with the
/// rule's `ρ = 0.01` and the table task's 5 N·m. The impact on the table jolts the wrist out of
/// it (with the sensor too: the UR5's `R_z` spends 148 ticks in force mode), and a rotation
/// axis in force mode without a contact is then held there by the RFOB itself: the
/// `(1 − β) A_n q̈` that `β` keeps reads the axis's own acceleration as the reaction it
/// regulates, and the axis cycles between its two force modes (UR5 `R_z` 1 274 ticks, the
/// wrist at ±0.3–0.7 rad/s; the normal force follows, RMS 11.2 %). Ten times the band
/// (±0.5 rad/s) keeps the axes in position mode: UR5 pose 11.2 % → 1.49 % (×0.8: 11.2 % →
/// 4.57 %); `ρ_rot = 0.03` leaves the UR5 at 6.9 % (×0.8) and `0.3` breaks the package's
/// Panda at ×0.8 (`rule_sweep -- DIR --rfob --rho-rot R`).
///
/// Why (measured on the table task, docs/bring-your-own-robot.md, "The RFOB on the table
/// task"): at the DOB bandwidth `g_d = 0.05/Δt` the first-order RFOB lags the contact by
/// 20 ms and the Panda's contact rings (force RMS 28.9 %); the error does not move with the
/// encoder quantization (29.0 % with a 2⁵² count encoder) but drops with the bandwidth (first
/// order: 3.4 % at 100 rad/s, 2.5 % at 200), which a first-order filter pays with the
/// differenced velocity noise `g_r A_n q̇_noise` in the torque (p99 2.1 and 4.6 kN·m/s). The
/// second order rolls that noise off as `g_r²/ω` above `g_r` (p99 0.51 kN·m/s at 200 rad/s,
/// 1.2 at 300). The remaining error on the circle is the `(1 − β) A_n q̈` that `β = 0.8`
/// keeps (β ≥ 0.9 makes the contact ring on the Panda at `A_n = A`), whose reference part the
/// exogenous term removes (Panda 3.27 % → 2.52 %, ×0.8: 5.19 % → 3.92 %).
pub fn rfob_route(p: &mut UmcParams, axes: &[Axis]) {
    p.force_source = ucm_core::ForceSource::ReactionObserver {
        bandwidth: (RFOB_BANDWIDTH_RATE / p.dt).min(2500.0),
    };
    p.rfob_filter_order = RFOB_FILTER_ORDER;
    p.rfob_exogenous_acceleration = true;
    for (i, ax) in axes.iter().enumerate() {
        if ax.row() >= 3 && i < p.rho.len() && i < p.d_en.len() {
            p.rho[i] *= RFOB_ROTATION_RHO_SCALE;
            p.d_en[i] /= RFOB_ROTATION_RHO_SCALE;
            if i < p.c.len() && i < p.k.len() {
                let c = (RFOB_ROTATION_C_RATE / p.dt).min(1.5 * p.k[i]);
                p.c[i] = p.c[i].max(c);
            }
        } else if ax.row() < 3 && i < p.c.len() {
            p.c[i] = p.c[i].min(RFOB_TRANSLATION_C_RATE / p.dt);
        }
    }
}

/// `UmcParams::for_chain(..)`: [`for_chain`] as an associated function of
/// [`UmcParams`] (bring the trait into scope, e.g. with `use ucm::prelude::*`).
pub trait ForChain: Sized {
    /// See [`for_chain`].
    fn for_chain(
        dynamics: &ChainDynamics,
        chain: &SerialChain,
        q0: &[f64],
        dt: f64,
        axes: &[Axis],
    ) -> Result<ChainGains, GainError>;
}

impl ForChain for UmcParams {
    fn for_chain(
        dynamics: &ChainDynamics,
        chain: &SerialChain,
        q0: &[f64],
        dt: f64,
        axes: &[Axis],
    ) -> Result<ChainGains, GainError> {
        for_chain(dynamics, chain, q0, dt, axes)
    }
}
