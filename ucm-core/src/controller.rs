//! The controller and its real-time tick.

use alloc::vec;
use alloc::vec::Vec;

use nalgebra::DMatrix;

use crate::error::{InputField, ParamError, TickError};
use crate::linalg::{
    cholesky_in_place, cholesky_solve_in_place, copy, first_non_finite, mat_tr_vec_impl,
    mat_vec_impl,
};
use crate::params::{
    Discretization, ForceSource, StiffnessScheduling, TaskAlpha, UmcParams, VelocitySource,
};
use crate::plugin::{Kinematics, KinematicsDims, NominalInertia, TorqueModel};
use crate::stages::{self, InertiaFactor};

/// The state of one task axis in a tick: which branch of (27) `η_i` took.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AxisMode {
    /// `−ρF⁺ < s_i < −ρF⁻`: `η_i = s_i`, position tracking, `α_i = 1`.
    #[default]
    Position,
    /// `s_i ≤ −ρF⁺`: `η_i = −ρF⁺_i`, the axis pushes in the positive direction and regulates
    /// the force to `F⁺_ref`; `α_i = ρD_en`.
    ForcePositive,
    /// `s_i ≥ −ρF⁻`: `η_i = −ρF⁻_i`, the axis pushes in the negative direction and regulates
    /// the force to `F⁻_ref`; `α_i = ρD_en`.
    ForceNegative,
}

impl AxisMode {
    /// `true` for either force mode (η saturated).
    pub fn is_force(self) -> bool {
        self != AxisMode::Position
    }
}

/// Everything one tick needs, borrowed from the caller. Slices are per joint (`n`) or per task
/// axis (`m`); the task reference `x_ref` has the kinematics' coordinate length.
///
/// Sign convention (paper (1), (8)): `force[i]` is the force the robot exerts on the
/// environment along task axis `i`, positive when the robot presses in the positive direction.
/// `f_pos[i] > 0` is the force to regulate when pressing in the positive direction, `f_neg[i] < 0`
/// the one for the negative direction.
#[derive(Clone, Copy, Debug)]
pub struct TickInput<'a> {
    /// Joint positions `q`, rad or m (length `n`).
    pub q: &'a [f64],
    /// Joint velocities `q̇`, rad/s or m/s (length `n`), measured or estimated.
    pub qd: &'a [f64],
    /// Task reference `x_ref` (length `coords`), m (and a unit quaternion for pose tasks).
    pub x_ref: &'a [f64],
    /// Task reference velocity `ẋ_ref` (length `m`), m/s or rad/s.
    pub xd_ref: &'a [f64],
    /// Task reference acceleration `ẍ_ref` (length `m`), m/s² or rad/s²; fed forward on
    /// axes in position mode.
    pub xdd_ref: &'a [f64],
    /// `F⁺_ref` per task axis, N (N·m), strictly positive.
    pub f_pos: &'a [f64],
    /// `F⁻_ref` per task axis, N (N·m), strictly negative.
    pub f_neg: &'a [f64],
    /// Measured contact force `F_e` per task axis, N (N·m). Required with
    /// [`ForceSource::Measured`]; with [`ForceSource::ReactionObserver`] it is ignored and must
    /// be `None` (so that nothing the caller gives is silently dropped).
    pub force: Option<&'a [f64]>,
    /// The period since the previous tick, s.
    pub dt: f64,
}

/// Where a tick writes its torque and diagnostics. Allocate once with [`Umc::new_output`].
///
/// Fields are public so that the [`stages`](crate::stages) can be called on them directly.
#[derive(Clone, Debug, PartialEq)]
pub struct TickOutput {
    /// Joint torque (force) command `T` of (4) after the torque limit, N·m or N (length `n`).
    pub torque: Vec<f64>,
    /// Task coordinates `x(q)` (length `coords`).
    pub x: Vec<f64>,
    /// Task error `e^x` of (26) (length `m`).
    pub e: Vec<f64>,
    /// Task velocity `ẋ = J q̇` (length `m`).
    pub xd: Vec<f64>,
    /// `s_i = ė_i + c_i e_i` (length `m`).
    pub s: Vec<f64>,
    /// `η^x` of (27) (length `m`).
    pub eta: Vec<f64>,
    /// `σ^x` of (28) (length `m`).
    pub sigma_x: Vec<f64>,
    /// `σ^q = Jᵀσ^x` of (29) (length `n`).
    pub sigma_q: Vec<f64>,
    /// Loop gain `α_i` of (15) per task axis (length `m`).
    pub alpha: Vec<f64>,
    /// Branch of (27) per task axis (length `m`).
    pub mode: Vec<AxisMode>,
    /// The contact force used in (28), measured or estimated, per task axis (length `m`).
    pub force: Vec<f64>,
    /// DOB estimate `T̂_dis` of (3) (length `n`).
    pub t_dis_hat: Vec<f64>,
    /// σ-observer estimate `σ̂_dis` of (21): per task axis in [`TaskAlpha::Consistent`]
    /// (length `m`), per joint in [`TaskAlpha::PaperLiteral`] (length `n`, first `n` entries
    /// of a buffer of length `max(n, m)`).
    pub sigma_dis_hat: Vec<f64>,
    /// Desired task acceleration after the anti-windup speed limit (length `m`); zero in
    /// [`TaskAlpha::PaperLiteral`].
    pub xdd_des: Vec<f64>,
    /// Desired joint acceleration `q̈_des` of (22) (length `n`).
    pub qdd_des: Vec<f64>,
    /// `true` if some joint torque hit its limit this tick.
    pub torque_saturated: bool,
    /// `true` if the saturated-axis speed limit cut the acceleration on some axis this tick.
    pub speed_limited: bool,
}

/// The buffers of a [`TickOutput`] cut to the controller's lengths (`n`, `m`, `coords`, the
/// σ length) once per tick by [`Umc::accept`], after which every slice has the literal length
/// of the size-specialised tick and its uses need no bounds check. Only in inlined code (a
/// view passed by reference to a function that is not inlined is written out to the stack).
pub(crate) struct OutView<'a> {
    pub(crate) torque: &'a mut [f64],
    pub(crate) x: &'a mut [f64],
    pub(crate) e: &'a mut [f64],
    pub(crate) xd: &'a mut [f64],
    pub(crate) s: &'a mut [f64],
    pub(crate) eta: &'a mut [f64],
    pub(crate) sigma_x: &'a mut [f64],
    pub(crate) sigma_q: &'a mut [f64],
    pub(crate) alpha: &'a mut [f64],
    pub(crate) mode: &'a mut [AxisMode],
    pub(crate) force: &'a mut [f64],
    pub(crate) t_dis_hat: &'a mut [f64],
    pub(crate) sigma_dis_hat: &'a mut [f64],
    pub(crate) xdd_des: &'a mut [f64],
    pub(crate) qdd_des: &'a mut [f64],
    pub(crate) torque_saturated: &'a mut bool,
    pub(crate) speed_limited: &'a mut bool,
}

/// `v` if it has exactly `len` entries (then a literal for the code it dominates).
#[inline(always)]
fn exact<T>(v: &mut [T], len: usize) -> Option<&mut [T]> {
    if v.len() == len { Some(v) } else { None }
}

/// [`exact`] for a shared slice.
#[inline(always)]
fn exact_ref<T>(v: &[T], len: usize) -> Option<&[T]> {
    if v.len() == len { Some(v) } else { None }
}

/// The universal motion controller: the model half.
///
/// Generic over the robot's [`Kinematics`] `K`, its [`NominalInertia`] `I`, and an optional
/// [`TorqueModel`] `M` (gravity, Coriolis, friction) used by the reaction force observer and to
/// seed the DOB. Like Pinocchio's `Model`, a `Umc` holds only what does not change while the
/// robot runs (validated parameters, dimensions, the providers) and is never modified by a
/// tick. Everything a tick writes lives in a [`UmcState`] made by [`Umc::new_state`] and owned
/// by the caller (Pinocchio's `Data`). Build once with [`Umc::new`], make the state and the
/// output once, then call [`Umc::step`] every period: only set-up allocates.
pub struct Umc<K, I, M = ()> {
    params: UmcParams,
    kin: K,
    inertia: I,
    model: M,
    dims: KinematicsDims,
    /// `A_n` at `q = 0` if it was valid there (the initial value of every state's inertia).
    a_n0: Option<DMatrix<f64>>,
    /// The parameter vectors the tick reads, copied from `params` into one allocation (see
    /// [`ParamVecs`]), so that one length check per tick covers them all.
    param_vecs: Vec<f64>,
}

/// The per-axis and per-joint parameter vectors the tick reads ([`UmcParams`]' `c`, `k`,
/// `rho`, `d_en`, `soft_start_speed`, `anti_windup.saturated_speed_limit`, `m` entries each,
/// then `torque_limit` and `torque_rate_limit`, `n` each), cut from `Umc::param_vecs` once per
/// tick, at offsets that are literals of the size-specialised tick.
struct ParamVecs<'a> {
    c: &'a [f64],
    k: &'a [f64],
    rho: &'a [f64],
    d_en: &'a [f64],
    soft_start_speed: &'a [f64],
    saturated_speed_limit: &'a [f64],
    torque_limit: &'a [f64],
    torque_rate_limit: &'a [f64],
}

impl<'a> ParamVecs<'a> {
    /// The vectors of `p` in the order of `split` (`p` validated for `n` joints, `m` axes).
    fn collect(p: &UmcParams) -> Vec<f64> {
        let mut v = Vec::new();
        for x in [
            &p.c,
            &p.k,
            &p.rho,
            &p.d_en,
            &p.soft_start_speed,
            &p.anti_windup.saturated_speed_limit,
            &p.torque_limit,
            &p.torque_rate_limit,
        ] {
            v.extend_from_slice(x);
        }
        v
    }

    /// Cuts `v` (made by `collect`) for `n` joints and `m` axes (`None` if its length is not
    /// `6 m + 2 n`).
    #[inline(always)]
    fn split(v: &'a [f64], n: usize, m: usize) -> Option<Self> {
        let v = exact_ref(v, 6 * m + 2 * n)?;
        let (c, v) = v.split_at_checked(m)?;
        let (k, v) = v.split_at_checked(m)?;
        let (rho, v) = v.split_at_checked(m)?;
        let (d_en, v) = v.split_at_checked(m)?;
        let (soft_start_speed, v) = v.split_at_checked(m)?;
        let (saturated_speed_limit, v) = v.split_at_checked(m)?;
        let (torque_limit, torque_rate_limit) = v.split_at_checked(n)?;
        Some(Self {
            c,
            k,
            rho,
            d_en,
            soft_start_speed,
            saturated_speed_limit,
            torque_limit,
            torque_rate_limit,
        })
    }
}

