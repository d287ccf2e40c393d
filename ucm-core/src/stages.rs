//! The tick in stages: one plain function per equation group of the paper, each on borrowed
//! buffers, allocation-free. [`crate::Umc::step`] is the list of these calls; the baseline
//! controllers of `ucm-robots` call the same functions (the DOB, the velocity-consistent torque
//! filter, the dynamically consistent resolution with its null space, the input (4)).
//!
//! | stage | paper |
//! |---|---|
//! | [`measured_acceleration`], [`torque_reference`], [`dob`] | (3) |
//! | [`reaction_observer`], [`task_force`] | RFOB, $F_e = J^{T\#} T_e$ |
//! | [`task_velocity`], [`transpose_map`] | (26), (29) |
//! | [`attraction_force`] | (27)-(28), α (15) |
//! | [`known_part`], [`sigma_observer`], [`control_law`], [`saturated_speed_limit`] | (16), (21), (22)-(25) |
//! | [`InertiaFactor`], [`consistent_inverse`], [`consistent_inverse_factored`], [`solve_task`], [`resolve`], [`resolve_factored`], [`null_space_torque`] | $\ddot q^{des} = J^\#\ddot x^{des} + N\ddot q_0$ |
//! | [`input_force`] | (4) with limits |
//!
//! Every function reads and writes only the slices it is given; lengths are the caller's
//! responsibility (the controller checks them once per tick). A slice longer than needed is
//! read up to the documented length.

use nalgebra::DMatrix;

use crate::controller::{AxisMode, TickOutput};
use crate::linalg::{
    cholesky_backward_impl, cholesky_forward_impl, cholesky_impl, cholesky_in_place,
    cholesky_solve_impl, cholesky_solve_in_place, copy, fixed_size2, gram_lower, gram_lower_impl,
    gram_tr_lower_impl, is_diagonal, mat_tr_vec, mat_vec, mat_vec_impl,
};
use crate::params::{ConvergenceLaw, UmcParams};
use crate::plugin::KinematicsFault;

/// The measured joint acceleration over the last period, $\ddot q_k = (\dot q_k - \dot
/// q_{k-1})/\Delta t$ (rad/s², m/s²), the acceleration the DOB (3) compares with the torque.
#[inline(always)]
pub fn measured_acceleration(qd: &[f64], qd_prev: &[f64], dt: f64, qdd: &mut [f64]) {
    for ((a, v), p) in qdd.iter_mut().zip(qd).zip(qd_prev) {
        *a = (v - p) / dt;
    }
}

/// The torque the DOB compares the measured acceleration with (N·m, N).
///
/// With an exact velocity (`velocity_pole = None`) it is the torque applied over the last
/// period, $T_{ref} = T_{k-1}$. With a velocity from a filtered difference of pole
/// $a_v = e^{-\omega_v\Delta t}$ (`Some(a_v)`), the acceleration seen is the true one through
/// that low-pass, so the torque goes through the same filter (velocity-consistent DOB):
/// $T_{ref} \leftarrow a_v T_{ref} + (1 - a_v)\tfrac12(T_{k-1} + T_{k-2})$.
#[inline(always)]
pub fn torque_reference(
    velocity_pole: Option<f64>,
    torque_prev: &[f64],
    torque_prev2: &[f64],
    torque_ref: &mut [f64],
) {
    match velocity_pole {
        None => {
            for (r, t) in torque_ref.iter_mut().zip(torque_prev) {
                *r = *t;
            }
        }
        Some(a) => {
            for ((r, t1), t2) in torque_ref.iter_mut().zip(torque_prev).zip(torque_prev2) {
                let mean = 0.5 * (t1 + t2);
                *r = a * *r + (1.0 - a) * mean;
            }
        }
    }
}

/// Disturbance observer (3), as the first-order low-pass it is equivalent to:
///
/// $$\hat T^{dis}_k = a\,\hat T^{dis}_{k-1} + (1-a)\,(T_{ref} - A_n\ddot q_k)$$
///
/// with the pole $a = e^{-g_d\Delta t}$ (exact) or $1 - g_d\Delta t$ (forward Euler of (3))
/// per joint in `pole`, and `an_qdd` $= A_n\ddot q_k$ (N·m, N).
#[inline(always)]
pub fn dob(pole: &[f64], torque_ref: &[f64], an_qdd: &[f64], t_dis_hat: &mut [f64]) {
    for (((t, &a), r), m) in t_dis_hat.iter_mut().zip(pole).zip(torque_ref).zip(an_qdd) {
        let d = r - m;
        *t = a * *t + (1.0 - a) * d;
    }
}

/// Reaction force observer: the DOB's disturbance minus the modelled torques,
///
/// $$\hat T^{e}_k = a\,\hat T^{e}_{k-1} + (1-a)\,(T_{ref} - A_n\ddot q_k - T_{model})$$
///
/// (N·m, N), with one pole `pole` for every joint and `model` = `None` when there is no
/// [`crate::TorqueModel`].
#[inline]
pub fn reaction_observer(
    pole: f64,
    torque_ref: &[f64],
    an_qdd: &[f64],
    model: Option<&[f64]>,
    t_ext_hat: &mut [f64],
) {
    for (i, t) in t_ext_hat.iter_mut().enumerate() {
        let m = model.map_or(0.0, |m| m[i]);
        let d = torque_ref[i] - an_qdd[i] - m;
        *t = pole * *t + (1.0 - pole) * d;
    }
}

/// Reaction force observer with an `N`-th order low-pass ([`crate::UmcParams::rfob_filter_order`]):
/// the residual of [`reaction_observer`] through `N` identical first-order sections of pole `a`,
///
/// $$z^{(1)}_k = a z^{(1)}_{k-1} + (1-a)(T_{ref} - A_n\ddot q_k - T_{model}),\quad
/// z^{(j)}_k = a z^{(j)}_{k-1} + (1-a) z^{(j-1)}_k,\quad \hat T^e_k = z^{(N)}_k$$
///
/// (N·m, N). `sections` holds `z^{(1)} … z^{(N−1)}` joint-major (`n (N − 1)` entries; empty for
/// `N = 1`, which is [`reaction_observer`] exactly); `t_ext_hat` is `z^{(N)}`.
#[inline]
pub fn reaction_observer_cascade(
    pole: f64,
    torque_ref: &[f64],
    an_qdd: &[f64],
    model: Option<&[f64]>,
    sections: &mut [f64],
    t_ext_hat: &mut [f64],
) {
    let n = t_ext_hat.len();
    let inner = sections.len().checked_div(n).unwrap_or(0);
    for (i, t) in t_ext_hat.iter_mut().enumerate() {
        let m = model.map_or(0.0, |m| m[i]);
        let mut u = torque_ref[i] - an_qdd[i] - m;
        for z in sections[i * inner..(i + 1) * inner].iter_mut() {
            *z = pole * *z + (1.0 - pole) * u;
            u = *z;
        }
        *t = pole * *t + (1.0 - pole) * u;
    }
}

/// Maps an estimated joint torque to the task: $\hat F = (JJ^T + \lambda^2 I)^{-1} J \hat T^e$
/// (N, N·m). The lower triangle of `jj` (`m × m`) is overwritten with the factor (the strict
/// upper triangle is not used).
///
/// # Errors
/// [`KinematicsFault::Singular`] if $JJ^T + \lambda^2 I$ is not positive definite.
#[inline]
pub fn task_force(
    jac: &DMatrix<f64>,
    t_ext_hat: &[f64],
    lambda2: f64,
    jj: &mut DMatrix<f64>,
    force: &mut [f64],
) -> Result<(), KinematicsFault> {
    gram_lower(jac, None, lambda2, jj);
    if !cholesky_in_place(jj) {
        return Err(KinematicsFault::Singular);
    }
    mat_vec(jac, t_ext_hat, force);
    cholesky_solve_in_place(jj, force);
    Ok(())
}

