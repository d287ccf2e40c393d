//! The one simulation loop, [`run_loop`], for every plant (the pantograph and the URDF arms): a
//! controller in the loop at a fixed period with zero-order-hold torque, the plant integrated
//! by RK4 substeps with the contact evaluated inside every RK stage, one record vocabulary
//! ([`crate::record::columns`]) and one metrics function ([`crate::metrics::fill`]).
//!
//! A plant is a [`Plant`]: its state, one control period of integration with substeps, and
//! what the sensors see at the current state ([`Sensed`]). [`PlantSim`] is the pantograph's,
//! `crate::arm::ArmPlant` the URDF arms'.
//!
//! Deterministic: the only randomness (sensor noise, period jitter, dropped ticks) comes from
//! [`crate::sensors::Pcg32`] streams seeded by the run's seed.
//!
//! Controllers plug in through [`TaskController`]; [`UmcController`] wraps `ucm_core::Umc`,
//! under `ucm_core::Supervisor` by default ([`Guarded`]), with the pantograph kinematics of
//! `ucm_kinematics` (the controller's model) and a nominal inertia and torque model taken from
//! the plant model scaled by `S` (the controller's belief). [`umc_step`] is the one place where
//! the simulation calls the controller's tick.

use ucm_core::nalgebra::DMatrix;
use ucm_core::{
    AxisMode, Fault, ForceSource, Kinematics, NominalInertia, ParamError, SafetyLimits, Supervisor,
    SupervisorState, TickInput, TickOutput, TorqueModel, Umc, UmcParams, UmcState,
};
use ucm_kinematics::Pantograph;

use crate::environment::Obstacle;
use crate::pantograph::{Geometry, PantographPlant, PlantState, task_velocity};
use crate::record::{FaultEvent, RunRecord, columns as col};
use crate::sensors::{ForceSensor, JointSensors, Pcg32, saturate};

/// Largest number of task axes a [`StepInfo`] reports.
pub const MAX_AXES: usize = 6;

/// What a controller sees in one tick. Slices are per joint or per task axis.
///
/// Forces follow the paper's convention: the force the robot exerts on the environment,
/// positive when the robot presses in the positive axis direction.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Time, s.
    pub t: f64,
    /// Period since the previous tick, s (measured, includes jitter).
    pub dt: f64,
    /// Measured joint angles, rad.
    pub q: &'a [f64],
    /// Estimated joint velocities, rad/s.
    pub qd: &'a [f64],
    /// Force fed to the controller, N; `None` when the controller estimates it (RFOB).
    pub force: Option<&'a [f64]>,
    /// Task reference, m.
    pub x_ref: &'a [f64],
    /// Reference velocity, m/s.
    pub xd_ref: &'a [f64],
    /// Reference acceleration, m/s².
    pub xdd_ref: &'a [f64],
    /// `F⁺_ref` per axis, N (> 0).
    pub f_pos: &'a [f64],
    /// `F⁻_ref` per axis, N (< 0).
    pub f_neg: &'a [f64],
}

/// What a controller reports about one tick.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepInfo {
    /// Number of task axes filled in `mode` and `force_used`.
    pub axes: usize,
    /// Mode per axis: 0 position, +1 force (pushing +), −1 force (pushing −).
    pub mode: [i8; MAX_AXES],
    /// The force the controller used (measured or estimated), N.
    pub force_used: [f64; MAX_AXES],
    /// `true` if the controller reported a fault this tick (it then wrote a safe torque).
    pub fault: bool,
    /// The fault the supervisor holds latched after this tick, if the controller runs under
    /// one (`None` otherwise).
    pub latched: Option<Fault>,
}

/// A task-space controller in the loop. Two required methods.
pub trait TaskController {
    /// A short name for records (`umc`, …).
    fn name(&self) -> &str;

    /// One control period: write the joint torque (N·m) into `torque`.
    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo;

    /// `true` (default) if the controller needs a force measurement in
    /// [`Observation::force`]; `false` if it estimates the force itself.
    fn wants_force(&self) -> bool {
        true
    }

    /// `true` if the controller runs under a supervisor. Default `false`.
    fn supervised(&self) -> bool {
        false
    }

    /// Clears a latched supervisor fault (`ucm_core::Supervisor::resume`) and returns it.
    /// Default: nothing to clear.
    fn resume(&mut self) -> Option<Fault> {
        None
    }
}

impl<T: TaskController + ?Sized> TaskController for &mut T {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        (**self).step(obs, torque)
    }
    fn wants_force(&self) -> bool {
        (**self).wants_force()
    }
    fn supervised(&self) -> bool {
        (**self).supervised()
    }
    fn resume(&mut self) -> Option<Fault> {
        (**self).resume()
    }
}

impl<T: TaskController + ?Sized> TaskController for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        (**self).step(obs, torque)
    }
    fn wants_force(&self) -> bool {
        (**self).wants_force()
    }
    fn supervised(&self) -> bool {
        (**self).supervised()
    }
    fn resume(&mut self) -> Option<Fault> {
        (**self).resume()
    }
}

