//! The robot models of section 4: `RobotModel`, the base class with the dynamics of eq. (63)
//! both share, and `TwoLinkArm` and `SerialChain`.

use nalgebra::{DMatrix, Matrix3, Vector3};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::py::convert::{real_array, real_vec, to_numpy};
use crate::py::errors::to_py;
use crate::py::errors::DimensionError;
use crate::robot::{Joint, Link, Robot, SerialChain, TwoLinkArm};

/// A rigid robot with the dynamics of eq. (63), ``M(q) qdd + C(q, qd) qd + G(q) = tau``: the
/// base class of :class:`TwoLinkArm` and :class:`SerialChain`, which share these methods.
/// Joint vectors have one finite entry per joint.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> q, qd, qdd = np.array([0.3, -0.2]), np.array([1.0, 0.5]), np.array([0.0, 2.0])
/// >>> tau = arm.inverse_dynamics(q, qd, qdd)
/// >>> np.allclose(arm.forward_dynamics(q, qd, tau), qdd)  # eq. (63) both ways
/// True
/// >>> M = arm.mass_matrix(q)
/// >>> np.allclose(tau, M @ qdd + arm.coriolis_matrix(q, qd) @ qd + arm.gravity(q))
/// True
#[pyclass(frozen, subclass, module = "dobkit._core", name = "RobotModel")]
pub struct PyRobot {
    pub(crate) inner: Robot,
}

impl PyRobot {
    fn joints(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        let v = real_vec(obj, what)?;
        self.inner.check(what, &v).map_err(to_py)?;
        Ok(v)
    }
}

#[pymethods]
impl PyRobot {
    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    /// ``M(q)`` (eq. 63; a serial chain's by composite rigid bodies).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> M = arm.mass_matrix([0.3, -0.2])
    /// >>> bool(np.allclose(M, M.T)), bool(np.all(np.linalg.eigvalsh(M) > 0))
    /// (True, True)
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(
            py,
            &self
                .inner
                .mass_matrix(&self.joints(q, "q")?)
                .map_err(to_py)?,
        )
    }

    /// ``C(q, qd)`` in the Christoffel form (eq. 63): ``Mdot = C + C^T``, so ``Mdot - 2 C`` is
    /// skew-symmetric (the property the passivity-based controller of section 4.4 relies on).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> q, qd = [0.3, -0.2], [1.0, 0.5]
    /// >>> C = arm.coriolis_matrix(q, qd)
    /// >>> chain = arm.to_chain()
    /// >>> N = chain.mass_matrix_dot(q, qd) - 2 * C  # skew-symmetric (section 4.4)
    /// >>> bool(np.allclose(N, -N.T, atol=1e-15))
    /// True
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, qd) = (self.joints(q, "q")?, self.joints(qd, "qd")?);
        to_numpy(py, &self.inner.coriolis_matrix(&q, &qd).map_err(to_py)?)
    }

    /// ``G(q)`` (eq. 63).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> arm.gravity([0.0, 0.0])  # both links horizontal: (m1 lc1 + m2 l1 + m2 lc2) g, m2 lc2 g
    /// array([9.81  , 2.4525])
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.gravity(&self.joints(q, "q")?).map_err(to_py)?,
        ))
    }

    /// ``M qdd + C qd + G``: the torque that produces ``qdd`` (eq. 63 with ``d = 0``; a serial
    /// chain's by recursive Newton-Euler).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> q, qd, qdd = [0.3, -0.2], [1.0, 0.5], [0.0, 2.0]
    /// >>> tau = arm.inverse_dynamics(q, qd, qdd)
    /// >>> bool(np.allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-13))
    /// True
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (
            self.joints(q, "q")?,
            self.joints(qd, "qd")?,
            self.joints(qdd, "qdd")?,
        );
        Ok(PyArray1::from_vec(
            py,
            self.inner.inverse_dynamics(&q, &qd, &qdd).map_err(to_py)?,
        ))
    }

    /// ``qdd = M^-1 (tau - C qd - G)``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> qdd = arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], arm.gravity([0.0, 0.0]))
    /// >>> bool(np.allclose(qdd, 0.0, atol=1e-15))  # gravity compensated: at rest
    /// True
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (
            self.joints(q, "q")?,
            self.joints(qd, "qd")?,
            self.joints(tau, "tau")?,
        );
        Ok(PyArray1::from_vec(
            py,
            self.inner.forward_dynamics(&q, &qd, &tau).map_err(to_py)?,
        ))
    }
}

