//! The speed sweep (paper Fig. 6): the optimal gait at each of a list of average speeds, by the
//! speed-constrained planner, warm-started along the list, and the measured speed edge.
//!
//! The root is the free optimum (no speed imposed) from the request's start (or the built-in
//! initial guess); then two chains walk outward from its speed (upward and downward through the
//! sorted list), each solve warm-started from the last optimal gait of its chain, on two
//! threads. The upward thread first solves for the speed edge from the free optimum
//! ([`crate::plan::speed_edge`]: the highest speed the constraints allow), then walks up to
//! it; requested speeds above the edge are reported as not reachable without a solve, and the
//! chain stops at the first speed it cannot reach (the rest, below the edge, are solved from
//! its last feasible gait). Then each active family's effect on the edge is measured. With
//! T_s free (`base.ts_bounds`) every solve optimises T_s too. Each chain is a fixed sequence of
//! deterministic solves, so the result does not depend on thread timing (only the `seconds`
//! fields do).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::gait::{Family, NP};
use crate::model::Robot;
use crate::plan::speed_edge::{edge_plan, measure_edge, SpeedEdge};
use crate::plan::{optimize, Plan, PlanRequest, PlanStatus};

/// Row values above −ACTIVE_TOL, or with a multiplier, count as active.
const ACTIVE_TOL: f64 = 1e-6;
/// Iteration cap of each speed's solve.
pub const SWEEP_MAX_ITER: usize = 100;

/// One speed of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Imposed average speed (m/s).
    pub speed: f64,
    /// Average speed reached (m/s).
    pub achieved_speed: f64,
    /// Half-step duration (s): the settings' T_s, or the optimal one when T_s is free.
    pub ts: f64,
    /// J at the solver's final point (N²·m·s).
    pub criterion: f64,
    /// `optimal` means optimal on the rows and feasible on the dense check.
    pub status: PlanStatus,
    /// Worst scaled constraint value at the final point (≤ 0 satisfied), including the speed.
    pub max_violation: f64,
    /// Worst path-constraint value of the dense check.
    pub dense_max_violation: f64,
    /// Half-step length d (m).
    pub step_length: f64,
    pub iterations: usize,
    pub evaluations: usize,
    /// Wall time of this solve (s) — the only field that depends on the machine.
    pub seconds: f64,
    /// Families with an active row at the final point (multiplier > 0 or value ≥ −1e-6),
    /// ordered by their total multiplier, largest first.
    pub active: Vec<Family>,
    /// Index of the speed whose solution this solve started from (`None`: the free optimum, or
    /// the request's start if that failed).
    pub warm_start_from: Option<usize>,
    /// Whether this speed was solved (speeds above the measured speed edge are not).
    pub solved: bool,
    /// The solver's message.
    pub message: String,
    /// Final parameters.
    pub params: Vec<f64>,
}

impl SweepPoint {
    /// Optimal and feasible (on the rows and on the dense check).
    pub fn is_feasible(&self) -> bool {
        self.status.is_feasible()
    }
}

/// The whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// In the order of the requested speeds.
    pub points: Vec<SweepPoint>,
    /// Highest requested speed solved optimal and feasible.
    pub max_feasible_speed: Option<f64>,
    /// Bounds of T_s when it was free (s).
    pub ts_bounds: Option<[f64; 2]>,
    /// The speed edge measured from the highest feasible speed: the top speed and what limits
    /// it (see [`crate::plan::speed_edge`]).
    pub edge: Option<SpeedEdge>,
    /// The constraint family whose relaxation moves the edge most (`None` also when T_s's
    /// lower bound moves it more: see `edge.binding`).
    pub limiting_family: Option<Family>,
    /// Total wall time (s).
    pub seconds: f64,
}

impl SweepResult {
    /// CSV with one line per speed, in the requested order.
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "speed,achieved_speed,ts,criterion,status,max_violation,dense_max_violation,\
             step_length,iterations,evaluations,seconds,active\n",
        );
        for p in &self.points {
            let active: Vec<&str> = p.active.iter().map(|f| f.key()).collect();
            // A value a failed solve does not have (NaN, ∞) is an empty cell.
            let num = |x: f64| {
                if x.is_finite() {
                    x.to_string()
                } else {
                    String::new()
                }
            };
            let exp = |x: f64| {
                if x.is_finite() {
                    format!("{x:e}")
                } else {
                    String::new()
                }
            };
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{:.4},{}\n",
                num(p.speed),
                num(p.achieved_speed),
                num(p.ts),
                num(p.criterion),
                // A speed above the measured edge is not solved: saying "locally infeasible"
                // would claim a solve that did not happen.
                if p.solved {
                    p.status.to_string()
                } else {
                    "not solved".to_string()
                },
                exp(p.max_violation),
                exp(p.dense_max_violation),
                num(p.step_length),
                p.iterations,
                p.evaluations,
                p.seconds,
                active.join(";"),
            ));
        }
        out
    }
}

