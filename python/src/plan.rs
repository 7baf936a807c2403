//! `gaitlab.optimize`, `Plan`, `sweep`, `replay`, `Replay` and `validate`.

use crate::arrays::{flat, vector};
use crate::robot::PyRobot;
use crate::{callback, chain, detached, input_err, SolverError};
use gaitlab::gait::evaluation::{evaluate, Evaluation, GaitModel};
use gaitlab::gait::file::{write_gait_dir, GaitFile};
use gaitlab::gait::{ConstraintSet, NP};
use gaitlab::io::OutputDir;
use gaitlab::kinematics::size::Size;
use gaitlab::model::{Robot, NJ};
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::sweep::SweepEvent;
use gaitlab::plan::{optimize as plan_optimize, PlanRequest};
use gaitlab::sim::{Reference, Side, SimSettings};
use gaitlab::validate::{replay_and_compare, Validation};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// A Python object from anything serde serialises (through JSON: the same numbers, every f64
/// round-trips).
pub fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| input_err(format!("serialise: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A planned gait: the 43 parameters, the half step they define, its record (gait.json) and
/// evaluation. From `gaitlab.optimize` or `Plan.load(dir)`.
#[pyclass(module = "gaitlab", name = "Plan", frozen)]
pub struct PyPlan {
    pub robot: Robot,
    pub gait: PlannedGait,
    pub record: GaitFile,
    pub evaluation: Evaluation,
    /// The planner's status (`optimal`, `near-optimal`, …; `loaded` for a loaded gait whose
    /// record says it is feasible).
    pub status: String,
    pub exit_code: i32,
}

fn arr<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v)
        .reshape(shape.to_vec())?
        .into_any())
}

impl PyPlan {
    /// The planner's result for `robot` as a Python plan (its record, evaluation and status).
    fn of_plan(robot: Robot, plan: &gaitlab::plan::Plan) -> Self {
        PyPlan {
            gait: PlannedGait::from_plan(&robot, plan),
            robot,
            record: plan.record.clone(),
            evaluation: plan.evaluation.clone(),
            status: plan.status.to_string(),
            exit_code: plan.status.exit_code(),
        }
    }
}

