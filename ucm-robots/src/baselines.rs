//! Conventional force/position controllers to compare the UMC with, behind the same
//! [`TaskController`] interface, the same sensors and the same metrics.
//!
//! * [`BaselineKind::Impedance`]: Cartesian impedance, the Franka example controller:
//!   $\tau = J^T \Lambda_0 (-K_p e - K_d \dot e) + h(q, \dot q) + \tau_{ns}$, no DOB.
//!   In contact it regulates nothing: the force is the stiffness times the penetration of
//!   the reference. **No force feedforward** (the Franka example has none).
//! * [`BaselineKind::Admittance`]: ros2_controllers-style admittance: the compliant
//!   reference $x_c = x_{ref} + \delta$ with
//!   $M_a \ddot\delta + D_a \dot\delta + K_a \delta = F_d - F$ on the force axes, tracked by an
//!   acceleration-resolved PD with the same DOB as the UMC.
//! * [`BaselineKind::Switching`]: position control until the measured force crosses a
//!   threshold, then a force PI on the contact axis; release with hysteresis (the force falls
//!   below a lower threshold, or the reference comes back out of the surface).
//! * [`BaselineKind::Parallel`]: parallel force/position control (Chiaverini–Sciavicco):
//!   position PD plus force PI (integral dominating) on the same axis.
//!
//! Sign convention (as everywhere in this crate): `F` is the force the robot exerts on the
//! environment, positive when it presses in the positive axis direction; the desired force
//! on an axis is `F⁺_ref` when the contact pushes in `+`, `F⁻_ref` when in `−`.
//!
//! # The common inner loop
//!
//! All but the impedance controller command a task acceleration `a` and resolve it with the
//! UMC's own stages (`ucm_core::stages`: the DOB, the velocity-consistent torque filter, the
//! dynamically consistent resolution with its null space, the input (4)): $\ddot q_{des} = J^\#_A a + N \ddot q_{ns}$ with the dynamically consistent
//! pseudo-inverse $J^\#_A = A^{-1}J^T(JA^{-1}J^T + \lambda^2 I)^{-1}$, the posture task
//! $\ddot q_{ns} = k_{ns}(q_0 - q) - d_{ns}\dot q$ in its null space $N = I - J^\#_A J$, and
//! $\tau = A \ddot q_{des} + \hat T_{dis}$ with the UMC's velocity-consistent DOB
//! (`ucm_core::VelocitySource::FilteredDifference`: the estimated acceleration is compared
//! with the torque filtered by the velocity estimator's low-pass). The position PD is
//! $a = \ddot x_{ref} - K_d \dot e - K_p e$.
//!
//! # Fair tuning
//!
//! The position loop of admittance, switching and parallel control gets the **same error
//! dynamics as the UMC in free motion**: the UMC's `ė + C e = σ`, `σ̇ = −K σ` has poles `−C`
//! and `−K`, so `K_p = C K` and `K_d = C + K` (pantograph: 75 000 1/s² and 650 1/s; Panda:
//! 8 000 and 420). The DOB bandwidth is the UMC's (500 rad/s pantograph, 600 Panda). Every
//! other gain (the force loops, the admittance, the impedance stiffness and damping, the
//! switching threshold) is the best point of a stated grid on the nominal case, by the rule of
//! [`crate::baseline_tuning`] (smallest force error with free motion ≤ 1 mm and torque chatter
//! ≤ 2 × the UMC's), then held fixed under every fault; see the constructors
//! [`BaselineParams::pantograph`] and [`BaselineParams::panda`] for the numbers.
//!
//! Allocation: every buffer is sized in [`Baseline::new`]; the tick's own code allocates only
//! on the first tick (the posture copy). Measured with a counting allocator: on the
//! pantograph 0 allocations per tick after the first; on the Panda (`Pose6` + `ChainDynamics`
//! models behind the traits) 1 per tick, outside this module (not located).

use ucm_core::nalgebra::DMatrix;
use ucm_core::stages::{self, InertiaFactor};
use ucm_core::{Kinematics, NominalInertia, TorqueModel};

use crate::sim::{MAX_AXES, Observation, StepInfo, TaskController};

/// Which conventional scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaselineKind {
    /// Cartesian impedance without force regulation (Franka example).
    Impedance,
    /// Admittance outer loop around the DOB position loop (ros2_controllers style).
    Admittance,
    /// Position control, force PI after a force threshold, hysteresis for release.
    Switching,
    /// Parallel force/position control: PD + force PI on the same axis.
    Parallel,
}