/// The mutable half of a controller: every buffer and every observer memory a tick writes,
/// and the providers' scratch (see [`Kinematics::Scratch`]). Made by [`Umc::new_state`],
/// sized once; a state belongs to the controller that made it
/// ([`TickError::StateBuffers`] otherwise).
pub struct UmcState<K: Kinematics, I: NominalInertia, M: TorqueModel> {
    /// Everything but the `f64` vectors and the Jacobian.
    core: StateCore<K, I, M>,
    /// `J(q)` of the last forward pass (`task × dof`), next to `core` and not in it: the tick
    /// borrows it as one slice of checked length beside the mutable `core`, so that its
    /// uses read no `DMatrix` header and check no length.
    jac: DMatrix<f64>,
    /// The `f64` vectors, one allocation of [`Layout::len`] entries cut by
    /// [`StateVecs::split`].
    arena: Vec<f64>,
}

/// The part of a [`UmcState`] that is not one of its `f64` vectors.
struct StateCore<K: Kinematics, I: NominalInertia, M: TorqueModel> {
    kin_scratch: K::Scratch,
    inertia_scratch: I::Scratch,
    model_scratch: M::Scratch,
    /// The lengths the arena was made for.
    layout: Layout,
    initialized: bool,
    /// `false` after a failed tick: the next tick re-synchronises the finite differences
    /// instead of advancing the observers.
    synced: bool,
    has_model: bool,
    /// Period the filter coefficients were computed for.
    coeff_dt: f64,
    a_rfob: f64,
    inertia: InertiaFactor,
    /// `W` of [`stages::consistent_inverse_factored`] (n × m): `A_n⁻¹ Jᵀ` for a diagonal
    /// `A_n`, `L⁻¹ Jᵀ` with the Cholesky factor `L` otherwise.
    y: DMatrix<f64>,
    /// `J A_n⁻¹ Jᵀ + λ² I`, factored.
    mm: DMatrix<f64>,
    /// `J Jᵀ + λ² I`, factored (RFOB force mapping).
    jj: DMatrix<f64>,
    /// Pole of the velocity estimator's filter.
    a_vel: f64,
    /// The stiffness schedule's poles for `coeff_dt` (see [`StiffnessPoles`]).
    stiffness_poles: StiffnessPoles,
    /// The axis modes of the last good tick ([`UmcParams::rfob_exogenous_acceleration`]).
    mode_prev: Vec<AxisMode>,
    /// `α^q = Jᵀ diag(α^x) J + λ²I`, factored ([`TaskAlpha::PaperLiteral`]; n × n).
    alpha_q: DMatrix<f64>,
    /// The time every task axis has been in position mode (s), for the RFOB friction
    /// correction (see `c_hat` of [`StateVecs`]).
    free_time: f64,
    /// Counts to `hold` between two snapshots of `ĉ` (see `c_snap` of [`StateVecs`]).
    snap_time: f64,
}

/// The error of a Jacobian that a [`Kinematics`] provider resized (kept out of the tick's
/// code).
#[cold]
#[inline(never)]
fn jacobian_shape(jac: &DMatrix<f64>, task: usize, dof: usize) -> TickError {
    TickError::JacobianShape {
        rows: jac.nrows(),
        cols: jac.ncols(),
        task,
        dof,
    }
}

/// The poles of the stiffness schedule's filters for one period `Δt` (dimensionless):
/// `exp(−ω Δt)` of [`StiffnessScheduling`]'s `estimate_bandwidth` (`ae`), `damping_highpass`
/// (`ah`), `damping_velocity_bandwidth` (`av`, 0 without it) and `release_bandwidth` (`ar`).
/// Computed with the other filter coefficients when the period changes, not every tick.
#[derive(Clone, Copy, Debug, Default)]
struct StiffnessPoles {
    ae: f64,
    ah: f64,
    av: f64,
    ar: f64,
}

impl StiffnessPoles {
    fn new(sp: &StiffnessScheduling, dt: f64) -> Self {
        Self {
            ae: libm::exp(-sp.estimate_bandwidth * dt),
            ah: libm::exp(-sp.damping_highpass * dt),
            av: match sp.damping_velocity_bandwidth {
                Some(w) if w.is_finite() => libm::exp(-w * dt),
                _ => 0.0,
            },
            ar: libm::exp(-sp.release_bandwidth * dt),
        }
    }
}

/// The lengths of a [`UmcState`]'s vectors: `n` joints, `m` task axes, `sig` entries of the
/// σ-observer (`m`, or `n` for [`TaskAlpha::PaperLiteral`]) and `sections` entries of the
/// RFOB filter's inner sections (`n (N − 1)`, [`UmcParams::rfob_filter_order`] `N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layout {
    n: usize,
    m: usize,
    sig: usize,
    sections: usize,
}

impl Layout {
    /// The stride of a σ block, `max(n, m)`: unlike `sig` (which depends on the parameters)
    /// a literal in the sized tick, so that every block but the RFOB sections sits at an
    /// offset known at compile time.
    #[inline(always)]
    fn sigma_stride(self) -> usize {
        self.n.max(self.m)
    }

    /// The entries before the RFOB sections (`None` on overflow).
    #[inline(always)]
    fn fixed_len(self) -> Option<usize> {
        let joint = StateVecs::<&[f64]>::PER_JOINT.checked_mul(self.n)?;
        let axis = StateVecs::<&[f64]>::PER_AXIS.checked_mul(self.m)?;
        let sigma = StateVecs::<&[f64]>::PER_SIGMA.checked_mul(self.sigma_stride())?;
        joint.checked_add(axis)?.checked_add(sigma)
    }

    /// The arena's length (`None` on overflow).
    fn len(self) -> Option<usize> {
        let sections = StateVecs::<&[f64]>::PER_SECTIONS.checked_mul(self.sections)?;
        self.fixed_len()?.checked_add(sections)
    }
}

/// A slice that can be cut in two, shared or mutable (for [`StateVecs::split`]).
trait Cut: Sized {
    /// The first `at` entries and the rest, `None` if there are fewer than `at`.
    fn cut(self, at: usize) -> Option<(Self, Self)>;
}

impl Cut for &[f64] {
    #[inline(always)]
    fn cut(self, at: usize) -> Option<(Self, Self)> {
        self.split_at_checked(at)
    }
}

impl Cut for &mut [f64] {
    #[inline(always)]
    fn cut(self, at: usize) -> Option<(Self, Self)> {
        self.split_at_mut_checked(at)
    }
}