/// [`task_force`] on the column-major storage of `jac` (`m × n`) and `jj` (`m × m`), with
/// the shape given (a literal in [`crate::Umc::step`]'s size-specialised tick): the same
/// operations in the same order.
#[inline(always)]
pub(crate) fn task_force_sized(
    js: &[f64],
    t_ext_hat: &[f64],
    lambda2: f64,
    jjs: &mut [f64],
    force: &mut [f64],
    m: usize,
    n: usize,
) -> Result<(), KinematicsFault> {
    gram_lower_impl(js, None, m, n, lambda2, jjs);
    if !cholesky_impl(jjs, m) {
        return Err(KinematicsFault::Singular);
    }
    mat_vec_impl(js, m, n, t_ext_hat, force);
    cholesky_solve_impl(jjs, force, m);
    Ok(())
}

/// The task velocity $\dot x = J\dot q$ (m/s, rad/s), from which $\dot e$ of (26) follows.
#[inline]
pub fn task_velocity(jac: &DMatrix<f64>, qd: &[f64], xd: &mut [f64]) {
    mat_vec(jac, qd, xd);
}

/// (29) and every other map of a task vector to the joints: $v^q = J^T v^x$ (for example
/// $\sigma^q = J^T\sigma^x$, or a task force to joint torques).
#[inline]
pub fn transpose_map(jac: &DMatrix<f64>, v_task: &[f64], v_joint: &mut [f64]) {
    mat_tr_vec(jac, v_task, v_joint);
}

/// Attraction force (27)-(28) and loop gain (15), per task axis `i`:
///
/// $$s_i = \dot e_i + c_i e_i,\quad
/// \eta_i = \operatorname{clamp}(s_i, -\rho_i F^+_{ref,i}, -\rho_i F^-_{ref,i}),\quad
/// \sigma^x_i = \eta_i + \rho_i F_{e,i},$$
///
/// $\alpha_i = 1$ while $\eta_i = s_i$, $\rho_i D_{en,i}$ when saturated. The error is taken
/// from the soft-start internal reference $x^{ref} + \delta$: $e - \delta$ and
/// $\dot e - \dot\delta$ (`offset` = δ, `delta_dot` = δ̇; zero once the soft start is over).
///
/// Reads `out.xd` ($\dot x$), `out.e` ($e$), `out.force` ($F_e$); writes `out.s`, `out.eta`,
/// `out.mode`, `out.alpha`, `out.sigma_x`. Uses `c`, `rho`, `d_en` of `p`.
#[inline]
pub fn attraction_force(
    p: &UmcParams,
    xd_ref: &[f64],
    f_pos: &[f64],
    f_neg: &[f64],
    offset: &[f64],
    delta_dot: &[f64],
    out: &mut TickOutput,
) {
    let m = out.s.len();
    let o = AttractionOut {
        xd: &out.xd,
        e: &out.e,
        force: &out.force,
        s: &mut out.s,
        eta: &mut out.eta,
        mode: &mut out.mode,
        alpha: &mut out.alpha,
        sigma_x: &mut out.sigma_x,
    };
    let (c, rho, d_en) = (&p.c[..], &p.rho[..], &p.d_en[..]);
    attraction_force_sized(c, rho, d_en, xd_ref, f_pos, f_neg, offset, delta_dot, o, m);
}

/// The buffers [`attraction_force_sized`] reads (`xd`, `e`, `force`) and writes, those of a
/// [`TickOutput`] or of the tick's view of one.
pub(crate) struct AttractionOut<'a> {
    pub(crate) xd: &'a [f64],
    pub(crate) e: &'a [f64],
    pub(crate) force: &'a [f64],
    pub(crate) s: &'a mut [f64],
    pub(crate) eta: &'a mut [f64],
    pub(crate) mode: &'a mut [AxisMode],
    pub(crate) alpha: &'a mut [f64],
    pub(crate) sigma_x: &'a mut [f64],
}

/// [`attraction_force`] for `m` task axes.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn attraction_force_sized(
    c: &[f64],
    rho: &[f64],
    d_en: &[f64],
    xd_ref: &[f64],
    f_pos: &[f64],
    f_neg: &[f64],
    offset: &[f64],
    delta_dot: &[f64],
    out: AttractionOut<'_>,
    m: usize,
) {
    // Every slice cut to the task length once, so that the loop has no bounds checks.
    let (c, rho, d_en) = (&c[..m], &rho[..m], &d_en[..m]);
    let (xd_ref, f_pos, f_neg) = (&xd_ref[..m], &f_pos[..m], &f_neg[..m]);
    let (offset, delta_dot) = (&offset[..m], &delta_dot[..m]);
    let AttractionOut {
        xd,
        e,
        force,
        s: s_out,
        eta: eta_out,
        mode: mode_out,
        alpha,
        sigma_x,
    } = out;
    let (xd, e, force) = (&xd[..m], &e[..m], &force[..m]);
    let (s_out, eta_out, mode_out) = (&mut s_out[..m], &mut eta_out[..m], &mut mode_out[..m]);
    let (alpha, sigma_x) = (&mut alpha[..m], &mut sigma_x[..m]);
    for i in 0..m {
        let ed = xd[i] - xd_ref[i] - delta_dot[i];
        let s = ed + c[i] * (e[i] - offset[i]);
        let lower = -rho[i] * f_pos[i];
        let upper = -rho[i] * f_neg[i];
        let (eta, mode) = if s <= lower {
            (lower, AxisMode::ForcePositive)
        } else if s >= upper {
            (upper, AxisMode::ForceNegative)
        } else {
            (s, AxisMode::Position)
        };
        s_out[i] = s;
        eta_out[i] = eta;
        mode_out[i] = mode;
        alpha[i] = if mode.is_force() {
            rho[i] * d_en[i]
        } else {
            1.0
        };
        sigma_x[i] = eta + rho[i] * force[i];
    }
}

/// The known part of $\dot\sigma^{dis}$ (16) on position axes, fed forward so that the
/// σ-observer estimates only the unknown rest: $\ddot x^{ref}_i - c_i(\dot e_i - \dot\delta_i)$
/// in position mode, 0 in force mode (m/s², rad/s²).
#[inline(always)]
pub fn known_part(
    c: &[f64],
    mode: &[AxisMode],
    xd: &[f64],
    xd_ref: &[f64],
    xdd_ref: &[f64],
    delta_dot: &[f64],
    known: &mut [f64],
) {
    let m = known.len();
    let (c, mode, xd, xd_ref) = (&c[..m], &mode[..m], &xd[..m], &xd_ref[..m]);
    let (xdd_ref, delta_dot) = (&xdd_ref[..m], &delta_dot[..m]);
    for (i, k) in known.iter_mut().enumerate() {
        *k = if mode[i].is_force() {
            0.0
        } else {
            xdd_ref[i] - c[i] * (xd[i] - xd_ref[i] - delta_dot[i])
        };
    }
}