/// A dobkit robot (TwoLinkArm or SerialChain) as the core's [`Robot`].
pub(crate) fn robot(obj: &Bound<'_, PyAny>) -> PyResult<Robot> {
    match obj.cast::<PyRobot>() {
        Ok(r) => Ok(r.get().inner.clone()),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "expected a TwoLinkArm or a SerialChain, got {}",
            obj.get_type().name()?
        ))),
    }
}

fn pair(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 2]> {
    let v = real_vec(obj, what)?;
    <[f64; 2]>::try_from(v.as_slice()).map_err(|_| {
        DimensionError::new_err(format!(
            "{what}: the two-link arm has 2 joints, got {} values",
            v.len()
        ))
    })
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
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> q2 = -0.2
/// >>> M = arm.mass_matrix([0.3, q2])
/// >>> m1, m2, l1, c1, c2, I1, I2 = 1.0, 1.0, 0.5, 0.25, 0.25, 0.02, 0.02
/// >>> M11 = m1 * c1**2 + I1 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * np.cos(q2)) + I2
/// >>> bool(np.isclose(M[0, 0], M11, rtol=1e-15))
/// True
/// >>> chain = arm.to_chain()  # the same arm as a SerialChain (RNEA, CRBA)
/// >>> np.allclose(chain.mass_matrix([0.3, q2]), M, rtol=1e-14)
/// True
#[pyclass(frozen, extends = PyRobot, module = "dobkit._core", name = "TwoLinkArm")]
pub struct PyTwoLinkArm {
    inner: TwoLinkArm,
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
    ) -> PyResult<PyClassInitializer<Self>> {
        let arm = TwoLinkArm::new(
            pair(m, "m")?,
            pair(l, "l")?,
            pair(lc, "lc")?,
            pair(inertia, "inertia")?,
            g,
        )
        .map_err(to_py)?;
        Ok(PyClassInitializer::from(PyRobot {
            inner: Robot::TwoLink(arm),
        })
        .add_subclass(Self { inner: arm }))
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

    /// The same arm as a :class:`SerialChain` (joints about z, links along x, gravity along
    /// -y; each link's inertia ``diag(I, I, I)``): equal dynamics, and how the arm is exported
    /// to MJCF.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> chain.n_joints, bool(np.allclose(chain.gravity([0.3, 0.1]), arm.gravity([0.3, 0.1])))
    /// (2, True)
    fn to_chain(&self, py: Python<'_>) -> PyResult<Py<PySerialChain>> {
        chain_object(py, self.inner.to_chain().map_err(to_py)?)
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

/// A serial chain of revolute joints from a parameter table (section 4, eq. 63).
///
/// Parameters
/// ----------
/// pos : (n, 3) array
///     Origin of each link frame in its parent's frame (the world for link 0), m.
/// rot : (n, 3, 3) array
///     Orientation of each link frame in its parent's frame at ``q = 0`` (rotation matrices).
/// axis : (n, 3) array
///     Joint axes in the link frames (normalised).
/// mass : (n,) array
///     Link masses, kg, > 0.
/// com : (n, 3) array
///     Centres of mass in the link frames, m.
/// inertia : (n, 3, 3) array
///     Inertia tensors about the centres of mass in the link frames, kg m^2: symmetric,
///     positive definite, principal moments satisfying the triangle inequality.
/// joint_pos : (n, 3) array, optional
///     A point of each joint axis in its link frame (default the link origin).
/// gravity : 3 floats, default (0, 0, -9.81)
///     World gravity, MuJoCo's default.
/// armature : (n,) array, optional
///     Rotor inertia reflected to each joint, kg m^2, >= 0 (MuJoCo's ``armature``): added to
///     the diagonal of ``M``, exact for a rotor on the joint's axis.
/// damping, stiffness : (n,) array, optional
///     Joint damping (N m s/rad) and spring stiffness (N m/rad), >= 0: the passive torques
///     ``-damping qd - stiffness (q - spring_ref)`` (MuJoCo's ``qfrc_passive``), in the
///     robot's forward and inverse dynamics but not in ``M``, ``C``, ``G``.
/// spring_ref : (n,) array, optional
///     The springs' rest angles, rad (MuJoCo's ``springref``).
///
/// Notes
/// -----
/// Recursive Newton-Euler for ``inverse_dynamics``, composite rigid bodies for ``M``, and the
/// Christoffel-form ``C`` from the exact derivatives of ``M`` (``Mdot = C + C^T``: the
/// skew-symmetry of ``Mdot - 2 C`` the passivity argument of section 4.4 needs).
///
/// Examples
/// --------
/// A pendulum: one link of 1 kg with its centre of mass 0.5 m below a y-axis joint.
///
/// >>> from dobkit import robots
/// >>> pendulum = robots.SerialChain(
/// ...     pos=[[0.0, 0.0, 0.0]], rot=[np.eye(3)], axis=[[0.0, 1.0, 0.0]],
/// ...     mass=[1.0], com=[[0.0, 0.0, -0.5]], inertia=[0.01 * np.eye(3)],
/// ... )
/// >>> pendulum
/// SerialChain(n_joints=1, mass=[1.0])
/// >>> float(pendulum.mass_matrix([0.3])[0, 0])  # I + m l^2
/// 0.26
/// >>> bool(np.isclose(pendulum.gravity([0.3])[0], 1.0 * 9.81 * 0.5 * np.sin(0.3), rtol=1e-15))
/// True
#[pyclass(frozen, extends = PyRobot, module = "dobkit._core", name = "SerialChain")]
pub struct PySerialChain {
    inner: SerialChain,
}

/// One ``(n_joints, N)`` array.
type Rows<'py> = Bound<'py, PyArray2<f64>>;

/// `chain` as a Python :class:`SerialChain`.
pub(super) fn chain_object(py: Python<'_>, chain: SerialChain) -> PyResult<Py<PySerialChain>> {
    let init = PyClassInitializer::from(PyRobot {
        inner: Robot::Chain(chain.clone()),
    })
    .add_subclass(PySerialChain { inner: chain });
    Py::new(py, init)
}

fn vec3(v: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
}

fn mat3(v: &[f64], i: usize) -> Matrix3<f64> {
    Matrix3::from_row_slice(&v[9 * i..9 * i + 9])
}

impl PySerialChain {
    fn joints(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        let v = real_vec(obj, what)?;
        self.inner.check(what, &v).map_err(to_py)?;
        Ok(v)
    }

    fn table<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Link) -> Vec<f64>,
        shape: &[usize],
    ) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self.inner.links().iter().flat_map(f).collect();
        Ok(PyArray1::from_vec(py, flat).reshape(shape)?.into_any())
    }
}

