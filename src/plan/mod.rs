//! The planner: the optimal gait for a half-step duration (and optionally a speed), by SQP on
//! the gait NLP (paper §4.4), from the built-in initial guess or a given start.
//!
//! * [`sweep`] — optimal gaits at imposed speeds (paper Fig. 6) and the top speed.
//! * [`reference`] — a planned gait as the simulator's [`Reference`](crate::sim::Reference).

pub mod reference;
pub mod speed_edge;
pub mod sweep;

use crate::gait::constraints::{EndRow, Family, Layout, PeakRow};
use crate::gait::dense::Refinement;
use crate::gait::evaluation::{evaluate, evaluate_at, Evaluation, GaitModel};
use crate::gait::file::{GaitFile, SolverRecord};
use crate::gait::initial::initial_guess;
use crate::gait::nlp::{GaitProblem, Objective};
use crate::gait::{GaitError, GaitSettings, NP};
use crate::kinematics::ik::IkError;
use crate::model::Robot;
use crate::optim::{solve, IterationLog, SqpResult, SqpSettings, SqpStatus};

/// Default cap on the dense-check refinement rounds.
pub const REFINEMENT_ROUNDS: usize = 8;

/// What to plan.
#[derive(Debug, Clone)]
pub struct PlanRequest {
    pub settings: GaitSettings,
    /// Impose this average speed (m/s).
    pub speed: Option<f64>,
    /// Start from these parameters instead of the built-in initial guess.
    pub start: Option<[f64; NP]>,
    /// Optimise T_s too, within these bounds (s), starting from `settings.ts`.
    pub ts_bounds: Option<(f64, f64)>,
    /// Minimise J (the planner) or −v (the speed edge).
    pub objective: Objective,
    /// Per-family relaxation ε of the rows (g − ε ≤ 0), indexed by [`Family::ordinal`].
    pub relax: [f64; Family::COUNT],
    /// Largest number of dense-check refinement rounds.
    pub refinement_rounds: usize,
    pub sqp: SqpSettings,
}

impl Default for PlanRequest {
    fn default() -> Self {
        PlanRequest {
            settings: GaitSettings::default(),
            speed: None,
            start: None,
            ts_bounds: None,
            objective: Objective::Criterion,
            relax: [0.0; Family::COUNT],
            refinement_rounds: REFINEMENT_ROUNDS,
            sqp: SqpSettings {
                max_iter: 300,
                time_limit: 120.0,
                // Rows within 0.1 of their limit enter the QP (the solver's default is 0.5): the
                // QP is two thirds of the planner's work and its cost grows with its rows; the
                // smaller set costs a few iterations (rows that become violated join the QP and
                // it is re-solved) but 20 % less time.
                screen_margin: 0.1,
                ..SqpSettings::default()
            },
        }
    }
}

/// How planning ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Optimal on the rows and feasible on the dense check.
    Optimal,
    /// Optimal on the rows, but the dense check still finds a path constraint violated
    /// between them after the last refinement round.
    InfeasibleBetweenGridPoints,
    /// The solver did not reach an optimum.
    Solver(SqpStatus),
}

impl PlanStatus {
    /// Process exit code: 0 optimal, the solver's 3–6, 7 infeasible between the grid points.
    pub fn exit_code(&self) -> i32 {
        match self {
            PlanStatus::Optimal => 0,
            PlanStatus::InfeasibleBetweenGridPoints => 7,
            PlanStatus::Solver(s) => s.exit_code(),
        }
    }

    pub fn is_optimal(&self) -> bool {
        *self == PlanStatus::Optimal
    }
}

impl std::fmt::Display for PlanStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanStatus::Optimal => f.write_str("optimal"),
            PlanStatus::InfeasibleBetweenGridPoints => {
                f.write_str("infeasible between the grid points")
            }
            PlanStatus::Solver(s) => s.fmt(f),
        }
    }
}

/// A planned gait.
#[derive(Debug, Clone)]
pub struct Plan {
    pub evaluation: Evaluation,
    /// The last solve (of the last refinement round); its iteration counts are of that solve.
    pub result: SqpResult,
    pub record: GaitFile,
    pub status: PlanStatus,
    /// The gait's settings (T_s = the optimal one when it was free).
    pub settings: GaitSettings,
    /// Refinement rounds run, and the SQP iterations, evaluations and seconds of all solves.
    pub refinement_rounds: usize,
    pub iterations: usize,
    pub refinement_iterations: usize,
    pub evaluations: usize,
    pub seconds: f64,
}

