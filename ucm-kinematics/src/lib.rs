#![doc = include_str!("../README.md")]
//!
//! # Conventions
//!
//! SI units throughout (m, rad, kg, s, N, N·m). Frames are [`Frame`]s (rotation matrix and
//! translation); a pose "of T in B" maps T coordinates to B coordinates. Jacobians are
//! `6 × n` with rows `[v; ω]`: the linear velocity of the tool-frame origin, then the angular
//! velocity, both in base-frame axes. Gravity defaults to `−9.81 m/s²` along the base `z`
//! axis. Forces `F_e` are those the robot exerts on the environment.

pub mod atomic;
pub mod chain;
pub mod dynamics;
pub mod error;
pub mod gains;
pub mod ik;
pub mod math;
pub mod model;
pub mod pantograph;
pub mod task;

pub use chain::SerialChain;
pub use chain::{MAX_CHAIN_DOF, MAX_JOINT_ANGLE, MAX_JOINT_SPEED};
pub use dynamics::{
    ChainDynamics, DynamicsData, DynamicsOptions, ModelInertia, ModelTorque, OffChainBodies,
    Pose6Dynamics,
};
pub use error::{DynamicsFault, Element, IkError, ModelError};
pub use gains::{
    ChainGains, FRICTION_FORCE_SCALE, ForChain, GainError, GainWarning, RFOB_BANDWIDTH_RATE,
    RFOB_FILTER_ORDER, RFOB_ROTATION_C_RATE, RFOB_ROTATION_RHO_SCALE, RFOB_TRANSLATION_C_RATE,
    SIGMA_BANDWIDTH_MAX_RATE, for_chain, rfob_route,
};
pub use ik::{ChainIkError, IkOptions};
pub use math::{Frame, frame_from_xyz_rpy};
pub use model::{
    INERTIA_EIG_RTOL, Inertial, Joint, JointDynamics, JointKind, JointLimits, LIMIT_MEANS_NONE,
    Link, MAX_JOINTS, MAX_LENGTH, MAX_LINKS, MAX_MIMIC_GAIN, MAX_MIMIC_OFFSET, MAX_URDF_BYTES,
    MAX_XML_DEPTH, Mimic, TRIANGLE_RTOL, UrdfModel, Warning,
};
pub use pantograph::{Pantograph, Singularity};
pub use task::{Axes, Axis, Pose6, Position3, TaskScratch};

/// `docs/bring-your-own-robot.md`, compiled and run as a doctest so that its code cannot
/// drift.
#[cfg(doctest)]
#[doc = include_str!("../../docs/bring-your-own-robot.md")]
pub struct BringYourOwnRobotGuide;
