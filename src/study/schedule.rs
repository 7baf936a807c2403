//! Running a study's points on the machine's cores, reproducibly.
//!
//! The base plan (the study's base, from the built-in initial guess) is solved first, by every
//! run and every shard alike. The points then run block by block: the blocks go to the worker
//! threads in order, and within a block the points run in order, each reusing or starting from
//! the plans of the base and of the earlier points *of its block* ([`super::plans`]). Nothing a
//! point sees depends on the other blocks, so the results are the same with any number of
//! threads and in any shard (only the `seconds` fields differ).

use super::file::Study;
use super::plans::{BlockPlans, Made};
use super::points::{Point, Shard};
use super::run_point::{plan_point, run_point, PlanOutcome, PointResult, WarmStart};
use super::StudyError;
use crate::plan::reference::PlannedGait;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What [`run`] reports while it works (from the worker threads).
#[derive(Debug, Clone, Copy)]
pub enum StudyProgress<'a> {
    /// The base gait is being planned.
    Base,
    /// A point finished.
    Point {
        done: usize,
        failed: usize,
        total: usize,
        /// Seconds since the points started, and the estimate of the time left.
        elapsed: f64,
        remaining: f64,
        result: &'a PointResult,
    },
}

/// A run's results: the base plan and this run's points (all of them, or a shard's), in order.
#[derive(Debug, Clone)]
pub struct StudyRun {
    pub base: Option<PlanOutcome>,
    pub results: Vec<PointResult>,
    /// Wall time of the whole run (s).
    pub seconds: f64,
}

/// Runs the points of `points` that `shard` owns (all without a shard) on `threads` threads.
pub fn run(
    study: &Study,
    points: &[Point],
    shard: Option<Shard>,
    threads: usize,
    progress: &(dyn Fn(StudyProgress) + Sync),
) -> Result<StudyRun, StudyError> {
    let t0 = Instant::now();
    progress(StudyProgress::Base);
    let (base, given) = base_start(study)?;
    let mine: Vec<&Point> = points
        .iter()
        .filter(|p| shard.is_none_or(|s| s.owns(p.block)))
        .collect();
    let mut blocks: Vec<Vec<&Point>> = Vec::new();
    for p in &mine {
        match blocks.last_mut() {
            Some(b) if b[0].block == p.block => b.push(p),
            _ => blocks.push(vec![p]),
        }
    }
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<PointResult>> = Mutex::new(Vec::with_capacity(mine.len()));
    let counts = Mutex::new((0usize, 0usize));
    let total = mine.len();
    let t_points = Instant::now();
    let worker = || loop {
        let b = next.fetch_add(1, Ordering::Relaxed);
        let Some(block) = blocks.get(b) else { break };
        let mut plans = BlockPlans::new(base.as_ref());
        for p in block {
            let r = run_point(study, p, &mut plans, given.as_ref());
            let (done, failed) = {
                let mut c = counts.lock().unwrap_or_else(|e| e.into_inner());
                c.0 += 1;
                c.1 += usize::from(r.failed());
                *c
            };
            let elapsed = t_points.elapsed().as_secs_f64();
            progress(StudyProgress::Point {
                done,
                failed,
                total,
                elapsed,
                remaining: elapsed / done as f64 * (total - done) as f64,
                result: &r,
            });
            results.lock().unwrap_or_else(|e| e.into_inner()).push(r);
        }
    };
    let threads = threads.clamp(1, blocks.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(worker);
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results.sort_by_key(|r| r.index);
    Ok(StudyRun {
        base: base.map(|b| b.outcome),
        results,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The base plan (the points' first candidate to reuse or start from) and the gait every point
/// of a `validate` study replays (its own, or the base plan's).
pub fn base_start(study: &Study) -> Result<(Option<Made>, Option<PlannedGait>), StudyError> {
    let base = base_plan(study)?;
    let given = if study.action.plans() {
        None
    } else {
        study
            .gait
            .clone()
            .or_else(|| base.as_ref().and_then(|b| b.gait.clone()))
    };
    Ok((base, given))
}

/// The base plan, for a study that plans or replays the base gait.
fn base_plan(study: &Study) -> Result<Option<Made>, StudyError> {
    let needs = study.action.plans() || study.gait.is_none();
    if !needs {
        return Ok(None);
    }
    let file = study.path.display().to_string();
    let c = &study.base;
    let built = super::run_point::Built {
        robot: study.base_robot.clone(),
        settings: c.settings.clone(),
        speed: c.speed,
        sim: c.sim.clone(),
        mismatch: None,
        push: None,
        absolute: Default::default(),
    };
    let (outcome, plan) = plan_point(study, &built, None).map_err(|source| StudyError::Plan {
        file: file.clone(),
        source: Box::new(source),
    })?;
    if !study.action.plans() && !outcome.feasible {
        return Err(StudyError::Invalid {
            file,
            field: "gait".into(),
            problem: format!(
                "the base plan is not feasible ({}, max violation {:?}): there is no gait to replay",
                outcome.status, outcome.max_violation
            ),
        });
    }
    let gait = outcome
        .feasible
        .then(|| PlannedGait::from_plan(&study.base_robot, &plan));
    let values: Vec<_> = study.variables.iter().map(|v| v.base.clone()).collect();
    Ok(Some(Made::new(
        WarmStart::Base,
        &values,
        &built,
        outcome,
        gait,
    )))
}