/// The UMC as the simulation runs it, model and state together: under the supervisor (the
/// default of every scenario, example and `ucm simulate`) or bare (`--no-supervisor`, for
/// comparison).
#[allow(clippy::large_enum_variant)]
pub enum Guarded<K: Kinematics, I: NominalInertia, M: TorqueModel> {
    /// `ucm_core::Supervisor` around the controller, and its state.
    Supervised(Supervisor<K, I, M>, SupervisorState<K, I, M>),
    /// The controller alone, and its state.
    Bare(Umc<K, I, M>, UmcState<K, I, M>),
}

impl<K: Kinematics, I: NominalInertia, M: TorqueModel> Guarded<K, I, M> {
    /// `umc` under a supervisor with `limits`, or bare when `limits` is `None`; the state is
    /// allocated here.
    pub fn new(umc: Umc<K, I, M>, limits: Option<SafetyLimits>) -> Result<Self, ParamError> {
        Ok(match limits {
            Some(l) => {
                let sup = Supervisor::new(umc, l)?;
                let st = sup.new_state();
                Guarded::Supervised(sup, st)
            }
            None => {
                let st = umc.new_state();
                Guarded::Bare(umc, st)
            }
        })
    }

    /// The controller.
    pub fn umc(&self) -> &Umc<K, I, M> {
        match self {
            Guarded::Supervised(s, _) => s.controller(),
            Guarded::Bare(u, _) => u,
        }
    }

    /// The supervisor's latched fault (`None` when bare).
    pub fn fault(&self) -> Option<Fault> {
        match self {
            Guarded::Supervised(_, st) => st.fault(),
            Guarded::Bare(..) => None,
        }
    }

    /// Tells the controller's state (and the supervisor's) which torque was applied before the
    /// next tick, the reference of the torque-rate limit (`UmcState::set_previous_torque`).
    /// Ignored if `torque` has the wrong length or a non-finite entry.
    pub fn set_previous_torque(&mut self, torque: &[f64]) {
        match self {
            Guarded::Supervised(_, st) => st.set_previous_torque(torque),
            Guarded::Bare(_, st) => st.set_previous_torque(torque),
        }
    }

    /// `SupervisorState::resume` (bare: nothing to clear, returns `None`).
    pub fn resume(&mut self) -> Option<Fault> {
        match self {
            Guarded::Supervised(_, st) => st.resume(),
            Guarded::Bare(..) => None,
        }
    }

    /// The same controller under a supervisor with `limits` (`None`: unchanged). The
    /// controller's state starts fresh.
    pub fn supervise(self, limits: Option<SafetyLimits>) -> Result<Self, ParamError> {
        match (self, limits) {
            (Guarded::Bare(u, _), Some(l)) => Guarded::new(u, Some(l)),
            (g, _) => Ok(g),
        }
    }
}

/// Whether and how a simulated UMC runs under `ucm_core::Supervisor`.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Supervision {
    /// Under the supervisor with the scenario's default limits ([`default_safety_limits`] of
    /// its force references and speeds). The default.
    #[default]
    ScenarioDefault,
    /// Under the supervisor with these limits.
    Limits(SafetyLimits),
    /// The bare controller (for comparison).
    Off,
}

impl Supervision {
    /// The limits to use, given the scenario's defaults (`None`: no supervisor).
    pub fn limits(&self, scenario_default: SafetyLimits) -> Option<SafetyLimits> {
        match self {
            Supervision::ScenarioDefault => Some(scenario_default),
            Supervision::Limits(l) => Some(l.clone()),
            Supervision::Off => None,
        }
    }
}

/// How long the contact force of a simulated scenario must stay above its cap before the
/// supervisor latches a `contact_force` fault, s: 5 ms (25 ticks), `SafetyLimits::contact_force_fault_time`.
/// An impact on a 1 MN/m surface exceeds the cap for about half a period of the contact's
/// resonance (1.2 ms), a force loop that pushes too hard for good (docs/robustness.md).
pub const DEFAULT_CONTACT_FORCE_FAULT_TIME: f64 = 5e-3;

/// Default supervisor limits of the simulated scenarios, from the largest force reference
/// `f_max` (N) and the fastest reference speed `v_max` (m/s) of the run: contact-force fault at
/// `10 f_max` (and at least 20 N), free-motion speed fault at `10 v_max` (and at least 1 m/s),
/// the watchdog's default window `[0.2, 5] Δt`, no force-reference cap. Chosen so that the
/// nominal runs never trip (checked by the tests: the paper's experiments and the arms' example
/// applications latch no fault and keep their metrics) while a controller that pushes 10 × too
/// hard or runs away is stopped.
pub fn default_safety_limits(f_max: f64, v_max: f64) -> SafetyLimits {
    SafetyLimits {
        contact_force_fault: (10.0 * f_max).max(20.0),
        contact_force_fault_time: DEFAULT_CONTACT_FORCE_FAULT_TIME,
        free_speed_fault: (10.0 * v_max).max(1.0),
        ..SafetyLimits::default()
    }
}