#[pymethods]
impl PySerialChain {
    #[new]
    // The parameter table of the Python constructor, one array per column.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (pos, rot, axis, mass, com, inertia, *, joint_pos = None, gravity = (0.0, 0.0, -9.81),
                        armature = None, damping = None, stiffness = None, spring_ref = None))]
    fn new(
        pos: &Bound<'_, PyAny>,
        rot: &Bound<'_, PyAny>,
        axis: &Bound<'_, PyAny>,
        mass: &Bound<'_, PyAny>,
        com: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
        joint_pos: Option<&Bound<'_, PyAny>>,
        gravity: (f64, f64, f64),
        armature: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        stiffness: Option<&Bound<'_, PyAny>>,
        spring_ref: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let mass = real_vec(mass, "mass")?;
        let n = mass.len();
        let pos = real_array(pos, "pos", &[n, 3])?;
        let rot = real_array(rot, "rot", &[n, 3, 3])?;
        let axis = real_array(axis, "axis", &[n, 3])?;
        let com = real_array(com, "com", &[n, 3])?;
        let inertia = real_array(inertia, "inertia", &[n, 3, 3])?;
        let joint_pos = match joint_pos.filter(|j| !j.is_none()) {
            Some(j) => real_array(j, "joint_pos", &[n, 3])?,
            None => vec![0.0; 3 * n],
        };
        let links = (0..n)
            .map(|i| Link {
                pos: vec3(&pos, i),
                rot: mat3(&rot, i),
                axis: vec3(&axis, i),
                joint_pos: vec3(&joint_pos, i),
                mass: mass[i],
                com: vec3(&com, i),
                inertia: mat3(&inertia, i),
            })
            .collect();
        let g = Vector3::new(gravity.0, gravity.1, gravity.2);
        let column = |v: Option<&Bound<'_, PyAny>>, what: &str| match v.filter(|v| !v.is_none()) {
            Some(v) => real_array(v, what, &[n]),
            None => Ok(vec![0.0; n]),
        };
        let (a, d) = (column(armature, "armature")?, column(damping, "damping")?);
        let (k, r) = (
            column(stiffness, "stiffness")?,
            column(spring_ref, "spring_ref")?,
        );
        let joints = (0..n)
            .map(|i| Joint {
                armature: a[i],
                damping: d[i],
                stiffness: k[i],
                spring_ref: r[i],
            })
            .collect();
        let chain = SerialChain::new(links, g)
            .map_err(to_py)?
            .with_joints(joints)
            .map_err(to_py)?;
        Ok(PyClassInitializer::from(PyRobot {
            inner: Robot::Chain(chain.clone()),
        })
        .add_subclass(Self { inner: chain }))
    }
    #[getter]
    fn pos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.pos.iter().copied().collect(),
            &[self.inner.n_joints(), 3],
        )
    }
    #[getter]
    fn rot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.rot.transpose().iter().copied().collect(),
            &[self.inner.n_joints(), 3, 3],
        )
    }
    #[getter]
    fn axis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.axis.iter().copied().collect(),
            &[self.inner.n_joints(), 3],
        )
    }
    #[getter]
    fn joint_pos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.joint_pos.iter().copied().collect(),
            &[self.inner.n_joints(), 3],
        )
    }
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(py, |l| vec![l.mass], &[self.inner.n_joints()])
    }
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.com.iter().copied().collect(),
            &[self.inner.n_joints(), 3],
        )
    }
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.table(
            py,
            |l| l.inertia.transpose().iter().copied().collect(),
            &[self.inner.n_joints(), 3, 3],
        )
    }
    /// Rotor inertia per joint, kg m^2 (added to ``M``'s diagonal).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.joints().iter().map(|j| j.armature).collect())
    }
    /// Viscous damping per joint, N m s/rad (passive torque ``-damping qd``).
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.joints().iter().map(|j| j.damping).collect())
    }
    /// Spring stiffness per joint, N m/rad (passive torque ``-stiffness (q - spring_ref)``).
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(
            py,
            self.inner.joints().iter().map(|j| j.stiffness).collect(),
        )
    }
    /// The springs' rest angles, rad.
    #[getter]
    fn spring_ref<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(
            py,
            self.inner.joints().iter().map(|j| j.spring_ref).collect(),
        )
    }

    /// The joints' passive torques ``-damping qd - stiffness (q - spring_ref)``, MuJoCo's
    /// ``qfrc_passive``: in :meth:`~RobotModel.forward_dynamics` and
    /// :meth:`~RobotModel.inverse_dynamics`, not in
    /// ``M``, ``C`` or ``G`` (a controller's model leaves them to the DOB).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> pendulum = robots.SerialChain(
    /// ...     pos=[[0.0, 0.0, 0.0]], rot=[np.eye(3)], axis=[[0.0, 1.0, 0.0]],
    /// ...     mass=[1.0], com=[[0.0, 0.0, -0.5]], inertia=[0.01 * np.eye(3)],
    /// ...     damping=[0.3], stiffness=[2.0], spring_ref=[0.1],
    /// ... )
    /// >>> pendulum.passive([0.3], [0.7])  # -0.3 * 0.7 - 2 * (0.3 - 0.1)
    /// array([-0.61])
    fn passive<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner
                .passive(&self.joints(q, "q")?, &self.joints(qd, "qd")?)
                .map_err(to_py)?,
        ))
    }

    #[getter]
    fn gravity_vector(&self) -> (f64, f64, f64) {
        let g = self.inner.gravity_vector();
        (g.x, g.y, g.z)
    }

    /// ``Mdot(q, qd) = sum_k dM/dq_k qd_k``, from the exact derivatives of ``M``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> q, qd, h = np.array([0.3, -0.2]), np.array([1.0, 0.5]), 1e-6
    /// >>> fd = (chain.mass_matrix(q + h * qd) - chain.mass_matrix(q - h * qd)) / (2 * h)
    /// >>> bool(np.allclose(chain.mass_matrix_dot(q, qd), fd, atol=1e-9))
    /// True
    fn mass_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_numpy(
            py,
            &self
                .inner
                .mass_matrix_dot(&self.joints(q, "q")?, &self.joints(qd, "qd")?)
                .map_err(to_py)?,
        )
    }

    /// ``C(q, qd) qd + G(q)``: MuJoCo's ``qfrc_bias``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> q, qd = [0.3, -0.2], [1.0, 0.5]
    /// >>> bias = chain.bias(q, qd)
    /// >>> bool(np.allclose(bias, chain.coriolis_matrix(q, qd) @ qd + chain.gravity(q), rtol=1e-13))
    /// True
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner
                .bias(&self.joints(q, "q")?, &self.joints(qd, "qd")?)
                .map_err(to_py)?,
        ))
    }

    /// Open-loop RK4 rollout, the torque ``tau[:, k]`` held over step ``k`` (as MuJoCo's
    /// ``ctrl`` with gear 1): returns ``(q, qd)``, each ``(n_joints, N + 1)``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> tau = np.tile(chain.gravity([0.0, 0.0])[:, None], (1, 100))  # hold it still
    /// >>> q, qd = chain.rollout([0.0, 0.0], [0.0, 0.0], tau, 1e-3)
    /// >>> q.shape, bool(np.abs(q).max() < 1e-12)
    /// ((2, 101), True)
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        qd0: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(Rows<'py>, Rows<'py>)> {
        let n = self.inner.n_joints();
        let (q0, qd0) = (self.joints(q0, "q0")?, self.joints(qd0, "qd0")?);
        let steps = tau
            .getattr("shape")
            .and_then(|s| s.get_item(1))
            .and_then(|s| s.extract::<usize>())
            .map_err(|_| DimensionError::new_err(format!("tau must be an ({n}, N) array")))?;
        let flat = real_array(tau, "tau", &[n, steps])?;
        let tau: Vec<Vec<f64>> = (0..steps)
            .map(|k| (0..n).map(|i| flat[i * steps + k]).collect())
            .collect();
        let (qs, qds) = py
            .detach(|| self.inner.rollout(&q0, &qd0, &tau, dt))
            .map_err(to_py)?;
        let rows = |v: &[Vec<f64>]| to_numpy(py, &DMatrix::from_fn(n, v.len(), |i, k| v[k][i]));
        Ok((rows(&qs)?, rows(&qds)?))
    }

    /// The joint-torque regressor ``Y(q, qd, qd_r, qdd_r)``, ``(n, 10 n)``: the dynamics of
    /// eq. (63) are linear in the links' inertial parameters (:meth:`parameters`), ``Y theta =
    /// M(q) qdd_r + C(q, qd) qd_r + G(q)`` with the Christoffel-form ``C`` of
    /// :meth:`~RobotModel.coriolis_matrix`: the Slotine-Li regressor of
    /// :class:`~dobkit.robots.AdaptivePassivityController`, and with ``qd_r = qd`` Pinocchio's
    /// ``computeJointTorqueRegressor``.
    ///
    /// Parameters
    /// ----------
    /// q, qd : (n,) array_like
    ///     Joint positions and velocities.
    /// qd_r, qdd_r : (n,) array_like
    ///     The reference velocity and acceleration (``qd`` and ``qdd`` for the inverse
    ///     dynamics).
    ///
    /// Returns
    /// -------
    /// (n, 10 n) ndarray
    ///     Column block ``i`` belongs to link ``i``'s ten parameters; it is zero in the rows
    ///     of the joints after ``i``.
    ///
    /// Notes
    /// -----
    /// One Newton-Euler pass over the links, each link force ``f_i = I_i a_i + v_i x* I_i v_i``
    /// written as a 6 x 10 matrix times ``theta_i``. For ``qd_r != qd`` the velocity products
    /// are polarised, ``C(q, qd) qd_r = (h(qd + qd_r) - h(qd - qd_r)) / 4`` with ``h(x) =
    /// C(q, x) x``, exact because the Christoffel symbols are symmetric. The joint attributes
    /// (armature, damping, springs) are not link parameters and are not in ``Y``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> q, qd, qd_r, qdd_r = [0.3, -0.2], [1.0, 0.5], [0.4, -0.6], [0.0, 2.0]
    /// >>> Y = chain.regressor(q, qd, qd_r, qdd_r)
    /// >>> Y.shape
    /// (2, 20)
    /// >>> rhs = chain.mass_matrix(q) @ qdd_r + chain.coriolis_matrix(q, qd) @ qd_r + chain.gravity(q)
    /// >>> bool(np.allclose(Y @ chain.parameters(), rhs, rtol=1e-13))
    /// True
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qd_r: &Bound<'py, PyAny>,
        qdd_r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let y = self
            .inner
            .regressor(
                &real_vec(q, "q")?,
                &real_vec(qd, "qd")?,
                &real_vec(qd_r, "qd_r")?,
                &real_vec(qdd_r, "qdd_r")?,
            )
            .map_err(to_py)?;
        to_numpy(py, &y)
    }

    /// The links' standard inertial parameters ``theta`` (length ``10 n``), in Pinocchio's
    /// order and frames: per link ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz,
    /// I_zz]`` in its joint frame (the link frame moved to ``joint_pos``; the link frame itself
    /// for URDF arms), ``c`` the centre of mass and ``I = I_c + m (|c|^2 1 - c c^T)`` the
    /// inertia about the joint point.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> theta = arm.to_chain().parameters()
    /// >>> theta.shape, float(theta[1]), float(theta[9])  # m lc, I + m lc^2 of link 0
    /// ((20,), 0.25, 0.0825)
    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.parameters())
    }

    /// The same chain (kinematics, gravity, joint attributes) with the inertial parameters
    /// ``theta`` of :meth:`parameters`: the inverse of ``parameters()``, e.g. to build a
    /// controller's model from estimated parameters.
    ///
    /// Parameters
    /// ----------
    /// theta : (10 n,) array_like
    ///     Per link, a positive mass and a physically consistent inertia (positive definite
    ///     about the centre of mass, triangle inequality); the errors name the link.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> chain = arm.to_chain()
    /// >>> heavier = robots.SerialChain.from_parameters(chain, 1.3 * chain.parameters())
    /// >>> heavier.mass, bool(np.allclose(heavier.com, chain.com))  # 30 % heavier, same centres
    /// (array([1.3, 1.3]), True)
    // A method, so that both `SerialChain.from_parameters(chain, theta)` and
    // `chain.from_parameters(theta)` read naturally.
    #[allow(clippy::wrong_self_convention)]
    fn from_parameters(
        &self,
        py: Python<'_>,
        theta: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PySerialChain>> {
        chain_object(
            py,
            self.inner
                .from_parameters(&real_vec(theta, "theta")?)
                .map_err(to_py)?,
        )
    }

    fn __repr__(&self) -> String {
        let masses: Vec<f64> = self.inner.links().iter().map(|l| l.mass).collect();
        format!(
            "SerialChain(n_joints={}, mass={masses:?})",
            self.inner.n_joints()
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let kw = PyDict::new(py);
        kw.set_item("joint_pos", me.joint_pos(py)?)?;
        kw.set_item("gravity", me.gravity_vector())?;
        kw.set_item("armature", me.armature(py))?;
        kw.set_item("damping", me.damping(py))?;
        kw.set_item("stiffness", me.stiffness(py))?;
        kw.set_item("spring_ref", me.spring_ref(py))?;
        let args = (
            me.pos(py)?,
            me.rot(py)?,
            me.axis(py)?,
            me.mass(py)?,
            me.com(py)?,
            me.inertia(py)?,
        );
        let ctor = py.import("dobkit._core")?.getattr("_serial_chain")?;
        PyTuple::new(
            py,
            [ctor.into_any(), (args, kw).into_pyobject(py)?.into_any()],
        )
    }
}

/// Rebuilds a pickled :class:`SerialChain` (``(args, kwargs)`` of its constructor).
#[pyfunction]
#[pyo3(name = "_serial_chain")]
fn serial_chain_from_args<'py>(
    args: &Bound<'py, PyTuple>,
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    args.py()
        .get_type::<PySerialChain>()
        .call(args, Some(kwargs))
}

