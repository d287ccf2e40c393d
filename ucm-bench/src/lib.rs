//! Measurement harness for ucm.
//!
//! The same set-ups serve the criterion benchmarks (`cargo bench -p ucm-bench`) and the quick
//! `ucm bench` command: a controller tick on the pantograph (2-DOF, analytic kinematics) and on
//! the Franka Panda (7-DOF URDF, 6-D pose task) with constant and with model inertia; the URDF
//! forward kinematics + Jacobian beside the `k` crate's on the same chain; and, given a counting
//! allocator, the number of heap allocations per tick.
//!
//! Timing: medians over repeated batches after a warm-up, with `std::time::Instant`. These are
//! measurements, never assertions.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::DMatrix;
use ucm_core::{
    ConstantInertia, Kinematics, KinematicsInertia, TickInput, TickOutput, Umc, UmcParams, UmcState,
};
use ucm_kinematics::{
    ChainDynamics, DynamicsData, ModelInertia, Pantograph, Pose6, Pose6Dynamics, SerialChain,
    UrdfModel,
};

pub mod alloc;

/// Where the shipped robot descriptions are.
pub fn models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../ucm-robots/models")
}

/// One closed-loop-like tick workload: a controller, its output buffer and the state it is fed.
pub trait Workload {
    /// Runs one iteration (one tick, or one FK + Jacobian).
    fn run(&mut self, k: usize);

    /// How many iterations so far returned an error (a tick refused its input or faulted),
    /// so that a benchmark cannot silently time an error path; 0 for workloads that cannot
    /// fail.
    fn failures(&self) -> usize {
        0
    }
}

/// Counts a refused or faulted tick ([`Workload::failures`]).
#[inline(always)]
fn tally(failures: &mut usize, tick: Result<(), ucm_core::TickError>) {
    if tick.is_err() {
        *failures += 1;
    }
}

/// Length of [`PantographTick`]'s table of tick inputs (0.2 s at 200 µs; the trajectory is
/// periodic over it, so cycling through it has no jump).
pub const PANTOGRAPH_INPUT_TICKS: usize = 1000;

/// The pantograph with Table 1 gains, analytic kinematics, constant diagonal inertia.
///
/// [`PantographTick::new`] feeds the tick from a table of inputs computed at set-up (joint
/// angles, reference position and velocity along a periodic trajectory), so that the time
/// measured is the controller's `Umc::step` and not the `sin`/`cos` that synthesise its input;
/// Pinocchio's benchmarks time their algorithms on precomputed states the same way.
/// [`PantographTick::synthesized`] is the workload as it was before issue 15's last round: the
/// input computed in the loop from `t` (two `sin` and one `sin_cos`, ≈ 290 instructions per
/// tick), kept so that earlier measurements can be repeated.
pub struct PantographTick {
    umc: Umc<Pantograph, ConstantInertia>,
    state: UmcState<Pantograph, ConstantInertia, ()>,
    out: TickOutput,
    q0: [f64; 2],
    /// Per tick: `q₁, q₂, x_ref, ẋ_ref` of the first axis (the second axis' reference is
    /// constant); empty for [`PantographTick::synthesized`].
    inputs: Vec<[f64; 4]>,
    failures: usize,
}

impl PantographTick {
    /// Builds the workload at the paper's reference start point, its inputs tabulated: the
    /// joints dithered by ±0.1 mrad and the reference moving by ±1 mm along x, both at
    /// 5 Hz, over [`PANTOGRAPH_INPUT_TICKS`] ticks of 200 µs.
    pub fn new() -> Self {
        let mut w = Self::synthesized();
        let omega = 2.0 * std::f64::consts::PI / (PANTOGRAPH_INPUT_TICKS as f64 * 200e-6);
        w.inputs = (0..PANTOGRAPH_INPUT_TICKS)
            .map(|k| {
                let (s, c) = (omega * k as f64 * 200e-6).sin_cos();
                let d = 1e-4 * s;
                [w.q0[0] + d, w.q0[1] - d, 1e-3 * s, 1e-3 * omega * c]
            })
            .collect();
        w
    }

