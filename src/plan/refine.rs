//! Dense-check refinement: solve on the uniform grid, check the path constraints densely in
//! time, add a row where they are violated (the violated row's maximum over a bracket, or a
//! sole corner's velocity at an end of the half step), re-solve from the last solution, until
//! the dense check passes or the rounds run out.
//!
//! * The first solve on the bare uniform grid stops at [`FIRST_SOLVE_TOL`]: its point is only
//!   the start of the refinement, and a last solve at the full tolerance always follows it. (A
//!   request that brings refinement rows of its own is solved at the full tolerance at once.)
//! * Every re-solve keeps the first solve's objective scale and is held to the first solve's
//!   absolute KKT tolerance (the solver's tolerance is relative to max(1, ‖∇f(x₀)‖∞) at its own
//!   start; a warm start next to the optimum has a small gradient and would be held to a
//!   tighter absolute tolerance than the solve it continues).
//! * A re-solve that stops on a numerical failure at a feasible point: if the dense check passes
//!   and the KKT error is below [`NEAR_OPTIMAL_KKT`], the plan is [`PlanStatus::NearOptimal`];
//!   otherwise it is refined (if the dense check asks) and solved once more from that point.
//! * Refinement stops when the dense check passes, when the rounds run out, or when it asks
//!   for no row the layout does not already have.

use super::{Plan, PlanError, PlanRequest, PlanStatus, NEAR_OPTIMAL_KKT};
use crate::gait::constraints::Layout;
use crate::gait::dense::Refinement;
use crate::gait::evaluation::{evaluate, evaluate_at, GaitModel};
use crate::gait::nlp::GaitProblem;
use crate::gait::{GaitSettings, NP};
use crate::model::Robot;
use crate::optim::{solve_warm, IterationLog, Problem, SqpStatus};

/// KKT tolerance (stationarity, complementarity) of the first solve on the uniform grid when
/// refinement follows. Measured on the default plan: a tight first solve spends iterations
/// converging to a point the refinement rows then move (38 + 24 iterations against 35 + 12,
/// the same optimum to 8 digits).
pub const FIRST_SOLVE_TOL: f64 = 1e-4;

/// max(1, ‖∇f(x₀)‖∞) of `problem` at its initial point (the solver's KKT scale), or 1 if the
/// derivatives cannot be evaluated there.
fn kkt_scale(problem: &mut GaitProblem) -> f64 {
    let (n, m, q) = (problem.num_vars(), problem.num_ineq(), problem.num_eq());
    let mut x = vec![0.0; n];
    problem.initial_point(&mut x);
    let (mut c, mut h, mut g) = (vec![0.0; m], vec![0.0; q], vec![0.0; n]);
    let (mut jc, mut jh) = (vec![0.0; m * n], vec![0.0; q * n]);
    match problem.eval_with_derivatives(&x, &mut c, &mut h, &mut g, &mut jc, &mut jh) {
        Ok(_) => g.iter().fold(1.0f64, |a, v| a.max(v.abs())),
        Err(_) => 1.0,
    }
}