impl BaselineKind {
    /// `impedance`, `admittance`, `switching`, `parallel`.
    pub fn name(self) -> &'static str {
        match self {
            BaselineKind::Impedance => "impedance",
            BaselineKind::Admittance => "admittance",
            BaselineKind::Switching => "switching",
            BaselineKind::Parallel => "parallel",
        }
    }

    /// All four.
    pub fn all() -> [BaselineKind; 4] {
        [
            BaselineKind::Impedance,
            BaselineKind::Admittance,
            BaselineKind::Switching,
            BaselineKind::Parallel,
        ]
    }
}

/// Parameters of a baseline. Per-axis vectors have the task dimension `m`, per-joint vectors
/// the DOF `n`. Defaults come from [`BaselineParams::pantograph`] / [`BaselineParams::panda`].
#[derive(Clone, Debug, PartialEq)]
pub struct BaselineParams {
    /// The scheme.
    pub kind: BaselineKind,
    /// Position stiffness `K_p` per task axis, 1/s² (task acceleration per metre or radian).
    pub kp: Vec<f64>,
    /// Position damping `K_d` per task axis, 1/s.
    pub kd: Vec<f64>,
    /// Impedance only: task stiffness per axis in N/m (N·m/rad for rotations) with the Franka
    /// example's damping `2√K` (N·s/m), instead of `Λ_0 K_p` and `Λ_0 K_d`. Default `None`.
    /// The controller is then named `impedance_franka`.
    pub stiffness: Option<Vec<f64>>,
    /// DOB bandwidth per joint, rad/s (not used by the impedance controller).
    pub dob_bandwidth: Vec<f64>,
    /// Bandwidth of the velocity estimator that produced `q̇`, rad/s (`None`: exact velocity).
    /// The DOB filters its torque the same way (velocity-consistent DOB).
    pub velocity_bandwidth: Option<f64>,
    /// Torque limit per joint, N·m: the output is clamped to it (the DOB sees the clamped
    /// torque).
    pub torque_limit: Vec<f64>,
    /// The task axes with force control (selection), per task axis.
    pub force_axes: Vec<bool>,
    /// Contact is detected on a force axis when `|F| > on_fraction · |F_ref|`. Default 0.25.
    pub on_fraction: f64,
    /// Contact is released when `|F| < off_fraction · |F_ref|` or the reference comes back
    /// out past the point where contact was detected. Default 0.1.
    pub off_fraction: f64,
    /// Force PI proportional gain, m/s² per N (switching, parallel).
    pub kf_p: f64,
    /// Force PI integral gain, m/s² per N·s (switching, parallel).
    pub kf_i: f64,
    /// Velocity damping of the switching scheme's force mode, 1/s.
    pub kf_v: f64,
    /// Decay rate of the parallel scheme's force integral while out of contact, 1/s.
    pub integral_leak: f64,
    /// Admittance mass `M_a`, kg.
    pub adm_mass: f64,
    /// Admittance damping `D_a`, N·s/m.
    pub adm_damping: f64,
    /// Admittance stiffness `K_a`, N/m.
    pub adm_stiffness: f64,
    /// Posture joint angles, rad (`None`: the first measured configuration). Used if `n > m`.
    pub posture: Option<Vec<f64>>,
    /// Posture stiffness, 1/s² (UMC default 25).
    pub posture_kp: f64,
    /// Posture damping, 1/s (UMC default 10).
    pub posture_kd: f64,
    /// Damping `λ` of the pseudo-inverse. Default 1e-6.
    pub singularity_damping: f64,
}