#[pymethods]
impl PyPlan {
    /// Reads a gait directory (or its gait.json) as `gaitlab replay --gait` does: the record
    /// is checked whole and the half step rebuilt from the parameters.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let (gait, record) = PlannedGait::load(&path).map_err(|e| input_err(chain(&e)))?;
        let model = GaitModel::new(gait.robot.clone(), record.settings.clone());
        let evaluation = evaluate(&model, &gait.params).map_err(|e| {
            input_err(format!(
                "{}: the parameters do not define a half step: {e}",
                path.display()
            ))
        })?;
        let status = record
            .solver
            .as_ref()
            .map(|s| s.status.clone())
            .unwrap_or_else(|| {
                if record.feasible {
                    "feasible"
                } else {
                    "infeasible"
                }
                .into()
            });
        Ok(PyPlan {
            robot: gait.robot.clone(),
            exit_code: if record.feasible { 0 } else { 7 },
            gait,
            record,
            evaluation,
            status,
        })
    }

    /// The plan a validation scenario replays: its gait directory, or its `[gait]` planned for
    /// its robot as `gaitlab validate` plans it (raises SolverError if that plan is not
    /// feasible, as the scenario's run fails). For replaying a scenario in another simulator
    /// (`gaitlab.mujoco.validate`).
    #[staticmethod]
    fn for_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        use gaitlab::validate::run::{plan_request, plan_spec, scenario_robot};
        use gaitlab::validate::scenario::Scenario;
        let scn = Scenario::load(&path).map_err(|e| input_err(chain(&e)))?;
        if let Some(gait) = &scn.gait_path {
            return Self::load(gait.clone());
        }
        let robot = scenario_robot(&scn).map_err(|e| input_err(chain(&e)))?;
        let Some(spec) = plan_spec(&scn) else {
            return Err(input_err(format!(
                "{}: [gait]: give `file` (a gait directory) or `ts` (plan it)",
                path.display()
            )));
        };
        let req = plan_request(&robot, &spec);
        let rr = &robot;
        let plan = detached(py, || plan_optimize(rr, &req, &mut |_| {}))?.map_err(|e| {
            input_err(format!(
                "{}: planning failed: {}",
                path.display(),
                chain(&e)
            ))
        })?;
        let p = PyPlan::of_plan(robot, &plan);
        if !plan.evaluation.is_feasible() {
            let err = SolverError::new_err(format!(
                "{}: the scenario's plan is not feasible ({})",
                path.display(),
                plan.status
            ));
            let v = err.value(py);
            v.setattr("status", plan.status.to_string())?;
            v.setattr("exit_code", p.exit_code)?;
            return Err(err);
        }
        Ok(p)
    }

    /// J = (1/d)∫ΓᵀΓ dt (N²·m·s, eq. 27).
    #[getter]
    fn criterion(&self) -> f64 {
        self.record.criterion
    }
    /// Half-step length d (m).
    #[getter]
    fn step_length(&self) -> f64 {
        self.record.step_length
    }
    /// Average speed v = d / T_s (m/s).
    #[getter]
    fn speed(&self) -> f64 {
        self.record.speed
    }
    /// Half-step duration T_s (s).
    #[getter]
    fn ts(&self) -> f64 {
        self.record.ts
    }
    /// The planner's status: `optimal`, `near-optimal`, `infeasible between the grid points`,
    /// or the solver's (`iteration limit`, …) — the CLI's words.
    #[getter]
    fn status(&self) -> String {
        self.status.clone()
    }
    /// The CLI's exit status for this plan (0 feasible, 3–6 solver, 7 infeasible between the
    /// grid points).
    #[getter]
    fn exit_code(&self) -> i32 {
        self.exit_code
    }
    /// Whether every row and the dense check hold.
    #[getter]
    fn feasible(&self) -> bool {
        self.record.feasible
    }
    /// The 43 parameters (q_int1[1..12], q_int2[1..12], dq_minus[1..12], y_lf, z_lf, phi_lf,
    /// x_h, y_h, z_h, theta_h), in that order.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        PyArray1::from_vec(py, self.gait.params.to_vec()).into_any()
    }
    /// The names of the 43 parameters, in the order of `params`.
    #[getter]
    fn param_names(&self) -> Vec<String> {
        (0..NP).map(gaitlab::gait::params::name).collect()
    }
    /// The robot the plan is for.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            robot: self.robot.clone(),
        }
    }
    /// gait.json as a dict (the record `save` writes).
    #[getter]
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.record)
    }

    /// The half step at times `t` (s, a number or a 1-D array, clamped to [0, T_s]): a dict of
    /// arrays `t`, `q`, `dq`, `ddq`, `tau` (N×12), `wrench` (N×6: the planned stance reaction,
    /// R0 axes, about O0) and `cop` (N×2) — what samples.csv holds at its 117 times.
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let scalar = t.extract::<f64>().is_ok();
        let ts = flat(t, "t")?;
        let n = ts.len();
        let (mut q, mut dq, mut ddq, mut tau) = (
            Vec::with_capacity(n * NJ),
            Vec::with_capacity(n * NJ),
            Vec::with_capacity(n * NJ),
            Vec::with_capacity(n * NJ),
        );
        let (mut w, mut cop) = (Vec::with_capacity(n * 6), Vec::with_capacity(n * 2));
        for &ti in &ts {
            let s = self.gait.sample(ti);
            q.extend_from_slice(&s.q);
            dq.extend_from_slice(&s.dq);
            ddq.extend_from_slice(&s.ddq);
            tau.extend_from_slice(&s.tau);
            w.extend_from_slice(&s.reaction.to_array());
            let (y, z) = s.reaction.cop();
            cop.extend_from_slice(&[y, z]);
        }
        let d = PyDict::new(py);
        let sh = |k: usize| if scalar { vec![k] } else { vec![n, k] };
        d.set_item(
            "t",
            if scalar {
                ts[0].into_pyobject(py)?.into_any()
            } else {
                arr(py, ts.clone(), &[n])?
            },
        )?;
        d.set_item("q", arr(py, q, &sh(NJ))?)?;
        d.set_item("dq", arr(py, dq, &sh(NJ))?)?;
        d.set_item("ddq", arr(py, ddq, &sh(NJ))?)?;
        d.set_item("tau", arr(py, tau, &sh(NJ))?)?;
        d.set_item("wrench", arr(py, w, &sh(6))?)?;
        d.set_item("cop", arr(py, cop, &sh(2))?)?;
        Ok(d)
    }

    /// The dense check of the path constraints between the grid points (every ≤ 1 ms, 10 µs
    /// near the impact, maxima located): a dict with `feasible`, `tolerance`, `max_violation`,
    /// `worst` (per family: value, time, index) and the grid.
    fn dense_check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = gaitlab::gait::dense::dense_check(
            &self.robot,
            &self.record.settings,
            &self.gait.half_step,
        );
        let v = to_py(py, &d)?;
        v.set_item("feasible", d.is_feasible())?;
        Ok(v)
    }

    /// Writes the gait directory as `gaitlab optimize -o DIR` does (gait.json, samples.csv,
    /// robot.toml and the figures), whole: built beside `dir` and moved into place. Returns
    /// the files written.
    fn save(&self, py: Python<'_>, dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        let (robot, record, ev) = (&self.robot, &self.record, &self.evaluation);
        detached(py, || -> Result<Vec<PathBuf>, String> {
            let out = OutputDir::begin(&dir).map_err(|e| chain(&e))?;
            let mut files = write_gait_dir(out.path(), robot, record, ev).map_err(|e| chain(&e))?;
            files.extend(
                gaitlab::report::gait_figures::gait_figures(out.path(), robot, ev)
                    .map_err(|e| chain(&e))?,
            );
            let tmp = out.path().to_path_buf();
            let target = out.commit().map_err(|e| chain(&e))?;
            Ok(files
                .into_iter()
                .map(|f| f.strip_prefix(&tmp).map(|r| target.join(r)).unwrap_or(f))
                .collect())
        })?
        .map_err(input_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan({}, J = {:.6}, d = {:.4} m, v = {:.4} m/s, T_s = {} s)",
            self.status,
            self.record.criterion,
            self.record.step_length,
            self.record.speed,
            self.record.ts
        )
    }
}