    /// The workload with its input computed in the loop from `t` (the measurement of
    /// `pantograph_tick_ns` until Dec 20 2026; `tick_ir pantograph_synth`).
    pub fn synthesized() -> Self {
        let pan = Pantograph::default();
        let q0 = pan.inverse([0.0, 0.25]).expect("reachable");
        let mut p = UmcParams::paper_table1();
        p.torque_limit = vec![1.5, 1.5];
        let umc = Umc::new(pan, ConstantInertia::diagonal(&[0.01, 0.01]), p).expect("params");
        let out = umc.new_output();
        let state = umc.new_state();
        Self {
            umc,
            state,
            out,
            q0,
            inputs: Vec::new(),
            failures: 0,
        }
    }
}

impl Default for PantographTick {
    fn default() -> Self {
        Self::new()
    }
}

impl Workload for PantographTick {
    fn run(&mut self, k: usize) {
        let (q, x_ref, xd_ref) = match self.inputs.get(k % PANTOGRAPH_INPUT_TICKS) {
            Some(&[q1, q2, x, xd]) => ([q1, q2], [x, 0.26], [xd, 0.0]),
            None => {
                let t = k as f64 * 200e-6;
                let d = 1e-4 * (t * 7.0).sin();
                (
                    [self.q0[0] + d, self.q0[1] - d],
                    [0.03 * t.sin(), 0.26],
                    [0.03 * t.cos(), 0.0],
                )
            }
        };
        let input = TickInput {
            q: &q,
            qd: &[0.01, -0.01],
            x_ref: &x_ref,
            xd_ref: &xd_ref,
            xdd_ref: &[0.0, 0.0],
            f_pos: &[2.0, 2.0],
            f_neg: &[-2.0, -2.0],
            force: Some(&[0.0, 0.1]),
            dt: 200e-6,
        };
        tally(
            &mut self.failures,
            self.umc.step(&mut self.state, &input, &mut self.out),
        );
    }

    fn failures(&self) -> usize {
        self.failures
    }
}

/// Loads the Panda chain `panda_link0` → `panda_link8`.
pub fn panda_chain() -> (UrdfModel, SerialChain) {
    let model = UrdfModel::from_file(models_dir().join("panda.urdf")).expect("panda.urdf");
    let chain = SerialChain::new(&model, "panda_link0", "panda_link8").expect("chain");
    (model, chain)
}

/// A Panda configuration away from singularities.
pub const PANDA_Q: [f64; 7] = [0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7];

/// The Panda with a 6-D pose task; inertia constant (the diagonal of A(q₀)) or from the model
/// (CRBA every tick).
///
/// The joint angles move along the same 1000-tick dither as before Dec 23 2026, its
/// `1e-4 sin(0.0063 k)` tabulated at set-up (so the inputs are bitwise the earlier ones
/// and the `sin` is not timed with the tick).
pub struct PandaTick<I: ucm_core::NominalInertia, K: Kinematics = Pose6> {
    umc: Umc<K, I>,
    state: UmcState<K, I, ()>,
    out: TickOutput,
    x_ref: [f64; 7],
    dither: Vec<f64>,
    failures: usize,
}

/// The Panda workloads' joint dither, one value per tick of its 1000-tick cycle.
fn panda_dither() -> Vec<f64> {
    (0..1000)
        .map(|k| 1e-4 * (k as f64 * 0.0063).sin())
        .collect()
}

fn panda_params() -> UmcParams {
    let mut p = UmcParams::new(7, 6);
    p.torque_limit = vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
    p
}

fn panda_reference(chain: &SerialChain) -> [f64; 7] {
    let mut jac = DMatrix::zeros(6, 7);
    let mut x = [0.0; 7];
    let pose = Pose6::new(chain.clone());
    let mut scratch = ucm_core::Kinematics::new_scratch(&pose);
    ucm_core::Kinematics::forward(&pose, &mut scratch, &PANDA_Q, &mut x, &mut jac).expect("fk");
    x[2] -= 0.01;
    x
}

