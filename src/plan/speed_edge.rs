//! The speed edge: the highest average speed the constraints allow (locally, from a given
//! gait), and what limits it, measured.
//!
//! The edge is the solution of the NLP with objective −v (same rows, same dense-check
//! refinement as the planner). Two measurements say which constraint family holds it there:
//!
//! * **Multipliers.** For rows g_i ≤ ε the edge moves by dv/dε = Σ λ_i (in m/s per unit of ε,
//!   the rows' scaled units) to first order, λ the multipliers of the max-speed solve; summed
//!   over a family that is the effect of relaxing the whole family by ε.
//! * **Relaxation.** The [`RESOLVED`] active families with the largest multiplier sums are
//!   relaxed by [`RELAXATION`] one at a time (rows g − ε ≤ 0, and the parameter bounds that
//!   duplicate a joint-position or joint-velocity row widened the same way) and the edge
//!   re-solved from the edge gait: the measured shift Δv. (Multipliers of linearly dependent
//!   rows are not unique — the four lift-off rows of one rigid sole are — so a large sum can
//!   be spurious; the re-solve is the measurement.)
//!
//! The binding family is the one whose relaxation moves the edge most.

use serde::Serialize;

use crate::gait::constraints::Family;
use crate::gait::nlp::Objective;
use crate::gait::NP;
use crate::model::Robot;
use crate::plan::{optimize, Plan, PlanRequest, PlanStatus, Refinements};

/// The relaxation ε of one family for the re-solve, in the rows' scaled units. On the
/// two-sided band rows ((v − c)/h)² − 1 it widens a limit by √(1+ε) − 1 ≈ 1 % (torque,
/// joint velocity, joint range); on the clearance rows it is 1 mm (lateral, leg) or 0.2 mm
/// (swing sole); on the stance friction and unilateral rows 2 % of the weight; on the impact
/// rows 2 % of the impulse that changes the robot's speed by 1 m/s; on the CoP rows about
/// 1 % of the sole's half size; on lift-off and touchdown 2 mm/s.
pub const RELAXATION: f64 = 0.02;
/// Relative relaxation of T_s's lower bound when the edge sits on it (T_s free).
pub const TS_RELAXATION: f64 = 0.01;
/// At most this many families (those with the largest multiplier sums) are re-solved
/// relaxed; the others are reported with their multiplier prediction only.
pub const RESOLVED: usize = 6;
/// Families whose multipliers at the edge sum to less than this (m/s per unit ε) are not
/// re-solved: their measured shift is below 1e-8 m/s.
const NEGLIGIBLE: f64 = 1e-8;
/// Rows above −ACTIVE (or with a positive multiplier) count as active.
const ACTIVE: f64 = 1e-6;
/// Speed unit of the max-speed objective (m/s; see `gait::nlp`).
const SPEED_UNIT: f64 = 0.1;

/// One family's effect on the edge.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyEffect {
    pub family: Family,
    /// Active rows of the family at the edge.
    pub active_rows: usize,
    /// Σλ over the family, as dv/dε (m/s per unit of ε): the predicted shift per unit relaxation.
    pub multiplier_dv_deps: f64,
    /// The edge with the family relaxed by [`RELAXATION`] (m/s), if that solve was optimal.
    pub relaxed_speed: Option<f64>,
    /// Measured shift of the edge, relaxed − edge (m/s).
    pub measured_shift: Option<f64>,
    /// The status of the relaxed solve (`None`: not re-solved: the multipliers sum to less than
    /// 1e-8 m/s per unit ε, or less than those of the [`RESOLVED`] families re-solved).
    pub relaxed_status: Option<PlanStatus>,
}

/// The effect of T_s's lower bound on the edge.
#[derive(Debug, Clone, Serialize)]
pub struct BoundEffect {
    /// The bound (s) and the relaxed one.
    pub bound: f64,
    pub relaxed_bound: f64,
    pub relaxed_speed: Option<f64>,
    pub measured_shift: Option<f64>,
    pub relaxed_status: PlanStatus,
}