impl Plan {
    pub fn status(&self) -> PlanStatus {
        self.status
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("the built-in initial guess does not fit this robot: {0}")]
    InitialGuess(IkError),
    #[error("the starting parameters do not define a half step: {0}")]
    Start(GaitError),
    #[error("the solver's final point does not define a half step: {0}")]
    Final(GaitError),
    #[error("{0}")]
    Settings(#[from] crate::gait::SettingsError),
}

/// Checks the T_s bounds of a request and puts the starting T_s inside them.
fn duration_settings(req: &PlanRequest) -> Result<GaitSettings, PlanError> {
    let mut settings = req.settings.clone();
    if let Some((a, b)) = req.ts_bounds {
        if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
            return Err(crate::gait::SettingsError {
                field: "ts_bounds",
                problem: format!("need 0 < lower < upper, got {a}:{b}"),
            }
            .into());
        }
        settings.ts = settings.ts.clamp(a, b);
    }
    settings.validate()?;
    Ok(settings)
}

/// Plans the optimal gait (eq. 28) and records it. The solve on the uniform grid is followed by
/// dense-check refinement: while the dense check finds a path constraint violated between the
/// rows' times, a row is added at each violated maximum and the problem re-solved from the
/// last solution, up to `req.refinement_rounds` times.
pub fn optimize(
    robot: &Robot,
    req: &PlanRequest,
    progress: &mut dyn FnMut(&IterationLog),
) -> Result<Plan, PlanError> {
    let mut settings = duration_settings(req)?;
    let mut p = match req.start {
        Some(p) => p,
        None => initial_guess(robot, &settings).map_err(PlanError::InitialGuess)?,
    };
    let mut peaks: Vec<PeakRow> = Vec::new();
    let mut ends: Vec<EndRow> = Vec::new();
    let mut scale = None;
    let (mut iterations, mut evaluations, mut seconds) = (0, 0, 0.0);
    let mut refinement_iterations = 0;
    let mut rounds = 0;
    let mut failures = 0;
    loop {
        let mut model =
            GaitModel::with_layout(robot.clone(), settings.clone(), Layout::refined(&settings, &peaks, &ends));
        model.ts_bounds = req.ts_bounds;
        model.relax = req.relax;
        if rounds == 0 {
            evaluate(&model, &p).map_err(PlanError::Start)?;
        }
        let mut problem = GaitProblem::with_objective(model, req.speed, p, req.objective);
        match scale {
            Some(s) => problem.set_objective_scale(s),
            None => scale = Some(problem.objective_scale()),
        }
        let result = solve(&mut problem, None, &req.sqp, progress);
        iterations += result.iterations;
        evaluations += result.evaluations + result.derivative_evaluations;
        seconds += result.seconds;
        if rounds > 0 {
            refinement_iterations += result.iterations;
        }
        p = problem.params(&result.x);
        let ts = problem.duration(&result.x);
        let evaluation = evaluate_at(&problem.model, &p, ts).map_err(PlanError::Final)?;
        settings.ts = ts;
        if std::env::var("GAITLAB_DEBUG").is_ok() {
            eprintln!(
                "round {rounds}: {} {} iters {} kkt {:.2e} viol {:.2e} J {:.7} dense {:.3e} ({} violations) peaks {} ends {}",
                result.status, result.message, result.iterations, result.kkt_error, result.max_violation,
                evaluation.criterion, evaluation.dense.max_violation, evaluation.dense.violations.len(), peaks.len(), ends.len()
            );
        }
        let optimal = result.status == SqpStatus::Optimal;
        let dense_ok = evaluation.dense.is_feasible();
        // A warm re-solve that stops on a numerical failure at a feasible point (the line
        // search or the QP direction failing next to the optimum) is treated as a finished
        // round (once): refined where the dense check asks, and solved again from that point.
        let recoverable = rounds > 0
            && failures < 1
            && result.status == SqpStatus::NumericalFailure
            && result.max_violation <= req.sqp.tol_feasibility;
        if recoverable {
            failures += 1;
        }
        if !(optimal || recoverable) || (optimal && dense_ok) || rounds >= req.refinement_rounds {
            let status = match (optimal, dense_ok) {
                (false, _) => PlanStatus::Solver(result.status),
                (true, false) => PlanStatus::InfeasibleBetweenGridPoints,
                (true, true) => PlanStatus::Optimal,
            };
            let record = GaitFile::new(
                robot,
                &settings,
                &evaluation,
                Some(SolverRecord {
                    status: status.to_string(),
                    iterations,
                    evaluations,
                    seconds,
                    speed_target: req.speed,
                    ts_bounds: req.ts_bounds.map(|(a, b)| [a, b]),
                    refinement_rounds: rounds,
                    refinement_iterations,
                    log: result
                        .log
                        .iter()
                        .filter_map(|l| serde_json::to_value(l).ok())
                        .collect(),
                }),
            );
            return Ok(Plan {
                evaluation,
                result,
                record,
                status,
                settings,
                refinement_rounds: rounds,
                iterations,
                refinement_iterations,
                evaluations,
                seconds,
            });
        }
        for v in &evaluation.dense.violations {
            match v.refinement() {
                Refinement::Peak(p) => peaks.push(p),
                Refinement::End(e) => ends.push(e),
            }
        }
        rounds += 1;
    }
}
