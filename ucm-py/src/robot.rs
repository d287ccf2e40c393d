//! `ucm.Robot`: a URDF serial chain with its kinematics and dynamics.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ucm_core::Kinematics;
use ucm_core::nalgebra::DMatrix;
use ucm_kinematics::{
    ChainDynamics, DynamicsData, Frame, JointLimits, Pose6, SerialChain, UrdfModel,
};

use crate::UrdfError;
use crate::args::read_into;

/// A serial chain loaded from a URDF, from `base` to `tip` (plus an optional tool offset).
///
/// Kinematics and dynamics follow `ucm kinematics --json`: the tip pose in base axes, the
/// 6 × n Jacobian (linear rows then angular rows, base axes, reference point the tip origin
/// or the tool point), the mass matrix A(q) (paper (1)), gravity torques g(q) with gravity
/// −9.81 m/s² along base z, and bias torques b(q, q̇) + g(q).
#[pyclass(module = "ucm", name = "Robot")]
pub struct Robot {
    pub(crate) model: UrdfModel,
    pub(crate) chain: SerialChain,
    /// The dynamics (model and its buffers), or the message explaining why they cannot be
    /// built.
    pub(crate) dynamics: Result<(ChainDynamics, DynamicsData), String>,
    pub(crate) source: String,
    jac: DMatrix<f64>,
    mass: DMatrix<f64>,
}

/// The tip link by the CLI's rule: the only leaf below `base`.
fn pick_tip(model: &UrdfModel, base: &str, source: &str) -> PyResult<String> {
    let b = model
        .link_index(base)
        .ok_or_else(|| UrdfError::new_err(format!("{source}: unknown base link '{base}'")))?;
    let below: Vec<&str> = model
        .leaves()
        .into_iter()
        .filter(|&l| l != b && model.path(b, l).is_some())
        .map(|l| model.links()[l].name.as_str())
        .collect();
    match below.as_slice() {
        [one] => Ok((*one).to_owned()),
        [] => Err(UrdfError::new_err(format!(
            "{source}: no link below base '{base}'; give tip"
        ))),
        many => Err(UrdfError::new_err(format!(
            "{source}: several leaves below '{base}' ({}); give tip",
            many.join(", ")
        ))),
    }
}

impl Robot {
    fn build(
        model: UrdfModel,
        source: String,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let base = base.unwrap_or_else(|| model.links()[model.root()].name.clone());
        let tip = match tip {
            Some(t) => t,
            None => pick_tip(&model, &base, &source)?,
        };
        let mut chain = SerialChain::new(&model, &base, &tip)
            .map_err(|e| UrdfError::new_err(format!("{source}: {e}")))?;
        if let Some(t) = tool_offset {
            let mut p = [0.0; 3];
            read_into("tool_offset", t, &mut p)?;
            let mut f = Frame::identity();
            f.translation.vector = p.into();
            chain.set_tool(f);
        }
        let dynamics = ChainDynamics::new(&model, &chain)
            .map(|d| {
                let data = d.new_data();
                (d, data)
            })
            .map_err(|e| format!("{source}: {e}"));
        let n = chain.dof();
        Ok(Self {
            model,
            chain,
            dynamics,
            source,
            jac: DMatrix::zeros(6, n),
            mass: DMatrix::zeros(n, n),
        })
    }

    /// The dynamics, or `ucm.UrdfError` saying why there are none.
    pub(crate) fn dynamics(&self) -> PyResult<&ChainDynamics> {
        self.dynamics
            .as_ref()
            .map(|(d, _)| d)
            .map_err(|e| UrdfError::new_err(e.clone()))
    }

    /// The chain's joint limits.
    pub(crate) fn limits(&self) -> &[JointLimits] {
        self.chain.limits()
    }
}

fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    // nalgebra is column-major; numpy gets a C-ordered copy.
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect();
    PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [0, 0], false))
}