impl BaselineParams {
    /// The pantograph tuning (Exp-1..3, 5 kHz, `K_e` = 5 000 N/m, `D_e` = 17 N·s/m), force
    /// axis y. The force-loop gains are the choices of the stated grids of
    /// [`crate::baseline_tuning`] on the worst of Exp-1..3 (F/T sensor; the smallest force
    /// error with free motion ≤ 1 mm and torque chatter ≤ 2 × the UMC's; `cargo run --release
    /// -p ucm-robots --example tune_baselines`); the numbers in brackets are the worst force
    /// error over Exp-1..3 of the previous default and of the choice:
    ///
    /// * position loop (admittance, switching, parallel): `K_p = C K = 150 · 500 = 75 000`
    ///   1/s², `K_d = C + K = 650` 1/s (the UMC's free-motion poles), DOB 500 rad/s, the
    ///   velocity estimate's 2 000 rad/s, torque limit 1.70 N·m (the drive's peak);
    /// * impedance: `K_p,i = ω_i²`, `K_d,i = 2 ζ ω_i` (times `Λ_ii(q_0)` in the law), ω = 100
    ///   rad/s on x, ω_f = 30 rad/s on the force axis y, ζ = 0.7: `K_p = (10 000, 900)` 1/s²,
    ///   `K_d = (140, 42)` 1/s (6.83 → 1.80, Exp-1). It has no force feedback; a soft force
    ///   axis is its only way to turn the reference's penetration into a force near the
    ///   reference, and the 1 mm free-motion limit stops it there (ω_f = 15: 0.47 with 3.5 mm).
    ///   The previous default, the position loop's 75 000 / 650 on both axes, pressed the
    ///   torque limit into the wall;
    /// * switching force mode: with a perfect inner loop `ẍ = a` and `F = K_e δ` the
    ///   characteristic polynomial is `s³ + k_v s² + k_fp K_e s + k_fi K_e`; a triple pole at
    ///   ω_f gives `k_v = 3ω_f`, `k_fp = 3ω_f²/K_e`, `k_fi = ω_f³/K_e`
    ///   ([`crate::baseline_tuning::switching_gains`]). ω_f = 500 rad/s: `k_v = 1 500` 1/s,
    ///   `k_fp = 150` m/s²/N, `k_fi = 25 000` m/s²/(N·s); contact detected at 50 % of the
    ///   reference, released at 20 % (0.115 → 0.030, Exp-3 the worst; ω_f = 600 is better
    ///   still, 0.026, but chatters beyond the limit);
    /// * parallel: `k_fp = 20` m/s²/N, `k_fi = 100 000` m/s²/(N·s) (0.083 → 0.045). The choice
    ///   sits next to divergent grid points (`k_fi = 100 000` diverges with `k_fp ≤ 1`,
    ///   `150 000` with `k_fp ≤ 10`): the rule asks for no margin, and the robustness table
    ///   shows what that costs;
    /// * admittance: `M_a = 0.02` kg, `D_a = 5` N·s/m, `K_a = 5` N/m (0.29, Exp-2 the worst;
    ///   the previous `M_a = 0.05` lost the free motion on Exp-2). In contact its force error
    ///   is `M_a ẍ_ref + D_a ẋ_ref + K_a (x_ref − x_surface)`, the reference moving into the
    ///   surface at up to 0.11 m/s: small `D_a`, `K_a` win until the chatter limit;
    /// * thresholds (admittance, parallel) 25 % / 10 % of the force reference (0.5 N / 0.2 N at
    ///   2 N: 10σ and 4σ of the sensor noise).
    pub fn pantograph(kind: BaselineKind, torque_limit: f64) -> Self {
        Self {
            kind,
            kp: vec![75_000.0; 2],
            kd: vec![650.0; 2],
            stiffness: None,
            dob_bandwidth: vec![500.0; 2],
            velocity_bandwidth: Some(crate::sensors::DEFAULT_VELOCITY_BANDWIDTH),
            torque_limit: vec![torque_limit; 2],
            force_axes: vec![false, true],
            on_fraction: 0.25,
            off_fraction: 0.1,
            kf_p: 24.0,
            kf_i: 1600.0,
            kf_v: 600.0,
            integral_leak: 20.0,
            adm_mass: 0.02,
            adm_damping: 5.0,
            adm_stiffness: 5.0,
            posture: None,
            posture_kp: 25.0,
            posture_kd: 10.0,
            singularity_damping: 1e-6,
        }
        .with_kind_defaults()
    }

    fn with_kind_defaults(mut self) -> Self {
        match self.kind {
            BaselineKind::Impedance => {
                self.kp = vec![10_000.0, 900.0];
                self.kd = vec![140.0, 42.0];
            }
            BaselineKind::Switching => {
                crate::baseline_tuning::switching_gains(&mut self, 500.0, 5_000.0);
                self.on_fraction = 0.5;
                self.off_fraction = 0.2;
            }
            BaselineKind::Parallel => {
                self.kf_p = 20.0;
                self.kf_i = 100_000.0;
            }
            BaselineKind::Admittance => {}
        }
        self
    }