/// σ-observer (21) (with $\ddot q^{des}$ for the paper's $\dot q^{des}$), as a first-order
/// low-pass of the disturbance measured over the last period: since
/// $\dot\sigma = \alpha(u - \dot\sigma^{dis})$,
///
/// $$\hat\sigma^{dis}_k = a\,\hat\sigma^{dis}_{k-1} + (1-a)\Big(u_{k-1} - \kappa_{k-1}
/// - \frac{\sigma_k - \sigma_{k-1}}{\alpha_k\Delta t}\Big)$$
///
/// per axis (task axes in [`crate::TaskAlpha::Consistent`], joints in
/// [`crate::TaskAlpha::PaperLiteral`]), with $u$ the acceleration fed last tick, $\kappa$ its
/// known part ([`known_part`]; `None` for none) and the pole
/// $a = e^{-g_\sigma\alpha\Delta t}$ per axis in `pole`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn sigma_observer(
    pole: &[f64],
    alpha: &[f64],
    u_prev: &[f64],
    known_prev: Option<&[f64]>,
    sigma: &[f64],
    sigma_prev: &[f64],
    dt: f64,
    sigma_dis_hat: &mut [f64],
) {
    let m = sigma_dis_hat.len();
    let (pole, alpha, u_prev) = (&pole[..m], &alpha[..m], &u_prev[..m]);
    let (sigma, sigma_prev) = (&sigma[..m], &sigma_prev[..m]);
    match known_prev {
        Some(k) => {
            let k = &k[..m];
            for (i, h) in sigma_dis_hat.iter_mut().enumerate() {
                let ds = (sigma[i] - sigma_prev[i]) / (alpha[i] * dt);
                let d = u_prev[i] - k[i] - ds;
                *h = pole[i] * *h + (1.0 - pole[i]) * d;
            }
        }
        None => {
            for (i, h) in sigma_dis_hat.iter_mut().enumerate() {
                let ds = (sigma[i] - sigma_prev[i]) / (alpha[i] * dt);
                let d = u_prev[i] - ds;
                *h = pole[i] * *h + (1.0 - pole[i]) * d;
            }
        }
    }
}

/// The convergence law Ψ of (24)-(25) for one axis: $K\sigma$, $K|\sigma|^\beta
/// \operatorname{sign}\sigma$ or $K \operatorname{sign}\sigma$.
#[inline(always)]
pub fn psi(law: ConvergenceLaw, k: f64, sigma: f64) -> f64 {
    match law {
        ConvergenceLaw::Exponential => k * sigma,
        ConvergenceLaw::FiniteTime { beta } => k * libm::pow(sigma.abs(), beta) * sign(sigma),
        ConvergenceLaw::SlidingMode => k * sign(sigma),
    }
}

#[inline(always)]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Control law (22): $u_i = \kappa_i + \hat\sigma^{dis}_i - \alpha_i^{-1}\Psi_i(\sigma_i)$,
/// with the known part κ (`None`: none, paper-literal) and `k` the gains $K$ (1/s).
#[inline(always)]
pub fn control_law(
    law: ConvergenceLaw,
    k: &[f64],
    sigma: &[f64],
    alpha: &[f64],
    known: Option<&[f64]>,
    sigma_dis_hat: &[f64],
    u: &mut [f64],
) {
    let m = u.len();
    let (k, sigma, alpha, sigma_dis_hat) = (&k[..m], &sigma[..m], &alpha[..m], &sigma_dis_hat[..m]);
    match known {
        Some(kn) => {
            let kn = &kn[..m];
            for (i, u) in u.iter_mut().enumerate() {
                let base = kn[i] + sigma_dis_hat[i];
                *u = base - psi(law, k[i], sigma[i]) / alpha[i];
            }
        }
        None => {
            for (i, u) in u.iter_mut().enumerate() {
                *u = sigma_dis_hat[i] - psi(law, k[i], sigma[i]) / alpha[i];
            }
        }
    }
}

/// Anti-windup on saturated axes ([`crate::AntiWindup`]): in the pushing direction the task
/// acceleration is cut to $g_v(v_{max} - \dot x_i)$ (`ForcePositive`) or raised to
/// $-g_v(v_{max} + \dot x_i)$ (`ForceNegative`), so the axis cannot exceed $v_{max}$ while it
/// pushes. Returns `true` if some axis was cut.
#[inline(always)]
pub fn saturated_speed_limit(
    v_max: &[f64],
    governor_bandwidth: f64,
    mode: &[AxisMode],
    xd: &[f64],
    xdd: &mut [f64],
) -> bool {
    let mut cut = false;
    let gv = governor_bandwidth;
    for (i, a) in xdd.iter_mut().enumerate() {
        let vmax = v_max[i];
        match mode[i] {
            AxisMode::ForcePositive if vmax.is_finite() => {
                let cap = gv * (vmax - xd[i]);
                if *a > cap {
                    *a = cap;
                    cut = true;
                }
            }
            AxisMode::ForceNegative if vmax.is_finite() => {
                let floor = -gv * (vmax + xd[i]);
                if *a < floor {
                    *a = floor;
                    cut = true;
                }
            }
            _ => {}
        }
    }
    cut
}

/// The nominal inertia $A_n$ and its factor: solves are divisions when $A_n$ is diagonal,
/// Cholesky solves otherwise. Sized once; [`factor`](InertiaFactor::factor) allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaFactor {
    a_n: DMatrix<f64>,
    chol: DMatrix<f64>,
    diagonal: bool,
    factored: bool,
}

impl InertiaFactor {
    /// An `n × n` zero inertia, not factored.
    #[inline]
    pub fn new(n: usize) -> Self {
        Self {
            a_n: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            diagonal: false,
            factored: false,
        }
    }

    /// $A_n$ (kg·m², kg).
    #[inline]
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.a_n
    }

    /// $A_n$ to overwrite; call [`factor`](InertiaFactor::factor) afterwards.
    #[inline]
    pub fn matrix_mut(&mut self) -> &mut DMatrix<f64> {
        self.factored = false;
        &mut self.a_n
    }

    /// Factors $A_n$. Returns `false` (and the factor is unusable) if it is not positive
    /// definite or not finite, or if it is no longer `n × n` (a plug-in that resized the
    /// matrix it was handed).
    #[inline]
    pub fn factor(&mut self) -> bool {
        if self.a_n.shape() != self.chol.shape() {
            self.factored = false;
            return false;
        }
        // One slice copy: nalgebra's `copy_from` walks the entries by index (≈ 500
        // instructions of the Panda's 7 × 7 per tick).
        copy(self.chol.as_mut_slice(), self.a_n.as_slice());
        self.factored = cholesky_in_place(&mut self.chol);
        if self.factored {
            self.diagonal = is_diagonal(&self.a_n);
        }
        self.factored
    }

    /// `true` after a successful [`factor`](InertiaFactor::factor) of the current matrix.
    #[inline]
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Solves $A_n y = b$ in place (`b` becomes `y`). Requires a successful
    /// [`factor`](InertiaFactor::factor).
    #[inline]
    pub fn solve(&self, b: &mut [f64]) {
        if self.diagonal {
            for (i, x) in b.iter_mut().enumerate() {
                *x /= self.a_n[(i, i)];
            }
        } else {
            cholesky_solve_in_place(&self.chol, b);
        }
    }

    /// `out = A_n v`.
    #[inline]
    pub fn mul(&self, v: &[f64], out: &mut [f64]) {
        if self.diagonal && self.factored {
            // The same sums as the full product: the off-diagonal terms are zero.
            let n = self.a_n.nrows();
            for (i, (o, x)) in out[..n].iter_mut().zip(v).enumerate() {
                *o = self.a_n[(i, i)] * x;
            }
        } else {
            mat_vec(&self.a_n, v, out);
        }
    }

    /// [`solve`](InertiaFactor::solve) for `n` joints (`b` of length at least `n`).
    #[inline(always)]
    pub(crate) fn solve_sized(&self, b: &mut [f64], n: usize) {
        let b = &mut b[..n];
        if self.diagonal {
            let d = &self.a_n.as_slice()[..n * n];
            for (i, x) in b.iter_mut().enumerate() {
                *x /= d[i * n + i];
            }
        } else {
            cholesky_solve_impl(self.chol.as_slice(), b, n);
        }
    }

    /// [`mul`](InertiaFactor::mul) for `n` joints.
    #[inline(always)]
    pub(crate) fn mul_sized(&self, v: &[f64], out: &mut [f64], n: usize) {
        let a = &self.a_n.as_slice()[..n * n];
        if self.diagonal && self.factored {
            for (i, (o, x)) in out[..n].iter_mut().zip(&v[..n]).enumerate() {
                *o = a[i * n + i] * x;
            }
        } else {
            mat_vec_impl(a, n, n, v, out);
        }
    }

    #[inline]
    pub(crate) fn clear(&mut self) {
        self.a_n.fill(0.0);
        self.chol.fill(0.0);
        self.factored = false;
    }
}