impl PandaTick<ConstantInertia> {
    /// Constant diagonal nominal inertia.
    pub fn constant() -> Self {
        let (model, chain) = panda_chain();
        let dynamics = ChainDynamics::new(&model, &chain).expect("dynamics");
        let mut dynamics_data = dynamics.new_data();
        let mut a = DMatrix::zeros(7, 7);
        dynamics.mass_matrix(&mut dynamics_data, &PANDA_Q, &mut a);
        let diag: Vec<f64> = (0..7).map(|i| a[(i, i)]).collect();
        let x_ref = panda_reference(&chain);
        let umc = Umc::new(
            Pose6::new(chain),
            ConstantInertia::diagonal(&diag),
            panda_params(),
        )
        .expect("params");
        let out = umc.new_output();
        let state = umc.new_state();
        Self {
            umc,
            state,
            out,
            x_ref,
            dither: panda_dither(),
            failures: 0,
        }
    }
}

impl PandaTick<KinematicsInertia, Pose6Dynamics> {
    /// `A_n(q)` from the URDF dynamics every tick, the frames computed once for the pose,
    /// the Jacobian and the CRBA ([`Pose6Dynamics`] with [`KinematicsInertia`]).
    pub fn model() -> Self {
        let (model, chain) = panda_chain();
        let x_ref = panda_reference(&chain);
        let kin = Pose6Dynamics::new(&model, chain).expect("dynamics");
        let umc = Umc::new(kin, KinematicsInertia, panda_params()).expect("params");
        let out = umc.new_output();
        let state = umc.new_state();
        Self {
            umc,
            state,
            out,
            x_ref,
            dither: panda_dither(),
            failures: 0,
        }
    }
}

impl PandaTick<ModelInertia> {
    /// `A_n(q)` from the URDF dynamics every tick, with a kinematic pass of its own
    /// ([`ModelInertia`] beside [`Pose6`]: two passes per tick; the set-up of
    /// [`PandaTick::model`] before it shared the pass).
    pub fn model_two_passes() -> Self {
        let (model, chain) = panda_chain();
        let dynamics = ChainDynamics::new(&model, &chain).expect("dynamics");
        let x_ref = panda_reference(&chain);
        let umc = Umc::new(
            Pose6::new(chain),
            ModelInertia::new(dynamics),
            panda_params(),
        )
        .expect("params");
        let out = umc.new_output();
        let state = umc.new_state();
        Self {
            umc,
            state,
            out,
            x_ref,
            dither: panda_dither(),
            failures: 0,
        }
    }
}

