//! Python bindings of ucm (the module `ucm._ucm`, re-exported by the Python package `ucm`).
//!
//! - [`robot::Robot`]: a URDF serial chain, its kinematics and rigid-body dynamics, with the
//!   conventions of `ucm kinematics --json`.
//! - [`controller::Controller`]: the universal motion controller (`ucm_core::Umc`) on a
//!   robot's 3-D position or 6-D pose task, one `step` per control period.
//! - [`simulate::simulate`]: the scenarios of `ucm simulate`, returning the CLI's `--json`
//!   object as a dict.
//! - [`metrics::metrics`], [`metrics::table_reference`]: ucm's metrics and the reference of
//!   `ucm simulate table`, for runs in other simulators (MuJoCo).
//!
//! Arrays in and out are numpy `float64` arrays (lists and tuples of numbers are accepted
//! too). Wrong lengths and non-finite values raise `ValueError` naming the argument; a URDF
//! that cannot be used raises `ucm.UrdfError` (a `ValueError`) with the CLI's message.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod args;
pub mod controller;
pub mod metrics;
pub mod robot;
pub mod simulate;

pyo3::create_exception!(
    ucm,
    UrdfError,
    PyValueError,
    "A URDF file, string or chain that cannot be used; the message is the one of the `ucm` command."
);

/// The extension module `ucm._ucm`.
#[pymodule]
fn _ucm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("UrdfError", m.py().get_type::<UrdfError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::metrics, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::table_reference, m)?)?;
    m.add("TABLE", metrics::table_constants(m.py())?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