/// The controller's nominal inertia: the plant model's `M(q)` times `scale` (`A_n = S M`).
/// Where the model cannot be assembled it returns the last good matrix (initially the
/// reflected rotor inertia on the diagonal).
#[derive(Clone, Debug)]
pub struct ModelInertia {
    plant: PantographPlant,
    scale: f64,
    last: [[f64; 2]; 2],
}

impl ModelInertia {
    /// `A_n(q) = scale · M(q)` of `plant`.
    pub fn new(plant: PantographPlant, scale: f64) -> Self {
        let jr = plant.params.motor.reflected_inertia() * scale;
        Self {
            plant,
            scale,
            last: [[jr, 0.0], [0.0, jr]],
        }
    }
}

impl NominalInertia for ModelInertia {
    /// The last valid `A_n` (held where the mass matrix cannot be evaluated).
    type Scratch = [[f64; 2]; 2];

    fn new_scratch(&self) -> [[f64; 2]; 2] {
        self.last
    }

    fn inertia(&self, last: &mut [[f64; 2]; 2], q: &[f64], a_n: &mut DMatrix<f64>) {
        // `mass_matrix` in its two steps: the geometry read in place in its `Result`, not
        // moved out of it or through a second one.
        if let Ok(g) = &self.plant.geometry([q[0], q[1]]) {
            let m = self.plant.mass_matrix_at(g);
            for r in 0..2 {
                for c in 0..2 {
                    last[r][c] = self.scale * m[r][c];
                }
            }
        }
        for r in 0..2 {
            for c in 0..2 {
                a_n[(r, c)] = last[r][c];
            }
        }
    }
}

/// The controller's torque model for the RFOB: nominal joint friction (the data-sheet
/// figures of [`crate::pantograph::MotorData`], with a wider Coulomb smoothing because the
/// velocity is an encoder estimate) and `S ×` the model's Coriolis/centrifugal torque.
#[derive(Clone, Debug)]
pub struct NominalTorque {
    plant: PantographPlant,
    scale: f64,
    /// Coulomb smoothing of the model, rad/s (default 0.05: about 2.5 × the velocity noise
    /// of the encoder estimate, so that noise does not flip the friction sign).
    pub smoothing: f64,
    /// `false`: no model (the RFOB then removes only `A_n q̈`).
    pub enabled: bool,
    /// Scale of the friction terms against the data sheet's, dimensionless (default 1): a
    /// wrong friction model.
    pub friction_scale: f64,
}

impl NominalTorque {
    /// The nominal model of `plant` with inertia scale `scale`.
    pub fn new(plant: PantographPlant, scale: f64, enabled: bool) -> Self {
        Self {
            plant,
            scale,
            smoothing: 0.05,
            enabled,
            friction_scale: 1.0,
        }
    }
}

impl TorqueModel for NominalTorque {
    type Scratch = ();

    fn new_scratch(&self) {}

    fn model_torque(&self, _: &mut (), q: &[f64], qd: &[f64], out: &mut [f64]) -> bool {
        if !self.enabled {
            return false;
        }
        let s = PlantState {
            q: [q[0], q[1]],
            qd: [qd[0], qd[1]],
        };
        let h = self.plant.bias(&s).unwrap_or([0.0; 2]);
        let m = &self.plant.params.motor;
        for i in 0..2 {
            out[i] = self.scale * h[i]
                + self.friction_scale
                    * (m.coulomb_friction * (qd[i] / self.smoothing).tanh()
                        + m.viscous_friction * qd[i]);
        }
        true
    }
}

/// The UMC (`ucm_core::Umc`) on the pantograph as a [`TaskController`], with the nominal
/// inertia `I` and torque model `M` it believes in (default: the plant model, scaled).
///
/// Built bare; [`UmcController::supervised`] puts it under `ucm_core::Supervisor` (what
/// `scenario::run_scenario` does by default).
pub struct UmcController<I: NominalInertia = ModelInertia, M: TorqueModel = NominalTorque> {
    umc: Guarded<Pantograph, I, M>,
    out: ucm_core::TickOutput,
    name: String,
}

impl<I: NominalInertia, M: TorqueModel> UmcController<I, M> {
    /// The UMC with a nominal inertia and torque model of the caller's (for example an
    /// identified model, `ucm_ident::IdentifiedDynamics`), named `name` in records.
    pub fn with_models(
        inertia: I,
        model: M,
        params: UmcParams,
        name: &str,
    ) -> Result<Self, ParamError> {
        let umc = Umc::with_model(Pantograph::default(), inertia, model, params)?;
        let out = umc.new_output();
        Ok(Self {
            umc: Guarded::new(umc, None)?,
            out,
            name: name.to_string(),
        })
    }

