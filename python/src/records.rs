//! Simulator records as arrays, both ways: a rapier replay's records out (`Replay.records()`),
//! and any simulator's records in (`gaitlab.compare(plan, records)`), judged by the library's
//! own comparison ([`gaitlab::validate::compare`]) — one code path for rapier and MuJoCo.
//!
//! The records are a dict of float64 arrays, one row per step (N steps), world axes of the
//! simulator (any right-handed frame; only the sole poses say where the model frame is):
//!
//! | key | shape | meaning |
//! |---|---|---|
//! | `dt` | scalar | time step (s) |
//! | `gravity` | 3 | the world's gravity (m/s²): which way is down in these axes |
//! | `t`, `t_half` | N | time at the step's end since the start / since its half step began |
//! | `half_step` | N | half-step index (0-based) |
//! | `stance` | N | stance foot: 0 right (link 0), 1 left (link 12) |
//! | `holding`, `passive` | N | final posture held after T_s; PD off (feed-forward only) |
//! | `q`, `dq`, `tau`, `tau_ff`, `q_ref`, `dq_ref` | N×12 | physical labelling (joint j from the right foot) |
//! | `plan_reaction` | N×6 | the plan's stance reaction at that instant (model frame) |
//! | `foot_force`, `foot_moment` | N×2×3 | mean ground-on-foot wrench over the step, about `foot_point` ([right, left]) |
//! | `foot_point` | N×2×3 | each foot's sole origin (R0 of link 0, R13 of link 12) |
//! | `normal_impulse` | N×2 | Σ normal impulse over the step (N·s); > 0: touching |
//! | `normal_moment` | N×2×3 | Σ normal impulse × contact point (N·s·m): / normal_impulse = CoP |
//! | `active_points` | N×2 | contacts with a positive normal impulse |
//! | `sole_rot`, `sole_pos` | N×2×3×3, N×2×3 | world poses of R0 (link 0) and R13 (link 12) |
//! | `foot_vel`, `foot_omega` | N×2×3 | each foot's centre-of-mass velocity and angular velocity |
//! | `momentum`, `com` | N×3 | total linear momentum and centre of mass |
//! | `stance_slip`, `stance_tilt` | N | stance sole's slip since its half step began (m), tilt (rad) |
//! | `touchdowns` | dict | `half_step`, `record`, `t_half`, `late`, `double_support` (one entry each) |

use crate::arrays::as_f64;
use crate::plan::{sim_settings, PyPlan};
use crate::{chain, input_err};
use gaitlab::dynamics::Wrench;
use gaitlab::kinematics::Frame;
use gaitlab::model::NJ;
use gaitlab::sim::contact::FootContact;
use gaitlab::sim::measure::StepRecord;
use gaitlab::sim::{ReplayResult, Side, Touchdown};
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn put<'py>(d: &Bound<'py, PyDict>, key: &str, v: Vec<f64>, shape: &[usize]) -> PyResult<()> {
    let a = PyArray1::from_vec(d.py(), v).reshape(shape.to_vec())?;
    d.set_item(key, a)
}