/// Plans the optimal gait (eq. 28) as `gaitlab optimize` does: SQP on the gait NLP, then the
/// dense check's refinement rounds.
///
/// robot: a Robot. ts: the half-step duration (s) or "free" (optimised within `ts_bounds`,
/// default (0.3, 1.0)). speed: impose this average speed (m/s). constraints: "full" or
/// "paper". start: 43 starting parameters (default: the built-in initial guess).
/// refinement_rounds: dense-check rounds (0: the grid only). hip_reach, swing_clearance: as the
/// CLI's options. progress: called as progress(iteration, J, violation, kkt) after every SQP
/// iteration (with the GIL; the solve itself runs without it). check: raise SolverError when
/// the plan is not feasible (its `plan` attribute holds it); False returns it anyway.
///
/// Ctrl-C (KeyboardInterrupt) stops the solve at the next iteration.
#[pyfunction]
#[pyo3(signature = (robot, ts = None, speed = None, constraints = "full", start = None, refinement_rounds = 8, ts_bounds = None, hip_reach = None, swing_clearance = None, progress = None, check = true))]
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    py: Python<'_>,
    robot: &PyRobot,
    ts: Option<&Bound<'_, PyAny>>,
    speed: Option<f64>,
    constraints: &str,
    start: Option<&Bound<'_, PyAny>>,
    refinement_rounds: usize,
    ts_bounds: Option<(f64, f64)>,
    hip_reach: Option<f64>,
    swing_clearance: Option<f64>,
    progress: Option<Py<PyAny>>,
    check: bool,
) -> PyResult<PyPlan> {
    let r = robot.robot.clone();
    let req = request(&r, ts, ts_bounds, constraints, hip_reach, swing_clearance)?;
    if let Some(v) = speed {
        gaitlab::plan::check_speed(v).map_err(|e| input_err(format!("speed: {e}")))?;
    }
    let start = match start {
        Some(s) => Some(<[f64; NP]>::try_from(vector(s, "start", NP)?).expect("43 parameters")),
        None => None,
    };
    let req = PlanRequest {
        speed,
        start,
        refinement_rounds,
        ..req
    };
    let rr = &r;
    let cb = progress.as_ref();
    let plan = detached(py, || {
        plan_optimize(rr, &req, &mut |log| {
            callback(cb, |_py| Ok((log.iter, log.f, log.violation, log.kkt)))
        })
    })?
    .map_err(|e| {
        let label = "<robot>: planning failed";
        input_err(format!("{label}: {}", chain(&e)))
    })?;
    let p = PyPlan::of_plan(r, &plan);
    if check && !plan.status.is_feasible() {
        let msg = format!(
            "planning ended {} ({}), exit status {}: {}",
            plan.status,
            plan.result.message,
            p.exit_code,
            if p.exit_code == 7 {
                "a path constraint is still violated between the grid points after the last refinement round"
            } else {
                "the solver did not reach an optimum"
            }
        );
        let err = SolverError::new_err(msg);
        let v = err.value(py);
        v.setattr("status", plan.status.to_string())?;
        v.setattr("exit_code", p.exit_code)?;
        v.setattr("plan", Py::new(py, p)?)?;
        return Err(err);
    }
    Ok(p)
}

