//! `dobkit.robots.TwoLinkArm`.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::convert::real_vec;
use super::errors::DimensionError;
use crate::robot::TwoLinkArm;

fn joints(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 2]> {
    let v = real_vec(obj, what)?;
    <[f64; 2]>::try_from(v.as_slice()).map_err(|_| {
        DimensionError::new_err(format!(
            "{what}: the two-link arm has 2 joints, got {} values",
            v.len()
        ))
    })
}

fn pair(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 2]> {
    joints(obj, what)
}

fn mat<'py>(py: Python<'py>, m: [[f64; 2]; 2]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray2::from_vec2(py, &[m[0].to_vec(), m[1].to_vec()])
        .map_err(|e| DimensionError::new_err(e.to_string()))
}

/// Planar two-link arm in closed form (section 4, eq. 63), gravity along ``-y``.
///
/// Parameters
/// ----------
/// m, l, lc, inertia : pair of float
///     Link masses (kg), lengths (m), centre-of-mass distances from the joint (m) and
///     inertias about the centre of mass (kg m^2), all but ``lc`` > 0.
/// g : float, default 9.81
///
/// Notes
/// -----
/// ``q[0]`` is link 1's absolute angle from the x axis, ``q[1]`` link 2's angle relative to
/// link 1. The Coriolis matrix is in the Christoffel form, so ``Mdot - 2 C`` is
/// skew-symmetric (the property the passivity-based controller of section 4.4 relies on).
#[pyclass(frozen, module = "dobkit._core", name = "TwoLinkArm")]
pub struct PyTwoLinkArm {
    pub(crate) inner: TwoLinkArm,
}

#[pymethods]
impl PyTwoLinkArm {
    #[new]
    #[pyo3(signature = (m, l, lc, inertia, g = 9.81))]
    fn new(
        m: &Bound<'_, PyAny>,
        l: &Bound<'_, PyAny>,
        lc: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
        g: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: TwoLinkArm::new(
                pair(m, "m")?,
                pair(l, "l")?,
                pair(lc, "lc")?,
                pair(inertia, "inertia")?,
                g,
            )?,
        })
    }

    /// Number of joints (2).
    #[getter]
    fn n_joints(&self) -> usize {
        2
    }
    #[getter]
    fn m(&self) -> (f64, f64) {
        (self.inner.m[0], self.inner.m[1])
    }
    #[getter]
    fn l(&self) -> (f64, f64) {
        (self.inner.l[0], self.inner.l[1])
    }
    #[getter]
    fn lc(&self) -> (f64, f64) {
        (self.inner.lc[0], self.inner.lc[1])
    }
    #[getter]
    fn inertia(&self) -> (f64, f64) {
        (self.inner.inertia[0], self.inner.inertia[1])
    }
    #[getter]
    fn g(&self) -> f64 {
        self.inner.g
    }

    /// ``M(q)`` (eq. 63).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat(py, self.inner.mass_matrix(joints(q, "q")?))
    }

    /// ``C(q, qd)`` in the Christoffel form (eq. 63).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat(
            py,
            self.inner
                .coriolis_matrix(joints(q, "q")?, joints(qd, "qd")?),
        )
    }

    /// ``G(q)`` (eq. 63).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            &self.inner.gravity(joints(q, "q")?),
        ))
    }

    /// ``M qdd + C qd + G``: the torque that produces ``qdd`` (eq. 63 with ``d = 0``).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t =
            self.inner
                .inverse_dynamics(joints(q, "q")?, joints(qd, "qd")?, joints(qdd, "qdd")?);
        Ok(PyArray1::from_slice(py, &t))
    }

    /// ``qdd = M^-1 (tau - C qd - G)``.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a =
            self.inner
                .forward_dynamics(joints(q, "q")?, joints(qd, "qd")?, joints(tau, "tau")?);
        Ok(PyArray1::from_slice(py, &a))
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "TwoLinkArm(m={:?}, l={:?}, lc={:?}, inertia={:?}, g={:?})",
            a.m, a.l, a.lc, a.inertia, a.g
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let a = slf.get().inner;
        let args = (
            a.m.to_vec(),
            a.l.to_vec(),
            a.lc.to_vec(),
            a.inertia.to_vec(),
            a.g,
        )
            .into_pyobject(py)?
            .into_any();
        PyTuple::new(py, [py.get_type::<Self>().into_any(), args])
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTwoLinkArm>()?;
    Ok(())
}
