//! The record of one simulated run: time series by column name, the obstacle outline, the
//! supervisor's faults and the metrics. Everything that writes files or plots reads this, and
//! nothing else: the simulation loop ([`crate::sim::run_loop`]) fills it for every plant, the
//! metrics ([`crate::metrics`]), the files ([`crate::output`]) and the plots (crate `ucm-plot`)
//! read it.

use std::collections::BTreeMap;

/// The one column vocabulary of every run (pantograph and URDF arms), in the paper's sign
/// convention: forces are those the robot exerts on the obstacle along the Cartesian task axes,
/// N; positions in m; modes are `0` (position), `+1` (η saturated, pushing in +), `−1` (pushing
/// in −).
///
/// Per Cartesian axis `a` ∈ {x, y, z} (x, y for the planar pantograph; x, y, z for the arms):
/// `a` (true tool position), `a_ref`, `fa` (true contact force). Per *force axis* (a task axis
/// that is a Cartesian force: x, y on the pantograph and the planar arm, x, y, z for the pose
/// tasks): `fa_used` (the force the controller used), `fa_meas` (the measurement fed to it, when
/// it takes one), `fa_ref_pos`, `fa_ref_neg` (`F⁺_ref`, `F⁻_ref`) and `mode_a`. Per joint `i`
/// (1-based): `q<i>`, `qd<i>` (true), `tau<i>` (commanded torque after the drive's limit).
/// Per tick: `contact`, `depth`, `fault`.
pub mod columns {
    /// Task position x, m.
    pub const X: &str = "x";
    /// Task position y, m.
    pub const Y: &str = "y";
    /// Reference x, m.
    pub const X_REF: &str = "x_ref";
    /// Reference y, m.
    pub const Y_REF: &str = "y_ref";
    /// True contact force along x, N.
    pub const FX: &str = "fx";
    /// True contact force along y, N.
    pub const FY: &str = "fy";
    /// Force along x as fed to the controller (sensor, RFOB or ideal), N.
    pub const FX_USED: &str = "fx_used";
    /// Force along y as fed to the controller, N.
    pub const FY_USED: &str = "fy_used";
    /// `F⁺_ref` along x, N.
    pub const FX_REF_POS: &str = "fx_ref_pos";
    /// `F⁻_ref` along x, N.
    pub const FX_REF_NEG: &str = "fx_ref_neg";
    /// `F⁺_ref` along y, N.
    pub const FY_REF_POS: &str = "fy_ref_pos";
    /// `F⁻_ref` along y, N.
    pub const FY_REF_NEG: &str = "fy_ref_neg";
    /// Axis mode along x.
    pub const MODE_X: &str = "mode_x";
    /// Axis mode along y.
    pub const MODE_Y: &str = "mode_y";
    /// Joint torque 1, N·m.
    pub const TAU1: &str = "tau1";
    /// Joint torque 2, N·m.
    pub const TAU2: &str = "tau2";
    /// `1` while in contact with the obstacle, else `0`.
    pub const CONTACT: &str = "contact";
    /// Task position z, m (3-D plants).
    pub const Z: &str = "z";
    /// Reference z, m.
    pub const Z_REF: &str = "z_ref";
    /// True contact force along z, N.
    pub const FZ: &str = "fz";
    /// Largest penetration depth, m.
    pub const DEPTH: &str = "depth";
    /// `1` on ticks where the controller reported a fault (it then wrote a safe torque; under the
    /// supervisor, every tick while a fault is latched).
    pub const FAULT: &str = "fault";

    /// The Cartesian axis names, in order.
    pub const AXES: [&str; 3] = ["x", "y", "z"];

    /// True contact force on Cartesian axis `a` (`"x"` → `fx`).
    pub fn force(a: &str) -> String {
        format!("f{a}")
    }
    /// Force the controller used on axis `a` (`fx_used`).
    pub fn force_used(a: &str) -> String {
        format!("f{a}_used")
    }
    /// Force measurement fed to the controller on axis `a` (`fx_meas`).
    pub fn force_measured(a: &str) -> String {
        format!("f{a}_meas")
    }
    /// `F⁺_ref` on axis `a` (`fx_ref_pos`).
    pub fn force_ref_pos(a: &str) -> String {
        format!("f{a}_ref_pos")
    }
    /// `F⁻_ref` on axis `a` (`fx_ref_neg`).
    pub fn force_ref_neg(a: &str) -> String {
        format!("f{a}_ref_neg")
    }
    /// Mode of axis `a` (`mode_x`).
    pub fn mode(a: &str) -> String {
        format!("mode_{a}")
    }
    /// Reference of axis `a` (`x_ref`).
    pub fn reference(a: &str) -> String {
        format!("{a}_ref")
    }
    /// True joint angle of joint `i` (0-based in, 1-based name: `q1`), rad.
    pub fn q(i: usize) -> String {
        format!("q{}", i + 1)
    }
    /// True joint velocity of joint `i` (`qd1`), rad/s.
    pub fn qd(i: usize) -> String {
        format!("qd{}", i + 1)
    }
    /// Torque of joint `i` (`tau1`), N·m.
    pub fn tau(i: usize) -> String {
        format!("tau{}", i + 1)
    }
}

/// A fault the supervisor (`ucm_core::Supervisor`) latched during a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FaultEvent {
    /// Simulated time of the tick that latched it, s.
    pub time_s: f64,
    /// Kind: `contact_force`, `speed`, `period` (the watchdog) or `tick` (the controller
    /// rejected a tick).
    pub kind: String,
    /// The fault's message (which axis, which value).
    pub detail: String,
}

/// One run.
#[derive(Clone, Debug, Default)]
pub struct RunRecord {
    /// Scenario name (`exp1`, …).
    pub scenario: String,
    /// Controller name (`umc`, …).
    pub controller: String,
    /// Force source (`sensor`, `rfob`, `ideal`).
    pub force_source: String,
    /// Sample times, s (one per control tick, or decimated).
    pub time: Vec<f64>,
    /// Columns, each as long as `time`.
    pub columns: BTreeMap<String, Vec<f64>>,
    /// Obstacle outlines in the task plane (closed or open polylines), m.
    pub obstacle: Vec<Vec<[f64; 2]>>,
    /// Named metrics (see `docs/metrics.md`); `NaN` where a metric does not apply.
    pub metrics: BTreeMap<String, f64>,
    /// Boolean metrics (`diverged`).
    pub flags: BTreeMap<String, bool>,
    /// Faults the supervisor latched, in order (empty without a supervisor). A latched fault
    /// holds until `resume()`, which the simulation never calls, so a run has at most one
    /// unless its controller resumes.
    pub supervisor_faults: Vec<FaultEvent>,
    /// `true` if the controller ran under the supervisor.
    pub supervised: bool,
}

impl RunRecord {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(|v| v.as_slice())
    }

    /// Appends a value to a column, creating it if needed.
    pub fn push(&mut self, name: &str, value: f64) {
        self.columns
            .entry(name.to_string())
            .or_default()
            .push(value);
    }
}