/// What binds the edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Binding {
    /// A constraint family (its rows relaxed by [`RELAXATION`]).
    Family(Family),
    /// T_s's lower bound (relaxed by [`TS_RELAXATION`]).
    TsLowerBound,
}

impl Binding {
    pub fn describe(&self) -> String {
        match self {
            Binding::Family(f) => format!("{} ({})", f.key(), f.description()),
            Binding::TsLowerBound => "the lower bound of T_s".to_string(),
        }
    }

    /// The family, if a family binds.
    pub fn family(&self) -> Option<Family> {
        match self {
            Binding::Family(f) => Some(*f),
            Binding::TsLowerBound => None,
        }
    }
}

/// The edge and its measurement.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedEdge {
    /// Highest average speed (m/s), when the max-speed solve was optimal and dense-feasible.
    pub speed: Option<f64>,
    /// The max-speed solve's final speed when that gait is feasible (rows and dense check) but
    /// the solve did not certify it optimal: a speed that can be reached, not the edge.
    pub feasible_speed: Option<f64>,
    pub status: PlanStatus,
    pub step_length: f64,
    /// Half-step duration at the edge (s).
    pub ts: f64,
    /// ε of the relaxation re-solves.
    pub relaxation: f64,
    /// Per active family, largest measured shift first.
    pub effects: Vec<FamilyEffect>,
    /// With T_s free and the edge on T_s's lower bound: the edge with that bound lowered by
    /// [`TS_RELAXATION`] (a variable bound, so it has no row multiplier).
    pub ts_bound: Option<BoundEffect>,
    /// What moves the edge most when relaxed.
    pub binding: Option<Binding>,
    pub iterations: usize,
    /// Wall time of the edge and its relaxations (s).
    pub seconds: f64,
    /// Parameters at the edge.
    pub params: Vec<f64>,
}

fn max_speed_request(
    base: &PlanRequest,
    start: [f64; NP],
    ts: f64,
    refinement: Refinements,
) -> PlanRequest {
    let mut req = PlanRequest {
        speed: None,
        start: Some(start),
        objective: Objective::MaxSpeed,
        refinement,
        ..base.clone()
    };
    req.settings.ts = ts;
    req
}

/// Called at every SQP iteration of the edge's solves (from their threads): where a caller
/// can see that it should stop (a Python caller's Ctrl-C), since these solves report no
/// result until the edge is measured.
pub type Heartbeat<'a> = &'a (dyn Fn() + Sync);

/// The speed edge from the gait `start` (at half-step duration `ts`), and each active family's
/// effect on it: [`edge_plan`] then [`measure_edge`].
pub fn speed_edge(
    robot: &Robot,
    base: &PlanRequest,
    start: [f64; NP],
    ts: f64,
    beat: Heartbeat,
) -> SpeedEdge {
    let t0 = std::time::Instant::now();
    match edge_plan(robot, base, start, ts, beat) {
        Some(plan) => measure_edge(robot, base, &plan, t0, beat),
        None => SpeedEdge {
            speed: None,
            feasible_speed: None,
            status: PlanStatus::Solver(crate::optim::SqpStatus::NumericalFailure),
            step_length: f64::NAN,
            ts,
            relaxation: RELAXATION,
            effects: Vec::new(),
            ts_bound: None,
            binding: None,
            iterations: 0,
            seconds: t0.elapsed().as_secs_f64(),
            params: Vec::new(),
        },
    }
}

/// The max-speed solve from the gait `start` (on the uniform grid, then refined: the
/// refinement rows of a slower gait sit where that gait's maxima were, and starting from them
/// made the solve fail). `None` if the planner could not start.
pub fn edge_plan(
    robot: &Robot,
    base: &PlanRequest,
    start: [f64; NP],
    ts: f64,
    beat: Heartbeat,
) -> Option<Plan> {
    let req = max_speed_request(base, start, ts, Refinements::default());
    optimize(robot, &req, &mut |_| beat()).ok()
}