#[pymethods]
impl Robot {
    /// Loads `path` (a URDF file) and builds the chain `base` → `tip`.
    ///
    /// `base` defaults to the URDF root, `tip` to the only leaf below `base`.
    /// `tool_offset` (m, 3 values, default none) moves the chain's end point along the tip
    /// link's axes (the contact point of a tool). Raises `ucm.UrdfError` with the message of
    /// the `ucm` command (`FILE: what is wrong and where`).
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, *, tool_offset=None))]
    fn from_urdf(
        path: std::path::PathBuf,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let source = path.display().to_string();
        let model = UrdfModel::from_file(&path)
            .map_err(|e| UrdfError::new_err(format!("{source}: {e}")))?;
        Self::build(model, source, base, tip, tool_offset)
    }

    /// Like `from_urdf`, from the URDF text itself (messages name `<string>`).
    #[staticmethod]
    #[pyo3(signature = (text, base=None, tip=None, *, tool_offset=None))]
    fn from_urdf_string(
        text: &str,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let source = "<string>".to_owned();
        let model =
            UrdfModel::from_str(text).map_err(|e| UrdfError::new_err(format!("{source}: {e}")))?;
        Self::build(model, source, base, tip, tool_offset)
    }

    /// Number of joints of the chain (fixed joints excluded).
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Joint names in chain order (the order of q).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names().to_vec()
    }

    /// What the loader accepted but changed or ignored, one sentence each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// Base link name.
    #[getter]
    fn base(&self) -> String {
        self.chain.base().to_owned()
    }

    /// Tip link name.
    #[getter]
    fn tip(&self) -> String {
        self.chain.tip().to_owned()
    }

    /// The tool offset in the tip frame, m, numpy (3,).
    #[getter]
    fn tool_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.tool().translation.vector.as_slice())
    }

    /// Joint limits, dict of numpy (n,): `lower`, `upper` (rad or m), `effort` (N·m or N),
    /// `velocity` (rad/s or m/s); ±inf where the URDF gives none.
    fn limits_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.limits();
        let d = PyDict::new(py);
        for (key, f) in [
            (
                "lower",
                (|l: &JointLimits| l.lower) as fn(&JointLimits) -> f64,
            ),
            ("upper", |l| l.upper),
            ("effort", |l| l.effort),
            ("velocity", |l| l.velocity),
        ] {
            let v: Vec<f64> = l.iter().map(f).collect();
            d.set_item(key, PyArray1::from_slice(py, &v))?;
        }
        Ok(d)
    }

    /// Kinematics and dynamics at `q` (rad or m, length dof) and `qd` (rad/s or m/s, default
    /// zeros), as a dict with the keys and conventions of `ucm kinematics --json`:
    /// `joints` (list of names), `position` (3,) m, `rotation` (3, 3) (tip axes in base
    /// axes), `jacobian` (6, n) linear rows (m/s per joint rate) then angular rows (rad/s),
    /// base axes; and unless `dynamics=False`: `mass_matrix` (n, n) kg·m² (kg),
    /// `gravity` (n,) N·m with g = −9.81 m/s² along base z, `bias` (n,) N·m = b(q, q̇) + g(q).
    #[pyo3(signature = (q, qd=None, *, dynamics=true))]
    fn kinematics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
        dynamics: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.chain.dof();
        let mut qv = vec![0.0; n];
        read_into("q", q, &mut qv)?;
        let mut qdv = vec![0.0; n];
        if let Some(qd) = qd {
            read_into("qd", qd, &mut qdv)?;
        }
        let pose = self.chain.forward(&qv, &mut self.jac);
        let r = pose.rotation;
        let d = PyDict::new(py);
        d.set_item("joints", self.chain.joint_names().to_vec())?;
        d.set_item(
            "position",
            PyArray1::from_slice(py, pose.translation.vector.as_slice()),
        )?;
        d.set_item(
            "rotation",
            matrix(
                py,
                &DMatrix::from_iterator(3, 3, r.matrix().iter().copied()),
            ),
        )?;
        d.set_item("jacobian", matrix(py, &self.jac))?;
        if dynamics {
            let (dyn_, data) = self.dynamics.as_mut().map_err(|e| {
                UrdfError::new_err(format!("{e}; use dynamics=False for kinematics only"))
            })?;
            dyn_.mass_matrix(data, &qv, &mut self.mass);
            let mut g = vec![0.0; n];
            dyn_.gravity_torque(data, &qv, &mut g);
            let mut b = vec![0.0; n];
            dyn_.bias(data, &qv, &qdv, &mut b);
            d.set_item("mass_matrix", matrix(py, &self.mass))?;
            d.set_item("gravity", PyArray1::from_slice(py, &g))?;
            d.set_item("bias", PyArray1::from_slice(py, &b))?;
        }
        Ok(d)
    }

    /// Tip position (m, (3,)) at `q`; cheaper than `kinematics` when only that is needed.
    fn position<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut qv = vec![0.0; self.chain.dof()];
        read_into("q", q, &mut qv)?;
        Ok(PyArray1::from_slice(
            py,
            self.chain.pose(&qv).translation.vector.as_slice(),
        ))
    }

    /// The default start configuration of `ucm simulate table` (without `--q0`), rad:
    /// `ucm_robots::table::default_q0`, IK from the middle of the joint ranges to the point
    /// `(0.5 r, 0, 0.4 r)` in front of the base (`r` the chain's reach). Raises `ValueError`
    /// if the IK fails.
    fn default_q0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = ucm_robots::table::default_q0(&self.chain).map_err(|e| {
            pyo3::exceptions::PyValueError::new_err(format!("default q0 (IK): {e}"))
        })?;
        Ok(PyArray1::from_slice(py, &q))
    }

    /// Task coordinates at `q` for `task` "position" (3: x, y, z in m) or "pose" (7: x, y,
    /// z in m, then the unit quaternion x, y, z, w with w ≥ 0): the `x_ref` layout of
    /// `Controller.step`.
    #[pyo3(signature = (q, task="position"))]
    fn task_coordinates<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut qv = vec![0.0; self.chain.dof()];
        read_into("q", q, &mut qv)?;
        let x = match task {
            "position" => self.chain.pose(&qv).translation.vector.as_slice().to_vec(),
            "pose" => {
                // The Pose6 task's own coordinates (the same quaternion convention).
                let mut x = vec![0.0; 7];
                let mut jac = DMatrix::zeros(6, self.chain.dof());
                let task = Pose6::new(self.chain.clone());
                let mut scratch = task.new_scratch();
                let _ = task.forward(&mut scratch, &qv, &mut x, &mut jac);
                x
            }
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "task must be \"position\" or \"pose\", got {other:?}"
                )));
            }
        };
        Ok(PyArray1::from_slice(py, &x))
    }

    /// Joint torques N·m (N) of the inverse dynamics A(q) q̈ + b(q, q̇) + g(q) (paper (1)
    /// without contact and friction).
    fn inverse_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.chain.dof();
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        read_into("q", q, &mut a)?;
        read_into("qd", qd, &mut b)?;
        read_into("qdd", qdd, &mut c)?;
        let (dyn_, data) = self
            .dynamics
            .as_mut()
            .map_err(|e| UrdfError::new_err(e.clone()))?;
        let mut tau = vec![0.0; n];
        dyn_.inverse_dynamics(data, &a, &b, &c, &mut tau);
        Ok(PyArray1::from_slice(py, &tau))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, base={:?}, tip={:?}, dof={})",
            self.source,
            self.chain.base(),
            self.chain.tip(),
            self.chain.dof()
        )
    }
}