/// The pieces of the dynamically consistent pseudo-inverse
/// $J^\# = A_n^{-1}J^T(JA_n^{-1}J^T + \lambda^2 I)^{-1}$: writes $Y = A_n^{-1}J^T$ (`y`,
/// `n × m`) and the factor of $M = JY + \lambda^2 I$ (the lower triangle of `mm`, `m × m`; its
/// strict upper triangle is not used).
///
/// # Errors
/// [`KinematicsFault::Singular`] if $M$ is not positive definite.
#[inline]
pub fn consistent_inverse(
    jac: &DMatrix<f64>,
    inertia: &InertiaFactor,
    lambda2: f64,
    y: &mut DMatrix<f64>,
    mm: &mut DMatrix<f64>,
) -> Result<(), KinematicsFault> {
    let (m, n) = jac.shape();
    let (js, ys, mms) = (jac.as_slice(), y.as_mut_slice(), mm.as_mut_slice());
    fixed_size2!(m, n, |m, n| consistent_inverse_sized(
        js, inertia, lambda2, ys, mms, m, n
    ))
}

/// [`consistent_inverse`] on the column-major storage of `J` (`m × n`), `Y` and `M`.
#[inline(always)]
fn consistent_inverse_sized(
    js: &[f64],
    inertia: &InertiaFactor,
    lambda2: f64,
    ys: &mut [f64],
    mms: &mut [f64],
    m: usize,
    n: usize,
) -> Result<(), KinematicsFault> {
    if inertia.diagonal {
        y_diagonal(js, inertia.a_n.as_slice(), m, n, ys);
    } else {
        y_cholesky(js, inertia.chol.as_slice(), m, n, ys);
    }
    // M is symmetric and only its lower triangle is factored and read.
    gram_lower_impl(js, Some(ys), m, n, lambda2, mms);
    if !cholesky_impl(mms, m) {
        return Err(KinematicsFault::Singular);
    }
    Ok(())
}

/// $Y = A_n^{-1}J^T$ for a diagonal $A_n$ (`d`, column-major `n × n`): $Y_{cr} = J_{rc} / A_{cc}$.
#[inline(always)]
fn y_diagonal(js: &[f64], d: &[f64], m: usize, n: usize, ys: &mut [f64]) {
    let (js, d, ys) = (&js[..m * n], &d[..n * n], &mut ys[..m * n]);
    for r in 0..m {
        for c in 0..n {
            ys[r * n + c] = js[r + c * m] / d[c * n + c];
        }
    }
}

/// `out = Jᵀ` for the column-major `m × n` Jacobian `js` (`out` column-major `n × m`, so
/// column r of `out` is row r of J): the start of [`y_cholesky`] and [`w_cholesky`].
#[inline(always)]
fn transpose_into(js: &[f64], m: usize, n: usize, out: &mut [f64]) {
    let (js, out) = (&js[..m * n], &mut out[..m * n]);
    for r in 0..m {
        for c in 0..n {
            out[r * n + c] = js[r + c * m];
        }
    }
}

/// $Y = A_n^{-1}J^T$ with the Cholesky factor `chol` of $A_n$: column r of Y is
/// $A_n^{-1}$ (row r of J)ᵀ, written and solved in place (Y and J are column-major).
#[inline(always)]
fn y_cholesky(js: &[f64], chol: &[f64], m: usize, n: usize, ys: &mut [f64]) {
    let ys = &mut ys[..m * n];
    transpose_into(js, m, n, ys);
    for col in ys.chunks_exact_mut(n) {
        cholesky_solve_impl(chol, col, n);
    }
}

/// [`consistent_inverse`] in the form [`crate::Umc::step`] uses, with half the triangular
/// solves for a full $A_n$: with its Cholesky factor $A_n = LL^T$, writes $W = L^{-1}J^T$
/// (`w`, `n × m`, one forward substitution per task row) and the factor of
/// $M = W^TW + \lambda^2 I = JA_n^{-1}J^T + \lambda^2 I$ (the lower triangle
/// of `mm`); the back substitution $L^{-T}$ is left to [`resolve_factored`], which needs it
/// once instead of once per task row. For a diagonal $A_n$, and for tasks of fewer than
/// three rows (where it would save one back substitution of a few instructions), it is
/// [`consistent_inverse`] ($W = Y = A_n^{-1}J^T$, bitwise the same): the 2-DOF pantograph of
/// the paper's experiments keeps the order of operations its results were validated with.
///
/// # Errors
/// [`KinematicsFault::Singular`] if $M$ is not positive definite.
#[inline]
pub fn consistent_inverse_factored(
    jac: &DMatrix<f64>,
    inertia: &InertiaFactor,
    lambda2: f64,
    w: &mut DMatrix<f64>,
    mm: &mut DMatrix<f64>,
) -> Result<(), KinematicsFault> {
    let (m, n) = jac.shape();
    let (js, ws, mms) = (jac.as_slice(), w.as_mut_slice(), mm.as_mut_slice());
    fixed_size2!(m, n, |m, n| consistent_inverse_factored_sized(
        js, inertia, lambda2, ws, mms, m, n
    ))
}

/// [`consistent_inverse_factored`] on the column-major storage of `J` (`m × n`), `W` and
/// `M`, with the shape given (a literal in [`crate::Umc::step`]'s size-specialised tick).
#[inline(always)]
pub(crate) fn consistent_inverse_factored_sized(
    js: &[f64],
    inertia: &InertiaFactor,
    lambda2: f64,
    ws: &mut [f64],
    mms: &mut [f64],
    m: usize,
    n: usize,
) -> Result<(), KinematicsFault> {
    if !uses_w(inertia, m) {
        return consistent_inverse_sized(js, inertia, lambda2, ws, mms, m, n);
    }
    w_cholesky(js, inertia.chol.as_slice(), m, n, ws);
    gram_tr_lower_impl(ws, m, n, lambda2, mms);
    if !cholesky_impl(mms, m) {
        return Err(KinematicsFault::Singular);
    }
    Ok(())
}