/// The planner request of `optimize` and `sweep`, checked as the CLI checks its options.
fn request(
    r: &Robot,
    ts: Option<&Bound<'_, PyAny>>,
    ts_bounds: Option<(f64, f64)>,
    constraints: &str,
    hip_reach: Option<f64>,
    swing_clearance: Option<f64>,
) -> PyResult<PlanRequest> {
    let mut req = PlanRequest::for_robot(r);
    req.settings.constraints =
        ConstraintSet::parse(constraints).map_err(|e| input_err(format!("constraints: {e}")))?;
    let free = match ts {
        None => false,
        Some(t) => match t.extract::<String>() {
            Ok(s) if s == "free" => true,
            Ok(s) => {
                return Err(input_err(format!(
                    "ts: `{s}`: expected a duration (s) or \"free\""
                )))
            }
            Err(_) => {
                let v: f64 = t
                    .extract()
                    .map_err(|_| input_err("ts: expected a duration (s) or \"free\""))?;
                req.settings.ts = v;
                false
            }
        },
    };
    if free {
        let (a, b) = ts_bounds.unwrap_or((0.3, 1.0));
        if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
            return Err(input_err(format!(
                "ts_bounds: need 0 < lower < upper (s), got ({a}, {b})"
            )));
        }
        req.ts_bounds = Some((a, b));
        req.settings.ts = req.settings.ts.clamp(a, b);
    } else if ts_bounds.is_some() {
        return Err(input_err("ts_bounds: only with ts=\"free\""));
    }
    if let Some(h) = hip_reach {
        req.settings.hip_reach = h;
    }
    if let Some(c) = swing_clearance {
        req.settings.swing_clearance = c;
    }
    req.settings
        .validate()
        .map_err(|e| input_err(format!("settings: {e}")))?;
    Ok(req)
}

/// Optimal gaits at imposed speeds (paper Fig. 6), as `gaitlab sweep`: a dict with `points`
/// (speed, achieved_speed, ts, criterion, status, …), `max_feasible_speed`, `edge` (the speed
/// edge and what limits it) — sweep.json's content. progress(speed, criterion, status) after
/// every point.
#[pyfunction]
#[pyo3(signature = (robot, speeds, ts = None, ts_bounds = None, constraints = "full", progress = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    speeds: &Bound<'py, PyAny>,
    ts: Option<&Bound<'py, PyAny>>,
    ts_bounds: Option<(f64, f64)>,
    constraints: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = &robot.robot;
    let req = request(r, ts, ts_bounds, constraints, None, None)?;
    let speeds = flat(speeds, "speeds")?;
    for (i, v) in speeds.iter().enumerate() {
        gaitlab::plan::check_speed(*v).map_err(|e| input_err(format!("speeds[{i}]: {e}")))?;
    }
    let cb = progress.as_ref();
    let result = detached(py, || {
        gaitlab::plan::sweep::sweep(r, &speeds, &req, &|e| match e {
            // Ctrl-C is looked for at every SQP iteration, the speed edge's solves included.
            SweepEvent::Iteration => callback(None, |_py| Ok(())),
            SweepEvent::Point(p) => {
                callback(cb, |_py| Ok((p.speed, p.criterion, p.status.to_string())))
            }
        })
    })?;
    to_py(py, &result)
}