    /// The Panda table tuning (1 kHz, `K_e` = 10 000 N/m, `D_e` = 100 N·s/m), force axis z.
    /// Force-loop gains and the impedance gains are the choices of the stated grids of
    /// [`crate::baseline_tuning`] on `panda_table` (same rule as the pantograph's; numbers in
    /// brackets: force error of the previous default and of the choice):
    ///
    /// * position loop: `K_p = C K = 20 · 400 = 8 000` 1/s², `K_d = 420` 1/s (the UMC's
    ///   `C = 20`, `K = 400`), DOB 600 rad/s, velocity estimate 2 000 rad/s, posture 25 / 10
    ///   (the UMC's);
    /// * impedance ([`PANDA_IMPEDANCE`]): ω = 40 rad/s on x, y and the rotations, ω_f = 30 rad/s
    ///   on z, ζ = 0.7 (`K_p,i = ω_i²`, `K_d,i = 2ζω_i`, times `Λ_ii(q_0)`) (38 → 4.4, peak
    ///   191 → 6.0, free-motion error 0.51 m → 0.69 mm). The previous default, the position
    ///   loop's 8 000 / 420 times `Λ(q_0)`, pressed the 2 cm reference penetration into the
    ///   table with hundreds of newtons and bounced. Softer z gains press closer to 10 N
    ///   (ω_f = 10: 0.21) but miss the 1 mm free-motion limit (3.0 mm);
    /// * switching: triple pole at ω_f = 80 rad/s: `k_v = 240`, `k_fp = 1.92`, `k_fi = 51.2`
    ///   (unchanged: the grid's best);
    /// * parallel: `k_fp = 2`, `k_fi = 5 000` (0.0183 → 0.0179);
    /// * admittance: `M_a = 0.56` kg, `D_a = 2` N·s/m, `K_a = 0` (0.026 → 0.021). With
    ///   `K_a = 0` the offset δ is not pulled back after release: the free-motion error rises
    ///   from 0.17 mm to 0.48 mm, inside the rule's 1 mm.
    pub fn panda(kind: BaselineKind, torque_limit: &[f64]) -> Self {
        let mut p = Self {
            kind,
            kp: vec![8_000.0; 6],
            kd: vec![420.0; 6],
            stiffness: None,
            dob_bandwidth: vec![600.0; 7],
            velocity_bandwidth: Some(2000.0),
            torque_limit: torque_limit.to_vec(),
            force_axes: vec![false, false, true, false, false, false],
            on_fraction: 0.25,
            off_fraction: 0.1,
            kf_p: 1.92,
            kf_i: 51.2,
            kf_v: 240.0,
            integral_leak: 20.0,
            adm_mass: 0.56,
            adm_damping: 2.0,
            adm_stiffness: 0.0,
            posture: None,
            posture_kp: 25.0,
            posture_kd: 10.0,
            singularity_damping: 1e-6,
        };
        match kind {
            BaselineKind::Parallel => {
                p.kf_p = 2.0;
                p.kf_i = 5000.0;
            }
            BaselineKind::Impedance => {
                let (w, w_f, zeta) = PANDA_IMPEDANCE;
                crate::baseline_tuning::impedance_gains(&mut p, w, w_f, zeta, 2);
            }
            BaselineKind::Switching | BaselineKind::Admittance => {}
        }
        p
    }
}

/// The impedance gains of the URDF arms (`ω`, `ω_f`, `ζ`: rad/s on every task axis but the
/// force axis, rad/s on the force axis, damping ratio), chosen by the grid of
/// [`crate::baseline_tuning`] on `panda_table` ([`BaselineParams::panda`]).
pub const PANDA_IMPEDANCE: (f64, f64, f64) = (40.0, 30.0, 0.7);

/// A baseline controller on kinematics `K`, with nominal inertia `I` and torque model `T`
/// (gravity, Coriolis, friction: used to seed the DOB and as the impedance controller's
/// compensation).
pub struct Baseline<K: Kinematics, I: NominalInertia, T: TorqueModel> {
    kin: K,
    inertia: I,
    model: T,
    kin_scratch: K::Scratch,
    inertia_scratch: I::Scratch,
    model_scratch: T::Scratch,
    p: BaselineParams,
    name: String,
    n: usize,
    m: usize,
    started: bool,
    x: Vec<f64>,
    e: Vec<f64>,
    jac: DMatrix<f64>,
    a_n: InertiaFactor,
    h: Vec<f64>,
    t_dis: Vec<f64>,
    qd_prev: Vec<f64>,
    tau_prev: Vec<f64>,
    tau_prev2: Vec<f64>,
    tau_ref: Vec<f64>,
    posture: Vec<f64>,
    lambda0: Vec<f64>,
    contact: Vec<i8>,
    x_contact: Vec<f64>,
    integral: Vec<f64>,
    delta: Vec<f64>,
    delta_d: Vec<f64>,
    switches: usize,
    w: Work,
}