impl<I: ucm_core::NominalInertia, K: Kinematics> Workload for PandaTick<I, K> {
    fn run(&mut self, k: usize) {
        let d = self.dither.get(k % 1000).copied().unwrap_or(0.0);
        let mut q = PANDA_Q;
        for (i, qi) in q.iter_mut().enumerate() {
            *qi += d * (i as f64 + 1.0);
        }
        let input = TickInput {
            q: &q,
            qd: &[0.01; 7],
            x_ref: &self.x_ref,
            xd_ref: &[0.0; 6],
            xdd_ref: &[0.0; 6],
            f_pos: &[10.0; 6],
            f_neg: &[-10.0; 6],
            force: Some(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            dt: 1e-3,
        };
        tally(
            &mut self.failures,
            self.umc.step(&mut self.state, &input, &mut self.out),
        );
    }

    fn failures(&self) -> usize {
        self.failures
    }
}

/// The compiled chain's forward kinematics + 6 × 7 Jacobian on the Panda.
pub struct UrdfFkJacobian {
    chain: SerialChain,
    jac: DMatrix<f64>,
    /// Sum of an entry, to keep the optimiser honest.
    pub sink: f64,
}

impl UrdfFkJacobian {
    /// The Panda chain.
    pub fn new() -> Self {
        let (_, chain) = panda_chain();
        Self {
            chain,
            jac: DMatrix::zeros(6, 7),
            sink: 0.0,
        }
    }
}

impl Default for UrdfFkJacobian {
    fn default() -> Self {
        Self::new()
    }
}

impl Workload for UrdfFkJacobian {
    fn run(&mut self, k: usize) {
        let mut q = PANDA_Q;
        q[0] += 1e-6 * (k % 100) as f64;
        let f = self.chain.forward(&q, &mut self.jac);
        self.sink += f.translation.vector[0] + self.jac[(0, 0)];
    }
}

/// The `k` crate on the same chain: `set_joint_positions_unchecked`, `update_transforms`,
/// `end_transform` and `k::jacobian` (allocating, behind locks).
pub struct KFkJacobian {
    arm: k::SerialChain<f64>,
    /// Sum of an entry, to keep the optimiser honest.
    pub sink: f64,
}

impl KFkJacobian {
    /// The Panda chain loaded by `k` from the same file.
    pub fn new() -> Self {
        let chain = k::Chain::<f64>::from_urdf_file(models_dir().join("panda.urdf"))
            .expect("k loads panda.urdf");
        let end = chain.find_link("panda_link8").expect("panda_link8");
        let arm = k::SerialChain::from_end(end);
        Self { arm, sink: 0.0 }
    }
}

impl Default for KFkJacobian {
    fn default() -> Self {
        Self::new()
    }
}

impl Workload for KFkJacobian {
    fn run(&mut self, k: usize) {
        let mut q = PANDA_Q;
        q[0] += 1e-6 * (k % 100) as f64;
        self.arm.set_joint_positions_unchecked(&q);
        self.arm.update_transforms();
        let t = self.arm.end_transform();
        let j = k::jacobian(&self.arm);
        self.sink += t.translation.vector[0] + j[(0, 0)];
    }
}

/// A fixed set of joint states to cycle through, as Pinocchio's benchmarks do (its
/// `benchmark/timings.cpp` times every algorithm over a batch of random configurations).
#[derive(Clone, Debug)]
pub struct States {
    n: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl States {
    /// `count` states of `chain`: `q` uniform within the joint position limits (±π where a
    /// limit is infinite), `q̇` and `q̈` uniform in [−1, 1] rad/s and rad/s², from a fixed
    /// seed (SplitMix64), so every run times the same inputs.
    pub fn random(chain: &SerialChain, count: usize, seed: u64) -> Self {
        let n = chain.dof();
        let mut state = seed;
        let mut unit = move || {
            // SplitMix64, then the top 53 bits as a double in [0, 1).
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..count {
            for l in chain.limits() {
                let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() {
                    (l.lower, l.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                q.push(lo + (hi - lo) * unit());
            }
            qd.extend((0..n).map(|_| 2.0 * unit() - 1.0));
            qdd.extend((0..n).map(|_| 2.0 * unit() - 1.0));
        }
        Self { n, q, qd, qdd }
    }

    /// States given as flat row-major arrays (`count × n` each), e.g. the configurations
    /// Pinocchio was timed on.
    ///
    /// # Panics
    /// If the lengths are not equal multiples of `n` (`n > 0`).
    #[track_caller]
    pub fn from_rows(n: usize, q: Vec<f64>, qd: Vec<f64>, qdd: Vec<f64>) -> Self {
        assert!(
            n > 0 && q.len().is_multiple_of(n) && q.len() == qd.len() && q.len() == qdd.len(),
            "states must be count x n"
        );
        Self { n, q, qd, qdd }
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.q.len() / self.n
    }

    /// `true` if there are none.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// State `k` (modulo the count): `(q, q̇, q̈)`.
    pub fn get(&self, k: usize) -> (&[f64], &[f64], &[f64]) {
        let i = (k % self.len()) * self.n;
        let r = i..i + self.n;
        (&self.q[r.clone()], &self.qd[r.clone()], &self.qdd[r])
    }
}

/// Number of random states of the CRBA, RNEA and FK + J measurements.
pub const RANDOM_STATES: usize = 1000;

/// The Panda chain's joint-space inertia `A(q)` by CRBA ([`ChainDynamics::mass_matrix`])
/// over [`States`].
pub struct PandaCrba {
    dynamics: ChainDynamics,
    data: DynamicsData,
    a: DMatrix<f64>,
    states: States,
    /// Sum of an entry, to keep the optimiser honest.
    pub sink: f64,
}

impl PandaCrba {
    /// On `states` (of the Panda chain).
    pub fn new(states: States) -> Self {
        let (model, chain) = panda_chain();
        let dynamics = ChainDynamics::new(&model, &chain).expect("dynamics");
        let data = dynamics.new_data();
        Self {
            dynamics,
            data,
            a: DMatrix::zeros(7, 7),
            states,
            sink: 0.0,
        }
    }

    /// The matrix of the last run.
    pub fn last(&self) -> &DMatrix<f64> {
        &self.a
    }
}

impl Workload for PandaCrba {
    fn run(&mut self, k: usize) {
        let (q, _, _) = self.states.get(k);
        self.dynamics.mass_matrix(&mut self.data, q, &mut self.a);
        self.sink += self.a[(0, 6)];
    }
}

/// The Panda chain's inverse dynamics `τ = A q̈ + b + g` by RNEA
/// ([`ChainDynamics::inverse_dynamics`]) over [`States`].
pub struct PandaRnea {
    dynamics: ChainDynamics,
    data: DynamicsData,
    tau: [f64; 7],
    states: States,
    /// Sum of an entry, to keep the optimiser honest.
    pub sink: f64,
}

impl PandaRnea {
    /// On `states` (of the Panda chain).
    pub fn new(states: States) -> Self {
        let (model, chain) = panda_chain();
        let dynamics = ChainDynamics::new(&model, &chain).expect("dynamics");
        let data = dynamics.new_data();
        Self {
            dynamics,
            data,
            tau: [0.0; 7],
            states,
            sink: 0.0,
        }
    }

    /// The torques of the last run.
    pub fn last(&self) -> &[f64; 7] {
        &self.tau
    }
}

impl Workload for PandaRnea {
    fn run(&mut self, k: usize) {
        let (q, qd, qdd) = self.states.get(k);
        self.dynamics
            .inverse_dynamics(&mut self.data, q, qd, qdd, &mut self.tau);
        self.sink += self.tau[0];
    }
}

/// The Panda chain's FK + 6 × 7 Jacobian ([`SerialChain::forward`]) over [`States`].
pub struct PandaFkJacobian {
    chain: SerialChain,
    jac: DMatrix<f64>,
    states: States,
    /// Sum of an entry, to keep the optimiser honest.
    pub sink: f64,
    last_position: [f64; 3],
}

impl PandaFkJacobian {
    /// On `states` (of the Panda chain).
    pub fn new(states: States) -> Self {
        let (_, chain) = panda_chain();
        Self {
            chain,
            jac: DMatrix::zeros(6, 7),
            states,
            sink: 0.0,
            last_position: [0.0; 3],
        }
    }

    /// The tool position and Jacobian of the last run.
    pub fn last(&self) -> ([f64; 3], &DMatrix<f64>) {
        (self.last_position, &self.jac)
    }
}

impl Workload for PandaFkJacobian {
    fn run(&mut self, k: usize) {
        let (q, _, _) = self.states.get(k);
        let f = self.chain.forward(q, &mut self.jac);
        let p = f.translation.vector;
        self.last_position = [p.x, p.y, p.z];
        self.sink += p.x + self.jac[(0, 0)];
    }
}

/// Simulated seconds per wall-clock second of Exp-1 with its default options (the median of
/// `runs` runs; sensor model, RK4 with the scenario's default 2 substeps, 5 kHz controller,
/// under the supervisor, every tick recorded, the metrics at the end).
pub fn exp1_realtime_factor(runs: usize) -> f64 {
    use ucm_robots::scenario::{Scenario, ScenarioOptions, run_scenario};
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    let mut factors: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            let rec = run_scenario(&scenario, &opts).expect("exp1 runs");
            let simulated = rec.time.last().copied().unwrap_or(0.0) + opts.dt;
            simulated / start.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut factors)
}

/// The median of `values` (the upper one of an even count), `NaN` if there are none.
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

/// One tick's [`Observation`](ucm_robots::sim::Observation), owned.
#[derive(Clone, Debug)]
struct OwnedObservation {
    t: f64,
    dt: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    force: Option<Vec<f64>>,
    x_ref: Vec<f64>,
    xd_ref: Vec<f64>,
    xdd_ref: Vec<f64>,
    f_pos: Vec<f64>,
    f_neg: Vec<f64>,
}

impl OwnedObservation {
    fn of(o: &ucm_robots::sim::Observation<'_>) -> Self {
        Self {
            t: o.t,
            dt: o.dt,
            q: o.q.to_vec(),
            qd: o.qd.to_vec(),
            force: o.force.map(<[f64]>::to_vec),
            x_ref: o.x_ref.to_vec(),
            xd_ref: o.xd_ref.to_vec(),
            xdd_ref: o.xdd_ref.to_vec(),
            f_pos: o.f_pos.to_vec(),
            f_neg: o.f_neg.to_vec(),
        }
    }

    fn view(&self) -> ucm_robots::sim::Observation<'_> {
        ucm_robots::sim::Observation {
            t: self.t,
            dt: self.dt,
            q: &self.q,
            qd: &self.qd,
            force: self.force.as_deref(),
            x_ref: &self.x_ref,
            xd_ref: &self.xd_ref,
            xdd_ref: &self.xdd_ref,
            f_pos: &self.f_pos,
            f_neg: &self.f_neg,
        }
    }
}

/// A controller in the loop that keeps every observation it is given and every torque it
/// writes (set-up only: it allocates).
struct Recording<C> {
    inner: C,
    observations: Vec<OwnedObservation>,
    torques: Vec<Vec<f64>>,
}

impl<C: ucm_robots::sim::TaskController> ucm_robots::sim::TaskController for Recording<C> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn step(
        &mut self,
        obs: &ucm_robots::sim::Observation<'_>,
        torque: &mut [f64],
    ) -> ucm_robots::sim::StepInfo {
        self.observations.push(OwnedObservation::of(obs));
        let info = self.inner.step(obs, torque);
        self.torques.push(torque.to_vec());
        info
    }
    fn wants_force(&self) -> bool {
        self.inner.wants_force()
    }
    fn supervised(&self) -> bool {
        self.inner.supervised()
    }
    fn resume(&mut self) -> Option<ucm_core::Fault> {
        self.inner.resume()
    }
}

/// Exp-1's controller alone: the supervised UMC of one Exp-1 run (default options), replayed
/// tick by tick on the observations it was given in that run, with no plant, sensor,
/// reference or recording around it.
///
/// A fresh controller replaying the same observations computes the same torques, bit for bit
/// ([`Exp1ControllerReplay::replay`] returns them); the set-up run recorded them.
pub struct Exp1ControllerReplay {
    scenario: ucm_robots::scenario::Scenario,
    opts: ucm_robots::scenario::ScenarioOptions,
    observations: Vec<OwnedObservation>,
    torques: Vec<Vec<f64>>,
    simulated_s: f64,
}

impl Exp1ControllerReplay {
    /// Runs Exp-1 once with its default options, recording the controller's observations and
    /// torques.
    pub fn new() -> Result<Self, ucm_robots::scenario::SimError> {
        use ucm_robots::scenario::{Scenario, ScenarioOptions, run_with, scenario_controller};
        let scenario = Scenario::exp1();
        let opts = ScenarioOptions::default();
        let (ctrl, torque_limit) = scenario_controller(&scenario, &opts)?;
        let mut rec = Recording {
            inner: ctrl,
            observations: Vec::new(),
            torques: Vec::new(),
        };
        let run = run_with(&scenario, &opts, &mut rec, &torque_limit)?;
        let simulated_s = run.time.last().copied().unwrap_or(0.0) + opts.dt;
        Ok(Self {
            scenario,
            opts,
            observations: rec.observations,
            torques: rec.torques,
            simulated_s,
        })
    }