/// Whether [`consistent_inverse_factored`] writes $W = L^{-1}J^T$ (`true`) or
/// $Y = A_n^{-1}J^T$: a full $A_n$ and at least three task rows.
#[inline]
fn uses_w(inertia: &InertiaFactor, m: usize) -> bool {
    !inertia.diagonal && m >= 3
}

/// $W = L^{-1}J^T$: column r of W is $L^{-1}$ (row r of J)ᵀ, written and solved in place.
#[inline(always)]
fn w_cholesky(js: &[f64], l: &[f64], m: usize, n: usize, ws: &mut [f64]) {
    let ws = &mut ws[..m * n];
    transpose_into(js, m, n, ws);
    // The body of `cholesky_forward_in_place` with `n` the caller's literal (no dispatch).
    for col in ws.chunks_exact_mut(n) {
        cholesky_forward_impl(l, col, n);
    }
}

/// [`resolve`] with `w` and `mm` from [`consistent_inverse_factored`]:
/// $\ddot q^{des} = \ddot q_0 + L^{-T}W M^{-1}(\ddot x^{des} - J\ddot q_0)$ (one back
/// substitution), or exactly [`resolve`] where [`consistent_inverse_factored`] wrote $Y$
/// (a diagonal $A_n$, fewer than three task rows). Scratch and aliasing as in [`resolve`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn resolve_factored(
    jac: &DMatrix<f64>,
    inertia: &InertiaFactor,
    w: &DMatrix<f64>,
    mm: &DMatrix<f64>,
    xdd_des: &[f64],
    qdd_0: Option<&[f64]>,
    tmp_m: &mut [f64],
    tmp_n: &mut [f64],
    qdd_des: &mut [f64],
) {
    let (m, n) = jac.shape();
    let (js, ws, mms) = (jac.as_slice(), w.as_slice(), mm.as_slice());
    fixed_size2!(m, n, |m, n| resolve_factored_sized(
        js, inertia, ws, mms, xdd_des, qdd_0, tmp_m, tmp_n, qdd_des, m, n
    ));
}

/// [`resolve_factored`] on the column-major storage of `J` (`m × n`), `W` and `M`, with the
/// shape given (a literal in [`crate::Umc::step`]'s size-specialised tick).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn resolve_factored_sized(
    js: &[f64],
    inertia: &InertiaFactor,
    ws: &[f64],
    mms: &[f64],
    xdd_des: &[f64],
    qdd_0: Option<&[f64]>,
    tmp_m: &mut [f64],
    tmp_n: &mut [f64],
    qdd_des: &mut [f64],
    m: usize,
    n: usize,
) {
    if !uses_w(inertia, m) {
        resolve_sized(js, ws, mms, xdd_des, qdd_0, tmp_m, tmp_n, qdd_des, m, n);
        return;
    }
    let chol = inertia.chol.as_slice();
    match qdd_0 {
        None => {
            tmp_m[..m].copy_from_slice(&xdd_des[..m]);
            cholesky_solve_impl(mms, tmp_m, m);
            mat_vec_impl(ws, n, m, tmp_m, qdd_des);
            cholesky_backward_impl(chol, qdd_des, n);
        }
        Some(q0) => {
            mat_vec_impl(js, m, n, q0, tmp_m);
            for (t, x) in tmp_m[..m].iter_mut().zip(&xdd_des[..m]) {
                *t = x - *t;
            }
            cholesky_solve_impl(mms, tmp_m, m);
            mat_vec_impl(ws, n, m, tmp_m, tmp_n);
            cholesky_backward_impl(chol, tmp_n, n);
            for ((o, a), b) in qdd_des[..n].iter_mut().zip(&q0[..n]).zip(&tmp_n[..n]) {
                *o = a + b;
            }
        }
    }
}

/// Solves $M y = b$ in place with the factor of $M = JA_n^{-1}J^T + \lambda^2 I$ from
/// [`consistent_inverse`] (or of $JJ^T + \lambda^2 I$ from [`task_force`]); for example the
/// task inertia $\Lambda = M^{-1}$ column by column.
#[inline]
pub fn solve_task(mm: &DMatrix<f64>, b: &mut [f64]) {
    cholesky_solve_in_place(mm, b);
}

/// Resolution to joint acceleration: $\ddot q^{des} = Y M^{-1}\ddot x^{des} + N\ddot q_0$ with
/// the null-space projection $N\ddot q_0 = \ddot q_0 - YM^{-1}J\ddot q_0$ of the posture
/// acceleration `qdd_0` (`None`: no null-space task), `y` and `mm` from
/// [`consistent_inverse`], computed with one solve as
/// $\ddot q^{des} = \ddot q_0 + YM^{-1}(\ddot x^{des} - J\ddot q_0)$.
/// `tmp_m` (length `m`) and `tmp_n` (length `n`) are scratch; with
/// `qdd_0 = Some(_)` its buffer must not alias them.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn resolve(
    jac: &DMatrix<f64>,
    y: &DMatrix<f64>,
    mm: &DMatrix<f64>,
    xdd_des: &[f64],
    qdd_0: Option<&[f64]>,
    tmp_m: &mut [f64],
    tmp_n: &mut [f64],
    qdd_des: &mut [f64],
) {
    let (m, n) = jac.shape();
    let (js, ys, mms) = (jac.as_slice(), y.as_slice(), mm.as_slice());
    fixed_size2!(m, n, |m, n| resolve_sized(
        js, ys, mms, xdd_des, qdd_0, tmp_m, tmp_n, qdd_des, m, n
    ));
}

/// [`resolve`] on the column-major storage of `J` (`m × n`), `Y` and `M`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn resolve_sized(
    js: &[f64],
    ys: &[f64],
    mms: &[f64],
    xdd_des: &[f64],
    qdd_0: Option<&[f64]>,
    tmp_m: &mut [f64],
    tmp_n: &mut [f64],
    qdd_des: &mut [f64],
    m: usize,
    n: usize,
) {
    match qdd_0 {
        None => {
            tmp_m[..m].copy_from_slice(&xdd_des[..m]);
            cholesky_solve_impl(mms, tmp_m, m);
            mat_vec_impl(ys, n, m, tmp_m, qdd_des);
        }
        Some(q0) => {
            // One solve for both: q̈ = q̈₀ + Y M⁻¹ (ẍ − J q̈₀).
            mat_vec_impl(js, m, n, q0, tmp_m);
            for (t, x) in tmp_m[..m].iter_mut().zip(&xdd_des[..m]) {
                *t = x - *t;
            }
            cholesky_solve_impl(mms, tmp_m, m);
            mat_vec_impl(ys, n, m, tmp_m, tmp_n);
            for ((o, a), b) in qdd_des[..n].iter_mut().zip(&q0[..n]).zip(&tmp_n[..n]) {
                *o = a + b;
            }
        }
    }
}

/// The torque that moves only in the null space of $J$:
/// $(I - J^T J^{\#T}) A_n\ddot q_0 = A_n\ddot q_0 - J^T M^{-1}J\ddot q_0$ (N·m, N), with `mm`
/// the factor from [`consistent_inverse`]. Scratch `tmp_m` (`m`), `tmp_n` (`n`).
#[inline]
pub fn null_space_torque(
    jac: &DMatrix<f64>,
    inertia: &InertiaFactor,
    mm: &DMatrix<f64>,
    qdd_0: &[f64],
    tmp_m: &mut [f64],
    tmp_n: &mut [f64],
    torque: &mut [f64],
) {
    inertia.mul(qdd_0, torque);
    mat_vec(jac, qdd_0, tmp_m);
    cholesky_solve_in_place(mm, tmp_m);
    mat_tr_vec(jac, tmp_m, tmp_n);
    for (t, b) in torque.iter_mut().zip(tmp_n.iter()) {
        *t -= b;
    }
}