/// Each active family's effect on the edge of `plan` (a max-speed plan): its multipliers, and
/// the edge re-solved with the family relaxed by [`RELAXATION`] from the edge gait with its
/// refinement rows, on two threads. `t0` is when the edge measurement started.
pub fn measure_edge(
    robot: &Robot,
    base: &PlanRequest,
    plan: &Plan,
    t0: std::time::Instant,
    beat: Heartbeat,
) -> SpeedEdge {
    let edge = plan.status.is_feasible().then_some(plan.evaluation.speed);
    let mut effects = active_effects(plan);
    let mut iterations = plan.iterations;
    let mut ts_bound = None;
    if let Some(v0) = edge {
        let edge_start = plan.evaluation.params;
        let edge_ts = plan.evaluation.ts;
        let edge_rows = plan.refinements();
        let mut ranked: Vec<&FamilyEffect> = effects
            .iter()
            .filter(|e| e.multiplier_dv_deps > NEGLIGIBLE)
            .collect();
        ranked.sort_by(|a, b| b.multiplier_dv_deps.total_cmp(&a.multiplier_dv_deps));
        let mut jobs: Vec<Option<Family>> = ranked
            .iter()
            .take(RESOLVED)
            .map(|e| Some(e.family))
            .collect();
        let on_bound = base
            .ts_bounds
            .filter(|(lo, _)| edge_ts <= lo * (1.0 + 1e-9));
        if on_bound.is_some() {
            jobs.push(None);
        }
        let solved: Vec<(Option<Family>, Option<Plan>)> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..2)
                .map(|lane| {
                    let jobs = &jobs;
                    let edge_rows = &edge_rows;
                    s.spawn(move || {
                        jobs.iter()
                            .skip(lane)
                            .step_by(2)
                            .map(|&f| {
                                let mut r =
                                    max_speed_request(base, edge_start, edge_ts, edge_rows.clone());
                                match f {
                                    Some(f) => r.relax[f.ordinal()] += RELAXATION,
                                    None => {
                                        r.ts_bounds = r
                                            .ts_bounds
                                            .map(|(lo, hi)| (lo * (1.0 - TS_RELAXATION), hi))
                                    }
                                }
                                (f, optimize(robot, &r, &mut |_| beat()).ok())
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        });
        for (f, p) in solved {
            iterations += p.as_ref().map_or(0, |p| p.iterations);
            let Some(f) = f else {
                let (lo, _) = on_bound.expect("bound job");
                ts_bound = Some(BoundEffect {
                    bound: lo,
                    relaxed_bound: lo * (1.0 - TS_RELAXATION),
                    relaxed_speed: p
                        .as_ref()
                        .filter(|p| p.status.is_feasible())
                        .map(|p| p.evaluation.speed),
                    measured_shift: p
                        .as_ref()
                        .filter(|p| p.status.is_feasible())
                        .map(|p| p.evaluation.speed - v0),
                    relaxed_status: p.map_or(
                        PlanStatus::Solver(crate::optim::SqpStatus::NumericalFailure),
                        |p| p.status,
                    ),
                });
                continue;
            };
            let e = effects.iter_mut().find(|e| e.family == f).expect("family");
            if let Some(p) = p {
                e.relaxed_status = Some(p.status);
                if p.status.is_feasible() {
                    e.relaxed_speed = Some(p.evaluation.speed);
                    e.measured_shift = Some(p.evaluation.speed - v0);
                }
            }
        }
    }
    effects.sort_by(|a, b| {
        b.measured_shift
            .unwrap_or(f64::NEG_INFINITY)
            .total_cmp(&a.measured_shift.unwrap_or(f64::NEG_INFINITY))
            .then(b.multiplier_dv_deps.total_cmp(&a.multiplier_dv_deps))
            .then(a.family.cmp(&b.family))
    });
    let best_family = effects
        .first()
        .and_then(|e| e.measured_shift.map(|d| (d, Binding::Family(e.family))));
    let bound = ts_bound
        .as_ref()
        .and_then(|b| b.measured_shift.map(|d| (d, Binding::TsLowerBound)));
    let binding = match (best_family, bound) {
        (Some(a), Some(b)) => Some(if b.0 > a.0 { b.1 } else { a.1 }),
        (a, b) => a.or(b).map(|x| x.1),
    };
    SpeedEdge {
        speed: edge,
        feasible_speed: plan
            .evaluation
            .is_feasible()
            .then_some(plan.evaluation.speed),
        status: plan.status,
        step_length: plan.evaluation.step_length,
        ts: plan.evaluation.ts,
        relaxation: RELAXATION,
        effects,
        ts_bound,
        binding,
        iterations,
        seconds: t0.elapsed().as_secs_f64(),
        params: plan.evaluation.params.to_vec(),
    }
}

/// The families with an active row at the max-speed solution, with their multiplier sums.
fn active_effects(plan: &Plan) -> Vec<FamilyEffect> {
    let ev = &plan.evaluation;
    let lam = &plan.result.lambda_ineq;
    let mut out: Vec<FamilyEffect> = Vec::new();
    for (i, (row, &v)) in ev.layout.rows.iter().zip(&ev.g).enumerate() {
        let l = lam.get(i).copied().unwrap_or(0.0).max(0.0);
        if !(l > 0.0 || v >= -ACTIVE) {
            continue;
        }
        let e = match out.iter_mut().position(|e| e.family == row.family) {
            Some(k) => &mut out[k],
            None => {
                out.push(FamilyEffect {
                    family: row.family,
                    active_rows: 0,
                    multiplier_dv_deps: 0.0,
                    relaxed_speed: None,
                    measured_shift: None,
                    relaxed_status: None,
                });
                out.last_mut().expect("pushed")
            }
        };
        e.active_rows += 1;
        // f = −v / SPEED_UNIT; relaxing g_i ≤ ε lowers f* by λ_i ε.
        e.multiplier_dv_deps += l * SPEED_UNIT;
    }
    out.sort_by_key(|e| e.family);
    out
}

/// The edge as a text table: each active family's multiplier prediction and measured shift.
pub fn edge_report(e: &SpeedEdge) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    match e.speed {
        Some(v) => {
            let _ = writeln!(
                s,
                "speed edge {v:.5} m/s (d = {:.4} m, T_s = {:.4} s; {} iterations, {:.1} s)",
                e.step_length, e.ts, e.iterations, e.seconds
            );
        }
        None => {
            let _ = writeln!(
                s,
                "speed edge not found: the max-speed solve ended {}{}",
                e.status,
                e.feasible_speed
                    .map(|v| format!(" at a feasible gait of {v:.5} m/s (not certified optimal)"))
                    .unwrap_or_default()
            );
            return s;
        }
    }
    let _ = writeln!(
        s,
        "{:<20} {:>6} {:>14} {:>14} {:>12}",
        "active family", "rows", "Σλ·ε (m/s)", "relaxed edge", "shift (m/s)"
    );
    for f in &e.effects {
        let _ = writeln!(
            s,
            "{:<20} {:>6} {:>14.2e} {:>14} {:>12}",
            f.family.key(),
            f.active_rows,
            f.multiplier_dv_deps * e.relaxation,
            f.relaxed_speed
                .map(|v| format!("{v:.5}"))
                .unwrap_or_else(|| "—".into()),
            f.measured_shift
                .map(|v| format!("{v:+.2e}"))
                .unwrap_or_else(|| match f.relaxed_status {
                    None => "not solved".into(),
                    Some(st) => st.to_string(),
                })
        );
    }
    if let Some(b) = &e.ts_bound {
        let _ = writeln!(
            s,
            "{:<20} {:>6} {:>14} {:>14} {:>12}",
            format!("T_s ≥ {} s", b.bound),
            "bound",
            "—",
            b.relaxed_speed
                .map(|v| format!("{v:.5}"))
                .unwrap_or_else(|| "—".into()),
            b.measured_shift
                .map(|v| format!("{v:+.2e}"))
                .unwrap_or_else(|| b.relaxed_status.to_string())
        );
    }
    let _ = writeln!(
        s,
        "each family relaxed by ε = {} (≈ 1 % on its limit{}) and the edge re-solved; binding: {}",
        e.relaxation,
        if e.ts_bound.is_some() {
            ", the T_s bound by 1 %"
        } else {
            ""
        },
        e.binding
            .map(|b| b.describe())
            .unwrap_or_else(|| "none measured".into())
    );
    s
}