    /// Controller ticks in the run.
    pub fn ticks(&self) -> usize {
        self.observations.len()
    }

    /// Simulated time of the run, s.
    pub fn simulated_s(&self) -> f64 {
        self.simulated_s
    }

    /// The torques the controller wrote in the recorded run, one per tick, N·m.
    pub fn recorded_torques(&self) -> &[Vec<f64>] {
        &self.torques
    }

    /// Replays every tick through a fresh controller, handing each tick's torque (N·m) to
    /// `each`; returns the wall time of the ticks, s (the controller's construction is not
    /// timed).
    fn run_replay(
        &self,
        mut each: impl FnMut(&[f64]),
    ) -> Result<f64, ucm_robots::scenario::SimError> {
        use ucm_robots::sim::TaskController;
        let (mut ctrl, torque_limit) =
            ucm_robots::scenario::scenario_controller(&self.scenario, &self.opts)?;
        let mut torque = vec![0.0; torque_limit.len()];
        let start = Instant::now();
        for o in &self.observations {
            std::hint::black_box(ctrl.step(&o.view(), &mut torque));
            each(&torque);
        }
        Ok(start.elapsed().as_secs_f64())
    }

    /// Replays every tick through a fresh controller; returns the wall time of the ticks
    /// alone, s.
    pub fn replay_timed(&self) -> Result<f64, ucm_robots::scenario::SimError> {
        self.run_replay(|_| {})
    }