impl<K: Kinematics, I: NominalInertia, T: TorqueModel> Baseline<K, I, T> {
    /// A baseline of `params.kind`.
    ///
    /// # Panics
    /// If a per-axis or per-joint vector of `params` does not match the kinematics' sizes.
    #[track_caller]
    pub fn new(kin: K, inertia: I, model: T, params: BaselineParams) -> Self {
        let d = kin.dims();
        let (n, m) = (d.dof, d.task);
        for (what, len, want) in [
            ("kp", params.kp.len(), m),
            ("kd", params.kd.len(), m),
            (
                "stiffness",
                params.stiffness.as_ref().map_or(m, Vec::len),
                m,
            ),
            ("force_axes", params.force_axes.len(), m),
            ("dob_bandwidth", params.dob_bandwidth.len(), n),
            ("torque_limit", params.torque_limit.len(), n),
        ] {
            assert_eq!(len, want, "BaselineParams::{what} has the wrong length");
        }
        Self {
            kin_scratch: kin.new_scratch(),
            inertia_scratch: inertia.new_scratch(),
            model_scratch: model.new_scratch(),
            kin,
            inertia,
            model,
            name: if params.kind == BaselineKind::Impedance && params.stiffness.is_some() {
                "impedance_franka".to_string()
            } else {
                params.kind.name().to_string()
            },
            p: params,
            n,
            m,
            started: false,
            x: vec![0.0; d.coords],
            e: vec![0.0; m],
            jac: DMatrix::zeros(m, n),
            a_n: InertiaFactor::new(n),
            h: vec![0.0; n],
            t_dis: vec![0.0; n],
            qd_prev: vec![0.0; n],
            tau_prev: vec![0.0; n],
            tau_prev2: vec![0.0; n],
            tau_ref: vec![0.0; n],
            posture: vec![0.0; n],
            lambda0: vec![1.0; m],
            contact: vec![0; m],
            x_contact: vec![0.0; m],
            integral: vec![0.0; m],
            delta: vec![0.0; m],
            delta_d: vec![0.0; m],
            switches: 0,
            w: Work::new(n, m),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &BaselineParams {
        &self.p
    }

    /// How many times a force axis switched from position to force (contact detections).
    pub fn contact_switches(&self) -> usize {
        self.switches
    }

    /// The diagonal of the task inertia `Λ = (J A⁻¹ Jᵀ)⁻¹` at the first tick (kg, kg·m²),
    /// which turns the impedance controller's `K_p`, `K_d` into N/m and N·s/m.
    pub fn task_inertia(&self) -> &[f64] {
        &self.lambda0
    }

    /// Updates the contact indicator of the force axes from the force `f` (N).
    fn update_contact(&mut self, obs: &Observation<'_>, f: &[f64]) {
        for i in 0..self.m {
            if !self.p.force_axes[i] {
                self.contact[i] = 0;
                continue;
            }
            let fi = f[i];
            match self.contact[i] {
                0 => {
                    let d: i8 = if fi >= 0.0 { 1 } else { -1 };
                    let r = if d > 0 { obs.f_pos[i] } else { obs.f_neg[i] };
                    if fi.abs() > self.p.on_fraction * r.abs() {
                        self.contact[i] = d;
                        self.x_contact[i] = self.x[i];
                        self.integral[i] = 0.0;
                        self.switches += 1;
                    }
                }
                d => {
                    let r = if d > 0 { obs.f_pos[i] } else { obs.f_neg[i] };
                    let weak = f64::from(d) * fi < self.p.off_fraction * r.abs();
                    let out = f64::from(d) * (obs.x_ref[i] - self.x_contact[i]) < 0.0;
                    if weak || out {
                        self.contact[i] = 0;
                    }
                }
            }
        }
    }
}

impl<K: Kinematics, I: NominalInertia, T: TorqueModel> TaskController for Baseline<K, I, T> {
    fn name(&self) -> &str {
        &self.name
    }

    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        let (n, m) = (self.n, self.m);
        let dt = obs.dt;
        let mut info = StepInfo {
            axes: m.min(MAX_AXES),
            ..StepInfo::default()
        };
        let lam2 = self.p.singularity_damping * self.p.singularity_damping;
        let w = &mut self.w;
        let kinematics = self
            .kin
            .forward(&mut self.kin_scratch, obs.q, &mut self.x, &mut self.jac);
        let resolvable = kinematics.is_ok() && {
            self.inertia
                .inertia(&mut self.inertia_scratch, obs.q, self.a_n.matrix_mut());
            // Y = A⁻¹Jᵀ and the factor of JA⁻¹Jᵀ + λ²I.
            self.a_n.factor()
                && stages::consistent_inverse(
                    &self.jac,
                    &self.a_n,
                    lam2,
                    &mut w.ainv_jt,
                    &mut w.jaj,
                )
                .is_ok()
        };
        if !resolvable {
            info.fault = true;
            torque.copy_from_slice(&self.t_dis);
            return info;
        }
        self.kin.task_error(&self.x, obs.x_ref, &mut self.e);
        if !self
            .model
            .model_torque(&mut self.model_scratch, obs.q, obs.qd, &mut self.h)
        {
            self.h.fill(0.0);
        }
        stages::task_velocity(&self.jac, obs.qd, &mut w.xd);

        if !self.started {
            self.started = true;
            self.posture = self.p.posture.clone().unwrap_or_else(|| obs.q.to_vec());
            for i in 0..m {
                // Λ₀ᵢᵢ = eᵢᵀ (JA⁻¹Jᵀ)⁻¹ eᵢ.
                w.y_m.fill(0.0);
                w.y_m[i] = 1.0;
                stages::solve_task(&w.jaj, &mut w.y_m);
                self.lambda0[i] = w.y_m[i];
            }
            self.t_dis.copy_from_slice(&self.h);
            self.qd_prev.copy_from_slice(obs.qd);
            self.tau_prev.copy_from_slice(&self.h);
            self.tau_prev2.copy_from_slice(&self.h);
            self.tau_ref.copy_from_slice(&self.h);
        } else if dt > 0.0 {
            // Velocity-consistent DOB (3), the UMC's stages.
            stages::measured_acceleration(obs.qd, &self.qd_prev, dt, &mut w.tmp_n);
            self.a_n.mul(&w.tmp_n, &mut w.tmp_n2);
            let a_vel = self.p.velocity_bandwidth.map(|g| (-g * dt).exp());
            stages::torque_reference(a_vel, &self.tau_prev, &self.tau_prev2, &mut self.tau_ref);
            for (a, g) in w.a_dob.iter_mut().zip(&self.p.dob_bandwidth) {
                *a = (-g * dt).exp();
            }
            stages::dob(&w.a_dob, &self.tau_ref, &w.tmp_n2, &mut self.t_dis);
            self.qd_prev.copy_from_slice(obs.qd);
        }

        let zeros = [0.0; MAX_AXES];
        let f: &[f64] = obs.force.unwrap_or(&zeros[..m]);
        self.update_contact(obs, f);
        let w = &mut self.w;

        // Posture acceleration q̈_ns (used if n > m).
        w.ns.fill(0.0);
        if n > m {
            for i in 0..n {
                w.ns[i] = self.p.posture_kp * (self.posture[i] - obs.q[i])
                    - self.p.posture_kd * obs.qd[i];
            }
        }
        match self.p.kind {
            BaselineKind::Impedance => {
                for i in 0..m {
                    let ed = w.xd[i] - obs.xd_ref[i];
                    w.acc[i] = match &self.p.stiffness {
                        Some(k) => -k[i] * self.e[i] - 2.0 * k[i].sqrt() * ed,
                        None => self.lambda0[i] * (-self.p.kp[i] * self.e[i] - self.p.kd[i] * ed),
                    };
                }
                stages::transpose_map(&self.jac, &w.acc, &mut w.tau);
                // Null-space torque (I − Jᵀ J#ᵀ) A q̈_ns = A q̈_ns − Jᵀ (JA⁻¹Jᵀ)⁻¹ J q̈_ns.
                stages::null_space_torque(
                    &self.jac,
                    &self.a_n,
                    &w.jaj,
                    &w.ns,
                    &mut w.y_m,
                    &mut w.tmp_n2,
                    &mut w.tmp_n,
                );
                for i in 0..n {
                    w.tau[i] += w.tmp_n[i] + self.h[i];
                }
            }
            kind => {
                for i in 0..m {
                    let ed = w.xd[i] - obs.xd_ref[i];
                    let pd = obs.xdd_ref[i] - self.p.kd[i] * ed - self.p.kp[i] * self.e[i];
                    let c = self.contact[i];
                    let f_d = match c {
                        1 => obs.f_pos[i],
                        -1 => obs.f_neg[i],
                        _ => 0.0,
                    };
                    let df = f_d - f[i];
                    w.acc[i] = match kind {
                        BaselineKind::Switching if c != 0 => {
                            self.integral[i] += df * dt;
                            self.p.kf_p * df + self.p.kf_i * self.integral[i]
                                - self.p.kf_v * w.xd[i]
                        }
                        BaselineKind::Parallel if self.p.force_axes[i] => {
                            if c != 0 {
                                self.integral[i] += df * dt;
                            } else {
                                self.integral[i] *= (-self.p.integral_leak * dt).exp();
                            }
                            let fc = if c != 0 { self.p.kf_p * df } else { 0.0 };
                            pd + fc + self.p.kf_i * self.integral[i]
                        }
                        BaselineKind::Admittance if self.p.force_axes[i] => {
                            // M δ̈ + D δ̇ + K δ = F_d − F (F_d only in contact).
                            let dd = (df
                                - self.p.adm_damping * self.delta_d[i]
                                - self.p.adm_stiffness * self.delta[i])
                                / self.p.adm_mass;
                            self.delta_d[i] += dd * dt;
                            self.delta[i] += self.delta_d[i] * dt;
                            obs.xdd_ref[i] + dd
                                - self.p.kd[i] * (ed - self.delta_d[i])
                                - self.p.kp[i] * (self.e[i] - self.delta[i])
                        }
                        _ => pd,
                    };
                }
                // q̈ = J#_A a + (I − J#_A J) q̈_ns, then τ = A q̈ + T̂_dis (4), the UMC's stages.
                stages::resolve(
                    &self.jac,
                    &w.ainv_jt,
                    &w.jaj,
                    &w.acc,
                    (n > m).then_some(&w.ns[..]),
                    &mut w.y_m,
                    &mut w.tmp_n2,
                    &mut w.tmp_n,
                );
                stages::input_force(
                    &self.a_n,
                    &w.tmp_n,
                    &self.t_dis,
                    &self.p.torque_limit,
                    &w.no_rate_limit,
                    &self.tau_prev,
                    dt,
                    &mut w.tau,
                );
            }
        }
        for i in 0..n {
            let lim = self.p.torque_limit[i];
            let v = if w.tau[i].is_finite() { w.tau[i] } else { 0.0 };
            torque[i] = v.clamp(-lim, lim);
            self.tau_prev2[i] = self.tau_prev[i];
            self.tau_prev[i] = torque[i];
        }
        for i in 0..info.axes {
            info.mode[i] = self.contact[i];
            info.force_used[i] = f[i];
        }
        info
    }
}

/// Per-tick scratch of a [`Baseline`], sized once.
struct Work {
    /// DOB poles of this tick.
    a_dob: Vec<f64>,
    /// The baselines have no torque-rate limit: +∞ per joint.
    no_rate_limit: Vec<f64>,
    xd: Vec<f64>,
    acc: Vec<f64>,
    y_m: Vec<f64>,
    tmp_n: Vec<f64>,
    tmp_n2: Vec<f64>,
    ns: Vec<f64>,
    tau: Vec<f64>,
    ainv_jt: DMatrix<f64>,
    jaj: DMatrix<f64>,
}

impl Work {
    fn new(n: usize, m: usize) -> Self {
        Self {
            a_dob: vec![0.0; n],
            no_rate_limit: vec![f64::INFINITY; n],
            xd: vec![0.0; m],
            acc: vec![0.0; m],
            y_m: vec![0.0; m],
            tmp_n: vec![0.0; n],
            tmp_n2: vec![0.0; n],
            ns: vec![0.0; n],
            tau: vec![0.0; n],
            ainv_jt: DMatrix::zeros(n, m),
            jaj: DMatrix::zeros(m, m),
        }
    }
}

/// A baseline on the pantograph: `ucm_kinematics::Pantograph::default()`, the inertia and the
/// torque model (Coriolis, nominal friction) of the plant model, the tuning of
/// [`BaselineParams::pantograph`] with the drive's peak torque.
pub type PantographBaseline =
    Baseline<ucm_kinematics::Pantograph, crate::sim::ModelInertia, crate::sim::NominalTorque>;

/// Builds [`PantographBaseline`] of `kind` for `scenario`'s plant, with the exact model
/// (nominal inertia and friction × 1) and the default tuning.
pub fn pantograph_baseline(
    kind: BaselineKind,
    scenario: &crate::scenario::Scenario,
) -> (PantographBaseline, Vec<f64>) {
    pantograph_baseline_with(kind, scenario, &ModelError::default(), |_| {})
}

/// How wrong a baseline's model of the robot is: the same faults the UMC gets from
/// `ScenarioOptions::inertia_scale` and `ScenarioOptions::friction_scale`, so that a
/// robustness comparison puts every controller on the same wrong model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelError {
    /// Nominal inertia `A_n = S · M(q)`, dimensionless. Default 1.
    pub inertia_scale: f64,
    /// Scale of the nominal friction model against the plant's (0: none), dimensionless.
    /// Default 1.
    pub friction_scale: f64,
}