/// A replay in rapier and its comparison with the model.
#[pyclass(module = "gaitlab", name = "Replay", frozen)]
pub struct PyReplay {
    pub validation: Validation,
    pub robot: Robot,
}

#[pymethods]
impl PyReplay {
    /// The metrics (summary.json's `metrics`: name → value or None).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in gaitlab::validate::experiment::metric_map(&self.validation) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    #[getter]
    fn fell(&self) -> bool {
        self.validation.replay.fell
    }
    #[getter]
    fn fall_reason(&self) -> Option<String> {
        self.validation.replay.fall_reason.clone()
    }
    #[getter]
    fn half_steps_completed(&self) -> usize {
        self.validation.replay.half_steps_completed
    }
    /// Time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.validation.replay.settings.dt
    }
    /// Time series, one row per simulated step: `t`, `half_step`, `stance` (0 right, 1 left),
    /// `q`, `dq`, `tau` (model labelling of the half step, N×12), `stance_wrench` (measured,
    /// R0 axes about O0, N×6), `model_wrench` (Newton–Euler on the simulated motion, NaN where
    /// it is not defined), `plan_wrench`, `cop` (measured from the contact points, N×2, NaN
    /// when unloaded) and `included` (counted in the continuous-phase metrics).
    #[getter]
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let steps = &self.validation.comparison.steps;
        let recs = &self.validation.replay.records;
        let n = steps.len();
        let mut t = Vec::with_capacity(n);
        let (mut hs, mut st) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut q, mut dq, mut tau) = (Vec::new(), Vec::new(), Vec::new());
        let (mut w, mut mw, mut pw, mut cop, mut inc) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (s, r) in steps.iter().zip(recs) {
            t.push(r.t);
            hs.push(r.half_step as f64);
            st.push(if r.stance == Side::Right { 0.0 } else { 1.0 });
            q.extend_from_slice(&s.view.q);
            dq.extend_from_slice(&s.view.dq);
            tau.extend_from_slice(&s.view.tau);
            w.extend_from_slice(&s.view.stance.to_array());
            match &s.predicted {
                Some(p) => mw.extend_from_slice(&p.reaction.to_array()),
                None => mw.extend_from_slice(&[f64::NAN; 6]),
            }
            pw.extend_from_slice(&s.plan.to_array());
            let c = s.view.cop[0].unwrap_or((f64::NAN, f64::NAN));
            cop.extend_from_slice(&[c.0, c.1]);
            inc.push(s.included);
        }
        let d = PyDict::new(py);
        d.set_item("t", arr(py, t, &[n])?)?;
        d.set_item("half_step", arr(py, hs, &[n])?)?;
        d.set_item("stance", arr(py, st, &[n])?)?;
        d.set_item("q", arr(py, q, &[n, NJ])?)?;
        d.set_item("dq", arr(py, dq, &[n, NJ])?)?;
        d.set_item("tau", arr(py, tau, &[n, NJ])?)?;
        d.set_item("stance_wrench", arr(py, w, &[n, 6])?)?;
        d.set_item("model_wrench", arr(py, mw, &[n, 6])?)?;
        d.set_item("plan_wrench", arr(py, pw, &[n, 6])?)?;
        d.set_item("cop", arr(py, cop, &[n, 2])?)?;
        d.set_item("included", numpy::PyArray1::from_vec(py, inc))?;
        Ok(d)
    }
    /// The raw records as `gaitlab.compare` takes them (the format `gaitlab.mujoco` builds):
    /// comparing them again gives these very metrics.
    fn records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::records::to_records(py, &self.validation.replay)
    }
    /// The time series and summary as `gaitlab replay -o DIR` writes them (timeseries.csv,
    /// summary.json), whole.
    fn save(&self, py: Python<'_>, dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        let v = &self.validation;
        detached(py, || -> Result<Vec<PathBuf>, String> {
            let out = OutputDir::begin(&dir).map_err(|e| chain(&e))?;
            let files = [
                out.path().join("timeseries.csv"),
                out.path().join("summary.json"),
            ];
            v.write_timeseries_csv(&files[0]).map_err(|e| chain(&e))?;
            v.write_summary_json(&files[1]).map_err(|e| chain(&e))?;
            let target = out.commit().map_err(|e| chain(&e))?;
            Ok(vec![
                target.join("timeseries.csv"),
                target.join("summary.json"),
            ])
        })?
        .map_err(input_err)
    }
    fn __repr__(&self) -> String {
        let r = &self.validation.replay;
        format!(
            "Replay({} half steps completed{}, {} steps of {} s)",
            r.half_steps_completed,
            if r.fell { ", fell" } else { "" },
            r.records.len(),
            r.settings.dt
        )
    }
}