/// A replay's records as the dict `compare` takes.
pub fn to_records<'py>(py: Python<'py>, r: &ReplayResult) -> PyResult<Bound<'py, PyDict>> {
    let recs = &r.records;
    let n = recs.len();
    let d = PyDict::new(py);
    d.set_item("dt", r.settings.dt)?;
    let gravity = recs.first().map_or(Vector3::zeros(), |x| x.gravity);
    put(&d, "gravity", gravity.iter().copied().collect(), &[3])?;
    let col = |f: &dyn Fn(&StepRecord) -> f64| recs.iter().map(f).collect::<Vec<f64>>();
    put(&d, "t", col(&|x| x.t), &[n])?;
    // Each record's own step: `dt`, or the fine step inside an impact window.
    put(&d, "step_dt", col(&|x| x.dt), &[n])?;
    put(&d, "t_half", col(&|x| x.t_half), &[n])?;
    put(&d, "half_step", col(&|x| x.half_step as f64), &[n])?;
    put(
        &d,
        "stance",
        col(&|x| if x.stance == Side::Right { 0.0 } else { 1.0 }),
        &[n],
    )?;
    put(
        &d,
        "holding",
        col(&|x| f64::from(u8::from(x.holding))),
        &[n],
    )?;
    put(
        &d,
        "passive",
        col(&|x| f64::from(u8::from(x.passive))),
        &[n],
    )?;
    put(&d, "stance_slip", col(&|x| x.stance_slip), &[n])?;
    put(&d, "stance_tilt", col(&|x| x.stance_tilt), &[n])?;
    let joints =
        |f: &dyn Fn(&StepRecord) -> [f64; NJ]| recs.iter().flat_map(f).collect::<Vec<f64>>();
    put(&d, "q", joints(&|x| x.q), &[n, NJ])?;
    put(&d, "dq", joints(&|x| x.dq), &[n, NJ])?;
    put(&d, "tau", joints(&|x| x.tau), &[n, NJ])?;
    put(&d, "tau_ff", joints(&|x| x.tau_ff), &[n, NJ])?;
    put(&d, "q_ref", joints(&|x| x.q_ref), &[n, NJ])?;
    put(&d, "dq_ref", joints(&|x| x.dq_ref), &[n, NJ])?;
    put(
        &d,
        "plan_reaction",
        recs.iter()
            .flat_map(|x| x.plan_reaction.to_array())
            .collect(),
        &[n, 6],
    )?;
    let v3 = |f: &dyn Fn(&StepRecord) -> Vector3<f64>| {
        recs.iter()
            .flat_map(|x| f(x).iter().copied().collect::<Vec<_>>())
            .collect::<Vec<f64>>()
    };
    put(&d, "momentum", v3(&|x| x.momentum), &[n, 3])?;
    put(&d, "com", v3(&|x| x.com), &[n, 3])?;
    let feet3 = |f: &dyn Fn(&StepRecord, usize) -> Vector3<f64>| {
        recs.iter()
            .flat_map(|x| (0..2).flat_map(move |i| f(x, i).iter().copied().collect::<Vec<_>>()))
            .collect::<Vec<f64>>()
    };
    put(&d, "foot_force", feet3(&|x, i| x.feet[i].force), &[n, 2, 3])?;
    put(
        &d,
        "foot_moment",
        feet3(&|x, i| x.feet[i].moment),
        &[n, 2, 3],
    )?;
    put(&d, "foot_point", feet3(&|x, i| x.feet[i].point), &[n, 2, 3])?;
    put(
        &d,
        "normal_moment",
        feet3(&|x, i| x.feet[i].normal_moment),
        &[n, 2, 3],
    )?;
    put(&d, "sole_pos", feet3(&|x, i| x.soles[i].pos), &[n, 2, 3])?;
    put(
        &d,
        "foot_vel",
        feet3(&|x, i| x.foot_twists[i].0),
        &[n, 2, 3],
    )?;
    put(
        &d,
        "foot_omega",
        feet3(&|x, i| x.foot_twists[i].1),
        &[n, 2, 3],
    )?;
    put(
        &d,
        "normal_impulse",
        recs.iter()
            .flat_map(|x| [x.feet[0].normal_impulse, x.feet[1].normal_impulse])
            .collect(),
        &[n, 2],
    )?;
    put(
        &d,
        "active_points",
        recs.iter()
            .flat_map(|x| {
                [
                    x.feet[0].active_points as f64,
                    x.feet[1].active_points as f64,
                ]
            })
            .collect(),
        &[n, 2],
    )?;
    let rot: Vec<f64> = recs
        .iter()
        .flat_map(|x| (0..2).flat_map(move |i| (0..9).map(move |k| x.soles[i].rot[(k / 3, k % 3)])))
        .collect();
    put(&d, "sole_rot", rot, &[n, 2, 3, 3])?;
    let td = PyDict::new(py);
    let tds = &r.touchdowns;
    let m = tds.len();
    put(
        &td,
        "half_step",
        tds.iter().map(|t| t.half_step as f64).collect(),
        &[m],
    )?;
    put(
        &td,
        "record",
        tds.iter().map(|t| t.record as f64).collect(),
        &[m],
    )?;
    put(&td, "t_half", tds.iter().map(|t| t.t_half).collect(), &[m])?;
    put(
        &td,
        "late",
        tds.iter().map(|t| f64::from(u8::from(t.late))).collect(),
        &[m],
    )?;
    put(
        &td,
        "double_support",
        tds.iter()
            .map(|t| f64::from(u8::from(t.double_support)))
            .collect(),
        &[m],
    )?;
    d.set_item("touchdowns", td)?;
    Ok(d)
}