/// Two rigid bodies welded together (``(mass, com, inertia about com)`` each, one frame):
/// masses added, inertias moved to the common centre by the parallel-axis theorem.
#[pyfunction]
#[pyo3(name = "_merge_bodies")]
fn merge_bodies<'py>(
    py: Python<'py>,
    a: (f64, Bound<'py, PyAny>, Bound<'py, PyAny>),
    b: (f64, Bound<'py, PyAny>, Bound<'py, PyAny>),
) -> PyResult<(f64, Bound<'py, PyAny>, Bound<'py, PyArray2<f64>>)> {
    let body = |(m, c, i): &(f64, Bound<'py, PyAny>, Bound<'py, PyAny>)| -> PyResult<_> {
        let c = real_array(c, "com", &[3])?;
        let i = real_array(i, "inertia", &[3, 3])?;
        Ok((*m, vec3(&c, 0), mat3(&i, 0)))
    };
    let (m, c, i) = crate::robot::merge_bodies(body(&a)?, body(&b)?).map_err(to_py)?;
    let com = PyArray1::from_slice(py, c.as_slice()).into_any();
    Ok((
        m,
        com,
        to_numpy(py, &DMatrix::from_fn(3, 3, |r, k| i[(r, k)]))?,
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_class::<PyTwoLinkArm>()?;
    m.add_class::<PySerialChain>()?;
    m.add_function(wrap_pyfunction!(serial_chain_from_args, m)?)?;
    m.add_function(wrap_pyfunction!(merge_bodies, m)?)?;
    Ok(())
}