    /// The same controller under `ucm_core::Supervisor` with `limits` (`None`: stays bare).
    pub fn supervised(self, limits: Option<SafetyLimits>) -> Result<Self, ParamError> {
        let umc = self.umc.supervise(limits)?;
        Ok(Self { umc, ..self })
    }

    /// The controller and its supervisor.
    pub fn guarded(&self) -> &Guarded<Pantograph, I, M> {
        &self.umc
    }
}

impl UmcController {
    /// Builds the controller: kinematics `ucm_kinematics::Pantograph::default()` (the paper's
    /// geometry), nominal inertia and torque model from `plant` scaled by `inertia_scale`.
    pub fn new(
        plant: PantographPlant,
        inertia_scale: f64,
        params: UmcParams,
    ) -> Result<Self, ParamError> {
        Self::with_friction_scale(plant, inertia_scale, 1.0, params)
    }

    /// As [`UmcController::new`], with the nominal friction model scaled by `friction_scale`
    /// ([`NominalTorque::friction_scale`]).
    pub fn with_friction_scale(
        plant: PantographPlant,
        inertia_scale: f64,
        friction_scale: f64,
        params: UmcParams,
    ) -> Result<Self, ParamError> {
        let rfob = matches!(params.force_source, ForceSource::ReactionObserver { .. });
        let kin = Pantograph::default();
        let mut model = NominalTorque::new(plant, inertia_scale, rfob);
        model.friction_scale = friction_scale;
        let umc = Umc::with_model(kin, ModelInertia::new(plant, inertia_scale), model, params)?;
        let out = umc.new_output();
        Ok(Self {
            umc: Guarded::new(umc, None)?,
            out,
            name: "umc".to_string(),
        })
    }
}

impl<I: NominalInertia, M: TorqueModel> UmcController<I, M> {
    /// The last tick's full diagnostics.
    pub fn output(&self) -> &ucm_core::TickOutput {
        &self.out
    }
}

impl<I: NominalInertia, M: TorqueModel> TaskController for UmcController<I, M> {
    fn name(&self) -> &str {
        &self.name
    }

    fn wants_force(&self) -> bool {
        matches!(self.umc.umc().params().force_source, ForceSource::Measured)
    }

    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        umc_step(&mut self.umc, &mut self.out, obs, torque)
    }

    fn supervised(&self) -> bool {
        matches!(self.umc, Guarded::Supervised(..))
    }

    fn resume(&mut self) -> Option<Fault> {
        self.umc.resume()
    }
}

/// One UMC tick behind [`TaskController::step`]: the observation as a `TickInput`, the
/// controller's tick (through its supervisor when it has one), the torque out, the per-axis
/// modes and forces as a [`StepInfo`]. Shared by every UMC controller of the simulations
/// (pantograph and URDF arms): the one place the simulation calls `Umc::step`.
pub fn umc_step<K: Kinematics, I: NominalInertia, M: TorqueModel>(
    umc: &mut Guarded<K, I, M>,
    out: &mut TickOutput,
    obs: &Observation<'_>,
    torque: &mut [f64],
) -> StepInfo {
    let input = TickInput {
        q: obs.q,
        qd: obs.qd,
        x_ref: obs.x_ref,
        xd_ref: obs.xd_ref,
        xdd_ref: obs.xdd_ref,
        f_pos: obs.f_pos,
        f_neg: obs.f_neg,
        force: obs.force,
        dt: obs.dt,
    };
    let (fault, latched) = match umc {
        Guarded::Supervised(s, st) => {
            let r = s.step(st, &input, out);
            (r.is_err(), st.fault())
        }
        Guarded::Bare(u, st) => (u.step(st, &input, out).is_err(), None),
    };
    torque.copy_from_slice(&out.torque);
    let mut info = StepInfo {
        axes: out.mode.len().min(MAX_AXES),
        fault,
        latched,
        ..StepInfo::default()
    };
    for i in 0..info.axes {
        info.mode[i] = match out.mode[i] {
            AxisMode::Position => 0,
            AxisMode::ForcePositive => 1,
            AxisMode::ForceNegative => -1,
        };
        info.force_used[i] = out.force[i];
    }
    info
}

/// The plant and its environment, integrated with RK4.
#[derive(Clone, Debug)]
pub struct PlantSim {
    /// The plant model.
    pub plant: PantographPlant,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Friction on (default) or off.
    pub friction: bool,
    /// State.
    pub state: PlantState,
    /// The geometry of the last [`Plant::sense`]: the first RK stage of the next
    /// [`PlantSim::advance`] starts from the same configuration and reuses it (checked: same
    /// link lengths and `q`, bit for bit).
    sensed: Option<SensedGeometry>,
}

/// A geometry with the link lengths and configuration it was evaluated for (the geometry
/// depends on nothing else).
#[derive(Clone, Copy, Debug)]
struct SensedGeometry {
    key: [u64; 5],
    geometry: Geometry,
}

