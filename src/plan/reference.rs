//! The planned half step as the replay's [`Reference`]: the spline's q, q̇, q̈ with the
//! Newton–Euler torques and stance reaction along it, and the planned impact.

use crate::dynamics::inverse_dynamics;
use crate::gait::file::{read_gait, GaitFile, GaitFileError};
use crate::gait::half_step::HalfStep;
use crate::gait::{Evaluation, GaitError, SettingsError, NP};
use crate::model::Robot;
use crate::sim::reference::{PlannedImpact, RefSample, Reference};

/// A planned half step, ready to replay.
#[derive(Debug, Clone)]
pub struct PlannedGait {
    pub robot: Robot,
    /// The 43 parameters the half step was built from.
    pub params: [f64; NP],
    pub half_step: HalfStep<f64>,
    /// J = (1/d)∫ΓᵀΓ dt (eq. 27) as the planner evaluated it: `gait.json`'s `criterion`, the
    /// one value every report quotes for this gait.
    pub criterion: f64,
}

impl Reference for PlannedGait {
    fn ts(&self) -> f64 {
        self.half_step.spline.duration()
    }

    fn sample(&self, t: f64) -> RefSample {
        let s = self.half_step.spline.eval(t.clamp(0.0, self.ts()));
        let id = inverse_dynamics(&self.robot, &s.q, &s.dq, &s.ddq);
        RefSample {
            q: s.q,
            dq: s.dq,
            ddq: s.ddq,
            tau: id.tau,
            reaction: id.reaction,
        }
    }

    fn impact(&self) -> PlannedImpact {
        PlannedImpact {
            dq_minus: self.half_step.dq_minus,
            dq_plus: self.half_step.impact.dq_plus,
            impulse: self.half_step.impact.impulse,
        }
    }
}

/// Why a gait directory cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    File(#[from] GaitFileError),
    #[error("{file}: the stored parameters do not define a half step: {source}")]
    Gait {
        file: String,
        #[source]
        source: GaitError,
    },
    #[error("{file}: settings: {source}")]
    Settings {
        file: String,
        #[source]
        source: SettingsError,
    },
}

impl PlannedGait {
    /// Rebuilds the planned half step stored in a gait directory (or gait.json).
    pub fn load(path: &std::path::Path) -> Result<(PlannedGait, GaitFile), LoadError> {
        let (record, p, robot) = read_gait(path)?;
        let file = path.display().to_string();
        record
            .settings
            .validate()
            .map_err(|source| LoadError::Settings {
                file: file.clone(),
                source,
            })?;
        let half_step = HalfStep::build(&robot, &record.settings, &p)
            .map_err(|source| LoadError::Gait { file, source })?;
        Ok((
            PlannedGait {
                robot,
                params: p,
                half_step,
                criterion: record.criterion,
            },
            record,
        ))
    }

    /// The gait a plan produced.
    pub fn from_plan(robot: &Robot, plan: &super::Plan) -> PlannedGait {
        Self::from_evaluation(robot, &plan.evaluation)
    }

    /// The gait of an evaluated parameter vector.
    pub fn from_evaluation(robot: &Robot, evaluation: &Evaluation) -> PlannedGait {
        PlannedGait {
            robot: robot.clone(),
            params: evaluation.params,
            half_step: evaluation.half_step.clone(),
            criterion: evaluation.criterion,
        }
    }
}
