#![doc = include_str!("../README.md")]

pub use ucm_core as core;
pub use ucm_kinematics as kinematics;
pub use ucm_plot as plot;
pub use ucm_robots as robots;

/// What the README example and the table task need, in one import:
/// `use ucm::prelude::*;`.
///
/// The controller ([`Umc`](ucm_core::Umc), its parameters and tick types), the URDF side
/// ([`UrdfModel`](ucm_kinematics::UrdfModel), [`SerialChain`](ucm_kinematics::SerialChain),
/// the tasks, [`ChainDynamics`](ucm_kinematics::ChainDynamics), the gain rule
/// [`for_chain`](ucm_kinematics::for_chain) with its [`ForChain`](ucm_kinematics::ForChain)
/// trait for `UmcParams::for_chain`, the IK options) and the table task
/// ([`ucm_robots::table`]).
///
/// ```
/// use ucm::prelude::*;
///
/// // The README's controller...
/// let umc = Umc::new(JointSpace { dof: 1 }, ConstantInertia::diagonal(&[1.0]), UmcParams::new(1, 1))
///     .unwrap();
/// let _state = umc.new_state();
/// // ...and gains and a start configuration for a URDF arm, from the URDF alone.
/// let model = UrdfModel::from_str(ucm::robots::arm::PANDA_URDF).unwrap();
/// let chain = SerialChain::new(&model, "panda_link0", "panda_link8").unwrap();
/// let dynamics = ChainDynamics::new(&model, &chain).unwrap();
/// let q0 = default_q0(&chain).unwrap();
/// let gains = UmcParams::for_chain(&dynamics, &chain, &q0, 1e-3, &[Axis::X, Axis::Y, Axis::Z])
///     .unwrap();
/// assert_eq!(gains.params.torque_limit[0], 87.0);
/// // ...and the table task on it, through the builder.
/// let scenario = ArmScenario::builder(UrdfSource::Text(ucm::robots::arm::PANDA_URDF.into()),
///     "panda_link0", "panda_link8")
///     .q0(q0)
///     .table_below(0.01)
///     .press(5.0)
///     .task(Task::Position)
///     .build()
///     .unwrap();
/// assert_eq!(scenario.task, Task::Position);
/// ```
pub mod prelude {
    pub use ucm_core::{
        AxisMode, ConstantInertia, ForceSource, JointSpace, TickInput, TickOutput, Umc, UmcParams,
        UmcState, VelocitySource,
    };
    pub use ucm_kinematics::{
        Axis, ChainDynamics, ChainGains, ForChain, Frame, IkOptions, ModelInertia, ModelTorque,
        Pose6, Position3, SerialChain, UrdfModel, for_chain,
    };
    pub use ucm_robots::arm::{
        ArmError, ArmGains, ArmOptions, ArmReference, ArmScenario, ArmScenarioBuilder, ArmTask,
        Task, UrdfSource, run_arm_scenario,
    };
    pub use ucm_robots::record::RunRecord;
    pub use ucm_robots::sim::{ForceFeed, RefSample};
    pub use ucm_robots::table::{
        contact_rms_tangential_error, default_q0, table_metrics, table_obstacle, table_reference,
        torque_rate_stats,
    };
}