/// The bits of everything [`PantographPlant::geometry`] depends on: `h`, `l1`, `l2`, `q`.
fn geometry_key(plant: &PantographPlant, q: [f64; 2]) -> [u64; 5] {
    let p = &plant.params;
    [p.h, p.l1, p.l2, q[0], q[1]].map(f64::to_bits)
}

/// Contact summary at a state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactState {
    /// Force the robot exerts on the environment (paper `F_e`), N, task axes x, y.
    pub f_e: [f64; 2],
    /// Largest penetration depth, m.
    pub depth: f64,
    /// `true` if touching some obstacle.
    pub touching: bool,
}

/// The plant left its sane bounds or could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlantFault;

impl PlantSim {
    /// A simulation of `plant` among `obstacles` from `state`, friction on or off.
    pub fn new(
        plant: PantographPlant,
        obstacles: Vec<Obstacle>,
        friction: bool,
        state: PlantState,
    ) -> Self {
        Self {
            plant,
            obstacles,
            friction,
            state,
            sensed: None,
        }
    }

    /// The geometry at `q`: the one [`Plant::sense`] kept when it was evaluated for this plant
    /// and exactly this `q`, else a new evaluation.
    fn geometry_at(&self, q: [f64; 2]) -> Result<Geometry, PlantFault> {
        if let Some(c) = &self.sensed
            && c.key == geometry_key(&self.plant, q)
        {
            return Ok(c.geometry);
        }
        self.plant.geometry(q).map_err(|_| PlantFault)
    }

    /// Contact force at time `t` for the current state.
    pub fn contact(&self, t: f64, s: &PlantState) -> Result<ContactState, PlantFault> {
        let g = self.plant.geometry(s.q).map_err(|_| PlantFault)?;
        Ok(self.contact_at(t, g.p, task_velocity(&g, s.qd)))
    }

    #[inline(always)]
    fn contact_at(&self, t: f64, p: [f64; 2], v: [f64; 2]) -> ContactState {
        let mut c = ContactState::default();
        for ob in &self.obstacles {
            let f = ob.force(t, [p[0], p[1], 0.0], [v[0], v[1], 0.0]);
            if f.touching {
                c.touching = true;
                c.depth = c.depth.max(f.depth);
                c.f_e[0] -= f.on_robot[0];
                c.f_e[1] -= f.on_robot[1];
            }
        }
        c
    }

    /// One RK stage. It is compiled as one piece of straight-line code in [`Self::advance`]:
    /// `#[inline(always)]` here, on `deriv_at`, `contact_at`, and on the plant's and the
    /// obstacles' functions they call (with `#[inline]` alone, LLVM kept two or three of them
    /// as calls, the values passed through memory: 74.1 M instead of 67.7 M instructions for
    /// 1 s of Exp-1).
    #[inline(always)]
    fn deriv(&self, t: f64, s: &PlantState, tau: [f64; 2]) -> Result<[f64; 4], PlantFault> {
        // The friction first, so that nothing of the geometry is live across its `tanh` calls.
        let fr = self.plant.friction_torque(s.qd, self.friction);
        // A match, not `map_err(..)?`: the geometry is used where it lies, not moved into a
        // second `Result`.
        match self.plant.geometry(s.q) {
            Ok(g) => Ok(self.deriv_at(t, s, &g, tau, fr)),
            Err(_) => Err(PlantFault),
        }
    }

    #[inline(always)]
    fn deriv_at(
        &self,
        t: f64,
        s: &PlantState,
        g: &Geometry,
        tau: [f64; 2],
        fr: [f64; 2],
    ) -> [f64; 4] {
        let c = self.contact_at(t, g.p, task_velocity(g, s.qd));
        let qdd = self
            .plant
            .acceleration_with_friction(s, g, tau, [-c.f_e[0], -c.f_e[1]], fr);
        [s.qd[0], s.qd[1], qdd[0], qdd[1]]
    }

