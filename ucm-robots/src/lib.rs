//! Robot models, environments, sensors and the simulation for the universal motion
//! controller; the paper's three experiments.
//!
//! * [`pantograph`]: the five-bar plant with motors, gearheads and friction;
//! * [`environment`]: obstacles with the spring-damper contact (8);
//! * [`sensors`]: encoder, velocity estimate, F/T sensor, delay, saturation, RNG;
//! * [`sim`]: the loop, the [`sim::TaskController`] interface and the UMC behind it;
//! * [`scenario`]: Exp-1..3 and [`scenario::run_scenario`];
//! * [`metrics`]: the metrics of `docs/metrics.md`;
//! * [`record`]: the shared record of a run (the plots of the `ucm-plot` crate read it and
//!   nothing else);
//! * [`output`]: CSV time series, JSON metrics and summary tables;
//! * [`table`]: the table task of `ucm simulate table` (reference, surface, default `q0`);
//! * [`validate`]: run options checked before anything is allocated;
//! * [`baselines`]: impedance, admittance, switching and parallel force/position control for comparison.
//! * [`baseline_tuning`]: the baselines' stated tuning grids and the rule that picks their
//!   defaults;
//! * [`robust_table`]: the robustness table of `docs/results.md` (every controller under the
//!   same faults).

pub mod arm;
pub mod baseline_tuning;
pub mod baselines;
pub mod environment;
pub mod math;
pub mod metrics;
pub mod output;
pub mod pantograph;
pub mod record;
pub mod robust_table;
pub mod scenario;
pub mod sensors;
pub mod sim;
pub mod table;
pub mod tuning;
pub mod validate;