/// What [`sweep`] reports while it works (from its threads, in completion order).
#[derive(Debug, Clone, Copy)]
pub enum SweepEvent<'a> {
    /// An SQP iteration of any of the sweep's solves (the free optimum, a speed, the speed
    /// edge and its re-solves): where a caller can stop it.
    Iteration,
    /// A speed finished.
    Point(&'a SweepPoint),
}

/// The sweep's progress callback.
type Report<'a> = &'a (dyn Fn(SweepEvent) + Sync);

/// A gait to warm-start from: parameters and T_s.
type Warm = Option<([f64; NP], f64)>;

/// Solves the speed-constrained problem at each of `speeds` (see the module docs) and
/// measures the speed edge. Never panics on an impossible speed: that point is reported with
/// its non-optimal status. `progress` is called once per finished speed and at every SQP
/// iteration ([`SweepEvent`]).
pub fn sweep(robot: &Robot, speeds: &[f64], base: &PlanRequest, progress: Report) -> SweepResult {
    let beat = &|| progress(SweepEvent::Iteration);
    let start = std::time::Instant::now();
    let mut order: Vec<usize> = (0..speeds.len()).collect();
    order.sort_by(|&a, &b| speeds[a].total_cmp(&speeds[b]));
    let mut points: Vec<Option<SweepPoint>> = vec![None; speeds.len()];
    let mut edge = None;
    if !order.is_empty() {
        // Root: the free optimum (no speed imposed); speeds above it walk up, the rest down.
        let free = optimize(
            robot,
            &PlanRequest {
                speed: None,
                ..base.clone()
            },
            &mut |_| beat(),
        )
        .ok()
        .filter(|p| p.status.is_feasible());
        let (warm, v_free) = match &free {
            Some(p) => (
                Some((p.evaluation.params, p.evaluation.ts)),
                p.evaluation.speed,
            ),
            None => (
                base.start.map(|p| (p, base.settings.ts)),
                speeds[order[order.len() / 2]],
            ),
        };
        let split = order.partition_point(|&i| speeds[i] < v_free);
        let up: Vec<usize> = order[split..].to_vec();
        let down: Vec<usize> = order[..split].iter().rev().copied().collect();
        let root = free.as_ref().and(warm);
        let (a, b) = std::thread::scope(|s| {
            // Upward: the edge from the free optimum first, then the speeds up to it.
            let hu = s.spawn(|| {
                let t0 = std::time::Instant::now();
                let ep = root.and_then(|(p, ts)| edge_plan(robot, base, p, ts, beat));
                let v_edge = ep
                    .as_ref()
                    .filter(|p| p.status.is_feasible())
                    .map(|p| p.evaluation.speed);
                let (reach, above): (Vec<usize>, Vec<usize>) = up
                    .iter()
                    .partition(|&&i| v_edge.is_none_or(|v| speeds[i] <= v));
                let c = chain(robot, base, speeds, &reach, warm, progress);
                // If the edge could not be solved from the free optimum, from the fastest
                // feasible gait of the chain.
                let ep = match ep {
                    Some(p) if !p.status.is_feasible() && c.from.is_some() => c
                        .warm
                        .and_then(|(p, ts)| edge_plan(robot, base, p, ts, beat))
                        .filter(|e| e.status.is_feasible())
                        .or(Some(p)),
                    ep => ep,
                };
                (c, above, ep, t0)
            });
            let hd = s.spawn(|| chain(robot, base, speeds, &down, warm, progress));
            (hu.join(), hd.join())
        });
        let mut rest = (Vec::new(), None, None);
        if let Ok((c, above, ep, t0)) = a {
            let v_edge = ep
                .as_ref()
                .filter(|p| p.status.is_feasible())
                .map(|p| p.evaluation.speed);
            for &i in &above {
                let mut p = failed_point(
                    speeds[i],
                    &format!(
                        "not solved: above the speed edge {:.5} m/s (max-speed solve)",
                        v_edge.unwrap_or(f64::NAN)
                    ),
                );
                p.status = PlanStatus::Solver(crate::optim::SqpStatus::LocallyInfeasible);
                progress(SweepEvent::Point(&p));
                points[i] = Some(p);
            }
            rest = (c.rest, c.warm, c.from);
            for (i, p) in c.points {
                points[i] = Some(p);
            }
            edge = ep.map(|p| (p, t0));
        }
        if let Ok(c) = b {
            for (i, p) in c.points {
                points[i] = Some(p);
            }
        }
        // Speeds below the edge the up chain could not reach in order: from its last gait.
        for (i, p) in lanes(robot, base, speeds, &rest.0, rest.1, rest.2, progress) {
            points[i] = Some(p);
        }
    }
    let edge = edge.map(|(p, t0)| measure_edge(robot, base, &p, t0, beat));
    // A chain thread that panicked leaves its points unsolved; report them as failures.
    let points: Vec<SweepPoint> = points
        .into_iter()
        .enumerate()
        .map(|(i, p)| p.unwrap_or_else(|| failed_point(speeds[i], "solver thread panicked")))
        .collect();
    let max_feasible_speed = order
        .iter()
        .rev()
        .find(|&&i| points[i].is_feasible())
        .map(|&i| points[i].speed);
    SweepResult {
        points,
        max_feasible_speed,
        ts_bounds: base.ts_bounds.map(|(a, b)| [a, b]),
        limiting_family: edge
            .as_ref()
            .and_then(|e| e.binding)
            .and_then(|b| b.family()),
        edge,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// What a chain solved, the speeds it left and its last feasible gait.
struct Chain {
    points: Vec<(usize, SweepPoint)>,
    rest: Vec<usize>,
    warm: Warm,
    from: Option<usize>,
}

/// Walks `indices` in order, warm-starting each solve from the last feasible one of the chain
/// (the first from `warm`, the free optimum), and stops at the first speed that cannot be
/// reached: the rest are left to [`sweep`].
fn chain(
    robot: &Robot,
    base: &PlanRequest,
    speeds: &[f64],
    indices: &[usize],
    mut warm: Warm,
    progress: Report,
) -> Chain {
    let mut from = None;
    let mut out = Vec::with_capacity(indices.len());
    let mut last = None;
    for (n, &i) in indices.iter().enumerate() {
        let p = solve_at(robot, base, speeds[i], warm, from, progress);
        progress(SweepEvent::Point(&p));
        let feasible = p.is_feasible();
        let (params, ts) = (p.params.clone(), p.ts);
        out.push((i, p));
        if feasible {
            warm = Some((std::array::from_fn(|k| params[k]), ts));
            from = Some(i);
        } else {
            last = Some(n + 1);
            break;
        }
    }
    let rest = last.map(|n| indices[n..].to_vec()).unwrap_or_default();
    Chain {
        points: out,
        rest,
        warm: if from.is_some() { warm } else { None },
        from,
    }
}

/// Solves `indices` from the same start on two threads (same warm start whatever the timing).
fn lanes(
    robot: &Robot,
    base: &PlanRequest,
    speeds: &[f64],
    indices: &[usize],
    start: Warm,
    from: Option<usize>,
    progress: Report,
) -> Vec<(usize, SweepPoint)> {
    let results: Vec<Vec<(usize, SweepPoint)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|lane| {
                s.spawn(move || {
                    indices
                        .iter()
                        .skip(lane)
                        .step_by(2)
                        .map(|&i| {
                            let p = solve_at(robot, base, speeds[i], start, from, progress);
                            progress(SweepEvent::Point(&p));
                            (i, p)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    results.into_iter().flatten().collect()
}

fn failed_point(speed: f64, why: &str) -> SweepPoint {
    SweepPoint {
        speed,
        achieved_speed: f64::NAN,
        ts: f64::NAN,
        criterion: f64::NAN,
        status: PlanStatus::Solver(crate::optim::SqpStatus::NumericalFailure),
        max_violation: f64::INFINITY,
        dense_max_violation: f64::INFINITY,
        step_length: f64::NAN,
        iterations: 0,
        evaluations: 0,
        seconds: 0.0,
        active: Vec::new(),
        warm_start_from: None,
        solved: false,
        message: why.to_string(),
        params: Vec::new(),
    }
}

fn solve_at(
    robot: &Robot,
    base: &PlanRequest,
    speed: f64,
    start: Warm,
    from: Option<usize>,
    progress: Report,
) -> SweepPoint {
    let t = std::time::Instant::now();
    let mut req = PlanRequest {
        speed: Some(speed),
        start: start.map(|s| s.0).or(base.start),
        ..base.clone()
    };
    if let Some((_, ts)) = start {
        req.settings.ts = ts;
    }
    // Warm-started feasible solves take 10–40 iterations; beyond the feasible range the solver
    // wanders in elastic mode, so cap it.
    req.sqp.max_iter = req.sqp.max_iter.min(SWEEP_MAX_ITER);
    match optimize(robot, &req, &mut |_| progress(SweepEvent::Iteration)) {
        Ok(plan) => summarize(&plan, speed, from, t.elapsed().as_secs_f64()),
        Err(_) => {
            let mut p = failed_point(speed, "planner error");
            p.solved = true;
            p.warm_start_from = from;
            p.seconds = t.elapsed().as_secs_f64();
            p
        }
    }
}

/// Active families of a solved plan, by total multiplier.
pub fn active_families(plan: &Plan) -> Vec<Family> {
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
    fams.into_iter().map(|f| f.0).collect()
}

fn summarize(plan: &Plan, speed: f64, from: Option<usize>, seconds: f64) -> SweepPoint {
    let ev = &plan.evaluation;
    let r = &plan.result;
    SweepPoint {
        speed,
        achieved_speed: ev.speed,
        ts: ev.ts,
        criterion: ev.criterion,
        status: plan.status,
        max_violation: r.max_violation,
        dense_max_violation: ev.dense.max_violation,
        step_length: ev.step_length,
        iterations: plan.iterations,
        evaluations: plan.evaluations,
        seconds,
        active: active_families(plan),
        warm_start_from: from,
        solved: true,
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