/// The replay settings: the harness defaults scaled to the robot (as `gaitlab replay`), then
/// the time step and the options given.
pub fn sim_settings(
    robot: &Robot,
    half_steps: usize,
    dt: Option<f64>,
    friction: Option<f64>,
    first_stance: &str,
) -> PyResult<SimSettings> {
    let mut s = SimSettings {
        half_steps,
        ..SimSettings::default().scaled(&Size::of(robot))
    };
    if let Some(dt) = dt {
        s = s.with_dt(dt);
    }
    if let Some(mu) = friction {
        s.friction = mu;
    }
    s.first_stance = match first_stance {
        "right" => Side::Right,
        "left" => Side::Left,
        other => {
            return Err(input_err(format!(
                "first_stance: `{other}`: expected \"right\" or \"left\""
            )))
        }
    };
    s.validate().map_err(|e| input_err(chain(&e)))?;
    Ok(s)
}

/// Replays a plan in rapier for `half_steps` half steps at time step `dt` (s) with the
/// harness's feed-forward + PD and passive impact windows, then compares it with the model
/// (as `gaitlab replay`). progress(half_step, t_half) every `progress_every` steps.
#[pyfunction]
#[pyo3(signature = (plan, half_steps = 10, dt = 1e-3, friction = None, first_stance = "right", progress = None, progress_every = 100))]
pub fn replay(
    py: Python<'_>,
    plan: &PyPlan,
    half_steps: usize,
    dt: f64,
    friction: Option<f64>,
    first_stance: &str,
    progress: Option<Py<PyAny>>,
    progress_every: usize,
) -> PyResult<PyReplay> {
    let settings = sim_settings(&plan.robot, half_steps, Some(dt), friction, first_stance)?;
    let cb = progress.as_ref();
    let (robot, gait) = (&plan.robot, &plan.gait);
    let every = progress_every.max(1);
    let mut k = 0usize;
    let v = detached(py, || {
        replay_and_compare(robot, robot, gait, &settings, &mut |h, t| {
            k += 1;
            if k % every == 0 {
                callback(cb, |_py| Ok((h, t)));
            }
        })
    })?
    .map_err(|e| input_err(format!("simulation: {}", chain(&e))))?;
    Ok(PyReplay {
        validation: v,
        robot: plan.robot.clone(),
    })
}

