//! `gaitlab.Robot`: loading, export, and the dynamics on one state or on N×12 batches.

use crate::arrays::{row, rows, same_rows, vector};
use crate::{chain, detached, input_err};
use gaitlab::dynamics::{crba, impact_map, inverse_dynamics};
use gaitlab::kinematics::forward_kinematics;
use gaitlab::model::{Robot, NJ};
use gaitlab::robot_file::urdf_import::{import_file, ImportOptions, LimitPatch, SoleSpec};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// A biped: the modified-DH chain from the stance (right) foot to the swing (left) foot, link
/// inertias, the sole and the joint limits. Immutable.
///
/// Build with `Robot.spejbl()`, `Robot.load(path)` (a robot TOML file) or
/// `Robot.from_urdf(path, right_foot=..., left_foot=...)`.
#[pyclass(module = "gaitlab", name = "Robot", frozen)]
#[derive(Clone)]
pub struct PyRobot {
    pub robot: Robot,
}

fn out1(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

fn out2(py: Python<'_>, v: Vec<f64>, n: usize, k: usize) -> PyResult<Bound<'_, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape([n, k])?.into_any())
}

fn shaped<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v)
        .reshape(shape.to_vec())?
        .into_any())
}

/// Newton–Euler over a batch into preallocated outputs (the loop the binding times itself
/// against): τ (N×12), the stance wrench (N×6) and the CoP (N×2).
pub fn id_loop(
    robot: &Robot,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    tau: &mut [f64],
    wrench: &mut [f64],
    cop: &mut [f64],
) {
    let n = q.len() / NJ;
    for i in 0..n {
        let s = i * NJ..(i + 1) * NJ;
        let a: &[f64; NJ] = q[s.clone()].try_into().expect("12");
        let b: &[f64; NJ] = dq[s.clone()].try_into().expect("12");
        let c: &[f64; NJ] = ddq[s.clone()].try_into().expect("12");
        let id = inverse_dynamics(robot, a, b, c);
        tau[s].copy_from_slice(&id.tau);
        wrench[i * 6..(i + 1) * 6].copy_from_slice(&id.reaction.to_array());
        let (y, z) = id.reaction.cop();
        cop[i * 2] = y;
        cop[i * 2 + 1] = z;
    }
}

#[pymethods]
impl PyRobot {
    /// The embedded SPEJBL robot (the paper's 13-link biped, 2.1385 kg).
    #[staticmethod]
    fn spejbl() -> Self {
        PyRobot {
            robot: Robot::spejbl(),
        }
    }

