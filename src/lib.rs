#![doc = include_str!("../README.md")]

pub use ucm_core as core;
pub use ucm_kinematics as kinematics;
pub use ucm_plot as plot;
pub use ucm_robots as robots;
