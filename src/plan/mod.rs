//! The planner: the optimal gait for a half-step duration (and optionally a speed), by SQP on
//! the gait NLP (paper §4.4), from the built-in initial guess or a given start.
//!
//! * [`sweep`] — optimal gaits at imposed speeds (paper Fig. 6) and the top speed.
//! * [`reference`](mod@reference) — a planned gait as the simulator's [`Reference`](crate::sim::Reference).

pub mod reference;
pub mod sweep;

use crate::gait::evaluation::{evaluate, Evaluation, GaitModel};
use crate::gait::file::{GaitFile, SolverRecord};
use crate::gait::initial::initial_guess;
use crate::gait::nlp::GaitProblem;
use crate::gait::{GaitError, GaitSettings, NP};
use crate::kinematics::ik::IkError;
use crate::model::Robot;
use crate::optim::{solve, IterationLog, SqpResult, SqpSettings, SqpStatus};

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
    pub sqp: SqpSettings,
}

impl Default for PlanRequest {
    fn default() -> Self {
        PlanRequest {
            settings: GaitSettings::default(),
            speed: None,
            start: None,
            sqp: SqpSettings {
                max_iter: 300,
                time_limit: 120.0,
                ..SqpSettings::default()
            },
        }
    }
}

/// A planned gait.
#[derive(Debug, Clone)]
pub struct Plan {
    pub evaluation: Evaluation,
    pub result: SqpResult,
    pub record: GaitFile,
}

impl Plan {
    pub fn status(&self) -> SqpStatus {
        self.result.status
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

/// Plans the optimal gait (eq. 28) and records it.
pub fn optimize(
    robot: &Robot,
    req: &PlanRequest,
    progress: &mut dyn FnMut(&IterationLog),
) -> Result<Plan, PlanError> {
    req.settings.validate()?;
    if let Some(v) = req.speed {
        check_speed(v).map_err(PlanError::Speed)?;
    }
    let start = match req.start {
        Some(p) => p,
        None => initial_guess(robot, &req.settings).map_err(PlanError::InitialGuess)?,
    };
    let model = GaitModel::new(robot.clone(), req.settings.clone());
    evaluate(&model, &start).map_err(PlanError::Start)?;
    let mut problem = GaitProblem::new(model, req.speed, start);
    let result = solve(&mut problem, None, &req.sqp, progress);
    let p = problem.params(&result.x);
    let evaluation = evaluate(&problem.model, &p).map_err(PlanError::Final)?;
    let record = GaitFile::new(
        robot,
        &req.settings,
        &evaluation,
        Some(SolverRecord {
            status: result.status.to_string(),
            iterations: result.iterations,
            evaluations: result.evaluations + result.derivative_evaluations,
            seconds: result.seconds,
            speed_target: req.speed,
            log: result
                .log
                .iter()
                .filter_map(|l| serde_json::to_value(l).ok())
                .collect(),
        }),
    );
    Ok(Plan {
        evaluation,
        result,
        record,
    })
}