    /// Replays every tick through a fresh controller, as [`Exp1ControllerReplay::replay_timed`]
    /// does, and returns every torque, N·m.
    pub fn replay(&self) -> Result<Vec<Vec<f64>>, ucm_robots::scenario::SimError> {
        let mut torques = Vec::with_capacity(self.observations.len());
        self.run_replay(|t| torques.push(t.to_vec()))?;
        Ok(torques)
    }
}

/// Simulated seconds per wall-clock second of Exp-1's controller alone (the median of `runs`
/// replays, [`Exp1ControllerReplay`]): the real-time factor Exp-1 would have if the plant,
/// sensors, reference and recording cost nothing, an upper bound on
/// [`exp1_realtime_factor`]. `NaN` if Exp-1 fails to run.
pub fn exp1_controller_realtime_factor(runs: usize) -> f64 {
    let Ok(replay) = Exp1ControllerReplay::new() else {
        return f64::NAN;
    };
    let mut factors: Vec<f64> = (0..runs.max(1))
        .filter_map(|_| replay.replay_timed().ok())
        .map(|elapsed| replay.simulated_s() / elapsed)
        .collect();
    median(&mut factors)
}

/// Median time per iteration, ns: `warmup` iterations, then `batches` batches of `per_batch`
/// (`NaN` if `batches` is 0).
pub fn median_ns(w: &mut dyn Workload, warmup: usize, batches: usize, per_batch: usize) -> f64 {
    let mut k = 0;
    for _ in 0..warmup {
        w.run(k);
        k += 1;
    }
    let mut times = Vec::with_capacity(batches);
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..per_batch {
            w.run(k);
            k += 1;
        }
        times.push(start.elapsed().as_nanos() as f64 / per_batch as f64);
    }
    median(&mut times)
}

/// Heap allocations on this thread over `iterations` runs of `w` (after one unmeasured run),
/// counted by the workspace's counting allocator ([`alloc`]; it must be the global allocator
/// of the binary).
pub fn allocations(w: &mut dyn Workload, iterations: usize) -> usize {
    w.run(0);
    let ((), counted) = ucm_testkit::measure(|| {
        for k in 1..=iterations {
            w.run(k);
        }
    });
    counted.calls
}

/// The numbers `ucm bench --json` prints (keys as named by the performance issue).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Median pantograph tick, ns (inputs from [`PantographTick`]'s table: `Umc::step` alone).
    pub pantograph_tick_ns: f64,
    /// Median Panda tick with constant inertia, ns.
    pub panda_tick_const_inertia_ns: f64,
    /// Median Panda tick with `A_n(q)` from the URDF dynamics, ns.
    pub panda_tick_model_inertia_ns: f64,
    /// Median Panda FK + Jacobian of the compiled chain, ns.
    pub urdf_fk_jacobian_ns: f64,
    /// Median Panda CRBA `A(q)` over [`RANDOM_STATES`] random configurations, ns.
    pub panda_crba_ns: f64,
    /// Median Panda RNEA `τ(q, q̇, q̈)` over [`RANDOM_STATES`] random states, ns.
    pub panda_rnea_ns: f64,
    /// Median Panda FK + Jacobian over [`RANDOM_STATES`] random configurations, ns.
    pub panda_fk_jacobian_ns: f64,
    /// Median Panda FK + Jacobian of the `k` crate, ns.
    pub k_fk_jacobian_ns: f64,
    /// Simulated seconds per wall-clock second for Exp-1.
    pub exp1_realtime_factor: f64,
    /// Simulated seconds per wall-clock second of Exp-1's controller alone (its ticks replayed
    /// on their recorded observations, [`Exp1ControllerReplay`]): the bound the controller
    /// puts on `exp1_realtime_factor`.
    pub exp1_controller_realtime_factor: f64,
    /// Largest heap allocation count per tick over the tick configurations (`None` without a
    /// counting allocator).
    pub allocations_per_tick: Option<f64>,
}