impl Default for ModelError {
    fn default() -> Self {
        Self {
            inertia_scale: 1.0,
            friction_scale: 1.0,
        }
    }
}

impl ModelError {
    /// The model error of a scenario run's options (its `inertia_scale`, `friction_scale`).
    pub fn of(opts: &crate::scenario::ScenarioOptions) -> Self {
        Self {
            inertia_scale: opts.inertia_scale,
            friction_scale: opts.friction_scale,
        }
    }
}

/// [`pantograph_baseline`] with a wrong model (`model`: the nominal inertia, and the
/// Coriolis and friction terms of the torque model, scaled as for the UMC) and the default
/// parameters edited by `edit` before construction (tuning grids).
///
/// # Panics
/// If `edit` leaves a per-axis or per-joint vector of the wrong length ([`Baseline::new`]).
#[track_caller]
pub fn pantograph_baseline_with(
    kind: BaselineKind,
    scenario: &crate::scenario::Scenario,
    model: &ModelError,
    edit: impl FnOnce(&mut BaselineParams),
) -> (PantographBaseline, Vec<f64>) {
    let plant = crate::pantograph::PantographPlant::new(scenario.plant);
    let lim = plant.params.motor.peak_output_torque();
    let mut params = BaselineParams::pantograph(kind, lim);
    edit(&mut params);
    let mut torque = crate::sim::NominalTorque::new(plant, model.inertia_scale, true);
    torque.friction_scale = model.friction_scale;
    let ctrl = Baseline::new(
        ucm_kinematics::Pantograph::default(),
        crate::sim::ModelInertia::new(plant, model.inertia_scale),
        torque,
        params,
    );
    (ctrl, vec![lim; 2])
}