/// The interval the torque of joint `i` must stay in: $\pm T_{max}$ (`limit`), and within
/// $r\Delta t$ of the previous torque (`rate`, N·m/s; infinite: no rate limit).
#[inline(always)]
pub fn torque_bounds(limit: f64, rate: f64, prev: f64, dt: f64) -> (f64, f64) {
    let step = rate * dt;
    let (mut lo, mut hi) = (-limit, limit);
    if step.is_finite() && prev.is_finite() {
        lo = lo.max(prev - step);
        hi = hi.min(prev + step);
        if lo > hi {
            // Only when the previous torque lies outside ±T_max: move towards the interval.
            let t = if prev > limit { hi } else { lo };
            return (t, t);
        }
    }
    (lo, hi)
}

/// Input force (4), $T = A_n\ddot q^{des} + \hat T^{dis}$, clamped per joint to
/// [`torque_bounds`] (`limit`, `rate`, the previous torque `torque_prev`, period `dt`).
/// Returns `true` if some joint hit a bound.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn input_force(
    inertia: &InertiaFactor,
    qdd_des: &[f64],
    t_dis_hat: &[f64],
    limit: &[f64],
    rate: &[f64],
    torque_prev: &[f64],
    dt: f64,
    torque: &mut [f64],
) -> bool {
    let n = torque.len();
    input_force_sized(
        inertia,
        qdd_des,
        t_dis_hat,
        limit,
        rate,
        torque_prev,
        dt,
        torque,
        n,
    )
}

