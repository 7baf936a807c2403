//! One point of a study on its own, for a scheduler outside gaitlab (a Dask or Ray cluster, a
//! Slurm array) that distributes a study point by point: the result is the one
//! [`super::run`] gives that point, so the merged results are the files `gaitlab study` writes.
//!
//! A point's plan reuses or starts from the plans of the base and of the earlier points of its
//! block ([`super::plans`]); run alone, the point therefore plans the base and re-runs the
//! earlier points of its block first. Studies distributed point by point
//! should use blocks of one point (`block = 1`, the default of replay-only studies), for which
//! no point is run twice.

use super::file::Study;
use super::plans::BlockPlans;
use super::points::Point;
use super::run_point::{run_point, PlanOutcome, PointResult};
use super::schedule::base_start;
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
    let (base, given) = base_start(study)?;
    let mut plans = BlockPlans::new(base.as_ref());
    for p in points
        .iter()
        .filter(|p| p.block == target.block && p.index <= index)
    {
        let r = run_point(study, p, &mut plans, given.as_ref());
        if p.index == index {
            return Ok((base.map(|b| b.outcome), r));
        }
    }
    unreachable!("the target point is in its own block")
}