/// A baseline on a URDF arm scenario (the Panda table task: [`ucm_kinematics::Pose6`]; the
/// planar arm: x-y [`ucm_kinematics::Axes`]), with the URDF's `ChainDynamics` as nominal
/// inertia and torque model (gravity, Coriolis), tuned by [`BaselineParams::panda`] with the
/// scenario's torque limits and force axis.
///
/// # Errors
/// If the URDF or the chain is rejected.
pub fn arm_baseline(
    kind: BaselineKind,
    s: &crate::arm::ArmScenario,
) -> Result<Box<dyn TaskController>, crate::arm::ArmError> {
    arm_baseline_with(kind, s, |_| {})
}

/// [`arm_baseline`] with the parameters edited by `edit` before construction (for tuning
/// sweeps).
///
/// # Errors
/// If the URDF or the chain is rejected.
pub fn arm_baseline_with(
    kind: BaselineKind,
    s: &crate::arm::ArmScenario,
    edit: impl FnOnce(&mut BaselineParams),
) -> Result<Box<dyn TaskController>, crate::arm::ArmError> {
    use ucm_kinematics::{
        Axes, Axis, ChainDynamics, ModelInertia, ModelTorque, Pose6, SerialChain, UrdfModel,
    };
    let model = UrdfModel::from_str(s.urdf)?;
    let mut chain = SerialChain::new(&model, s.base, s.tip)?;
    let mut tool = ucm_kinematics::Frame::identity();
    tool.translation.vector.z = s.tool_z;
    chain.set_tool(tool);
    let n = chain.dof();
    let kin: Box<dyn Kinematics<Scratch = ucm_kinematics::TaskScratch>> = match s.task {
        crate::arm::ArmTask::PlanarXY => Box::new(Axes::new(chain.clone(), &[Axis::X, Axis::Y])?),
        crate::arm::ArmTask::Pose => Box::new(Pose6::new(chain.clone())),
    };
    let m = kin.dims().task;
    let umc = (s.params)(n, m);
    let mut p = BaselineParams::panda(kind, &umc.torque_limit);
    p.kp = vec![umc.c[0] * umc.k[0]; m];
    p.kd = vec![umc.c[0] + umc.k[0]; m];
    if kind == BaselineKind::Impedance {
        let (w, w_f, zeta) = PANDA_IMPEDANCE;
        crate::baseline_tuning::impedance_gains(&mut p, w, w_f, zeta, s.force_axis);
    }
    p.dob_bandwidth = umc.dob_bandwidth.clone();
    p.force_axes = (0..m).map(|i| i == s.force_axis).collect();
    p.posture = Some(s.q0.clone());
    p.posture_kp = umc.null_space.stiffness;
    p.posture_kd = umc.null_space.damping;
    edit(&mut p);
    let dynamics = ChainDynamics::new(&model, &chain)?;
    Ok(Box::new(Baseline::new(
        kin,
        ModelInertia::new(dynamics.clone()),
        ModelTorque::new(dynamics),
        p,
    )))
}
