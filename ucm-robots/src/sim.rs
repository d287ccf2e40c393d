//! The simulation loop: a controller in the loop at a fixed period with zero-order-hold
//! torque, the plant integrated with RK4 substeps, contact evaluated inside every RK stage.
//!
//! Deterministic: the only randomness (sensor noise, period jitter) comes from [`crate::sensors::Pcg32`]
//! streams seeded by the run's seed.
//!
//! Controllers plug in through [`TaskController`]; [`UmcController`] wraps `ucm_core::Umc` with
//! the pantograph kinematics of `ucm_kinematics` (the controller's model) and a nominal inertia
//! and torque model taken from the plant model scaled by `S` (the controller's belief).

use ucm_core::nalgebra::DMatrix;
use ucm_core::{
    AxisMode, ForceSource, NominalInertia, ParamError, TickInput, TorqueModel, Umc, UmcParams,
};
use ucm_kinematics::Pantograph;

use crate::environment::Obstacle;
use crate::pantograph::{PantographPlant, PlantState, task_velocity};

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
        if let Ok(m) = self.plant.mass_matrix([q[0], q[1]]) {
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
pub struct UmcController<I: NominalInertia = ModelInertia, M: TorqueModel = NominalTorque> {
    umc: Umc<Pantograph, I, M>,
    state: ucm_core::UmcState<Pantograph, I, M>,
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
            state: umc.new_state(),
            umc,
            out,
            name: name.to_string(),
        })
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
            state: umc.new_state(),
            umc,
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
        matches!(self.umc.params().force_source, ForceSource::Measured)
    }

    fn step(&mut self, obs: &Observation<'_>, torque: &mut [f64]) -> StepInfo {
        umc_step(&self.umc, &mut self.state, &mut self.out, obs, torque)
    }
}

/// One UMC tick behind [`TaskController::step`]: the observation as a `TickInput`, the torque
/// out, the per-axis modes and forces as a [`StepInfo`]. Shared by every UMC controller of the
/// simulations (pantograph and URDF arms).
pub fn umc_step<K: ucm_core::Kinematics, I: NominalInertia, M: TorqueModel>(
    umc: &Umc<K, I, M>,
    state: &mut ucm_core::UmcState<K, I, M>,
    out: &mut ucm_core::TickOutput,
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
    let fault = umc.step(state, &input, out).is_err();
    torque.copy_from_slice(&out.torque);
    let mut info = StepInfo {
        axes: out.mode.len().min(MAX_AXES),
        fault,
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
    /// Contact force at time `t` for the current state.
    pub fn contact(&self, t: f64, s: &PlantState) -> Result<ContactState, PlantFault> {
        let g = self.plant.geometry(s.q).map_err(|_| PlantFault)?;
        Ok(self.contact_at(t, g.p, task_velocity(&g, s.qd)))
    }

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

    fn deriv(&self, t: f64, s: &PlantState, tau: [f64; 2]) -> Result<[f64; 4], PlantFault> {
        let g = self.plant.geometry(s.q).map_err(|_| PlantFault)?;
        let c = self.contact_at(t, g.p, task_velocity(&g, s.qd));
        let qdd = self
            .plant
            .acceleration_at(s, &g, tau, [-c.f_e[0], -c.f_e[1]], self.friction);
        Ok([s.qd[0], s.qd[1], qdd[0], qdd[1]])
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
            let k1 = self.deriv(t0, &s, tau)?;
            let k2 = self.deriv(t0 + h / 2.0, &add(&s, &k1, h / 2.0), tau)?;
            let k3 = self.deriv(t0 + h / 2.0, &add(&s, &k2, h / 2.0), tau)?;
            let k4 = self.deriv(t0 + h, &add(&s, &k3, h), tau)?;
            let mut k = [0.0; 4];
            for i in 0..4 {
                k[i] = (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0;
            }
            self.state = add(&s, &k, h);
        }
        Ok(())
    }
}
