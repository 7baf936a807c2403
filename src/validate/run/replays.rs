//! A scenario's independent replays as one point set: its own run, the floor's refined and
//! contact-variant runs, the convergence study's time steps (with their fixed-step column) and
//! the push-recovery's unpushed run depend on nothing but the scenario's setup, so they run
//! together on the worker threads ([`super::substudies`]' `in_parallel`), one replay per
//! distinct settings, the costliest first after the scenario's own run. Each study then reads
//! its replays by their settings. The results depend only on each replay's input: bit-identical
//! whatever the number of threads or the order the replays ran in.

use super::substudies::in_parallel;
use super::{metric_map, ScenarioProgress, Setup, ValidateError, Validation};
use crate::sim::settings::SimSettings;
use std::collections::BTreeMap;

/// One replay a scenario asks for: its settings, whether the scenario's push is applied, what
/// the progress calls it, and whether the whole replay (not only its metrics) is kept.
#[derive(Debug, Clone)]
pub(super) struct ReplayJob {
    pub settings: SimSettings,
    pub pushed: bool,
    pub what: String,
    pub keep: bool,
}

impl ReplayJob {
    /// The scenario's gait replayed at `settings`, pushed if the scenario pushes.
    pub fn new(settings: SimSettings, what: impl Into<String>) -> Self {
        ReplayJob {
            settings,
            pushed: true,
            what: what.into(),
            keep: false,
        }
    }

    /// The same job, its whole replay kept.
    pub fn kept(mut self) -> Self {
        self.keep = true;
        self
    }

    /// The same job without the scenario's push.
    pub fn unpushed(mut self) -> Self {
        self.pushed = false;
        self
    }

    fn same_replay(&self, other: &ReplayJob) -> bool {
        self.pushed == other.pushed && self.settings == other.settings
    }
}

/// What one replay gave.
#[derive(Debug)]
pub(super) struct Replayed {
    pub metrics: BTreeMap<String, Option<f64>>,
    pub half_steps_completed: usize,
    /// The whole replay, for a job that asked to keep it.
    pub full: Option<Validation>,
}

/// The replays run so far, found by their settings.
#[derive(Debug, Default)]
pub(super) struct Replays {
    done: Vec<(ReplayJob, Replayed)>,
}

impl Replays {
    /// Runs every job whose replay has not run yet (one replay per distinct settings and push,
    /// with the first such job's label and `keep`: list the jobs to keep first), on the worker
    /// threads: the first job first, then the finest time steps first (the longest replays
    /// start early, the short ones fill in). The first error in that order, if any.
    pub fn run(
        &mut self,
        setup: &Setup,
        jobs: Vec<ReplayJob>,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<(), ValidateError> {
        let mut todo: Vec<ReplayJob> = Vec::with_capacity(jobs.len());
        for job in jobs {
            let mut run = self.done.iter().map(|(j, _)| j).chain(&todo);
            if !run.any(|j| j.same_replay(&job)) {
                todo.push(job);
            }
        }
        if let Some((_, rest)) = todo.split_first_mut() {
            rest.sort_by(|a, b| {
                let key = |j: &ReplayJob| (j.settings.dt, j.settings.fine_dt());
                key(a)
                    .partial_cmp(&key(b))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
        }
        let results = in_parallel(&todo, progress, |job, progress| {
            let r = setup.run(&job.settings, job.pushed, &job.what, progress)?;
            Ok(Replayed {
                metrics: metric_map(&r),
                half_steps_completed: r.replay.half_steps_completed,
                full: job.keep.then_some(r),
            })
        })?;
        self.done.extend(todo.into_iter().zip(results));
        Ok(())
    }

    fn find(&self, job: &ReplayJob) -> Option<&Replayed> {
        self.done
            .iter()
            .find(|(j, _)| j.same_replay(job))
            .map(|(_, r)| r)
    }

    /// The replay of `job` (run by [`Replays::run`]).
    pub fn get(&self, job: &ReplayJob) -> &Replayed {
        self.find(job)
            .expect("every replay a study reads was run first")
    }

    /// The whole replay of `job`, taken out (it was run first and kept).
    pub fn take(&mut self, job: &ReplayJob) -> Validation {
        self.done
            .iter_mut()
            .find(|(j, _)| j.same_replay(job))
            .and_then(|(_, r)| r.full.take())
            .expect("a kept replay is taken once")
    }
}
