//! The speed sweep (paper Fig. 6): the optimal gait at each of a list of average speeds, by the
//! speed-constrained planner, warm-started along the list.
//!
//! The root is the free optimum (no speed imposed) from the request's start (or the built-in
//! initial guess); then two chains walk outward from its speed (upward and downward through the
//! sorted list), each solve warm-started from the last optimal gait of its chain. The two chains run on two
//! threads. Each chain is a fixed sequence of deterministic solves, so the result does not depend
//! on thread timing (only the `seconds` fields do).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::gait::{Family, NP};
use crate::model::Robot;
use crate::optim::SqpStatus;
use crate::plan::{optimize, Plan, PlanRequest};

/// Row values above −ACTIVE_TOL, or with a multiplier, count as active.
const ACTIVE_TOL: f64 = 1e-6;
/// Iteration cap of each speed's solve.
pub const SWEEP_MAX_ITER: usize = 100;
/// Feasibility threshold for "feasible speed" (scaled rows, as the SQP's tolerance).
const FEASIBLE_TOL: f64 = 1e-6;

/// One speed of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Imposed average speed (m/s).
    pub speed: f64,
    /// Average speed reached (m/s).
    pub achieved_speed: f64,
    /// J at the solver's final point (N²·m·s).
    pub criterion: f64,
    pub status: SqpStatus,
    /// Worst scaled constraint value at the final point (≤ 0 satisfied), including the speed.
    pub max_violation: f64,
    /// Half-step length d (m).
    pub step_length: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub derivative_evaluations: usize,
    /// Wall time of this solve (s) — the only field that depends on the machine.
    pub seconds: f64,
    /// Families with an active row at the final point (multiplier > 0 or value ≥ −1e-6),
    /// ordered by their total multiplier, largest first.
    pub active: Vec<Family>,
    /// At an optimal point: the family with the largest total multiplier. Otherwise: the family
    /// of the most violated row.
    pub limiting: Option<Family>,
    /// Index of the speed whose solution this solve started from (`None`: the free optimum, or
    /// the request's start if that failed).
    pub warm_start_from: Option<usize>,
    /// The solver's message.
    pub message: String,
    /// Final parameters.
    pub params: Vec<f64>,
}

impl SweepPoint {
    /// Optimal and feasible.
    pub fn is_feasible(&self) -> bool {
        self.status == SqpStatus::Optimal && self.max_violation <= FEASIBLE_TOL
    }
}

/// The whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// In the order of the requested speeds.
    pub points: Vec<SweepPoint>,
    /// Highest speed solved optimal and feasible.
    pub max_feasible_speed: Option<f64>,
    /// The family limiting it: the most violated family at the next (infeasible) speed above it,
    /// or, if every speed above was feasible or none was tried, the family with the largest
    /// multiplier at the highest feasible speed.
    pub limiting_family: Option<Family>,
    /// Total wall time (s).
    pub seconds: f64,
}

impl SweepResult {
    /// CSV with one line per speed, in the requested order.
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "speed,achieved_speed,criterion,status,max_violation,step_length,iterations,\
             evaluations,derivative_evaluations,seconds,limiting,active\n",
        );
        for p in &self.points {
            let active: Vec<&str> = p.active.iter().map(|f| f.key()).collect();
            // A value a failed solve does not have (NaN, ∞) is an empty cell.
            let num = |x: f64| if x.is_finite() { x.to_string() } else { String::new() };
            let exp = |x: f64| if x.is_finite() { format!("{x:e}") } else { String::new() };
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{:.4},{},{}\n",
                num(p.speed),
                num(p.achieved_speed),
                num(p.criterion),
                p.status,
                exp(p.max_violation),
                num(p.step_length),
                p.iterations,
                p.evaluations,
                p.derivative_evaluations,
                p.seconds,
                p.limiting.map(|f| f.key()).unwrap_or(""),
                active.join(";"),
            ));
        }
        out
    }
}