/// Plans from `start` with refinement (see the module docs).
pub(super) fn plan(
    robot: &Robot,
    req: &PlanRequest,
    mut settings: GaitSettings,
    mut p: [f64; NP],
    progress: &mut dyn FnMut(&IterationLog),
) -> Result<Plan, PlanError> {
    let (mut peaks, mut ends) = (req.refinement.peaks.clone(), req.refinement.ends.clone());
    let (mut scale, mut kkt0) = (None, 1.0);
    let (mut iterations, mut evaluations, mut seconds) = (0, 0, 0.0);
    let (mut refinement_iterations, mut failures) = (0, 0);
    // Each re-solve starts from the last solve's quasi-Newton matrix (same variables, same
    // scaling; the added rows are few), except the retry after a numerical failure.
    let mut warm: Option<Vec<f64>> = None;
    for round in 0.. {
        let layout = Layout::refined(&settings, &peaks, &ends);
        let mut model = GaitModel::with_layout(robot.clone(), settings.clone(), layout);
        model.ts_bounds = req.ts_bounds;
        model.relax = req.relax;
        if round == 0 {
            evaluate(&model, &p).map_err(PlanError::Start)?;
        }
        let mut problem = GaitProblem::with_objective(model, req.speed, p, req.objective);
        let loose = round == 0
            && req.refinement_rounds > 0
            && req.refinement.peaks.is_empty()
            && req.refinement.ends.is_empty();
        let mut sqp = req.sqp.clone();
        match scale {
            None => {
                scale = Some(problem.objective_scale());
                kkt0 = kkt_scale(&mut problem);
            }
            Some(s) => {
                problem.set_objective_scale(s);
                let k = kkt0 / kkt_scale(&mut problem);
                sqp.tol_stationarity *= k.max(1.0);
                sqp.tol_complementarity *= k.max(1.0);
            }
        }
        if loose {
            sqp.tol_stationarity = sqp.tol_stationarity.max(FIRST_SOLVE_TOL);
            sqp.tol_complementarity = sqp.tol_complementarity.max(FIRST_SOLVE_TOL);
        }
        let result = solve_warm(&mut problem, None, warm.as_deref(), &sqp, progress);
        let warmed = warm.is_some();
        iterations += result.iterations;
        evaluations += result.evaluations + result.derivative_evaluations;
        seconds += result.seconds;
        if round > 0 {
            refinement_iterations += result.iterations;
        }
        p = problem.params(&result.x);
        let ts = problem.duration(&result.x);
        let evaluation = evaluate_at(&problem.model, &p, ts).map_err(PlanError::Final)?;
        settings.ts = ts;
        let dense_ok = evaluation.dense.is_feasible() && !loose;
        let feasible = result.max_violation <= req.sqp.tol_feasibility;
        // The rows the dense check asks for that the layout does not have yet.
        let (mut new_peaks, mut new_ends) = (Vec::new(), Vec::new());
        for v in &evaluation.dense.violations {
            match v.refinement(ts) {
                Refinement::Peak(p) if !peaks.contains(&p) && !new_peaks.contains(&p) => {
                    new_peaks.push(p)
                }
                Refinement::End(e) if !ends.contains(&e) && !new_ends.contains(&e) => {
                    new_ends.push(e)
                }
                _ => {}
            }
        }
        // Out of rounds, or nothing left to add (the same problem would be solved again).
        let stuck = !loose && new_peaks.is_empty() && new_ends.is_empty();
        let last = round >= req.refinement_rounds || stuck;
        let status = match result.status {
            SqpStatus::Optimal if dense_ok => Some(PlanStatus::Optimal),
            SqpStatus::Optimal if last => Some(PlanStatus::InfeasibleBetweenGridPoints),
            SqpStatus::Optimal => None,
            // A warm-started re-solve that fails is retried once from a fresh quasi-Newton
            // matrix, feasible or not (the old matrix may not fit the new rows).
            SqpStatus::NumericalFailure if warmed && failures == 0 && !(dense_ok && feasible) => {
                failures += 1;
                warm = None;
                None
            }
            SqpStatus::NumericalFailure if round > 0 && feasible => {
                if dense_ok && result.kkt_error <= NEAR_OPTIMAL_KKT {
                    Some(PlanStatus::NearOptimal)
                } else if failures == 0 && round < req.refinement_rounds {
                    failures += 1;
                    warm = None;
                    None
                } else {
                    Some(PlanStatus::Solver(result.status))
                }
            }
            s => Some(PlanStatus::Solver(s)),
        };
        if let Some(status) = status {
            let draft = Draft {
                evaluation,
                result,
                status,
                settings,
                refinement_rounds: round,
                iterations,
                refinement_iterations,
                evaluations,
                seconds,
            };
            return Ok(draft.finish(robot, req));
        }
        if failures == 0 || result.status != SqpStatus::NumericalFailure {
            warm = Some(result.hessian.clone());
        }
        peaks.extend(new_peaks);
        ends.extend(new_ends);
    }
    unreachable!("the refinement loop returns")
}

/// A plan before its record.
struct Draft {
    evaluation: crate::gait::Evaluation,
    result: crate::optim::SqpResult,
    status: PlanStatus,
    settings: GaitSettings,
    refinement_rounds: usize,
    iterations: usize,
    refinement_iterations: usize,
    evaluations: usize,
    seconds: f64,
}

impl Draft {
    fn finish(self, robot: &Robot, req: &PlanRequest) -> Plan {
        let record = record(robot, req, &self);
        Plan {
            evaluation: self.evaluation,
            result: self.result,
            record,
            status: self.status,
            settings: self.settings,
            refinement_rounds: self.refinement_rounds,
            iterations: self.iterations,
            refinement_iterations: self.refinement_iterations,
            evaluations: self.evaluations,
            seconds: self.seconds,
        }
    }
}

/// The gait file's record of a finished plan.
fn record(robot: &Robot, req: &PlanRequest, d: &Draft) -> crate::gait::file::GaitFile {
    use crate::gait::file::{GaitFile, SolverRecord};
    GaitFile::new(
        robot,
        &d.settings,
        &d.evaluation,
        Some(SolverRecord {
            status: d.status.to_string(),
            iterations: d.iterations,
            evaluations: d.evaluations,
            seconds: d.seconds,
            speed_target: req.speed,
            ts_bounds: req.ts_bounds.map(|(a, b)| [a, b]),
            refinement_rounds: d.refinement_rounds,
            refinement_iterations: d.refinement_iterations,
            log: d
                .result
                .log
                .iter()
                .filter_map(|l| serde_json::to_value(l).ok())
                .collect(),
        }),
    )
}