/// Runs validation scenarios (scenarios/*.toml) as `gaitlab validate` does
/// ([`gaitlab::suite::run_loaded`]): a list of dicts (name, passed, as_expected, expect,
/// metrics, verdicts, fell, …). With `out`, the report is written there as the CLI writes it
/// (a directory per scenario, `index.html`, `summary.md`).
#[pyfunction]
#[pyo3(signature = (paths, out = None, progress = None))]
pub fn validate<'py>(
    py: Python<'py>,
    paths: Vec<PathBuf>,
    out: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    use gaitlab::suite::{run_loaded, ScenarioResult, SuiteOptions, SuiteSink};
    use gaitlab::validate::run::ScenarioProgress;
    use gaitlab::validate::scenario::Scenario;
    /// The user's callback with each scenario's name; Ctrl-C checked at every event.
    struct Callback<'c>(Option<&'c Py<PyAny>>);
    impl SuiteSink for Callback<'_> {
        fn scenario_start(&mut self, scn: &Scenario) {
            let name = scn.spec.name.clone();
            callback(self.0, |_py| Ok((name,)));
        }
        fn scenario_event(&mut self, _: &str, _: ScenarioProgress) {
            callback(None, |_py| Ok(()));
        }
    }
    let loaded = Scenario::load_all(&paths).map_err(|e| input_err(chain(&e)))?;
    let options = SuiteOptions {
        output: out,
        baselines: Default::default(),
        force: false,
        command: format!(
            "gaitlab.validate({})",
            paths
                .iter()
                .map(|p| format!("{:?}", p.display().to_string()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let cb = progress.as_ref();
    let suite = detached(py, || run_loaded(loaded, &options, &mut Callback(cb)))?
        .map_err(|e| input_err(chain(&e)))?;
    let list = PyList::empty(py);
    for r in &suite.scenarios {
        match r {
            ScenarioResult::Ran { outcome, .. } => list.append(to_py(py, outcome)?)?,
            ScenarioResult::Failed {
                name,
                error,
                as_expected,
                ..
            } => {
                let d = PyDict::new(py);
                d.set_item("name", name)?;
                d.set_item("passed", false)?;
                d.set_item("as_expected", *as_expected)?;
                d.set_item("error", chain(error))?;
                list.append(d)?;
            }
        }
    }
    Ok(list)
}

/// Every metric's facts, from the one table the reports and the calibration read: a list of
/// dicts with `name` (the key of every metrics dict), `unit`, `label`, `worse` (`higher` or
/// `lower`), `group`, `floor` (whether the simulator's floor applies) and `k` (the calibration
/// factor, or None).
#[pyfunction]
pub fn metric_table(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    to_py(py, &gaitlab::validate::metric_table::METRICS)
}

/// The harness settings a replay of `plan` uses at time step `dt` (the defaults scaled to the
/// robot, the impact window and fit rescaled to keep their durations): a dict for simulators
/// driven from Python (`gaitlab.mujoco`), so that they run the same controller and windows.
#[pyfunction]
#[pyo3(signature = (plan, half_steps = 10, dt = 1e-3, friction = None))]
pub fn harness_settings<'py>(
    py: Python<'py>,
    plan: &PyPlan,
    half_steps: usize,
    dt: f64,
    friction: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = sim_settings(&plan.robot, half_steps, Some(dt), friction, "right")?;
    let d = PyDict::new(py);
    d.set_item("dt", s.dt)?;
    d.set_item("half_steps", s.half_steps)?;
    d.set_item("friction", s.friction)?;
    d.set_item("kp", PyArray1::from_vec(py, s.kp.to_vec()))?;
    d.set_item("kd", PyArray1::from_vec(py, s.kd.to_vec()))?;
    d.set_item("touchdown_early", s.touchdown_early)?;
    d.set_item("touchdown_late", s.touchdown_late)?;
    d.set_item("touchdown_timeout", s.touchdown_timeout)?;
    d.set_item("impact_window_steps", s.impact_window_steps)?;
    d.set_item("impact_fit_steps", s.impact_fit_steps)?;
    d.set_item("impact_record_steps", s.impact_record_steps())?;
    d.set_item("impact_settle_frac", s.impact_settle_frac)?;
    d.set_item("passive_impacts", s.passive_impacts)?;
    d.set_item("passive_lead", s.passive_lead)?;
    d.set_item("resume_blend", s.resume_blend)?;
    d.set_item("fall_height_frac", s.fall_height_frac)?;
    d.set_item("fall_tilt_deg", s.fall_tilt_deg)?;
    d.set_item("fall_clearance", s.fall_clearance)?;
    d.set_item("weight", plan.robot.weight())?;
    let ref_impact = plan.gait.impact();
    d.set_item(
        "dq_plus",
        PyArray1::from_vec(py, ref_impact.dq_plus.to_vec()),
    )?;
    Ok(d)
}