    /// Advances the state from `t` by `dt` with `substeps` RK4 steps, torque `tau` held.
    pub fn advance(
        &mut self,
        t: f64,
        dt: f64,
        substeps: usize,
        tau: [f64; 2],
    ) -> Result<(), PlantFault> {
        let h = dt / substeps as f64;
        let add = |s: &PlantState, k: &[f64; 4], f: f64| PlantState {
            q: [s.q[0] + f * k[0], s.q[1] + f * k[1]],
            qd: [s.qd[0] + f * k[2], s.qd[1] + f * k[3]],
        };
        for n in 0..substeps {
            let t0 = t + n as f64 * h;
            let s = self.state;
            // The first stage reuses the geometry of the last `sense` where it lies (as
            // `geometry_at` would, without copying it out).
            let k1 = match &self.sensed {
                Some(c) if n == 0 && c.key == geometry_key(&self.plant, s.q) => {
                    let fr = self.plant.friction_torque(s.qd, self.friction);
                    self.deriv_at(t0, &s, &c.geometry, tau, fr)
                }
                _ => self.deriv(t0, &s, tau)?,
            };
            let k2 = self.deriv(t0 + h / 2.0, &add(&s, &k1, h / 2.0), tau)?;
            let k3 = self.deriv(t0 + h / 2.0, &add(&s, &k2, h / 2.0), tau)?;
            let k4 = self.deriv(t0 + h, &add(&s, &k3, h), tau)?;
            let mut k = [0.0; 4];
            for i in 0..4 {
                k[i] = (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0;
            }
            self.state = add(&s, &k, h);
        }
        self.sensed = None;
        Ok(())
    }
}

/// What the sensors can see of a plant at its current state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sensed {
    /// Tool (end-effector) position, m; `z = 0` for the planar pantograph.
    pub p: [f64; 3],
    /// Contact force the robot exerts on the environment (paper `F_e`), N, Cartesian axes.
    pub f_e: [f64; 3],
    /// Largest penetration depth, m.
    pub depth: f64,
    /// `true` if touching some obstacle.
    pub touching: bool,
}

/// A simulated plant for [`run_loop`]: its state, one control period of integration with the
/// torque held, and what the sensors see. Two plants: [`PlantSim`] (the pantograph) and
/// `crate::arm::ArmPlant` (URDF arms).
pub trait Plant {
    /// Number of joints `n`.
    fn dof(&self) -> usize;
    /// True joint positions, rad (length `n`).
    fn q(&self) -> &[f64];
    /// True joint velocities, rad/s (length `n`).
    fn qd(&self) -> &[f64];
    /// Tool position and contact at time `t` (s) for the current state.
    fn sense(&mut self, t: f64) -> Result<Sensed, PlantFault>;
    /// Advances the state from `t` by `dt` (s) with `substeps` integration steps, joint torque
    /// `tau` (N·m, length `n`) held (zero-order hold).
    fn advance(&mut self, t: f64, dt: f64, substeps: usize, tau: &[f64]) -> Result<(), PlantFault>;
}

impl Plant for PlantSim {
    fn dof(&self) -> usize {
        2
    }
    fn q(&self) -> &[f64] {
        &self.state.q
    }
    fn qd(&self) -> &[f64] {
        &self.state.qd
    }
    fn sense(&mut self, t: f64) -> Result<Sensed, PlantFault> {
        let s = self.state;
        let g = self.geometry_at(s.q)?;
        self.sensed = Some(SensedGeometry {
            key: geometry_key(&self.plant, s.q),
            geometry: g,
        });
        let c = self.contact_at(t, g.p, task_velocity(&g, s.qd));
        Ok(Sensed {
            p: [g.p[0], g.p[1], 0.0],
            f_e: [c.f_e[0], c.f_e[1], 0.0],
            depth: c.depth,
            touching: c.touching,
        })
    }
    fn advance(&mut self, t: f64, dt: f64, substeps: usize, tau: &[f64]) -> Result<(), PlantFault> {
        PlantSim::advance(self, t, dt, substeps, [tau[0], tau[1]])
    }
}

/// Where the force fed to the controller comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceFeed {
    /// The exact contact force.
    Ideal,
    /// The F/T sensor model ([`crate::sensors::ForceSensorParams`]).
    Sensor,
    /// None: the controller's reaction force observer (`ForceSource::ReactionObserver`).
    Rfob,
}

impl ForceFeed {
    /// `ideal`, `sensor`, `rfob`.
    pub fn name(self) -> &'static str {
        match self {
            ForceFeed::Ideal => "ideal",
            ForceFeed::Sensor => "sensor",
            ForceFeed::Rfob => "rfob",
        }
    }
}

/// Sane bounds of a run: beyond them it stops and is flagged `diverged` (`docs/metrics.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Largest joint speed `|q̇_i|`, rad/s.
    pub max_joint_speed: f64,
    /// Largest joint angle `|q_i|`, rad.
    pub max_joint_angle: f64,
    /// Largest contact force on a Cartesian axis, N.
    pub max_force: f64,
    /// Largest penetration depth, m.
    pub max_depth: f64,
}

/// A reference sample: what the controller is asked to do at one instant. Sized once by
/// [`RefSample::new`]; a [`ReferenceSource`] overwrites it every tick.
#[derive(Clone, Debug, PartialEq)]
pub struct RefSample {
    /// Task reference `x_ref` (task coordinates: m, and a quaternion for pose tasks).
    pub x: Vec<f64>,
    /// `ẋ_ref` per task axis.
    pub xd: Vec<f64>,
    /// `ẍ_ref` per task axis.
    pub xdd: Vec<f64>,
    /// `F⁺_ref` per task axis, N (N·m), > 0.
    pub f_pos: Vec<f64>,
    /// `F⁻_ref` per task axis, N (N·m), < 0.
    pub f_neg: Vec<f64>,
    /// The tool position the reference stands for, m, Cartesian (recorded as `x_ref`, `y_ref`,
    /// `z_ref`).
    pub position: [f64; 3],
}