/// One array of the records, of `n` rows of `shape`.
fn field(
    d: &Bound<'_, PyDict>,
    key: &str,
    n: Option<usize>,
    shape: &[usize],
) -> PyResult<(Vec<f64>, usize)> {
    let obj = d
        .get_item(key)?
        .ok_or_else(|| input_err(format!("records: missing `{key}`")))?;
    let a = as_f64(&obj)
        .map_err(|e| input_err(format!("records[{key}]: not an array of numbers ({e})")))?;
    let sh = a.shape().to_vec();
    let rows = sh.first().copied().unwrap_or(0);
    if sh.len() != shape.len() + 1 || sh[1..] != *shape || n.is_some_and(|n| n != rows) {
        return Err(input_err(format!(
            "records[{key}]: expected shape ({}{}), got {sh:?}",
            n.map_or("N".into(), |n| n.to_string()),
            shape.iter().map(|k| format!(", {k}")).collect::<String>()
        )));
    }
    let v = a.as_slice()?.to_vec();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        let per: usize = shape.iter().product::<usize>().max(1);
        return Err(input_err(format!(
            "records[{key}]: row {}: not a finite number ({})",
            i / per,
            v[i]
        )));
    }
    Ok((v, rows))
}

fn v3(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

fn whole(x: f64, key: &str, i: usize, max: usize) -> PyResult<usize> {
    if x >= 0.0 && x.fract() == 0.0 && (x as usize) <= max {
        Ok(x as usize)
    } else {
        Err(input_err(format!(
            "records[{key}]: row {i}: expected a whole number in 0..={max}, got {x}"
        )))
    }
}

/// Builds the step records and touchdowns from the dict (see the module documentation).
pub fn from_records(d: &Bound<'_, PyDict>) -> PyResult<(f64, Vec<StepRecord>, Vec<Touchdown>)> {
    let dt: f64 = d
        .get_item("dt")?
        .ok_or_else(|| input_err("records: missing `dt`"))?
        .extract()
        .map_err(|_| input_err("records[dt]: expected a number (s)"))?;
    let gravity = match d.get_item("gravity")? {
        Some(g) => {
            let v: Vec<f64> = as_f64(&g)
                .map_err(|_| input_err("records[gravity]: expected 3 numbers (m/s², world axes)"))?
                .as_slice()
                .map_err(|_| input_err("records[gravity]: expected 3 numbers (m/s², world axes)"))?
                .to_vec();
            if v.len() != 3 || !v.iter().all(|x| x.is_finite()) {
                return Err(input_err(
                    "records[gravity]: expected 3 finite numbers (m/s², world axes)",
                ));
            }
            Vector3::new(v[0], v[1], v[2])
        }
        None => {
            return Err(input_err(
                "records: missing `gravity` (the world's gravity, m/s², 3 numbers)",
            ))
        }
    };
    let (t, n) = field(d, "t", None, &[])?;
    let n1 = Some(n);
    let g = |k: &str, s: &[usize]| field(d, k, n1, s).map(|x| x.0);
    let (t_half, half, stance, holding, passive) = (
        g("t_half", &[])?,
        g("half_step", &[])?,
        g("stance", &[])?,
        g("holding", &[])?,
        g("passive", &[])?,
    );
    let (slip, tilt) = (g("stance_slip", &[])?, g("stance_tilt", &[])?);
    // Optional: each record's step (records of a fixed-step simulator may leave it out).
    let step_dt = match d.get_item("step_dt")? {
        Some(_) => g("step_dt", &[])?,
        None => vec![dt; n],
    };
    let j = |k: &str| g(k, &[NJ]);
    let (q, dq, tau, tau_ff, q_ref, dq_ref) = (
        j("q")?,
        j("dq")?,
        j("tau")?,
        j("tau_ff")?,
        j("q_ref")?,
        j("dq_ref")?,
    );
    let plan = g("plan_reaction", &[6])?;
    let (mom, com) = (g("momentum", &[3])?, g("com", &[3])?);
    let f3 = |k: &str| g(k, &[2, 3]);
    let (ff, fm, fp, nm, sp, fv, fw) = (
        f3("foot_force")?,
        f3("foot_moment")?,
        f3("foot_point")?,
        f3("normal_moment")?,
        f3("sole_pos")?,
        f3("foot_vel")?,
        f3("foot_omega")?,
    );
    let ni = g("normal_impulse", &[2])?;
    let ap = g("active_points", &[2])?;
    let sr = g("sole_rot", &[2, 3, 3])?;
    let mut recs = Vec::with_capacity(n);
    for i in 0..n {
        let arr12 = |v: &[f64]| -> [f64; NJ] { std::array::from_fn(|k| v[i * NJ + k]) };
        let side = match whole(stance[i], "stance", i, 1)? {
            0 => Side::Right,
            _ => Side::Left,
        };
        let foot = |f: usize| -> PyResult<FootContact> {
            let at = (i * 2 + f) * 3;
            Ok(FootContact {
                force: v3(&ff, at),
                moment: v3(&fm, at),
                point: v3(&fp, at),
                normal_impulse: ni[i * 2 + f],
                normal_moment: v3(&nm, at),
                active_points: whole(ap[i * 2 + f], "active_points", i, 1 << 20)?,
            })
        };
        let sole = |f: usize| {
            let at = (i * 2 + f) * 9;
            Frame {
                rot: Matrix3::from_fn(|a, b| sr[at + a * 3 + b]),
                pos: v3(&sp, (i * 2 + f) * 3),
            }
        };
        recs.push(StepRecord {
            t: t[i],
            dt: step_dt[i],
            half_step: whole(half[i], "half_step", i, 1 << 20)?,
            t_half: t_half[i],
            stance: side,
            holding: whole(holding[i], "holding", i, 1)? == 1,
            passive: whole(passive[i], "passive", i, 1)? == 1,
            q: arr12(&q),
            dq: arr12(&dq),
            tau: arr12(&tau),
            tau_ff: arr12(&tau_ff),
            q_ref: arr12(&q_ref),
            dq_ref: arr12(&dq_ref),
            plan_reaction: Wrench::from_slice(&plan[i * 6..i * 6 + 6]),
            feet: [foot(0)?, foot(1)?],
            soles: [sole(0), sole(1)],
            foot_twists: [
                (v3(&fv, i * 6), v3(&fw, i * 6)),
                (v3(&fv, i * 6 + 3), v3(&fw, i * 6 + 3)),
            ],
            momentum: v3(&mom, i * 3),
            com: v3(&com, i * 3),
            stance_slip: slip[i],
            stance_tilt: tilt[i],
            gravity,
        });
    }
    let td = d
        .get_item("touchdowns")?
        .ok_or_else(|| input_err("records: missing `touchdowns`"))?;
    let td = td
        .cast::<PyDict>()
        .map_err(|_| input_err("records[touchdowns]: expected a dict of arrays"))?;
    let (th, m) = field(td, "half_step", None, &[])?;
    let tg = |k: &str| field(td, k, Some(m), &[]).map(|x| x.0);
    let (tr, tt, tl, tds) = (
        tg("record")?,
        tg("t_half")?,
        tg("late")?,
        tg("double_support")?,
    );
    let mut touchdowns = Vec::with_capacity(m);
    for k in 0..m {
        let record = whole(tr[k], "touchdowns.record", k, n.saturating_sub(1))?;
        touchdowns.push(Touchdown {
            half_step: whole(th[k], "touchdowns.half_step", k, 1 << 20)?,
            record,
            t_half: tt[k],
            late: whole(tl[k], "touchdowns.late", k, 1)? == 1,
            double_support: whole(tds[k], "touchdowns.double_support", k, 1)? == 1,
        });
    }
    Ok((dt, recs, touchdowns))
}

/// Compares a simulator's records (see the module documentation: `Replay.records()` gives
/// rapier's, `gaitlab.mujoco.replay` MuJoCo's) with the model and the plan, with gaitlab's own
/// comparison — the one `gaitlab replay` and `validate` use. Returns the metrics dict.
/// `half_steps` is the number of half steps the run was asked for (the harness settings at the
/// records' `dt` give the excluded windows and the impact window).
#[pyfunction]
#[pyo3(signature = (plan, records, half_steps = 10))]
pub fn compare<'py>(
    py: Python<'py>,
    plan: &PyPlan,
    records: &Bound<'py, PyDict>,
    half_steps: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (dt, recs, tds) = from_records(records)?;
    let settings = sim_settings(&plan.robot, half_steps, Some(dt), None, "right")
        .map_err(|e| input_err(format!("records[dt]: {e}")))?;
    if recs.is_empty() {
        return Err(input_err("records: no steps"));
    }
    let robot = &plan.robot;
    let gait = &plan.gait;
    let c = crate::detached(py, || {
        // The records are of the plan's robot (its MJCF); the link-shape contacts too, as
        // `validate::replay_and_compare` adds them.
        let mut c = gaitlab::validate::compare(robot, gait, &settings, &recs, &tds, robot);
        let contacts = gaitlab::sim::measure::link_contacts(robot, &recs);
        c.metrics.set_link_contacts(&contacts);
        c
    })?;
    let _ = chain;
    let d = PyDict::new(py);
    for (k, v) in c.metrics.pairs() {
        d.set_item(k, v)?;
    }
    Ok(d)
}
