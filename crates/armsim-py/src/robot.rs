//! `armsim.Robot`: a URDF or robot folder, its joints and links, and its rigid-body dynamics
//! (armsim-dynamics' Featherstone algorithms) on numpy arrays.

use std::collections::BTreeMap;
use std::path::PathBuf;

use armsim_dynamics::{aba, crba, forward_kinematics, gravity, link_jacobian, link_pose, rnea};
use armsim_dynamics::{Multibody, DEFAULT_GRAVITY};
use armsim_model::robot::resolve_robot;
use armsim_model::RobotModel;
use nalgebra::{DMatrix, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::armsim_error;
use crate::arrays::{matrix, vector};

/// A robot: its model (joints in the order of every vector) and its multibody.
#[pyclass(module = "armsim._native", frozen)]
pub struct Robot {
    pub(crate) model: RobotModel,
    multibody: Multibody,
}

impl Robot {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn joint_list(&self) -> String {
        let names: Vec<&str> = self.model.joints.iter().map(|j| j.name.as_str()).collect();
        format!(
            "the robot's {} moving joints: {}",
            names.len(),
            names.join(", ")
        )
    }

    pub(crate) fn q(&self, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        vector(obj, name, self.dof(), &self.joint_list())
    }

    /// The multibody, with `gravity` \[m/s²\] where given.
    fn body(&self, g: Option<&Bound<'_, PyAny>>) -> PyResult<Multibody> {
        let mut mb = self.multibody.clone();
        if let Some(g) = g {
            let g = vector(g, "gravity", 3, "x, y, z in m/s²")?;
            mb.gravity = Vector3::new(g[0], g[1], g[2]);
        }
        Ok(mb)
    }

    fn link(&self, link: Option<&str>) -> PyResult<usize> {
        let name = link.unwrap_or(self.model.default_end_effector());
        self.model.link_index(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "link `{name}`: no such link in {}",
                self.model.source.display()
            ))
        })
    }
}

#[pymethods]
impl Robot {
    /// Loads a robot folder (robot.urdf or robot.toml, its package paths and locked joints) or a
    /// URDF. `package_paths` maps `package://NAME` to folders, searched before `ROS_PACKAGE_PATH`.
    #[staticmethod]
    #[pyo3(signature = (path, package_paths = None))]
    fn load(path: PathBuf, package_paths: Option<BTreeMap<String, PathBuf>>) -> PyResult<Self> {
        let flags: Vec<(String, PathBuf)> = package_paths.unwrap_or_default().into_iter().collect();
        let source = resolve_robot(&path, None, &flags, &[], false).map_err(armsim_error)?;
        let locked = source.locked(&BTreeMap::new()).map_err(armsim_error)?;
        let model = source.load_model(locked).map_err(armsim_error)?;
        let multibody = Multibody::new(&model, Vector3::from(DEFAULT_GRAVITY));
        Ok(Robot { model, multibody })
    }

    /// The robot's name (the URDF's).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The number of moving joints: the length of q.
    #[getter(dof)]
    fn py_dof(&self) -> usize {
        self.dof()
    }

    /// The moving joints in q's order: dicts of name, kind, lower and upper \[rad or m\],
    /// velocity \[rad/s or m/s\] and effort \[N·m or N\] limits, parent and child link.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .joints
            .iter()
            .map(|j| {
                let d = PyDict::new(py);
                d.set_item("name", &j.name)?;
                d.set_item("kind", j.kind.name())?;
                d.set_item("lower", j.lower)?;
                d.set_item("upper", j.upper)?;
                d.set_item("velocity", j.velocity)?;
                d.set_item("effort", j.effort)?;
                d.set_item("parent_link", &j.parent_link)?;
                d.set_item("child_link", &j.child_link)?;
                Ok(d)
            })
            .collect()
    }

    /// Every link's name, fixed ones included.
    #[getter]
    fn links(&self) -> Vec<String> {
        self.model.links.iter().map(|l| l.name.clone()).collect()
    }

    /// The default end effector: the last link of the longest chain.
    #[getter]
    fn end_effector(&self) -> String {
        self.model.default_end_effector().to_string()
    }

    /// world_from_link of `link` (default: the end effector) at q, a (4, 4) homogeneous transform
    /// \[m\].
    #[pyo3(signature = (q, link = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q, "q")?;
        let l = self.link(link)?;
        let mut ws = self.multibody.workspace();
        forward_kinematics(&self.multibody, &mut ws, &q);
        let t = link_pose(&self.multibody, &ws, l);
        let mut m = DMatrix::identity(4, 4);
        for r in 0..3 {
            for c in 0..3 {
                m[(r, c)] = t.rot[(r, c)];
            }
            m[(r, 3)] = t.pos[r];
        }
        matrix(py, &m)
    }

    /// The geometric Jacobian of `link`'s origin (default: the end effector) in world axes at q,
    /// (6, dof): rows 0-2 linear velocity \[m/s per joint unit\], rows 3-5 angular \[rad/s\].
    #[pyo3(signature = (q, link = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q, "q")?;
        let l = self.link(link)?;
        let mut ws = self.multibody.workspace();
        forward_kinematics(&self.multibody, &mut ws, &q);
        let mut jac = DMatrix::zeros(6, self.dof());
        link_jacobian(&self.multibody, &ws, l, &mut jac);
        matrix(py, &jac)
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) \[N·m or N\], (dof,).
    #[pyo3(signature = (q, qd, qdd, gravity = None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (self.q(q, "q")?, self.q(qd, "qd")?, self.q(qdd, "qdd")?);
        let mb = self.body(gravity)?;
        let mut ws = mb.workspace();
        let mut tau = vec![0.0; self.dof()];
        rnea(&mb, &mut ws, &q, &qd, &qdd, &mut tau);
        Ok(PyArray1::from_vec(py, tau))
    }

    /// The gravity torques g(q) \[N·m or N\], (dof,).
    #[pyo3(signature = (q, gravity = None))]
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q, "q")?;
        let mb = self.body(gravity)?;
        let mut ws = mb.workspace();
        let mut g = vec![0.0; self.dof()];
        self::gravity_of(&mb, &mut ws, &q, &mut g);
        Ok(PyArray1::from_vec(py, g))
    }

    /// The joint-space inertia matrix M(q) \[kg·m² or kg\], (dof, dof), symmetric.
    fn crba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q, "q")?;
        let mut ws = self.multibody.workspace();
        let mut m = DMatrix::zeros(self.dof(), self.dof());
        crba(&self.multibody, &mut ws, &q, &mut m);
        matrix(py, &m)
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − g) \[rad/s² or m/s²\], (dof,).
    #[pyo3(signature = (q, qd, tau, gravity = None))]
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (self.q(q, "q")?, self.q(qd, "qd")?, self.q(tau, "tau")?);
        let mb = self.body(gravity)?;
        let mut ws = mb.workspace();
        let mut qdd = vec![0.0; self.dof()];
        aba(&mb, &mut ws, &q, &qd, &tau, &mut qdd);
        Ok(PyArray1::from_vec(py, qdd))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, dof={}, source={:?})",
            self.model.name,
            self.dof(),
            self.model.source.display().to_string()
        )
    }
}

/// armsim-dynamics' `gravity` (a method of the same name shadows it above).
fn gravity_of(mb: &Multibody, ws: &mut armsim_dynamics::Workspace, q: &[f64], g: &mut [f64]) {
    gravity(mb, ws, q, g);
}