/// Declares [`StateVecs`], the named slices of a [`UmcState`]'s arena, from the list of its
/// blocks in arena order, and [`StateVecs::split`].
macro_rules! state_vecs {
    (
        per_joint { $($(#[$jd:meta])* $j:ident,)* }
        per_axis { $($(#[$ad:meta])* $a:ident,)* }
        per_sigma { $($(#[$sd:meta])* $s:ident,)* }
        per_section { $($(#[$xd:meta])* $x:ident,)* }
    ) => {
        /// The `f64` vectors of a [`UmcState`], cut from its one allocation (the arena) once
        /// per tick, so that in the sized tick the offsets are compile-time functions of the
        /// literal `n`, `m` and a single length check covers them.
        ///
        /// Arena layout, in this order: the per-joint blocks (`n` entries each), the per-axis
        /// blocks (`m` each), the σ blocks (stride `max(n, m)`, the first
        /// [`Layout`]`::sig` used), then the RFOB filter sections (`n (N − 1)` each).
        /// `S` is `&[f64]` or `&mut [f64]`.
        struct StateVecs<S> {
            $($(#[$jd])* $j: S,)*
            $($(#[$ad])* $a: S,)*
            $($(#[$sd])* $s: S,)*
            $($(#[$xd])* $x: S,)*
        }

        impl<S: Cut> StateVecs<S> {
            const PER_JOINT: usize = [$(stringify!($j)),*].len();
            const PER_AXIS: usize = [$(stringify!($a)),*].len();
            const PER_SIGMA: usize = [$(stringify!($s)),*].len();
            const PER_SECTIONS: usize = [$(stringify!($x)),*].len();

            /// Cuts an arena of `layout` into its vectors (`None` if it is too short).
            #[inline(always)]
            fn split(arena: S, layout: Layout) -> Option<Self> {
                let Layout { n, m, sig, sections } = layout;
                let stride = layout.sigma_stride();
                let (fixed, rest) = arena.cut(layout.fixed_len()?)?;
                let (joint, fixed) = fixed.cut(Self::PER_JOINT * n)?;
                let (axis, sigma) = fixed.cut(Self::PER_AXIS * m)?;
                $(let ($j, joint) = joint.cut(n)?;)*
                $(let ($a, axis) = axis.cut(m)?;)*
                $(
                    let ($s, sigma) = sigma.cut(stride)?;
                    let ($s, _) = $s.cut(sig)?;
                )*
                $(let ($x, rest) = rest.cut(sections)?;)*
                let _ = (joint, axis, sigma, rest);
                Some(Self {
                    $($j,)*
                    $($a,)*
                    $($s,)*
                    $($x,)*
                })
            }
        }
    };
}

state_vecs! {
    per_joint {
        a_dob,
        qd_prev,
        torque_prev,
        /// The torque before `torque_prev` (for [`VelocitySource::FilteredDifference`]).
        torque_prev2,
        /// The torque the DOB compares the measured acceleration with (filtered like the
        /// velocity estimate).
        torque_ref,
        qdd_meas,
        t_ext_hat,
        /// The unlimited command `A_n q̈_des + T̂_dis` of the last two ticks and its
        /// velocity-consistent filter (as `torque_ref`), for
        /// [`UmcParams::rfob_exogenous_acceleration`].
        torque_cmd_prev,
        torque_cmd_prev2,
        torque_cmd_ref,
        model_buf,
        tmp_n,
        tmp_n2,
        posture,
        t_dis_hat,
        /// The observers' estimates before this tick, restored after a numerical fault (with
        /// `sigma_hold` and `rfob_sections_hold`).
        t_dis_hold,
        t_ext_hold,
        /// The torque applied before this tick, restored after a numerical fault (the safe
        /// torque is rate-limited against it).
        torque_hold,
        /// The joint positions last tick (for `xd_diff`).
        q_last,
        /// RFOB friction correction ([`crate::FrictionAdaptation`]): the learned Coulomb
        /// amplitude `ĉ` per joint (N·m, N), its value before this tick (restored after a
        /// numerical fault), the corrected estimate `T̂_e − ĉ φ` (and `free_time` of the
        /// state, the time every task axis has been in position mode).
        c_hat,
        c_hat_hold,
        t_ext_corr,
        /// Snapshots of `ĉ` taken every `hold` of free motion (the newer and the one before);
        /// a change to force mode rolls `ĉ` back to the older one, so that what was learned
        /// from an impact that happened in position mode is forgotten. `snap_time` of the
        /// state counts to `hold`.
        c_snap,
        c_snap_prev,
    }
    per_axis {
        tmp_m,
        /// Known part of σ̇_dis (16) this tick and last tick (consistent mode).
        known,
        known_prev,
        /// Soft-start offset of the internal reference from the commanded one (task tangent
        /// space).
        offset,
        /// Its rate.
        delta_dot,
        /// Stiffness scheduling, per task axis: the position as the integral of ẋ, its and
        /// the force's low-passes (the high-pass reference), the averaged products `F̃x̃` and
        /// `x̃²`, the estimate `K̂_e`, and the low-passed task velocity (the virtual damping
        /// acts on `ẋ` minus it).
        x_int,
        x_lp,
        f_lp,
        fx_avg,
        ff_avg,
        xx_avg,
        k_hat,
        xd_lp,
        /// The task velocity from the difference of `q_last` and `q`, low-passed
        /// (`StiffnessScheduling::damping_velocity_bandwidth`).
        xd_diff,
    }
    per_sigma {
        /// σ-observer poles for α = 1 and α = ρ D_en (per task axis or per joint).
        a_sigma_free,
        a_sigma_sat,
        /// The poles of this tick's σ-observer, per axis.
        a_sigma,
        sigma_prev,
        /// Acceleration fed to the σ-observer last tick: task (consistent) or joint (literal).
        u_prev,
        sigma_dis_hat,
        /// `sigma_dis_hat` before this tick (see `t_dis_hold`).
        sigma_hold,
    }
    per_section {
        /// The inner sections of an `N`-th order RFOB low-pass
        /// ([`UmcParams::rfob_filter_order`]), `n (N − 1)` entries, and their values before
        /// this tick (restored after a fault).
        rfob_sections,
        rfob_sections_hold,
    }
}

/// The mutable view of a [`UmcState`]'s vectors.
type VecsMut<'a> = StateVecs<&'a mut [f64]>;

impl<K: Kinematics, I: NominalInertia, M: TorqueModel> UmcState<K, I, M> {
    /// The vectors, mutably (`None` only if the arena does not match the layout, which
    /// [`Umc::new_state`] never makes).
    fn vecs_mut(&mut self) -> Option<(&mut StateCore<K, I, M>, VecsMut<'_>)> {
        let v = StateVecs::split(&mut self.arena[..], self.core.layout)?;
        Some((&mut self.core, v))
    }

    /// The vectors, shared.
    fn vecs(&self) -> Option<StateVecs<&[f64]>> {
        StateVecs::split(&self.arena[..], self.core.layout)
    }

    /// Forgets all observer state; the next tick starts as the first one did. The last torque
    /// is kept, so the torque-rate limit stays continuous across a reset.
    pub fn reset(&mut self) {
        let Some((st, v)) = self.vecs_mut() else {
            return;
        };
        st.initialized = false;
        st.synced = false;
        for w in [
            v.t_dis_hat,
            v.t_ext_hat,
            v.rfob_sections,
            v.sigma_dis_hat,
            v.u_prev,
            v.known_prev,
            v.fx_avg,
            v.ff_avg,
            v.xx_avg,
            v.c_hat,
            v.c_snap,
            v.c_snap_prev,
        ] {
            w.fill(0.0);
        }
        st.free_time = 0.0;
        st.snap_time = 0.0;
        // K̂_e back to the nominal stiffness: `xx_avg = 0` makes the next tick use `K_en`.
        v.k_hat.fill(0.0);
    }

    /// Tells the state which torque was applied last tick (when something after the
    /// controller replaced its output), so that the DOB and the torque-rate limit use it.
    /// Ignored if `torque` has the wrong length or a non-finite entry.
    pub fn set_previous_torque(&mut self, torque: &[f64]) {
        if let Some((_, v)) = self.vecs_mut()
            && torque.len() == v.torque_prev.len()
            && torque.iter().all(|t| t.is_finite())
        {
            v.torque_prev.copy_from_slice(torque);
        }
    }

    /// The torque output last tick (N·m, N), the reference of the torque-rate limit.
    pub fn previous_torque(&self) -> &[f64] {
        self.vecs().map_or(&[], |v| v.torque_prev)
    }

    /// The DOB estimate `T̂_dis` of (3) (N·m, N).
    pub fn t_dis_hat(&self) -> &[f64] {
        self.vecs().map_or(&[], |v| v.t_dis_hat)
    }

    /// The Coulomb amplitude correction `ĉ` learned by the RFOB's friction adaptation
    /// ([`crate::FrictionAdaptation`]), per joint, N·m (N); zeros while it is off.
    pub fn rfob_friction_amplitude(&self) -> &[f64] {
        self.vecs().map_or(&[], |v| v.c_hat)
    }

    /// The kinematics provider's scratch.
    pub fn kinematics_scratch(&mut self) -> &mut K::Scratch {
        &mut self.core.kin_scratch
    }
}

impl<K: Kinematics, I: NominalInertia> Umc<K, I, ()> {
    /// Builds a controller without a torque model (the RFOB then removes only `A_n q̈`).
    pub fn new(kin: K, inertia: I, params: UmcParams) -> Result<Self, ParamError> {
        Umc::with_model(kin, inertia, (), params)
    }
}

impl<K: Kinematics, I: NominalInertia, M: TorqueModel> Umc<K, I, M> {
    /// Builds a controller with a [`TorqueModel`]. Validates the parameters against the
    /// kinematics' dimensions and checks a constant `A_n` for symmetry and positive
    /// definiteness (a configuration-dependent one is checked at every tick:
    /// [`TickError::Inertia`]).
    pub fn with_model(kin: K, inertia: I, model: M, params: UmcParams) -> Result<Self, ParamError> {
        let dims = kin.dims();
        params.validate(dims)?;
        if dims.coords < dims.task {
            return Err(ParamError::Coordinates {
                coords: dims.coords,
                task: dims.task,
            });
        }
        let n = dims.dof;
        let q0 = vec![0.0; n];
        let mut a_n = DMatrix::zeros(n, n);
        if inertia.is_from_kinematics() {
            // A_n from the kinematics' own pass (KinematicsInertia); q = 0 may be outside a
            // closed chain's assembly space, so only a provider without inertia is an error.
            let mut ks = kin.new_scratch();
            let mut x = vec![0.0; dims.coords];
            let mut jac = DMatrix::zeros(dims.task, n);
            if kin.forward(&mut ks, &q0, &mut x, &mut jac).is_ok() {
                if !kin.inertia_after_forward(&mut ks, &mut a_n) {
                    return Err(ParamError::InertiaUnavailable);
                }
            } else {
                a_n.fill(f64::NAN);
            }
        } else {
            let mut scratch = inertia.new_scratch();
            inertia.inertia(&mut scratch, &q0, &mut a_n);
        }
        if a_n.shape() != (n, n) {
            return Err(ParamError::InertiaShape {
                rows: a_n.nrows(),
                cols: a_n.ncols(),
                dof: n,
            });
        }
        let mut a_chol = a_n.clone();
        let symmetric = (0..n).all(|i| {
            (0..n).all(|j| {
                let (a, b) = (a_n[(i, j)], a_n[(j, i)]);
                (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
            })
        });
        let valid = symmetric && cholesky_in_place(&mut a_chol);
        if !valid && inertia.is_constant() {
            return Err(ParamError::InertiaNotPositiveDefinite);
        }
        // A configuration-dependent inertia is checked at every tick instead (q = 0 may not
        // even be a valid configuration, e.g. of a closed chain).
        Ok(Self {
            param_vecs: ParamVecs::collect(&params),
            params,
            kin,
            inertia,
            model,
            dims,
            a_n0: valid.then_some(a_n),
        })
    }

    /// The validated parameters.
    pub fn params(&self) -> &UmcParams {
        &self.params
    }

    /// The kinematics' dimensions.
    pub fn dims(&self) -> KinematicsDims {
        self.dims
    }

    /// The kinematics provider.
    pub fn kinematics(&self) -> &K {
        &self.kin
    }

    /// The kinematics provider, mutably (e.g. to change a tool offset between ticks; a tick
    /// itself never changes it).
    pub fn kinematics_mut(&mut self) -> &mut K {
        &mut self.kin
    }

    fn sigma_len(&self) -> usize {
        if self.params.task_alpha == TaskAlpha::PaperLiteral {
            self.dims.dof
        } else {
            self.dims.task
        }
    }

    /// The lengths of the vectors of a state of this controller.
    #[inline(always)]
    fn layout(&self, n: usize, m: usize) -> Layout {
        Layout {
            n,
            m,
            sig: self.sigma_len(),
            sections: n * (self.params.rfob_filter_order - 1),
        }
    }

    /// Allocates a state: every buffer a tick writes, the observers at rest, and the
    /// providers' scratch (`new_scratch` of each). Call once per robot the controller runs;
    /// the first [`step`](Umc::step) on it starts the observers.
    #[must_use]
    pub fn new_state(&self) -> UmcState<K, I, M> {
        let KinematicsDims {
            dof: n, task: m, ..
        } = self.dims;
        let layout = self.layout(n, m);
        let mut inertia = InertiaFactor::new(n);
        if let Some(a_n) = &self.a_n0 {
            inertia.matrix_mut().copy_from(a_n);
        } else {
            inertia.clear();
        }
        // Zero but for a given posture. `len` overflows only for dimensions no allocation
        // could hold.
        let mut arena = vec![0.0; layout.len().unwrap_or(0)];
        if let Some(v) = StateVecs::split(&mut arena[..], layout)
            && let Some(posture) = &self.params.null_space.posture
        {
            v.posture.copy_from_slice(posture);
        }
        UmcState {
            core: StateCore {
                kin_scratch: self.kin.new_scratch(),
                inertia_scratch: self.inertia.new_scratch(),
                model_scratch: self.model.new_scratch(),
                layout,
                initialized: false,
                synced: false,
                has_model: false,
                coeff_dt: f64::NAN,
                a_rfob: 0.0,
                inertia,
                y: DMatrix::zeros(n, m),
                mm: DMatrix::zeros(m, m),
                jj: DMatrix::zeros(m, m),
                a_vel: 0.0,
                stiffness_poles: StiffnessPoles::default(),
                mode_prev: vec![AxisMode::Position; m],
                alpha_q: DMatrix::zeros(n, n),
                free_time: 0.0,
                snap_time: 0.0,
            },
            jac: DMatrix::zeros(m, n),
            arena,
        }
    }

    /// Allocates an output buffer of the right sizes. Call once, reuse every tick.
    #[must_use]
    pub fn new_output(&self) -> TickOutput {
        let KinematicsDims {
            dof: n,
            task: m,
            coords,
        } = self.dims;
        TickOutput {
            torque: vec![0.0; n],
            x: vec![0.0; coords],
            e: vec![0.0; m],
            xd: vec![0.0; m],
            s: vec![0.0; m],
            eta: vec![0.0; m],
            sigma_x: vec![0.0; m],
            sigma_q: vec![0.0; n],
            alpha: vec![1.0; m],
            mode: vec![AxisMode::Position; m],
            force: vec![0.0; m],
            t_dis_hat: vec![0.0; n],
            sigma_dis_hat: vec![0.0; self.sigma_len()],
            xdd_des: vec![0.0; m],
            qdd_des: vec![0.0; n],
            torque_saturated: false,
            speed_limited: false,
        }
    }

    /// `true` if `state` was made by this controller (`n`, `m` are `self.dims`).
    #[inline(always)]
    fn state_fits(&self, state: &UmcState<K, I, M>, n: usize, m: usize) -> bool {
        state.core.layout == self.layout(n, m)
    }

    /// The state's core and vectors, if `state` was made by this controller (the layout of
    /// `n` joints and `m` task axes, `self.dims`).
    #[inline(always)]
    fn state_parts<'s>(
        &self,
        state: &'s mut UmcState<K, I, M>,
        n: usize,
        m: usize,
    ) -> Option<(&'s mut StateCore<K, I, M>, VecsMut<'s>)> {
        if !self.state_fits(state, n, m) {
            return None;
        }
        let v = StateVecs::split(&mut state.arena[..], self.layout(n, m))?;
        Some((&mut state.core, v))
    }

    /// One control period: reads `input`, advances `state`, writes the torque and the
    /// diagnostics into `out`. `self` is not modified.
    ///
    /// On error the observers are not advanced and `out.torque` holds the safe torque of
    /// [`Umc::safe_torque`]; the next good tick re-synchronises the observers' finite
    /// differences. A state made by another controller is rejected
    /// ([`TickError::StateBuffers`], zero torque).
    pub fn step(
        &self,
        state: &mut UmcState<K, I, M>,
        input: &TickInput<'_>,
        out: &mut TickOutput,
    ) -> Result<(), TickError> {
        // The tick compiled for the (task, joint, coordinate) shapes of the shipped robots
        // (those of `linalg`'s fixed sizes), so that every loop has a literal length; any other shape
        // runs the same body with the sizes as variables. Bitwise the same operations.
        match (self.dims.task, self.dims.dof, self.dims.coords) {
            (2, 2, 2) => self.step_sized(state, input, out, 2, 2, 2),
            (3, 6, 3) => self.step_sized(state, input, out, 6, 3, 3),
            (3, 7, 3) => self.step_sized(state, input, out, 7, 3, 3),
            (6, 6, 7) => self.step_sized(state, input, out, 6, 6, 7),
            (6, 7, 7) => self.step_sized(state, input, out, 7, 6, 7),
            (m, n, coords) => self.step_sized(state, input, out, n, m, coords),
        }
    }

    /// [`step`](Umc::step) for `n` joints, `m` task axes and `coords` task coordinates
    /// (`self.dims`).
    #[inline(always)]
    fn step_sized(
        &self,
        state: &mut UmcState<K, I, M>,
        input: &TickInput<'_>,
        out: &mut TickOutput,
        n: usize,
        m: usize,
        coords: usize,
    ) -> Result<(), TickError> {
        // The cold paths (a rejected tick, new filter poles, a numerical fault) take the
        // whole state and cut it themselves: the views `v`, `inp` and `o` of the hot path are
        // never passed to a function that is not inlined, so that they stay in registers
        // (offsets from the arena's base) instead of being written out as ~50 slices every
        // tick.
        if !self.state_fits(state, n, m) {
            out.torque.fill(0.0);
            return Err(TickError::StateBuffers);
        }
        let Some((inp, mut o)) = self.accept(input, out, n, m, coords) else {
            // `accept` is `check(..).is_ok()`; `check` names the first fault.
            let e = self
                .check(input, out)
                .err()
                .unwrap_or(TickError::OutputBuffers);
            return self.reject(state, input, out, e);
        };
        if state.core.coeff_dt != inp.dt {
            self.update_coefficients(state, inp.dt);
        }
        let UmcState {
            core: st,
            jac,
            arena,
        } = &mut *state;
        let Some(mut v) = StateVecs::split(&mut arena[..], self.layout(n, m)) else {
            o.torque.fill(0.0);
            return Err(TickError::StateBuffers);
        };
        v.t_dis_hold.copy_from_slice(v.t_dis_hat);
        v.t_ext_hold.copy_from_slice(v.t_ext_hat);
        copy(v.rfob_sections_hold, v.rfob_sections);
        v.sigma_hold.copy_from_slice(v.sigma_dis_hat);
        v.torque_hold.copy_from_slice(v.torque_prev);
        v.c_hat_hold.copy_from_slice(v.c_hat);
        let r = self.tick(st, jac, &mut v, &inp, &mut o, n, m);
        // `t · 0` is ±0 for a finite `t`, NaN otherwise (`linalg::first_non_finite`).
        let mut acc = 0.0;
        for t in &o.torque[..n] {
            acc += t * 0.0;
        }
        match r {
            Ok(()) if acc == 0.0 => Ok(()),
            Ok(()) => self.numerical_fault(state, input, out),
            Err(e) => self.reject(state, input, out, e),
        }
    }

    /// A tick that failed with error `e` (bad input before it started, or a fault inside
    /// it): the safe torque.
    #[cold]
    #[inline(never)]
    fn reject(
        &self,
        state: &mut UmcState<K, I, M>,
        input: &TickInput<'_>,
        out: &mut TickOutput,
        e: TickError,
    ) -> Result<(), TickError> {
        state.core.synced = false;
        self.safe_torque(state, input.q, input.qd, out);
        Err(e)
    }

    /// A tick whose torque overflowed: the estimates of the last good tick restored.
    #[cold]
    #[inline(never)]
    fn numerical_fault(
        &self,
        state: &mut UmcState<K, I, M>,
        input: &TickInput<'_>,
        out: &mut TickOutput,
    ) -> Result<(), TickError> {
        let Some((st, v)) = self.state_parts(state, self.dims.dof, self.dims.task) else {
            out.torque.fill(0.0);
            return Err(TickError::StateBuffers);
        };
        // Hold the estimates of the last good tick, as after any other fault:
        // the overflow came from this tick's inputs, not from the estimates.
        v.t_dis_hat.copy_from_slice(v.t_dis_hold);
        v.t_ext_hat.copy_from_slice(v.t_ext_hold);
        v.rfob_sections.copy_from_slice(v.rfob_sections_hold);
        v.sigma_dis_hat.copy_from_slice(v.sigma_hold);
        v.torque_prev.copy_from_slice(v.torque_hold);
        v.c_hat.copy_from_slice(v.c_hat_hold);
        st.synced = false;
        for i in 0..v.k_hat.len() {
            let vals = [
                v.x_int[i],
                v.x_lp[i],
                v.f_lp[i],
                v.fx_avg[i],
                v.ff_avg[i],
                v.xx_avg[i],
                v.k_hat[i],
                v.xd_lp[i],
                v.xd_diff[i],
            ];
            if !vals.iter().all(|x| x.is_finite()) {
                for w in [
                    &mut *v.x_int,
                    &mut *v.x_lp,
                    &mut *v.f_lp,
                    &mut *v.fx_avg,
                    &mut *v.ff_avg,
                    &mut *v.xx_avg,
                    &mut *v.k_hat,
                    &mut *v.xd_lp,
                    &mut *v.xd_diff,
                ] {
                    w[i] = 0.0;
                }
            }
        }
        self.safe_torque(state, input.q, input.qd, out);
        Err(TickError::Numerical)
    }

    /// The input and the output cut to `n` joints, `m` task axes and `coords` coordinates
    /// (`self.dims`; literals in the size-specialised tick), exactly when
    /// [`check`](Umc::check) accepts the tick: every length, finiteness, sign and period
    /// condition of `check` (finiteness as one multiply-add per entry without early exits,
    /// [`first_non_finite`]'s test). The lengths are tested for equality once, here, so the
    /// tick's uses of the slices have no bounds checks.
    #[inline(always)]
    fn accept<'i, 'o>(
        &self,
        input: &TickInput<'i>,
        out: &'o mut TickOutput,
        n: usize,
        m: usize,
        coords: usize,
    ) -> Option<(TickInput<'i>, OutView<'o>)> {
        let sig = self.sigma_len();
        let o = OutView {
            torque: exact(&mut out.torque, n)?,
            x: exact(&mut out.x, coords)?,
            e: exact(&mut out.e, m)?,
            xd: exact(&mut out.xd, m)?,
            s: exact(&mut out.s, m)?,
            eta: exact(&mut out.eta, m)?,
            sigma_x: exact(&mut out.sigma_x, m)?,
            sigma_q: exact(&mut out.sigma_q, n)?,
            alpha: exact(&mut out.alpha, m)?,
            mode: exact(&mut out.mode, m)?,
            force: exact(&mut out.force, m)?,
            t_dis_hat: exact(&mut out.t_dis_hat, n)?,
            sigma_dis_hat: exact(&mut out.sigma_dis_hat, sig)?,
            xdd_des: exact(&mut out.xdd_des, m)?,
            qdd_des: exact(&mut out.qdd_des, n)?,
            torque_saturated: &mut out.torque_saturated,
            speed_limited: &mut out.speed_limited,
        };
        let i = TickInput {
            q: exact_ref(input.q, n)?,
            qd: exact_ref(input.qd, n)?,
            x_ref: exact_ref(input.x_ref, coords)?,
            xd_ref: exact_ref(input.xd_ref, m)?,
            xdd_ref: exact_ref(input.xdd_ref, m)?,
            f_pos: exact_ref(input.f_pos, m)?,
            f_neg: exact_ref(input.f_neg, m)?,
            force: match (self.params.force_source, input.force) {
                (ForceSource::Measured, Some(f)) => Some(exact_ref(f, m)?),
                (ForceSource::ReactionObserver { .. }, None) => None,
                _ => return None,
            },
            dt: input.dt,
        };
        let mut acc = 0.0;
        for v in [i.q, i.qd, i.x_ref, i.xd_ref, i.xdd_ref, i.f_pos, i.f_neg] {
            for x in v {
                acc += x * 0.0;
            }
        }
        if let Some(f) = i.force {
            for x in f {
                acc += x * 0.0;
            }
        }
        let mut ok = true;
        for (p, q) in i.f_pos.iter().zip(i.f_neg) {
            ok &= (*p > 0.0) & (*q < 0.0);
        }
        // A NaN period fails `dt > 0`, an infinite one `dt <= MAX`.
        (ok & (acc == 0.0) & (i.dt > 0.0) & (i.dt <= f64::MAX)).then_some((i, o))
    }

    /// `true` exactly when [`check`](Umc::check) accepts the tick ([`accept`](Umc::accept)).
    #[cfg(test)]
    fn input_ok(&self, input: &TickInput<'_>, out: &mut TickOutput, n: usize, m: usize) -> bool {
        self.accept(input, out, n, m, self.dims.coords).is_some()
    }

    fn check(&self, input: &TickInput<'_>, out: &TickOutput) -> Result<(), TickError> {
        let KinematicsDims {
            dof: n,
            task: m,
            coords,
        } = self.dims;
        let fields: [(InputField, &[f64], usize); 7] = [
            (InputField::Q, input.q, n),
            (InputField::Qd, input.qd, n),
            (InputField::XRef, input.x_ref, coords),
            (InputField::XdRef, input.xd_ref, m),
            (InputField::XddRef, input.xdd_ref, m),
            (InputField::ForcePositive, input.f_pos, m),
            (InputField::ForceNegative, input.f_neg, m),
        ];
        let out_ok = out.torque.len() == n
            && out.x.len() == coords
            && [
                &out.e,
                &out.xd,
                &out.s,
                &out.eta,
                &out.sigma_x,
                &out.alpha,
                &out.force,
                &out.xdd_des,
            ]
            .iter()
            .all(|v| v.len() == m)
            && out.mode.len() == m
            && out.sigma_q.len() == n
            && out.t_dis_hat.len() == n
            && out.qdd_des.len() == n
            && out.sigma_dis_hat.len() == self.sigma_len();
        if !out_ok {
            return Err(TickError::OutputBuffers);
        }
        for (field, v, len) in fields {
            if v.len() != len {
                return Err(TickError::WrongLength {
                    field,
                    expected: len,
                    got: v.len(),
                });
            }
            if let Some(index) = first_non_finite(v) {
                return Err(TickError::NotFinite { field, index });
            }
        }
        if let Some(index) = input.f_pos.iter().position(|&f| f <= 0.0) {
            return Err(TickError::ForceSign {
                field: InputField::ForcePositive,
                index,
            });
        }
        if let Some(index) = input.f_neg.iter().position(|&f| f >= 0.0) {
            return Err(TickError::ForceSign {
                field: InputField::ForceNegative,
                index,
            });
        }
        match (self.params.force_source, input.force) {
            (ForceSource::Measured, None) => return Err(TickError::MissingForce),
            (ForceSource::Measured, Some(f)) => {
                if f.len() != m {
                    return Err(TickError::WrongLength {
                        field: InputField::Force,
                        expected: m,
                        got: f.len(),
                    });
                }
                if let Some(index) = first_non_finite(f) {
                    return Err(TickError::NotFinite {
                        field: InputField::Force,
                        index,
                    });
                }
            }
            (ForceSource::ReactionObserver { .. }, Some(_)) => {
                return Err(TickError::UnusedForce);
            }
            (ForceSource::ReactionObserver { .. }, None) => {}
        }
        if !input.dt.is_finite() {
            return Err(TickError::NotFinite {
                field: InputField::Dt,
                index: 0,
            });
        }
        if input.dt <= 0.0 {
            return Err(TickError::Period);
        }
        Ok(())
    }

    /// Writes the safe torque into `out.torque`: gravity compensation from the
    /// [`TorqueModel`] at `(q, 0)` when there is a model and `q` is valid, otherwise the last
    /// disturbance estimate `T̂_dis` held; minus the damping `A_n (b q̇)`
    /// (`b` = [`UmcParams::safe_damping`], non-finite velocities read as zero); clamped to the
    /// torque limit and rate-limited over the nominal period. Always finite. Allocation-free.
    /// The observers are not advanced; the next regular tick re-synchronises them. With a
    /// state of another controller, writes zero.
    pub fn safe_torque(
        &self,
        state: &mut UmcState<K, I, M>,
        q: &[f64],
        qd: &[f64],
        out: &mut TickOutput,
    ) {
        let n = self.dims.dof;
        if out.torque.len() != n {
            return;
        }
        let Some((st, v)) = self.state_parts(state, n, self.dims.task) else {
            out.torque.fill(0.0);
            return;
        };
        st.synced = false;
        v.tmp_n2.fill(0.0);
        let q_ok = q.len() == n && q.iter().all(|x| x.is_finite());
        let modelled = q_ok
            && self
                .model
                .model_torque(&mut st.model_scratch, q, v.tmp_n2, v.model_buf);
        let a_n = st.inertia.matrix();
        // A plug-in may have resized `A_n` (then no damping term: `factor` failed on it).
        let a_ok = a_n.shape() == (n, n);
        for i in 0..n {
            let mut t = 0.0;
            for j in 0..n {
                let qd_j = qd.get(j).copied().filter(|x| x.is_finite()).unwrap_or(0.0);
                if a_ok {
                    t -= a_n[(i, j)] * self.params.safe_damping * qd_j;
                }
            }
            let hold = if modelled {
                v.model_buf[i]
            } else {
                v.t_dis_hat[i]
            };
            if hold.is_finite() {
                t += hold;
            }
            let t = if t.is_finite() { t } else { 0.0 };
            let (lo, hi) = stages::torque_bounds(
                self.params.torque_limit[i],
                self.params.torque_rate_limit[i],
                v.torque_prev[i],
                self.params.dt,
            );
            out.torque[i] = t.clamp(lo, hi);
            v.torque_prev[i] = out.torque[i];
        }
    }

    /// The filter poles for the period `dt` (recomputed only when it changes).
    #[cold]
    #[inline(never)]
    fn update_coefficients(&self, state: &mut UmcState<K, I, M>, dt: f64) {
        let Some((st, v)) = self.state_parts(state, self.dims.dof, self.dims.task) else {
            return;
        };
        st.coeff_dt = dt;
        let p = &self.params;
        let pole = |g: f64| match p.discretization {
            Discretization::Exact => libm::exp(-g * dt),
            Discretization::ForwardEuler => 1.0 - g * dt,
        };
        for (a, &g) in v.a_dob.iter_mut().zip(&p.dob_bandwidth) {
            *a = pole(g);
        }
        if let ForceSource::ReactionObserver { bandwidth } = p.force_source {
            st.a_rfob = pole(bandwidth);
        }
        if let VelocitySource::FilteredDifference { bandwidth } = p.velocity_source {
            // The estimator's own pole is always the exact one (VelocityEstimator).
            st.a_vel = libm::exp(-bandwidth * dt);
        }
        if p.stiffness.enabled {
            st.stiffness_poles = StiffnessPoles::new(&p.stiffness, dt);
        }
        let lit = p.task_alpha == TaskAlpha::PaperLiteral;
        let alpha_sat_lit = literal_alpha_sat(p);
        for i in 0..v.a_sigma_free.len() {
            let g = p.sigma_bandwidth[i];
            let alpha_sat = if lit {
                alpha_sat_lit
            } else {
                p.rho[i] * p.d_en[i]
            };
            v.a_sigma_free[i] = pole(g);
            v.a_sigma_sat[i] = pole(g * alpha_sat);
        }
    }

    /// The tick, stage by stage ([`crate::stages`]); equation numbers are the paper's. `n`
    /// and `m` are `self.dims`' joints and task axes (literals for the shapes of
    /// [`step`](Umc::step)); every buffer is cut to them once.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn tick(
        &self,
        st: &mut StateCore<K, I, M>,
        jac: &mut DMatrix<f64>,
        v: &mut VecsMut<'_>,
        input: &TickInput<'_>,
        out: &mut OutView<'_>,
        n: usize,
        m: usize,
    ) -> Result<(), TickError> {
        let p = &self.params;
        let dt = input.dt;
        let lambda2 = p.singularity_damping * p.singularity_damping;
        let (q, qd) = (&input.q[..n], &input.qd[..n]);
        // `with_model` made `param_vecs` for these lengths.
        let Some(pv) = ParamVecs::split(&self.param_vecs, n, m) else {
            return Err(TickError::StateBuffers);
        };

        // Kinematics: x(q), J(q), e = x ⊖ x_ref (26), ẋ = J q̇.
        self.kin
            .forward(&mut st.kin_scratch, q, out.x, jac)
            .map_err(TickError::Kinematics)?;
        // From here on `J` is this slice (column-major, `m × n`), its length tested once.
        let jac = match exact_ref(jac.as_slice(), m * n) {
            Some(j) if jac.shape() == (m, n) => j,
            _ => return Err(jacobian_shape(jac, m, n)),
        };
        self.kin.task_error(out.x, input.x_ref, &mut out.e[..m]);
        // stages::task_velocity
        mat_vec_impl(jac, m, n, qd, &mut out.xd[..m]);

        // Nominal inertia A_n(q), factored (once if it is constant).
        if !(self.inertia.is_constant() && st.inertia.is_factored()) {
            if self.inertia.is_from_kinematics() {
                // From the frames of the forward pass above (KinematicsInertia).
                if !self
                    .kin
                    .inertia_after_forward(&mut st.kin_scratch, st.inertia.matrix_mut())
                {
                    return Err(TickError::Inertia);
                }
            } else {
                self.inertia
                    .inertia(&mut st.inertia_scratch, q, st.inertia.matrix_mut());
            }
            if !st.inertia.factor() {
                return Err(TickError::Inertia);
            }
        }

        // Advance the observers only over a period measured between two good ticks.
        let advance = st.initialized && st.synced;
        if !st.initialized {
            self.start(st, v, input, out);
        }
        if advance {
            // DOB (3) and the reaction force observer, on the acceleration measured over the
            // last period and the torque that produced it.
            stages::measured_acceleration(qd, &v.qd_prev[..n], dt, &mut v.qdd_meas[..n]);
            st.inertia.mul_sized(&v.qdd_meas[..n], &mut v.tmp_n[..n], n);
            let velocity_pole = match p.velocity_source {
                VelocitySource::Exact => None,
                VelocitySource::FilteredDifference { .. } => Some(st.a_vel),
            };
            stages::torque_reference(
                velocity_pole,
                &v.torque_prev[..n],
                &v.torque_prev2[..n],
                &mut v.torque_ref[..n],
            );
            stages::dob(
                &v.a_dob[..n],
                &v.torque_ref[..n],
                &v.tmp_n[..n],
                &mut v.t_dis_hat[..n],
            );
            if let ForceSource::ReactionObserver { .. } = p.force_source {
                let model = st.has_model
                    && self.model.model_torque(
                        &mut st.model_scratch,
                        input.q,
                        input.qd,
                        v.model_buf,
                    );
                // The RFOB removes the fraction β of A_n q̈ (UmcParams::rfob_inertia_fraction).
                let beta = p.rfob_inertia_fraction;
                if p.rfob_exogenous_acceleration && p.task_alpha == TaskAlpha::Consistent {
                    // (1 − β) Jᵀ Λ ẍ^ff with last tick's factor of M = J A_n⁻¹ Jᵀ + λ²I.
                    for i in 0..m {
                        v.tmp_m[i] = if st.mode_prev[i].is_force() {
                            0.0
                        } else {
                            input.xdd_ref[i]
                        };
                    }
                    stages::solve_task(&st.mm, v.tmp_m);
                    // stages::transpose_map
                    mat_tr_vec_impl(jac, m, n, v.tmp_m, v.tmp_n2);
                    // What the limits took away, filtered like T_ref.
                    stages::torque_reference(
                        velocity_pole,
                        v.torque_cmd_prev,
                        v.torque_cmd_prev2,
                        v.torque_cmd_ref,
                    );
                    for i in 0..v.tmp_n2.len() {
                        let limited = v.torque_ref[i] - v.torque_cmd_ref[i];
                        v.tmp_n2[i] = beta * v.tmp_n[i] + (1.0 - beta) * (v.tmp_n2[i] + limited);
                    }
                } else {
                    for i in 0..v.tmp_n2.len() {
                        v.tmp_n2[i] = beta * v.tmp_n[i];
                    }
                }
                if v.rfob_sections.is_empty() {
                    stages::reaction_observer(
                        st.a_rfob,
                        v.torque_ref,
                        v.tmp_n2,
                        model.then_some(&v.model_buf[..]),
                        v.t_ext_hat,
                    );
                } else {
                    stages::reaction_observer_cascade(
                        st.a_rfob,
                        v.torque_ref,
                        v.tmp_n2,
                        model.then_some(&v.model_buf[..]),
                        v.rfob_sections,
                        v.t_ext_hat,
                    );
                }
            }
        } else {
            // (Re)start the filtered torque from the torque held so far.
            v.torque_ref[..n].copy_from_slice(&v.torque_prev[..n]);
            v.torque_cmd_ref.copy_from_slice(v.torque_prev);
            v.torque_cmd_prev.copy_from_slice(v.torque_prev);
        }

        // Contact force in task space: measured, or F̂ = (J Jᵀ + λ²I)⁻¹ J T̂_e, with T̂_e
        // corrected by the learned Coulomb friction (FrictionAdaptation).
        match input.force {
            Some(f) => out.force[..m].copy_from_slice(&f[..m]),
            None => {
                self.rfob_friction(st, v, input, out.force, advance, dt);
                stages::task_force_sized(
                    jac,
                    &v.t_ext_corr[..n],
                    lambda2,
                    st.jj.as_mut_slice(),
                    &mut out.force[..m],
                    m,
                    n,
                )
                .map_err(TickError::Kinematics)?
            }
        }

        // Attraction force (27)-(28), loop gain (15); σ^q = Jᵀ σ^x (29).
        stages::attraction_force_sized(
            pv.c,
            pv.rho,
            pv.d_en,
            input.xd_ref,
            input.f_pos,
            input.f_neg,
            v.offset,
            v.delta_dot,
            stages::AttractionOut {
                xd: out.xd,
                e: out.e,
                force: out.force,
                s: out.s,
                eta: out.eta,
                mode: out.mode,
                alpha: out.alpha,
                sigma_x: out.sigma_x,
            },
            m,
        );
        if p.stiffness.enabled && p.task_alpha == TaskAlpha::Consistent {
            self.stiffness_schedule(st, jac, v, input, advance, dt, out);
        }
        // stages::transpose_map
        mat_tr_vec_impl(jac, m, n, &out.sigma_x[..m], &mut out.sigma_q[..n]);

        // σ-observer (21) and law (22), then the joint acceleration q̈_des.
        match p.task_alpha {
            TaskAlpha::PaperLiteral => self.sigma_per_joint(st, jac, v, advance, dt, out)?,
            TaskAlpha::Consistent => {
                self.sigma_per_task_axis(v, &pv, input, advance, dt, out, m);
                // q̈_des = J# ẍ_des + N q̈_0, J# = A⁻¹Jᵀ(J A⁻¹ Jᵀ + λ²I)⁻¹.
                stages::consistent_inverse_factored_sized(
                    jac,
                    &st.inertia,
                    lambda2,
                    st.y.as_mut_slice(),
                    st.mm.as_mut_slice(),
                    m,
                    n,
                )
                .map_err(TickError::Kinematics)?;
                let posture = if n > m {
                    let ns = &p.null_space;
                    let posture = &v.posture[..n];
                    for (((t, x), p0), w) in v.tmp_n[..n].iter_mut().zip(q).zip(posture).zip(qd) {
                        *t = -ns.stiffness * (x - p0) - ns.damping * w;
                    }
                    Some(&v.tmp_n[..n])
                } else {
                    None
                };
                stages::resolve_factored_sized(
                    jac,
                    &st.inertia,
                    st.y.as_slice(),
                    st.mm.as_slice(),
                    &out.xdd_des[..m],
                    posture,
                    &mut v.tmp_m[..m],
                    &mut v.tmp_n2[..n],
                    &mut out.qdd_des[..n],
                    m,
                    n,
                );
            }
        }

        // Input force (4): T = A_n q̈_des + T̂_dis, then the torque and torque-rate limits.
        *out.torque_saturated = stages::input_force_sized(
            &st.inertia,
            &out.qdd_des[..n],
            &v.t_dis_hat[..n],
            pv.torque_limit,
            pv.torque_rate_limit,
            &v.torque_prev[..n],
            dt,
            &mut out.torque[..n],
            n,
        );

        self.remember(st, jac, v, &pv, input, out, n, m);
        Ok(())
    }

    /// First tick (and after a reset): seed the DOB from the model, take the posture, start
    /// the soft start from the current error.
    #[inline(always)]
    fn start(
        &self,
        st: &mut StateCore<K, I, M>,
        v: &mut VecsMut<'_>,
        input: &TickInput<'_>,
        out: &OutView<'_>,
    ) {
        let p = &self.params;
        st.has_model =
            self.model
                .model_torque(&mut st.model_scratch, input.q, input.qd, v.model_buf);
        if st.has_model {
            v.t_dis_hat.copy_from_slice(v.model_buf);
        }
        if p.null_space.posture.is_none() {
            v.posture.copy_from_slice(input.q);
        }
        v.q_last.copy_from_slice(input.q);
        for i in 0..self.dims.task {
            v.x_int[i] = 0.0;
            v.x_lp[i] = 0.0;
            v.f_lp[i] = 0.0;
            v.xd_lp[i] = out.xd[i];
            v.xd_diff[i] = out.xd[i];
            v.offset[i] = if p.soft_start_speed[i].is_finite() {
                out.e[i]
            } else {
                0.0
            };
            v.delta_dot[i] = 0.0;
        }
    }

    /// The RFOB's friction correction ([`crate::FrictionAdaptation`]): writes
    /// `t_ext_corr` = `T̂_e − ĉ φ(q̇)` and, in free motion held for `hold`, adapts `ĉ` by
    /// least mean squares on the corrected estimate (which is the model error there).
    #[inline(always)]
    fn rfob_friction(
        &self,
        st: &mut StateCore<K, I, M>,
        v: &mut VecsMut<'_>,
        input: &TickInput<'_>,
        force_prev: &[f64],
        advance: bool,
        dt: f64,
    ) {
        let fa = &self.params.rfob_friction;
        if !fa.enabled {
            copy(v.t_ext_corr, v.t_ext_hat);
            return;
        }
        // Free motion: every axis in position mode for `hold`, and last tick's estimate below
        // a quarter of the smaller force reference on every axis (an impact starts in
        // position mode).
        let quiet = force_prev
            .iter()
            .enumerate()
            .all(|(i, f)| libm::fabs(*f) < 0.25 * input.f_pos[i].min(-input.f_neg[i]));
        let adapt = advance && quiet && st.free_time >= fa.hold;
        let qd = input.qd;
        for i in 0..self.dims.dof {
            let phi = libm::tanh(qd[i] / fa.smoothing);
            let r = v.t_ext_hat[i] - v.c_hat[i] * phi;
            v.t_ext_corr[i] = r;
            // Only where |q̇| ≥ 3ε, φ = ±1: near zero speed φ follows the velocity noise, which
            // the residual also contains (through A_n q̈ = A_n Δq̇/Δt), and the product biases ĉ.
            if adapt && libm::fabs(qd[i]) >= 3.0 * fa.smoothing {
                v.c_hat[i] += fa.rate * dt * r * phi;
            }
        }
    }

    /// Contact-stiffness scheduling ([`crate::StiffnessScheduling`]): `K̂_e` from the
    /// high-passed position and force while an axis presses, then on a force-mode axis with
    /// `K̂_e > K_en` the loop gain `α K̂_e / K_en` and the virtual damping
    /// `D_v = D_en (K̂_e / K_en − 1)` on the high-passed velocity in σ.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn stiffness_schedule(
        &self,
        st: &mut StateCore<K, I, M>,
        jac: &[f64],
        v: &mut VecsMut<'_>,
        input: &TickInput<'_>,
        advance: bool,
        dt: f64,
        out: &mut OutView<'_>,
    ) {
        let p = &self.params;
        let sp = &p.stiffness;
        let StiffnessPoles { ae, ah, av, ar } = st.stiffness_poles;
        for i in 0..self.dims.task {
            let xd_d = match sp.damping_velocity_bandwidth {
                Some(_) if advance => {
                    let mut dx = 0.0;
                    for j in 0..self.dims.dof {
                        dx += jac[i + j * self.dims.task] * (input.q[j] - v.q_last[j]);
                    }
                    av * v.xd_diff[i] + (1.0 - av) * dx / dt
                }
                _ => out.xd[i],
            };
            v.xd_diff[i] = xd_d;
            let k_en = sp.nominal[i];
            if v.k_hat[i] < k_en {
                v.k_hat[i] = k_en;
            }
            // The position along the axis as the integral of ẋ (only its changes matter;
            // this works in any task tangent space).
            v.x_int[i] += out.xd[i] * dt;
            let xt = v.x_int[i] - v.x_lp[i];
            let ft = out.force[i] - v.f_lp[i];
            v.x_lp[i] = ae * v.x_lp[i] + (1.0 - ae) * v.x_int[i];
            v.f_lp[i] = ae * v.f_lp[i] + (1.0 - ae) * out.force[i];
            let pressing = match out.mode[i] {
                AxisMode::ForcePositive => out.force[i] > 0.25 * input.f_pos[i],
                AxisMode::ForceNegative => out.force[i] < 0.25 * input.f_neg[i],
                AxisMode::Position => false,
            };
            if advance && pressing {
                v.fx_avg[i] = ae * v.fx_avg[i] + (1.0 - ae) * ft * xt;
                v.ff_avg[i] = ae * v.ff_avg[i] + (1.0 - ae) * ft * ft;
                v.xx_avg[i] = ae * v.xx_avg[i] + (1.0 - ae) * xt * xt;
                if v.xx_avg[i] > STIFFNESS_MIN_EXCITATION {
                    v.k_hat[i] =
                        stiffness_estimate(sp, k_en, v.fx_avg[i], v.xx_avg[i], v.ff_avg[i]);
                }
            } else if advance && out.mode[i].is_force() && sp.release_bandwidth > 0.0 {
                // Contact lost in force mode: back towards K_en.
                v.k_hat[i] = k_en + ar * (v.k_hat[i] - k_en);
            }
            let hp = xd_d - v.xd_lp[i];
            v.xd_lp[i] = ah * v.xd_lp[i] + (1.0 - ah) * xd_d;
            let inv_f = v.k_hat[i] / k_en;
            if out.mode[i].is_force() && inv_f > 1.0 {
                out.alpha[i] *= inv_f;
                out.sigma_x[i] += p.rho[i] * p.d_en[i] * sp.damping_scale * (inv_f - 1.0) * hp;
            }
        }
        v.q_last.copy_from_slice(input.q);
    }

    /// [`TaskAlpha::PaperLiteral`]: (21)-(22) on σ^q per joint, with the configuration-space
    /// loop gain α^q = Jᵀ diag(α^x) J (the loop gain from q̈ to σ̇^q = Jᵀσ̇^x; with α^q = ᾱ I
    /// the σ-observer absorbs a gain error of 1/λ(JᵀJ) ≈ 45 on the pantograph and the loop
    /// diverged in contact, docs/simulation.md, "The paper's algorithm").
    #[inline(always)]
    fn sigma_per_joint(
        &self,
        st: &mut StateCore<K, I, M>,
        jac: &[f64],
        v: &mut VecsMut<'_>,
        advance: bool,
        dt: f64,
        out: &mut OutView<'_>,
    ) -> Result<(), TickError> {
        let p = &self.params;
        let (n, m) = (self.dims.dof, self.dims.task);
        let any_sat = out.mode.iter().any(|m| m.is_force());
        let lambda2 = p.singularity_damping * p.singularity_damping;
        for r in 0..n {
            for c in 0..n {
                let mut v = 0.0;
                for k in 0..m {
                    v += jac[k + r * m] * out.alpha[k] * jac[k + c * m];
                }
                st.alpha_q[(r, c)] = v + if r == c { lambda2 } else { 0.0 };
            }
        }
        if !cholesky_in_place(&mut st.alpha_q) {
            return Err(TickError::Kinematics(
                crate::plugin::KinematicsFault::Singular,
            ));
        }
        for i in 0..n {
            v.tmp_n[i] = (out.sigma_q[i] - v.sigma_prev[i]) / dt;
            v.tmp_n2[i] = stages::psi(p.law, p.k[i], out.sigma_q[i]);
        }
        cholesky_solve_in_place(&st.alpha_q, v.tmp_n);
        cholesky_solve_in_place(&st.alpha_q, v.tmp_n2);
        for i in 0..n {
            if advance {
                let a = if any_sat {
                    v.a_sigma_sat[i]
                } else {
                    v.a_sigma_free[i]
                };
                let d = v.u_prev[i] - v.tmp_n[i];
                v.sigma_dis_hat[i] = a * v.sigma_dis_hat[i] + (1.0 - a) * d;
            }
            // (22): q̈_des = σ̂_dis − (α^q)⁻¹ Ψ(σ^q), K per joint.
            out.qdd_des[i] = v.sigma_dis_hat[i] - v.tmp_n2[i];
        }
        v.sigma_prev.copy_from_slice(out.sigma_q);
        out.xdd_des.fill(0.0);
        *out.speed_limited = false;
        Ok(())
    }

    /// [`TaskAlpha::Consistent`]: (16) fed forward, (21)-(22) per task axis with α^x, the
    /// anti-windup speed limit; writes `out.xdd_des`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn sigma_per_task_axis(
        &self,
        v: &mut VecsMut<'_>,
        pv: &ParamVecs<'_>,
        input: &TickInput<'_>,
        advance: bool,
        dt: f64,
        out: &mut OutView<'_>,
        m: usize,
    ) {
        let p = &self.params;
        let mode = &out.mode[..m];
        stages::known_part(
            pv.c,
            mode,
            &out.xd[..m],
            &input.xd_ref[..m],
            &input.xdd_ref[..m],
            &v.delta_dot[..m],
            &mut v.known[..m],
        );
        let (free, sat) = (&v.a_sigma_free[..m], &v.a_sigma_sat[..m]);
        for (((a, md), f), s) in v.a_sigma[..m].iter_mut().zip(mode).zip(free).zip(sat) {
            *a = if md.is_force() { *s } else { *f };
        }
        if advance {
            stages::sigma_observer(
                &v.a_sigma[..m],
                &out.alpha[..m],
                &v.u_prev[..m],
                Some(&v.known_prev[..m]),
                &out.sigma_x[..m],
                &v.sigma_prev[..m],
                dt,
                &mut v.sigma_dis_hat[..m],
            );
        }
        stages::control_law(
            p.law,
            pv.k,
            &out.sigma_x[..m],
            &out.alpha[..m],
            Some(&v.known[..m]),
            &v.sigma_dis_hat[..m],
            &mut out.xdd_des[..m],
        );
        *out.speed_limited = stages::saturated_speed_limit(
            pv.saturated_speed_limit,
            p.anti_windup.governor_bandwidth,
            &out.mode[..m],
            &out.xd[..m],
            &mut out.xdd_des[..m],
        );
        v.known_prev[..m].copy_from_slice(&v.known[..m]);
        v.sigma_prev[..m].copy_from_slice(&out.sigma_x[..m]);
    }

    /// End of a good tick: the acceleration the σ-observer is fed next tick (anti-windup: the
    /// one the saturated torque produces, q̈ = A_n⁻¹(T_sat − T̂_dis)), the torques and velocity
    /// the DOB differentiates, the soft-start offset, the diagnostics.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn remember(
        &self,
        st: &mut StateCore<K, I, M>,
        jac: &[f64],
        v: &mut VecsMut<'_>,
        pv: &ParamVecs<'_>,
        input: &TickInput<'_>,
        out: &mut OutView<'_>,
        n: usize,
        m: usize,
    ) {
        let p = &self.params;
        let lit = p.task_alpha == TaskAlpha::PaperLiteral;
        let applied = p.anti_windup.observe_applied_acceleration && *out.torque_saturated;
        let tmp = &mut v.tmp_n[..n];
        if applied {
            for ((t, u), d) in tmp.iter_mut().zip(&out.torque[..n]).zip(&v.t_dis_hat[..n]) {
                *t = u - d;
            }
            st.inertia.solve_sized(tmp, n);
        } else {
            tmp.copy_from_slice(&out.qdd_des[..n]);
        }
        if lit {
            v.u_prev[..n].copy_from_slice(tmp);
        } else if applied {
            mat_vec_impl(jac, m, n, tmp, &mut v.u_prev[..m]);
        } else {
            v.u_prev[..m].copy_from_slice(&out.xdd_des[..m]);
        }

        if p.rfob_exogenous_acceleration
            && matches!(p.force_source, ForceSource::ReactionObserver { .. })
        {
            // This tick's modes, read by the exogenous term next tick (only there).
            st.mode_prev.copy_from_slice(out.mode);
            // The unlimited command T^cmd = A_n q̈_des + T̂_dis of this tick.
            copy(v.torque_cmd_prev2, v.torque_cmd_prev);
            st.inertia.mul(out.qdd_des, v.torque_cmd_prev);
            for i in 0..n {
                v.torque_cmd_prev[i] += v.t_dis_hat[i];
            }
        }
        v.torque_prev2[..n].copy_from_slice(&v.torque_prev[..n]);
        v.torque_prev[..n].copy_from_slice(&out.torque[..n]);
        v.qd_prev[..n].copy_from_slice(&input.qd[..n]);
        // Soft start: δ̈ = −2ωδ̇ − ω²δ, |δ̇| ≤ v (semi-implicit Euler; ωΔt < 1 is validated).
        let w = p.soft_start_bandwidth;
        let dt = input.dt;
        let speed = &pv.soft_start_speed[..m];
        for ((offset, delta_dot), &v) in v.offset[..m]
            .iter_mut()
            .zip(&mut v.delta_dot[..m])
            .zip(speed)
        {
            if *offset == 0.0 && *delta_dot == 0.0 {
                continue;
            }
            let acc = -2.0 * w * *delta_dot - w * w * *offset;
            *delta_dot = (*delta_dot + acc * dt).clamp(-v, v);
            *offset += *delta_dot * dt;
            if offset.abs() < 1e-12 && delta_dot.abs() < 1e-9 {
                *offset = 0.0;
                *delta_dot = 0.0;
            }
        }
        if out.mode[..m].iter().all(|m| !m.is_force()) {
            st.free_time += dt;
            st.snap_time += dt;
            if st.snap_time >= p.rfob_friction.hold {
                st.snap_time = 0.0;
                v.c_snap_prev.copy_from_slice(v.c_snap);
                v.c_snap.copy_from_slice(v.c_hat);
            }
        } else {
            if st.free_time > 0.0 {
                // Free motion just ended: forget what the last `hold`…2 `hold` taught.
                v.c_hat.copy_from_slice(v.c_snap_prev);
                v.c_snap.copy_from_slice(v.c_snap_prev);
            }
            st.free_time = 0.0;
            st.snap_time = 0.0;
        }
        st.initialized = true;
        st.synced = true;
        let sig = if lit { n } else { m };
        out.t_dis_hat[..n].copy_from_slice(&v.t_dis_hat[..n]);
        out.sigma_dis_hat[..sig].copy_from_slice(&v.sigma_dis_hat[..sig]);
    }
}

/// The stiffness estimate of [`crate::StiffnessScheduling`] from the averaged products
/// `fx = LPF(F̃ x̃)`, `xx = LPF(x̃²)` and `ff = LPF(F̃²)` by its
/// [`crate::StiffnessRegression`], clamped to `[K_en, max_ratio K_en]` (`K_en` where the
/// regression divides by zero or is not positive).
fn stiffness_estimate(
    sp: &crate::StiffnessScheduling,
    k_en: f64,
    fx: f64,
    xx: f64,
    ff: f64,
) -> f64 {
    let k = match sp.regression {
        crate::StiffnessRegression::ForceOnPosition => fx / xx,
        crate::StiffnessRegression::PositionOnForce => ff / fx,
        crate::StiffnessRegression::Geometric => {
            if fx > 0.0 {
                libm::sqrt(ff / xx)
            } else {
                0.0
            }
        }
    };
    if k.is_finite() {
        k.clamp(k_en, k_en * sp.max_ratio)
    } else {
        k_en
    }
}

/// `x̃²` (task unit²) the stiffness estimate needs before it is used: (2 µm)², about two encoder
/// counts of the pantograph at its end effector.
const STIFFNESS_MIN_EXCITATION: f64 = 4e-12;

/// `ᾱ` of [`TaskAlpha::PaperLiteral`] while some axis is saturated: the largest `ρ_i D_en,i`.
fn literal_alpha_sat(p: &UmcParams) -> f64 {
    p.rho
        .iter()
        .zip(&p.d_en)
        .map(|(r, d)| r * d)
        .fold(f64::MIN_POSITIVE, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugin::{ConstantInertia, JointSpace};

    type Case = ([Vec<f64>; 8], bool, f64, Option<usize>);

    /// A controller on `n` joints in joint space with a diagonal inertia of 0.5 kg·m², and the
    /// RFOB (300 rad/s) instead of the force input if `rfob`.
    fn joint_space(n: usize, mut p: UmcParams, rfob: bool) -> Umc<JointSpace, ConstantInertia> {
        if rfob {
            p.force_source = ForceSource::ReactionObserver { bandwidth: 300.0 };
        }
        Umc::new(
            JointSpace { dof: n },
            ConstantInertia::diagonal(&vec![0.5; n]),
            p,
        )
        .unwrap()
    }

    /// Every faulty input `check` names, and the good one, in a shape of the size-specialised
    /// tick (2 joints) and one of the variable-size body (4 joints), with either force source:
    /// `input_ok` accepts exactly what `check` accepts, and `step` returns `check`'s error.
    #[test]
    fn the_combined_input_check_is_check() {
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, 1.0];
        for n in [2, 4] {
            for rfob in [false, true] {
                let umc = joint_space(n, UmcParams::new(n, n), rfob);
                let mut state = umc.new_state();
                let good = [
                    vec![0.1; n],
                    vec![0.2; n],
                    vec![0.0; n],
                    vec![0.0; n],
                    vec![0.0; n],
                    vec![2.0; n],
                    vec![-2.0; n],
                    vec![0.5; n],
                ];
                // (the eight input vectors, force given, dt, output buffer made wrong)
                let mut cases: Vec<Case> = Vec::new();
                for dt in [
                    200e-6,
                    f64::NAN,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    0.0,
                    -1e-3,
                ] {
                    for force in [false, true] {
                        cases.push((good.clone(), force, dt, None));
                    }
                }
                for field in 0..8 {
                    for i in 0..n {
                        for &x in &bad {
                            let mut v = good.clone();
                            v[field][i] = x;
                            cases.push((v, !rfob, 200e-6, None));
                        }
                    }
                    for len in [n - 1, n + 1] {
                        let mut v = good.clone();
                        v[field].resize(len, 1.0);
                        cases.push((v, !rfob, 200e-6, None));
                    }
                }
                for o in 0..17 {
                    cases.push((good.clone(), !rfob, 200e-6, Some(o)));
                }
                let mut accepted = 0;
                for (v, force, dt, short_output) in cases {
                    let mut out = umc.new_output();
                    if let Some(o) = short_output {
                        let TickOutput {
                            torque,
                            x,
                            e,
                            xd,
                            s,
                            eta,
                            sigma_x,
                            sigma_q,
                            alpha,
                            mode,
                            force,
                            t_dis_hat,
                            sigma_dis_hat,
                            xdd_des,
                            qdd_des,
                            ..
                        } = &mut out;
                        let vecs = [
                            torque,
                            x,
                            e,
                            xd,
                            s,
                            eta,
                            sigma_x,
                            sigma_q,
                            alpha,
                            force,
                            t_dis_hat,
                            sigma_dis_hat,
                            xdd_des,
                            qdd_des,
                        ];
                        match o {
                            14 => mode.push(AxisMode::Position),
                            15 => {
                                mode.pop();
                            }
                            16 => {}
                            o => {
                                vecs.into_iter().nth(o).unwrap().push(0.0);
                            }
                        }
                    }
                    let input = TickInput {
                        q: &v[0],
                        qd: &v[1],
                        x_ref: &v[2],
                        xd_ref: &v[3],
                        xdd_ref: &v[4],
                        f_pos: &v[5],
                        f_neg: &v[6],
                        force: force.then_some(&v[7][..]),
                        dt,
                    };
                    let checked = umc.check(&input, &out);
                    assert_eq!(
                        umc.input_ok(&input, &mut out, n, n),
                        checked.is_ok(),
                        "{input:?}"
                    );
                    let stepped = umc.step(&mut state, &input, &mut out);
                    if checked.is_ok() {
                        accepted += 1;
                        assert!(stepped.is_ok(), "{input:?}: {stepped:?}");
                    } else {
                        assert_eq!(stepped, checked, "{input:?}");
                    }
                }
                // The good input with the right force option, and the `0.0`/`±1.0` values
                // that are valid where they are (q, q̇, the references, the force).
                assert!(accepted > 1, "n = {n}");
            }
        }
    }

    /// The coefficients kept for the last period (the observers' and filters' poles, the
    /// stiffness schedule's) are the ones a fresh computation gives: a controller that sees a
    /// jittering period ticks bit for bit like one forced to recompute them every tick.
    #[test]
    fn kept_coefficients_follow_the_period() {
        for (n, rfob) in [(2, false), (2, true), (4, false)] {
            let mut p = UmcParams::new(n, n);
            p.stiffness.enabled = true;
            p.stiffness.nominal = vec![5000.0; n];
            p.stiffness.release_bandwidth = 20.0;
            p.stiffness.damping_velocity_bandwidth = Some(300.0);
            p.velocity_source = VelocitySource::FilteredDifference { bandwidth: 400.0 };
            let umc = joint_space(n, p, rfob);
            let (mut kept, mut fresh) = (umc.new_state(), umc.new_state());
            let (mut out_kept, mut out_fresh) = (umc.new_output(), umc.new_output());
            let periods = [200e-6, 200e-6, 300e-6, 100e-6, 200e-6, 250e-6];
            let mut force_ticks = 0;
            for k in 0..600 {
                let t = k as f64 * 2e-4;
                let q: Vec<f64> = (0..n)
                    .map(|i| 0.01 * (t * (3.0 + i as f64)).sin())
                    .collect();
                let qd: Vec<f64> = (0..n)
                    .map(|i| 0.02 * (t * (5.0 + i as f64)).cos())
                    .collect();
                // Pressing harder than the nominal stiffness would explain, then released.
                let f: Vec<f64> = (0..n)
                    .map(|i| {
                        if (k / 150) % 2 == 0 {
                            3.0 + 200.0 * q[i]
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let zero = vec![0.0; n];
                let input = TickInput {
                    q: &q,
                    qd: &qd,
                    x_ref: &zero,
                    xd_ref: &zero,
                    xdd_ref: &zero,
                    f_pos: &vec![2.0; n],
                    f_neg: &vec![-2.0; n],
                    force: (!rfob).then_some(&f[..]),
                    dt: periods[k % periods.len()],
                };
                fresh.core.coeff_dt = f64::NAN;
                let a = umc.step(&mut kept, &input, &mut out_kept);
                let b = umc.step(&mut fresh, &input, &mut out_fresh);
                assert_eq!(a, b, "tick {k}");
                let bits = |o: &TickOutput| {
                    let mut v: Vec<u64> = Vec::new();
                    for x in [
                        &o.torque,
                        &o.xd,
                        &o.alpha,
                        &o.sigma_q,
                        &o.t_dis_hat,
                        &o.force,
                    ] {
                        v.extend(x.iter().map(|x| x.to_bits()));
                    }
                    v
                };
                assert_eq!(
                    bits(&out_kept),
                    bits(&out_fresh),
                    "n {n}, rfob {rfob}, tick {k}"
                );
                let (sp, dt) = (&umc.params().stiffness, input.dt);
                let sp_kept = kept.core.stiffness_poles;
                assert_eq!(
                    sp_kept.ae,
                    libm::exp(-sp.estimate_bandwidth * dt),
                    "tick {k}"
                );
                assert_eq!(sp_kept.ah, libm::exp(-sp.damping_highpass * dt), "tick {k}");
                assert_eq!(sp_kept.av, libm::exp(-300.0 * dt), "tick {k}");
                assert_eq!(
                    sp_kept.ar,
                    libm::exp(-sp.release_bandwidth * dt),
                    "tick {k}"
                );
                force_ticks += usize::from(out_kept.mode.iter().any(|m| m.is_force()));
            }
            // The schedule's pressing and releasing branches were both reached.
            assert!(force_ticks > 50 && force_ticks < 550, "{force_ticks}");
        }
    }
}