/// A quick run (a few seconds in all) of the tick, kinematics and simulation measurements.
/// Allocations are counted if [`alloc::Counting`] is the global allocator.
pub fn quick() -> Report {
    let (warmup, batches, per) = (2_000, 31, 2_000);
    let mut pan = PantographTick::new();
    let mut pc = PandaTick::constant();
    let mut pm = PandaTick::model();
    let mut ours = UrdfFkJacobian::new();
    let mut theirs = KFkJacobian::new();
    let (_, chain) = panda_chain();
    let states = States::random(&chain, RANDOM_STATES, 1);
    let mut crba = PandaCrba::new(states.clone());
    let mut rnea = PandaRnea::new(states.clone());
    let mut fkj = PandaFkJacobian::new(states);
    let allocations_per_tick = ucm_testkit::is_installed().then(|| {
        let n = 10_000;
        let worst = [
            allocations(&mut pan, n),
            allocations(&mut pc, n),
            allocations(&mut pm, n),
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        worst as f64 / n as f64
    });
    let report = Report {
        pantograph_tick_ns: median_ns(&mut pan, warmup, batches, per),
        panda_tick_const_inertia_ns: median_ns(&mut pc, warmup, batches, per),
        panda_tick_model_inertia_ns: median_ns(&mut pm, warmup, batches, per),
        urdf_fk_jacobian_ns: median_ns(&mut ours, warmup, batches, per),
        panda_crba_ns: median_ns(&mut crba, RANDOM_STATES, batches, RANDOM_STATES),
        panda_rnea_ns: median_ns(&mut rnea, RANDOM_STATES, batches, RANDOM_STATES),
        panda_fk_jacobian_ns: median_ns(&mut fkj, RANDOM_STATES, batches, RANDOM_STATES),
        k_fk_jacobian_ns: median_ns(&mut theirs, warmup, batches / 3, per / 4),
        exp1_realtime_factor: exp1_realtime_factor(3),
        exp1_controller_realtime_factor: exp1_controller_realtime_factor(5),
        allocations_per_tick,
    };
    std::hint::black_box((ours.sink, theirs.sink, crba.sink, rnea.sink, fkj.sink));
    report
}