    /// Reads and validates a robot file (TOML, see `gaitlab model --write`). Raises InputError
    /// naming the file, the field and the problem.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Robot::load(&path)
            .map(|robot| PyRobot { robot })
            .map_err(|e| input_err(chain(&e)))
    }

    /// Parses robot TOML text (`name` names it in error messages).
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        Robot::from_toml_str(text, name)
            .map(|robot| PyRobot { robot })
            .map_err(|e| input_err(chain(&e)))
    }

    /// Imports a biped's URDF as `gaitlab import` does.
    ///
    /// right_foot, left_foot: the foot links (gaitlab's links 0 and 12).
    /// lock: {joint: value} joints locked at a value (rad or m); off-path joints default to 0.
    /// sole: (width, length[, offset_y, offset_z[, depth]]) in m, or None (from the collision
    ///   geometry). limits: {joint: {"q_min"|"q_max"|"dq_max"|"tau_max": value}}.
    /// symmetrize: average each link and joint with its mirror image.
    #[staticmethod]
    #[pyo3(signature = (path, right_foot, left_foot, lock = None, sole = None, limits = None, symmetrize = false))]
    fn from_urdf(
        path: PathBuf,
        right_foot: &str,
        left_foot: &str,
        lock: Option<std::collections::BTreeMap<String, f64>>,
        sole: Option<Vec<f64>>,
        limits: Option<std::collections::BTreeMap<String, std::collections::BTreeMap<String, f64>>>,
        symmetrize: bool,
    ) -> PyResult<Self> {
        let mut opts = ImportOptions::new(right_foot, left_foot);
        opts.locks = lock.unwrap_or_default();
        opts.symmetrize = symmetrize;
        if let Some(v) = sole {
            let (oy, oz, d) = match v.as_slice() {
                [_, _] => (0.0, 0.0, 0.0),
                [_, _, y, z] => (*y, *z, 0.0),
                [_, _, y, z, d] => (*y, *z, *d),
                _ => {
                    return Err(input_err(
                        "sole: expected (width, length[, offset_y, offset_z[, depth]]) in m",
                    ))
                }
            };
            opts.sole = Some(SoleSpec {
                width: v[0],
                length: v[1],
                offset_y: oy,
                offset_z: oz,
                depth: d,
            });
        }
        for (joint, fields) in limits.unwrap_or_default() {
            let patch: &mut LimitPatch = opts.limits.entry(joint.clone()).or_default();
            for (field, v) in fields {
                patch
                    .set(&field, v)
                    .map_err(|e| input_err(format!("limits[{joint}][{field}]: {e}")))?;
            }
        }
        import_file(&path, &opts)
            .map(|imp| PyRobot { robot: imp.robot })
            .map_err(|e| input_err(chain(&e)))
    }

    /// The robot as URDF (root link = stance foot, its frame R0), as `gaitlab urdf` writes it.
    fn to_urdf(&self) -> String {
        gaitlab::robot_file::urdf::to_urdf(&self.robot)
    }

    /// The robot as MJCF (MuJoCo), as `gaitlab mjcf` writes it.
    ///
    /// fixed_base=False: a free-floating robot above a floor plane with friction `friction`
    /// (world z up, x forward; the stance sole at the origin), sole boxes colliding with the
    /// floor only. fixed_base=True: the stance foot welded to the world with R0 as the world
    /// frame and gravity (−g, 0, 0) — gaitlab's own convention, for dynamics checks.
    #[pyo3(signature = (fixed_base = false, friction = 0.7, timestep = 5e-5))]
    fn to_mjcf(&self, fixed_base: bool, friction: f64, timestep: f64) -> PyResult<String> {
        let opts = gaitlab::robot_file::mjcf::MjcfOptions {
            fixed_base,
            friction,
            timestep,
            ..Default::default()
        };
        opts.validate().map_err(input_err)?;
        Ok(gaitlab::robot_file::mjcf::to_mjcf(&self.robot, &opts))
    }

    /// The robot file (TOML).
    fn to_toml(&self) -> String {
        self.robot.to_toml()
    }

    /// Mass, links, joints, limits, foot and gravity as a dict (`text`: what `gaitlab model`
    /// prints).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.robot;
        let d = PyDict::new(py);
        d.set_item("name", &r.name)?;
        d.set_item("mass", r.total_mass())?;
        d.set_item("weight", r.weight())?;
        d.set_item("gravity", r.gravity)?;
        let links = PyList::empty(py);
        for l in &r.links {
            let x = PyDict::new(py);
            x.set_item("name", &l.name)?;
            x.set_item("mass", l.mass)?;
            x.set_item("com", out1(py, l.com.iter().copied().collect()))?;
            let i: Vec<f64> = (0..9).map(|k| l.inertia[(k / 3, k % 3)]).collect();
            x.set_item("inertia", out2(py, i, 3, 3)?)?;
            links.append(x)?;
        }
        d.set_item("links", links)?;
        let joints = PyList::empty(py);
        for j in &r.joints {
            let x = PyDict::new(py);
            x.set_item("name", &j.name)?;
            x.set_item("alpha", j.dh.alpha())?;
            x.set_item("theta_offset", j.dh.theta_offset)?;
            x.set_item("r", j.dh.r)?;
            x.set_item("d", j.dh.d)?;
            x.set_item("q_min", j.limits.q_min)?;
            x.set_item("q_max", j.limits.q_max)?;
            x.set_item("dq_max", j.limits.dq_max)?;
            x.set_item("tau_max", j.limits.tau_max)?;
            joints.append(x)?;
        }
        d.set_item("joints", joints)?;
        let f = PyDict::new(py);
        f.set_item("width", r.foot.width)?;
        f.set_item("length", r.foot.length)?;
        f.set_item("center", r.foot.center.to_vec())?;
        f.set_item("thickness", r.foot.thickness)?;
        d.set_item("foot", f)?;
        d.set_item("exchange_signs", r.exchange_signs().to_vec())?;
        d.set_item("text", r.summary())?;
        Ok(d)
    }

    #[getter]
    fn name(&self) -> String {
        self.robot.name.clone()
    }

    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.robot.total_mass()
    }

    /// Weight m·g (N).
    #[getter]
    fn weight(&self) -> f64 {
        self.robot.weight()
    }

    /// Newton–Euler with the stance foot at rest (eq. 1, 4) on one state (arrays of 12) or on
    /// N states (N×12 arrays). Returns (tau, wrench, cop): joint torques (N·m), the ground
    /// reaction on the stance foot [fx, fy, fz, mx, my, mz] (R0 axes, moment about O0) and its
    /// centre of pressure (y, z) = (−mz/fx, my/fx) (m). The GIL is released over the batch.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        ddq: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (q, dq, ddq) = (
            rows(q, "q", NJ)?,
            rows(dq, "dq", NJ)?,
            rows(ddq, "ddq", NJ)?,
        );
        same_rows(&[("q", &q), ("dq", &dq), ("ddq", &ddq)])?;
        let n = q.n;
        let (qs, dqs, ddqs) = (q.data(), dq.data(), ddq.data());
        let mut tau = vec![0.0; n * NJ];
        let mut wrench = vec![0.0; n * 6];
        let mut cop = vec![0.0; n * 2];
        let robot = &self.robot;
        let mut run = || id_loop(robot, qs, dqs, ddqs, &mut tau, &mut wrench, &mut cop);
        if n > 64 {
            py.detach(run);
        } else {
            run();
        }
        if q.single {
            Ok((out1(py, tau), out1(py, wrench), out1(py, cop)))
        } else {
            Ok((
                out2(py, tau, n, NJ)?,
                out2(py, wrench, n, 6)?,
                out2(py, cop, n, 2)?,
            ))
        }
    }

    /// The joint-space mass matrix D_s (12×12, CRBA) at one configuration, or N×12×12.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = rows(q, "q", NJ)?;
        let (qs, n) = (q.data(), q.n);
        let robot = &self.robot;
        let out = detached(py, || {
            let mut out = vec![0.0; n * NJ * NJ];
            for i in 0..n {
                let m = crba(robot, &row::<NJ>(qs, i));
                for a in 0..NJ {
                    for b in 0..NJ {
                        out[i * NJ * NJ + a * NJ + b] = m[(a, b)];
                    }
                }
            }
            out
        })?;
        if q.single {
            shaped(py, out, &[NJ, NJ])
        } else {
            shaped(py, out, &[q.n, NJ, NJ])
        }
    }

    /// The impact map (eq. 11–13) at touchdown configuration q with pre-impact rates dq_minus:
    /// a dict with `dq_plus` (12), `v0`, `w0` (the former stance foot's twist after it, R0),
    /// `impulse` [ix, iy, iz, jx, jy, jz] (ground on the landing foot, R0 axes, moment about
    /// O13) and `energy_lost` (J).
    fn impact<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq_minus: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q: [f64; NJ] = vector(q, "q", NJ)?.try_into().expect("12");
        let dq: [f64; NJ] = vector(dq_minus, "dq_minus", NJ)?.try_into().expect("12");
        let i = impact_map(&self.robot, &q, &dq).map_err(|e| input_err(format!("impact: {e}")))?;
        let d = PyDict::new(py);
        d.set_item("dq_plus", out1(py, i.dq_plus.to_vec()))?;
        d.set_item("v0", out1(py, i.v0.iter().copied().collect()))?;
        d.set_item("w0", out1(py, i.w0.iter().copied().collect()))?;
        d.set_item("impulse", out1(py, i.impulse.to_array().to_vec()))?;
        d.set_item("energy_lost", i.energy_lost())?;
        Ok(d)
    }

    /// Frames 0..13 in R0 as homogeneous transforms (14×4×4): frame j of link j (frame 0 =
    /// R0, the stance sole; frame 13 = the swing sole R13).
    fn frames<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let q: [f64; NJ] = vector(q, "q", NJ)?.try_into().expect("12");
        let f = forward_kinematics(&self.robot, &q);
        let mut out = vec![0.0; 14 * 16];
        for (k, fr) in f.iter().enumerate() {
            for a in 0..3 {
                for b in 0..3 {
                    out[k * 16 + a * 4 + b] = fr.rot[(a, b)];
                }
                out[k * 16 + a * 4 + 3] = fr.pos[a];
            }
            out[k * 16 + 15] = 1.0;
        }
        shaped(py, out, &[14, 4, 4])
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, {} links, {:.4} kg)",
            self.robot.name,
            self.robot.links.len(),
            self.robot.total_mass()
        )
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.robot == other.robot
    }
}