/// [`input_force`] for `n` joints.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn input_force_sized(
    inertia: &InertiaFactor,
    qdd_des: &[f64],
    t_dis_hat: &[f64],
    limit: &[f64],
    rate: &[f64],
    torque_prev: &[f64],
    dt: f64,
    torque: &mut [f64],
    n: usize,
) -> bool {
    let torque = &mut torque[..n];
    inertia.mul_sized(qdd_des, torque, n);
    let (t_dis_hat, limit, rate) = (&t_dis_hat[..n], &limit[..n], &rate[..n]);
    let torque_prev = &torque_prev[..n];
    let mut saturated = false;
    for (i, out) in torque.iter_mut().enumerate() {
        let t = *out + t_dis_hat[i];
        let (lo, hi) = torque_bounds(limit[i], rate[i], torque_prev[i], dt);
        *out = if t > hi {
            saturated = true;
            hi
        } else if t < lo {
            saturated = true;
            lo
        } else {
            t
        };
    }
    saturated
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KinematicsDims, TaskAlpha, UmcParams};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    fn output(n: usize, m: usize) -> TickOutput {
        TickOutput {
            torque: vec![0.0; n],
            x: vec![0.0; m],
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
            sigma_dis_hat: vec![0.0; m],
            xdd_des: vec![0.0; m],
            qdd_des: vec![0.0; n],
            torque_saturated: false,
            speed_limited: false,
        }
    }

    #[test]
    fn dob_is_a_low_pass_of_torque_minus_inertia_times_acceleration() {
        // A_n = 2 kg, q̇ 0 → 0.01 m/s over Δt = 1 ms: q̈ = 10 m/s², A_n q̈ = 20 N. T_prev = 26 N,
        // so the disturbance is 6 N; with a = 0.75 and T̂ = 2 N before: 0.75·2 + 0.25·6 = 3 N.
        let mut qdd = [0.0];
        measured_acceleration(&[0.01], &[0.0], 1e-3, &mut qdd);
        assert!(close(qdd[0], 10.0));
        let mut t_ref = [0.0];
        torque_reference(None, &[26.0], &[0.0], &mut t_ref);
        assert_eq!(t_ref, [26.0]);
        let mut t = [2.0];
        dob(&[0.75], &t_ref, &[2.0 * qdd[0]], &mut t);
        assert!(close(t[0], 3.0));
    }

    #[test]
    fn velocity_consistent_torque_filters_the_mean_of_the_last_two() {
        // a_v = 0.5, T_ref = 4, T_{k−1} = 10, T_{k−2} = 6: 0.5·4 + 0.5·8 = 6.
        let mut r = [4.0];
        torque_reference(Some(0.5), &[10.0], &[6.0], &mut r);
        assert!(close(r[0], 6.0));
    }

    #[test]
    fn rfob_cascade_is_n_first_order_sections() {
        // No sections: exactly the first-order observer.
        let (mut a, mut b) = ([0.5], [0.5]);
        reaction_observer(0.5, &[5.0], &[1.0], Some(&[1.5]), &mut a);
        reaction_observer_cascade(0.5, &[5.0], &[1.0], Some(&[1.5]), &mut [], &mut b);
        assert_eq!(a, b);
        // Two joints, order 3 (two inner sections each), a = 0.5, residual 4 and 2 from rest:
        // z1 = 2, z2 = 1, T̂ = 0.5 (joint 0); 1, 0.5, 0.25 (joint 1).
        let mut z = [0.0; 4];
        let mut t = [0.0; 2];
        reaction_observer_cascade(0.5, &[5.0, 2.0], &[1.0, 0.0], None, &mut z, &mut t);
        assert_eq!(z, [2.0, 1.0, 1.0, 0.5]);
        assert!(close(t[0], 0.5) && close(t[1], 0.25));
        // A constant residual is passed with unit gain.
        for _ in 0..200 {
            reaction_observer_cascade(0.5, &[5.0, 2.0], &[1.0, 0.0], None, &mut z, &mut t);
        }
        assert!(close(t[0], 4.0) && close(t[1], 2.0));
    }

    #[test]
    fn rfob_removes_the_model_and_maps_to_the_task() {
        // T_ref = 5, A_n q̈ = 1, model = 1.5: 2.5 measured; a = 0.5 from 0.5: 1.5.
        let mut t = [0.5];
        reaction_observer(0.5, &[5.0], &[1.0], Some(&[1.5]), &mut t);
        assert!(close(t[0], 1.5));
        // Without a model: 4; 0.5·0.5 + 0.5·4 = 2.25.
        let mut t = [0.5];
        reaction_observer(0.5, &[5.0], &[1.0], None, &mut t);
        assert!(close(t[0], 2.25));
        // J = [2 0; 0 4] (λ = 0): F = (JJᵀ)⁻¹ J T = J⁻ᵀ T = [T₀/2, T₁/4].
        let jac = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 4.0]);
        let mut jj = DMatrix::zeros(2, 2);
        let mut f = [0.0; 2];
        task_force(&jac, &[3.0, 2.0], 0.0, &mut jj, &mut f).unwrap();
        assert!(close(f[0], 1.5) && close(f[1], 0.5));
        let zero = DMatrix::zeros(2, 2);
        assert_eq!(
            task_force(&zero, &[3.0, 2.0], 0.0, &mut jj, &mut f),
            Err(KinematicsFault::Singular)
        );
    }

    #[test]
    fn attraction_force_saturates_at_rho_times_the_references() {
        // ρ = 0.06, C = 40, D_en = 17, F⁺ = 2, F⁻ = −2: limits ∓0.12.
        let mut p = UmcParams::new(2, 2);
        p.rho = vec![0.06; 2];
        p.c = vec![40.0; 2];
        p.d_en = vec![17.0; 2];
        let mut out = output(2, 2);
        // Axis 0: e = 1 mm, ė = 0.01: s = 0.01 + 0.04 = 0.05 (inside), F = 0.5: σ = 0.08.
        // Axis 1: e = −5 mm, ė = 0: s = −0.2 ≤ −0.12: η = −0.12, F = 1: σ = −0.06, α = 1.02.
        out.e.copy_from_slice(&[0.001, -0.005]);
        out.xd.copy_from_slice(&[0.01, 0.0]);
        out.force.copy_from_slice(&[0.5, 1.0]);
        attraction_force(
            &p, &[0.0; 2], &[2.0; 2], &[-2.0; 2], &[0.0; 2], &[0.0; 2], &mut out,
        );
        assert!(close(out.s[0], 0.05) && close(out.eta[0], 0.05));
        assert_eq!(out.mode, [AxisMode::Position, AxisMode::ForcePositive]);
        assert!(close(out.sigma_x[0], 0.08) && close(out.alpha[0], 1.0));
        assert!(close(out.s[1], -0.2) && close(out.eta[1], -0.12));
        assert!(close(out.sigma_x[1], -0.06) && close(out.alpha[1], 1.02));
        // The soft-start offset δ = e moves the internal reference onto the robot: s = ė.
        attraction_force(
            &p,
            &[0.0; 2],
            &[2.0; 2],
            &[-2.0; 2],
            &[0.001, -0.005],
            &[0.0; 2],
            &mut out,
        );
        assert!(close(out.s[0], 0.01) && close(out.s[1], 0.0));
        // Negative saturation: s = +0.3 ≥ 0.12.
        out.xd.copy_from_slice(&[0.3, 0.0]);
        attraction_force(
            &p, &[0.0; 2], &[2.0; 2], &[-2.0; 2], &[0.0; 2], &[0.0; 2], &mut out,
        );
        assert_eq!(out.mode[0], AxisMode::ForceNegative);
        assert!(close(out.eta[0], 0.12));
    }

    #[test]
    fn sigma_observer_and_law_in_task_axes() {
        // Consistent mode, one task axis: u_prev = 3, κ_prev = 1, σ 0.02 → 0.01 over 1 ms with
        // α = 0.5: σ̇ = −10, σ̇/α = −20, measured σ̇_dis = 3 − 1 + 20 = 22; pole 0.9 from 2:
        // 0.9·2 + 0.1·22 = 4.
        let mut h = [2.0];
        sigma_observer(
            &[0.9],
            &[0.5],
            &[3.0],
            Some(&[1.0]),
            &[0.01],
            &[0.02],
            1e-3,
            &mut h,
        );
        assert!(close(h[0], 4.0));
        // (22) with κ = 1, K = 100, σ = 0.01, α = 0.5: 1 + 4 − 100·0.01/0.5 = 3.
        let mut u = [0.0];
        control_law(
            ConvergenceLaw::Exponential,
            &[100.0],
            &[0.01],
            &[0.5],
            Some(&[1.0]),
            &h,
            &mut u,
        );
        assert!(close(u[0], 3.0));
        // Finite time β = 0.5: Ψ = 100·√0.01 = 10 → 1 + 4 − 20 = −15; sliding: Ψ = 100 → −195.
        control_law(
            ConvergenceLaw::FiniteTime { beta: 0.5 },
            &[100.0],
            &[0.01],
            &[0.5],
            Some(&[1.0]),
            &h,
            &mut u,
        );
        assert!(close(u[0], -15.0));
        control_law(
            ConvergenceLaw::SlidingMode,
            &[100.0],
            &[0.01],
            &[0.5],
            Some(&[1.0]),
            &h,
            &mut u,
        );
        assert!(close(u[0], -195.0));
        // Known part: position axis ẍ_ref − c(ẋ − ẋ_ref) = 2 − 40·0.1 = −2; force axis 0.
        let mut k = [9.0; 2];
        known_part(
            &[40.0; 2],
            &[AxisMode::Position, AxisMode::ForceNegative],
            &[0.1, 0.1],
            &[0.0; 2],
            &[2.0; 2],
            &[0.0; 2],
            &mut k,
        );
        assert!(close(k[0], -2.0) && k[1] == 0.0);
    }

    #[test]
    fn sigma_observer_and_law_per_joint_paper_literal() {
        // PaperLiteral: per joint, no known part, ᾱ = 1.02 on both joints; u_prev = [1, −1],
        // σ^q from [0, 0] to [0.00102, 0] in 1 ms: σ̇/ᾱ = [1, 0]; measured [0, −1];
        // pole 0.5 from 0: [0, −0.5]. Law K = 10: [0 − 10·0.00102/1.02, −0.5] = [−0.01, −0.5].
        let alpha = [1.02; 2];
        let mut h = [0.0; 2];
        let sigma = [0.00102, 0.0];
        sigma_observer(
            &[0.5; 2],
            &alpha,
            &[1.0, -1.0],
            None,
            &sigma,
            &[0.0; 2],
            1e-3,
            &mut h,
        );
        assert!(close(h[0], 0.0) && close(h[1], -0.5));
        let mut u = [0.0; 2];
        control_law(
            ConvergenceLaw::Exponential,
            &[10.0; 2],
            &sigma,
            &alpha,
            None,
            &h,
            &mut u,
        );
        assert!(close(u[0], -0.01) && close(u[1], -0.5));
        // And the mode is selectable in the parameters.
        let mut p = UmcParams::new(2, 2);
        p.task_alpha = TaskAlpha::PaperLiteral;
        assert!(p.validate(KinematicsDims::vector(2, 2)).is_ok());
    }

    #[test]
    fn speed_limit_cuts_only_the_pushing_direction() {
        // g_v = 100, v_max = 0.05: ForcePositive at ẋ = 0.03 caps at 100·0.02 = 2.
        let mut a = [5.0, -5.0, 5.0];
        let modes = [
            AxisMode::ForcePositive,
            AxisMode::ForceNegative,
            AxisMode::Position,
        ];
        assert!(saturated_speed_limit(
            &[0.05; 3],
            100.0,
            &modes,
            &[0.03, -0.03, 1.0],
            &mut a
        ));
        assert!(close(a[0], 2.0) && close(a[1], -2.0) && a[2] == 5.0);
        // Pulling back is never cut.
        let mut a = [-5.0, 5.0, 0.0];
        assert!(!saturated_speed_limit(
            &[0.05; 3], 100.0, &modes, &[0.0; 3], &mut a
        ));
    }

    #[test]
    fn resolution_with_a_null_space_on_a_two_joint_one_axis_robot() {
        // J = [1 1], A_n = diag(1, 3), λ = 0. Y = A⁻¹Jᵀ = [1, 1/3], M = J Y = 4/3.
        // ẍ = 4: q̈ = Y M⁻¹ 4 = [3, 1] (J q̈ = 4). Posture q̈₀ = [1, −1]: J q̈₀ = 0, so N q̈₀ = q̈₀.
        // Posture q̈₀ = [1, 1]: J q̈₀ = 2, Y M⁻¹ 2 = [1.5, 0.5], N q̈₀ = [−0.5, 0.5] (J N q̈₀ = 0).
        let jac = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let mut inertia = InertiaFactor::new(2);
        inertia.matrix_mut().copy_from(&DMatrix::from_diagonal(
            &nalgebra::DVector::from_column_slice(&[1.0, 3.0]),
        ));
        assert!(inertia.factor());
        let (mut y, mut mm) = (DMatrix::zeros(2, 1), DMatrix::zeros(1, 1));
        let (mut tmp_m, mut tmp_n) = ([0.0], [0.0; 2]);
        consistent_inverse(&jac, &inertia, 0.0, &mut y, &mut mm).unwrap();
        assert!(close(y[(0, 0)], 1.0) && close(y[(1, 0)], 1.0 / 3.0));
        let mut qdd = [0.0; 2];
        resolve(
            &jac,
            &y,
            &mm,
            &[4.0],
            None,
            &mut tmp_m,
            &mut tmp_n,
            &mut qdd,
        );
        assert!(close(qdd[0], 3.0) && close(qdd[1], 1.0));
        resolve(
            &jac,
            &y,
            &mm,
            &[4.0],
            Some(&[1.0, -1.0]),
            &mut tmp_m,
            &mut tmp_n,
            &mut qdd,
        );
        assert!(close(qdd[0], 4.0) && close(qdd[1], 0.0));
        resolve(
            &jac,
            &y,
            &mm,
            &[0.0],
            Some(&[1.0, 1.0]),
            &mut tmp_m,
            &mut tmp_n,
            &mut qdd,
        );
        assert!(close(qdd[0], -0.5) && close(qdd[1], 0.5));
        // Null-space torque of q̈₀ = [1, 1]: A q̈₀ = [1, 3], Jᵀ M⁻¹ J q̈₀ = [1.5, 1.5]:
        // [−0.5, 1.5]; it does no work along J: J A⁻¹ τ = −0.5 + 0.5 = 0.
        let mut tau = [0.0; 2];
        null_space_torque(
            &jac,
            &inertia,
            &mm,
            &[1.0, 1.0],
            &mut tmp_m,
            &mut tmp_n,
            &mut tau,
        );
        assert!(close(tau[0], -0.5) && close(tau[1], 1.5));
        // A full inertia goes through the Cholesky factor: [2 1; 1 2] y = [3, 3] → [1, 1].
        let mut full = InertiaFactor::new(2);
        full.matrix_mut()
            .copy_from(&DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]));
        assert!(full.factor());
        let mut b = [3.0, 3.0];
        full.solve(&mut b);
        assert!(close(b[0], 1.0) && close(b[1], 1.0));
        full.matrix_mut()
            .copy_from(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]));
        assert!(!full.factor());
    }

    #[test]
    fn factored_resolution_is_the_resolution() {
        // A full 7 × 7 A_n and a 6 × 7 J: W = L⁻¹Jᵀ with one back substitution gives the
        // q̈ of Y = A⁻¹Jᵀ to rounding; a diagonal A_n gives it bitwise.
        let (n, m) = (7, 6);
        let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
        let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.5;
        let jac = DMatrix::from_fn(m, n, |i, j| ((i * 5 + j * 11) as f64 * 0.21).cos());
        let xdd = [0.3, -1.0, 0.2, 0.5, 0.0, -0.7];
        let q0 = [0.1, 0.2, -0.3, 0.4, 0.0, 0.5, -0.6];
        for full in [true, false] {
            let mut inertia = InertiaFactor::new(n);
            if full {
                inertia.matrix_mut().copy_from(&a);
            } else {
                inertia
                    .matrix_mut()
                    .copy_from(&DMatrix::from_diagonal(&a.diagonal()));
            }
            assert!(inertia.factor());
            let (mut y, mut w) = (DMatrix::zeros(n, m), DMatrix::zeros(n, m));
            let (mut m1, mut m2) = (DMatrix::zeros(m, m), DMatrix::zeros(m, m));
            consistent_inverse(&jac, &inertia, 1e-4, &mut y, &mut m1).unwrap();
            consistent_inverse_factored(&jac, &inertia, 1e-4, &mut w, &mut m2).unwrap();
            let (mut tm, mut tn) = ([0.0; 6], [0.0; 7]);
            for posture in [None, Some(&q0[..])] {
                let (mut r1, mut r2) = ([0.0; 7], [0.0; 7]);
                resolve(&jac, &y, &m1, &xdd, posture, &mut tm, &mut tn, &mut r1);
                resolve_factored(
                    &jac, &inertia, &w, &m2, &xdd, posture, &mut tm, &mut tn, &mut r2,
                );
                for (u, v) in r1.iter().zip(&r2) {
                    if full {
                        assert!((u - v).abs() <= 1e-10 * (1.0 + u.abs()), "{u} {v}");
                    } else {
                        assert_eq!(u.to_bits(), v.to_bits());
                    }
                }
            }
        }
        // Two task rows with a full A_n keep Y = A⁻¹Jᵀ, bitwise.
        let mut inertia = InertiaFactor::new(2);
        inertia
            .matrix_mut()
            .copy_from(&DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]));
        assert!(inertia.factor());
        let j2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, -0.2, 0.8]);
        let (mut y, mut w) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
        let (mut m1, mut m2) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
        consistent_inverse(&j2, &inertia, 0.0, &mut y, &mut m1).unwrap();
        consistent_inverse_factored(&j2, &inertia, 0.0, &mut w, &mut m2).unwrap();
        assert_eq!(y, w);
        // A singular M is reported (W path: a full 3 × 3 A_n, three task rows).
        let mut inertia = InertiaFactor::new(3);
        inertia.matrix_mut().copy_from(&DMatrix::from_row_slice(
            3,
            3,
            &[2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0],
        ));
        assert!(inertia.factor());
        let zero = DMatrix::zeros(3, 3);
        let (mut w, mut mm) = (DMatrix::zeros(3, 3), DMatrix::zeros(3, 3));
        assert_eq!(
            consistent_inverse_factored(&zero, &inertia, 0.0, &mut w, &mut mm),
            Err(KinematicsFault::Singular)
        );
    }

    #[test]
    fn input_force_adds_the_disturbance_and_clamps() {
        // A_n = diag(2, 2), q̈ = [1, 3], T̂ = [0.5, 0.5]: [2.5, 6.5]; limit 5 → [2.5, 5].
        let mut inertia = InertiaFactor::new(2);
        inertia
            .matrix_mut()
            .copy_from(&DMatrix::from_diagonal_element(2, 2, 2.0));
        assert!(inertia.factor());
        let mut tau = [0.0; 2];
        let inf = [f64::INFINITY; 2];
        let sat = input_force(
            &inertia,
            &[1.0, 3.0],
            &[0.5; 2],
            &[5.0; 2],
            &inf,
            &[0.0; 2],
            1e-3,
            &mut tau,
        );
        assert!(sat && close(tau[0], 2.5) && tau[1] == 5.0);
        // Rate limit 1000 N·m/s over 1 ms from 0: ±1.
        let sat = input_force(
            &inertia,
            &[1.0, -3.0],
            &[0.5; 2],
            &[5.0; 2],
            &[1000.0; 2],
            &[0.0; 2],
            1e-3,
            &mut tau,
        );
        assert!(sat && tau == [1.0, -1.0]);
        // Previous torque 7 above the limit 5 (rate window [6, 8] outside ±5): the limit.
        assert_eq!(torque_bounds(5.0, 1000.0, 7.0, 1e-3), (5.0, 5.0));
        // Previous torque 4.5: the window [3.5, 5.5] cut at the limit.
        assert_eq!(torque_bounds(5.0, 1000.0, 4.5, 1e-3), (3.5, 5.0));
        assert_eq!(torque_bounds(5.0, f64::INFINITY, 7.0, 1e-3), (-5.0, 5.0));
    }
}