impl RefSample {
    /// Zeros for `coords` task coordinates and `m` task axes.
    pub fn new(coords: usize, m: usize) -> Self {
        Self {
            x: vec![0.0; coords],
            xd: vec![0.0; m],
            xdd: vec![0.0; m],
            f_pos: vec![0.0; m],
            f_neg: vec![0.0; m],
            position: [0.0; 3],
        }
    }
}

/// A reference trajectory. Two required methods.
pub trait ReferenceSource {
    /// A sample of the right sizes (called once, at set-up).
    fn sample(&self) -> RefSample;
    /// The reference at `t` (s) into `r` (allocation-free).
    fn at(&self, t: f64, r: &mut RefSample);
}

/// Configuration of one [`run_loop`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoopConfig {
    /// Nominal control period, s.
    pub dt: f64,
    /// Integration substeps per control period.
    pub substeps: usize,
    /// Number of control periods.
    pub ticks: usize,
    /// Period jitter: each period is `dt (1 + jitter · u)`, `u` uniform in `[−1, 1]`.
    pub jitter: f64,
    /// Probability that a controller tick is dropped (the drive holds the last torque).
    pub drop_rate: f64,
    /// Seed of the jitter and drop streams.
    pub seed: u64,
    /// Record every n-th tick (≥ 1). [`run_loop`] reads 0 as 1; the scenario and arm front
    /// ends refuse 0 with a typed error before they get here.
    pub record_every: usize,
    /// Where the force fed to the controller comes from (when it wants one).
    pub force_feed: ForceFeed,
    /// Feed the exact joint velocity instead of the estimate.
    pub exact_velocity: bool,
    /// The drive's torque limit per joint, N·m.
    pub torque_limit: Vec<f64>,
    /// Cartesian axes recorded (`x, y` = 2 for the pantograph; 3 for arms).
    pub position_axes: usize,
    /// Task axes 0..`force_axes` are Cartesian forces (the F/T reading is fed to them, and they
    /// get the per-force-axis columns); the other task axes get zero force.
    pub force_axes: usize,
    /// Sane bounds.
    pub bounds: Bounds,
}

/// The sensors of a run: joint encoders with the velocity estimate, and the F/T sensor
/// (`force_axes` channels).
#[derive(Clone, Debug)]
pub struct LoopSensors {
    /// Encoders, delay, velocity estimate.
    pub joints: JointSensors,
    /// The F/T sensor model.
    pub force: ForceSensor,
}

fn fault_kind(f: &Fault) -> &'static str {
    match f {
        Fault::Tick(_) => "tick",
        Fault::Period { .. } => "period",
        Fault::ContactForce { .. } => "contact_force",
        Fault::Speed { .. } => "speed",
        _ => "other",
    }
}

