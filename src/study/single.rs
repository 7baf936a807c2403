//! One point of a study on its own, for a scheduler outside gaitlab (a Dask or Ray cluster, a
//! Slurm array) that distributes a study point by point: the result is the one
//! [`super::run`] gives that point, so the merged results are the files `gaitlab study` writes.
//!
//! A point's plan is warm-started from the nearest feasible plan among the base plan and the
//! earlier points of its block ([`super::schedule`]); run alone, the point therefore plans the
//! base and re-runs the earlier points of its block first. Studies distributed point by point
//! should use blocks of one point (`block = 1`, the default of replay-only studies), for which
//! no point is run twice.

use super::file::Study;
use super::points::Point;
use super::run_point::{run_point, PlanOutcome, PointResult};
use super::schedule::{base_start, warm_start};
use super::StudyError;

/// Runs point `index` of `points` (the study's point set) as [`super::run`] would: returns
/// the base plan's outcome (`None` for a study that does not plan one) and the point's result.
pub fn run_single(
    study: &Study,
    points: &[Point],
    index: usize,
) -> Result<(Option<PlanOutcome>, PointResult), StudyError> {
    let Some(target) = points.get(index) else {
        return Err(StudyError::Invalid {
            file: study.path.display().to_string(),
            field: "index".into(),
            problem: format!("no point {index}: the study has {} points", points.len()),
        });
    };
    let (base, warm_base, given) = base_start(study)?;
    let mut solved = Vec::new();
    for p in points
        .iter()
        .filter(|p| p.block == target.block && p.index <= index)
    {
        let start = warm_start(study, p, warm_base, &solved);
        let (r, params) = run_point(study, p, start, given.as_ref());
        if p.index == index {
            return Ok((base, r));
        }
        if let Some(x) = params {
            solved.push((p.index, p.values.as_slice(), x));
        }
    }
    unreachable!("the target point is in its own block")
}
