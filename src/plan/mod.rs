//! The planner: the optimal gait for a half-step duration (and optionally a speed), by SQP on
//! the gait NLP (paper §4.4), from the built-in initial guess or a given start.
//!
//! * [`sweep`] — optimal gaits at imposed speeds (paper Fig. 6) and the top speed.
//! * [`reference`](mod@reference) — a planned gait as the simulator's [`Reference`](crate::sim::Reference).

pub mod reference;
mod refine;
pub mod speed_edge;
pub mod sweep;

use crate::gait::constraints::{EndRow, Family, PeakRow};
use crate::gait::evaluation::Evaluation;
use crate::gait::file::GaitFile;
use crate::gait::initial::initial_guess;
use crate::gait::nlp::Objective;
use crate::gait::{GaitError, GaitSettings, NP};
use crate::kinematics::ik::IkError;
use crate::model::Robot;
use crate::optim::{IterationLog, SqpResult, SqpSettings, SqpStatus};

/// Default cap on the dense-check refinement rounds.
pub const REFINEMENT_ROUNDS: usize = 8;

/// Largest average speed that can be imposed (m/s): a walking biped's speed is a few m/s.
pub const MAX_SPEED: f64 = 10.0;

/// An imposed average speed must be a number in (0, [`MAX_SPEED`]] m/s.
pub fn check_speed(v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v <= MAX_SPEED {
        Ok(())
    } else {
        Err(format!(
            "the average speed must be in (0, {MAX_SPEED}] m/s, got {v}"
        ))
    }
}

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
    /// Refinement rows to start with (e.g. those of the gait `start` came from), added to the
    /// uniform grid from the first solve on.
    pub refinement: Refinements,
    pub sqp: SqpSettings,
}

/// Refinement rows beyond the uniform grid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Refinements {
    pub peaks: Vec<PeakRow>,
    pub ends: Vec<EndRow>,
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
            refinement: Refinements::default(),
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

impl PlanRequest {
    /// The default request with the gait settings' defaults for `robot`
    /// ([`GaitSettings::for_robot`]).
    pub fn for_robot(robot: &Robot) -> Self {
        PlanRequest {
            settings: GaitSettings::for_robot(robot),
            ..PlanRequest::default()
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
    /// The solver stopped on a numerical failure (its line search or QP direction failing at
    /// the noise floor) at a point feasible on the rows and on the dense check, with a KKT
    /// error below [`NEAR_OPTIMAL_KKT`] but above its tolerance.
    NearOptimal,
    /// The solver did not reach an optimum.
    Solver(SqpStatus),
}

/// Largest KKT error of a [`PlanStatus::NearOptimal`] plan (10 × the solver's tolerance).
pub const NEAR_OPTIMAL_KKT: f64 = 1e-5;

impl PlanStatus {
    /// Process exit code: 0 optimal, the solver's 3–6, 7 infeasible between the grid points.
    pub fn exit_code(&self) -> i32 {
        match self {
            PlanStatus::Optimal | PlanStatus::NearOptimal => 0,
            PlanStatus::InfeasibleBetweenGridPoints => 7,
            PlanStatus::Solver(s) => s.exit_code(),
        }
    }

    pub fn is_optimal(&self) -> bool {
        *self == PlanStatus::Optimal
    }

    /// A gait that may be written as feasible: optimal or near-optimal, feasible on the rows
    /// and on the dense check.
    pub fn is_feasible(&self) -> bool {
        matches!(self, PlanStatus::Optimal | PlanStatus::NearOptimal)
    }
}

impl std::fmt::Display for PlanStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanStatus::Optimal => f.write_str("optimal"),
            PlanStatus::InfeasibleBetweenGridPoints => {
                f.write_str("infeasible between the grid points")
            }
            PlanStatus::NearOptimal => f.write_str("near-optimal"),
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

    /// The refinement rows of the final layout (to warm-start a related solve with).
    pub fn refinements(&self) -> Refinements {
        Refinements {
            peaks: self.evaluation.layout.peaks.clone(),
            ends: self.evaluation.layout.ends.clone(),
        }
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
    #[error("speed: {0}")]
    Speed(String),
}

/// The built-in initial guess of `req` (its T_s, its constraint settings) as a gait, unplanned:
/// a double-support posture and the splines through it, evaluated once. What a test that needs
/// only a posture near the gait's (the drop test) uses when the planner finds no feasible gait.
pub fn initial_gait(robot: &Robot, req: &PlanRequest) -> Result<reference::PlannedGait, PlanError> {
    let settings = duration_settings(req)?;
    let start = initial_guess(robot, &settings).map_err(PlanError::InitialGuess)?;
    let model = crate::gait::evaluation::GaitModel::new(robot.clone(), settings);
    let evaluation = crate::gait::evaluate(&model, &start).map_err(PlanError::Start)?;
    Ok(reference::PlannedGait::from_evaluation(robot, &evaluation))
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

/// Plans the optimal gait (eq. 28) and records it: the solve on the uniform grid, then
/// dense-check refinement (`refine`).
pub fn optimize(
    robot: &Robot,
    req: &PlanRequest,
    progress: &mut dyn FnMut(&IterationLog),
) -> Result<Plan, PlanError> {
    let settings = duration_settings(req)?;
    if let Some(v) = req.speed {
        check_speed(v).map_err(PlanError::Speed)?;
    }
    let start = match req.start {
        Some(p) => p,
        None => initial_guess(robot, &settings).map_err(PlanError::InitialGuess)?,
    };
    refine::plan(robot, req, settings, start, progress)
}