/// The one simulation loop. Per control tick: sense the plant, read the encoders (and the F/T
/// sensor when the controller wants a force), build the [`Observation`], call the controller,
/// saturate, record, then integrate the plant over the period with the torque held. A dropped
/// tick (`drop_rate`) skips the controller; the next one sees the longer period. A fault the
/// supervisor latches goes into `rec.supervisor_faults`. The run stops early, flagged
/// `diverged`, when the plant cannot be evaluated or leaves `cfg.bounds`.
///
/// `rec` carries the header (scenario, controller, force source, obstacle outline); the loop
/// fills the columns of [`crate::record::columns`], `max_depth_m` and the metrics of
/// [`crate::metrics::fill`]. Every buffer is allocated before the first tick.
pub fn run_loop<P, C, R>(
    plant: &mut P,
    ctrl: &mut C,
    reference: &R,
    sensors: &mut LoopSensors,
    cfg: &LoopConfig,
    mut rec: RunRecord,
) -> RunRecord
where
    P: Plant + ?Sized,
    C: TaskController + ?Sized,
    R: ReferenceSource + ?Sized,
{
    let n = plant.dof();
    let na = cfg.position_axes.min(3);
    let nf = cfg.force_axes.min(na).min(MAX_AXES);
    let wants_force = ctrl.wants_force();
    rec.supervised = ctrl.supervised();
    let mut r = reference.sample();
    let m = r.f_pos.len();

    // Column layout, fixed at set-up; filled by index in the loop (a map lookup per column
    // per tick cost 10 % of the run), moved into the record at the end.
    let mut names: Vec<String> = Vec::new();
    for a in &col::AXES[..na] {
        names.push(a.to_string());
        names.push(col::reference(a));
        names.push(col::force(a));
    }
    for a in &col::AXES[..nf] {
        names.push(col::force_used(a));
        names.push(col::force_ref_pos(a));
        names.push(col::force_ref_neg(a));
        names.push(col::mode(a));
        if wants_force {
            names.push(col::force_measured(a));
        }
    }
    for i in 0..n {
        names.push(col::tau(i));
        names.push(col::q(i));
        names.push(col::qd(i));
    }
    names.push(col::CONTACT.into());
    names.push(col::DEPTH.into());
    names.push(col::FAULT.into());
    let record_every = cfg.record_every.max(1);
    let cap = cfg.ticks / record_every + 1;
    rec.time.reserve(cap);
    let mut cols: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(cap)).collect();

    let mut jitter_rng = Pcg32::new(cfg.seed, 0x7177E5);
    let mut drop_rng = Pcg32::new(cfg.seed, 0xD409);
    let mut info = StepInfo::default();
    let mut q_meas = vec![0.0; n];
    let mut qd_est = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut f_sensor = vec![0.0; nf];
    let mut f_task = vec![0.0; m];
    let mut t = 0.0;
    let mut dt_prev = cfg.dt;
    let mut diverged = false;
    let mut max_depth: f64 = 0.0;
    let mut latched: Option<Fault> = None;
    for k in 0..cfg.ticks {
        let Ok(c) = plant.sense(t) else {
            diverged = true;
            break;
        };
        max_depth = max_depth.max(c.depth);
        let dropped = cfg.drop_rate > 0.0 && k > 0 && drop_rng.next_f64() < cfg.drop_rate;
        reference.at(t, &mut r);
        if !dropped {
            let v = sensors.joints.read(plant.q(), dt_prev, &mut q_meas);
            if cfg.exact_velocity {
                qd_est.copy_from_slice(plant.qd());
            } else {
                qd_est.copy_from_slice(v);
            }
            let force: Option<&[f64]> = if !wants_force {
                None
            } else {
                match cfg.force_feed {
                    ForceFeed::Ideal => f_sensor.copy_from_slice(&c.f_e[..nf]),
                    ForceFeed::Sensor | ForceFeed::Rfob => {
                        sensors.force.read(&c.f_e[..nf], dt_prev, &mut f_sensor)
                    }
                }
                f_task.fill(0.0);
                f_task[..nf].copy_from_slice(&f_sensor);
                Some(&f_task)
            };
            let obs = Observation {
                t,
                dt: dt_prev,
                q: &q_meas,
                qd: &qd_est,
                force,
                x_ref: &r.x,
                xd_ref: &r.xd,
                xdd_ref: &r.xdd,
                f_pos: &r.f_pos,
                f_neg: &r.f_neg,
            };
            info = ctrl.step(&obs, &mut tau);
            saturate(&mut tau, &cfg.torque_limit);
            dt_prev = 0.0;
            if info.latched != latched {
                if let Some(f) = info.latched {
                    rec.supervisor_faults.push(FaultEvent {
                        time_s: t,
                        kind: fault_kind(&f).to_string(),
                        detail: f.to_string(),
                    });
                }
                latched = info.latched;
            }
        }

        if k % record_every == 0 {
            rec.time.push(t);
            // Straight into the columns, in their order (no row buffer to copy from).
            let mut next = cols.iter_mut();
            let mut put = |v: f64| {
                if let Some(column) = next.next() {
                    column.push(v);
                }
            };
            for a in 0..na {
                put(c.p[a]);
                put(r.position[a]);
                put(c.f_e[a]);
            }
            for a in 0..nf {
                put(info.force_used[a]);
                put(r.f_pos[a]);
                put(r.f_neg[a]);
                put(f64::from(info.mode[a]));
                if wants_force {
                    put(f_sensor[a]);
                }
            }
            let (q, qd) = (plant.q(), plant.qd());
            for i in 0..n {
                put(tau[i]);
                put(q[i]);
                put(qd[i]);
            }
            put(if c.touching { 1.0 } else { 0.0 });
            put(c.depth);
            put(if info.fault { 1.0 } else { 0.0 });
        }

        let dt_k = if cfg.jitter > 0.0 {
            cfg.dt * (1.0 + cfg.jitter * (2.0 * jitter_rng.next_f64() - 1.0))
        } else {
            cfg.dt
        };
        if plant.advance(t, dt_k, cfg.substeps, &tau).is_err() {
            diverged = true;
            break;
        }
        t += dt_k;
        // The period the next controller tick sees: all the time since the last one.
        dt_prev += dt_k;
        let b = &cfg.bounds;
        let (q, qd) = (plant.q(), plant.qd());
        let sane = q.iter().chain(qd).all(|v| v.is_finite())
            && qd.iter().all(|v| v.abs() < b.max_joint_speed)
            && q.iter().all(|v| v.abs() < b.max_joint_angle)
            && c.f_e.iter().all(|f| f.abs() < b.max_force)
            && c.depth < b.max_depth;
        if !sane {
            diverged = true;
            break;
        }
    }
    for (name, column) in names.into_iter().zip(cols) {
        rec.columns.insert(name, column);
    }
    rec.metrics.insert("max_depth_m".into(), max_depth);
    crate::metrics::fill(&mut rec, diverged);
    rec
}