/// Times the Rust loop of `Robot.inverse_dynamics` on the same N×12 arrays, outputs
/// preallocated, no Python in between: the seconds of the fastest of `repeats` runs (the
/// benchmark's reference, python/bench/).
#[pyfunction]
pub fn rust_loop_seconds(
    py: Python<'_>,
    robot: &PyRobot,
    q: &Bound<'_, PyAny>,
    dq: &Bound<'_, PyAny>,
    ddq: &Bound<'_, PyAny>,
    repeats: usize,
) -> PyResult<f64> {
    let (q, dq, ddq) = (
        rows(q, "q", NJ)?,
        rows(dq, "dq", NJ)?,
        rows(ddq, "ddq", NJ)?,
    );
    same_rows(&[("q", &q), ("dq", &dq), ("ddq", &ddq)])?;
    let n = q.n;
    let (qs, dqs, ddqs) = (q.data(), dq.data(), ddq.data());
    let robot = &robot.robot;
    Ok(py.detach(|| {
        let mut tau = vec![0.0; n * NJ];
        let mut wrench = vec![0.0; n * 6];
        let mut cop = vec![0.0; n * 2];
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let t = std::time::Instant::now();
            id_loop(robot, qs, dqs, ddqs, &mut tau, &mut wrench, &mut cop);
            std::hint::black_box(&tau);
            best = best.min(t.elapsed().as_secs_f64());
        }
        best
    }))
}