/// Solves the speed-constrained problem at each of `speeds` (see the module docs). Never
/// panics on an impossible speed: that point is reported with its non-optimal status.
/// `progress` is called once per finished speed (from the worker threads, in completion order).
pub fn sweep(
    robot: &Robot,
    speeds: &[f64],
    base: &PlanRequest,
    progress: &(dyn Fn(&SweepPoint) + Sync),
) -> SweepResult {
    let start = std::time::Instant::now();
    let mut order: Vec<usize> = (0..speeds.len()).collect();
    order.sort_by(|&a, &b| speeds[a].total_cmp(&speeds[b]));
    let mut points: Vec<Option<SweepPoint>> = vec![None; speeds.len()];
    if !order.is_empty() {
        // Root: the free optimum (no speed imposed); speeds above it walk up, the rest down.
        let free = optimize(
            robot,
            &PlanRequest {
                speed: None,
                ..base.clone()
            },
            &mut |_| {},
        )
        .ok()
        .filter(|p| p.result.status == SqpStatus::Optimal);
        let (warm, v_free) = match &free {
            Some(p) => (Some(p.evaluation.params), p.evaluation.speed),
            None => (base.start, speeds[order[order.len() / 2]]),
        };
        let split = order.partition_point(|&i| speeds[i] < v_free);
        let up: Vec<usize> = order[split..].to_vec();
        let down: Vec<usize> = order[..split].iter().rev().copied().collect();
        let (a, b) = std::thread::scope(|s| {
            let hu = s.spawn(|| chain(robot, base, speeds, &up, warm, progress));
            let hd = s.spawn(|| chain(robot, base, speeds, &down, warm, progress));
            (hu.join(), hd.join())
        });
        for (i, p) in a.into_iter().flatten().chain(b.into_iter().flatten()) {
            points[i] = Some(p);
        }
        // A chain thread that panicked leaves its points unsolved; report them as failures.
        for (i, p) in points.iter_mut().enumerate() {
            if p.is_none() {
                *p = Some(failed_point(speeds[i], "solver thread panicked"));
            }
        }
    }
    let points: Vec<SweepPoint> = points.into_iter().map(|p| p.expect("filled")).collect();
    let best = order
        .iter()
        .rev()
        .position(|&i| points[i].is_feasible())
        .map(|r| order.len() - 1 - r);
    let max_feasible_speed = best.map(|k| points[order[k]].speed);
    let limiting_family = best.and_then(|k| {
        let above = order.get(k + 1).map(|&i| &points[i]);
        match above {
            Some(p) if !p.is_feasible() && p.limiting.is_some() => p.limiting,
            _ => points[order[k]].limiting,
        }
    });
    SweepResult {
        points,
        max_feasible_speed,
        limiting_family,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Walks `indices` in order, warm-starting each solve from the last feasible one of the chain
/// (the first from `warm`, the free optimum). After the first speed that cannot be reached, the
/// remaining speeds of the chain all start from the last feasible solution, so they are
/// independent and are solved on two threads (same warm starts whatever the timing).
fn chain(
    robot: &Robot,
    base: &PlanRequest,
    speeds: &[f64],
    indices: &[usize],
    mut warm: Option<[f64; NP]>,
    progress: &(dyn Fn(&SweepPoint) + Sync),
) -> Vec<(usize, SweepPoint)> {
    let mut from = None;
    let mut out = Vec::with_capacity(indices.len());
    let mut rest = &indices[indices.len()..];
    for (n, &i) in indices.iter().enumerate() {
        let p = solve_at(robot, base, speeds[i], warm.or(base.start), from);
        progress(&p);
        let feasible = p.is_feasible();
        out.push((i, p));
        if feasible {
            warm = Some(to_params(&p_params(&out)));
            from = Some(i);
        } else {
            rest = &indices[n + 1..];
            break;
        }
    }
    let start = warm.or(base.start);
    let results: Vec<Vec<(usize, SweepPoint)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|lane| {
                s.spawn(move || {
                    rest.iter()
                        .skip(lane)
                        .step_by(2)
                        .map(|&i| {
                            let p = solve_at(robot, base, speeds[i], start, from);
                            progress(&p);
                            (i, p)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    out.extend(results.into_iter().flatten());
    out
}

fn p_params(out: &[(usize, SweepPoint)]) -> Vec<f64> {
    out.last()
        .map(|(_, p)| p.params.clone())
        .unwrap_or_default()
}

fn to_params(v: &[f64]) -> [f64; NP] {
    std::array::from_fn(|k| v[k])
}

fn failed_point(speed: f64, why: &str) -> SweepPoint {
    SweepPoint {
        speed,
        achieved_speed: f64::NAN,
        criterion: f64::NAN,
        status: SqpStatus::NumericalFailure,
        max_violation: f64::INFINITY,
        step_length: f64::NAN,
        iterations: 0,
        evaluations: 0,
        derivative_evaluations: 0,
        seconds: 0.0,
        active: Vec::new(),
        limiting: None,
        warm_start_from: None,
        message: why.to_string(),
        params: Vec::new(),
    }
}

fn solve_at(
    robot: &Robot,
    base: &PlanRequest,
    speed: f64,
    start: Option<[f64; NP]>,
    from: Option<usize>,
) -> SweepPoint {
    let t = std::time::Instant::now();
    let mut req = PlanRequest {
        speed: Some(speed),
        start,
        ..base.clone()
    };
    // Warm-started feasible solves take 10–40 iterations; beyond the feasible range the solver
    // wanders in elastic mode, so cap it.
    req.sqp.max_iter = req.sqp.max_iter.min(SWEEP_MAX_ITER);
    match optimize(robot, &req, &mut |_| {}) {
        Ok(plan) => summarize(&plan, speed, from, t.elapsed().as_secs_f64()),
        Err(_) => {
            let mut p = failed_point(speed, "planner error");
            p.warm_start_from = from;
            p.seconds = t.elapsed().as_secs_f64();
            p
        }
    }
}

/// Active families (by total multiplier) and the limiting one of a solved plan.
pub fn active_families(plan: &Plan) -> (Vec<Family>, Option<Family>) {
    let ev = &plan.evaluation;
    let lam = &plan.result.lambda_ineq;
    let mut total: BTreeMap<Family, f64> = BTreeMap::new();
    for (i, (row, &v)) in ev.layout.rows.iter().zip(&ev.g).enumerate() {
        let l = lam.get(i).copied().unwrap_or(0.0);
        if l > 0.0 || v >= -ACTIVE_TOL {
            *total.entry(row.family).or_insert(0.0) += l.max(0.0);
        }
    }
    let mut fams: Vec<(Family, f64)> = total.into_iter().collect();
    fams.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let limiting = if plan.result.status == SqpStatus::Optimal {
        fams.first().map(|f| f.0)
    } else {
        ev.worst
            .iter()
            .filter(|w| w.value > FEASIBLE_TOL)
            .max_by(|a, b| a.value.total_cmp(&b.value))
            .map(|w| w.family)
    };
    (fams.into_iter().map(|f| f.0).collect(), limiting)
}

fn summarize(plan: &Plan, speed: f64, from: Option<usize>, seconds: f64) -> SweepPoint {
    let ev = &plan.evaluation;
    let r = &plan.result;
    let (active, limiting) = active_families(plan);
    SweepPoint {
        speed,
        achieved_speed: ev.speed,
        criterion: ev.criterion,
        status: r.status,
        max_violation: r.max_violation,
        step_length: ev.step_length,
        iterations: r.iterations,
        evaluations: r.evaluations,
        derivative_evaluations: r.derivative_evaluations,
        seconds,
        active,
        limiting,
        warm_start_from: from,
        message: r.message.clone(),
        params: ev.params.to_vec(),
    }
}

/// A speed list for the command line: `FROM:TO:STEP` (inclusive, to within half a step) or a
/// comma-separated list, in m/s.
pub fn parse_speeds(text: &str) -> Result<Vec<f64>, SpeedListError> {
    let bad = |why: &str| SpeedListError(format!("--speeds `{text}`: {why}"));
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| bad(&format!("`{s}` is not a number")))
    };
    let speeds: Vec<f64> = if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("expected FROM:TO:STEP"));
        }
        let (a, b, h) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
        if !(h > 0.0) || b < a {
            return Err(bad("need FROM ≤ TO and STEP > 0"));
        }
        let n = ((b - a) / h + 0.5).floor() as usize;
        if n > 1000 {
            return Err(bad("more than 1000 speeds"));
        }
        (0..=n).map(|k| a + h * k as f64).collect()
    } else {
        text.split(',').map(num).collect::<Result<_, _>>()?
    };
    if speeds.is_empty() {
        return Err(bad("no speed given"));
    }
    if let Some(e) = speeds.iter().find_map(|v| super::check_speed(*v).err()) {
        return Err(bad(&e));
    }
    Ok(speeds)
}

/// A malformed speed list.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SpeedListError(pub String);
