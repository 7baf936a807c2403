//! Design and robustness studies: many plans or replays over a set of points, on the machine's
//! cores and, through shards, on many machines.
//!
//! * [`file`](mod@file) — study files (`studies/*.toml`): the base, what varies, what each point does;
//!   checked whole (every point) before any work.
//! * [`apply`] — the paths a study varies (robot-file values, planner and replay settings,
//!   mismatch, push) and how a value or a factor changes them (the robot stays symmetric).
//! * [`points`] — the point set: grid, one at a time, seeded sampling ([`rng`]); the fixed
//!   order, the blocks, the shards, the normalised distance.
//! * [`run_point`] — one point: plan (warm-started), replay in rapier, judge.
//! * [`schedule`] — the points over threads, each plan warm-started from the nearest solved
//!   point of its block: the same results with any number of threads and in any shard.
//! * [`table`], [`summary`], [`figures`] — `study.json`, `study.csv`, `summary.md` and the
//!   figures; [`merge`] — shards into the whole study's output
//!   ([`crate::fingerprint`] keeps shards of different studies apart).

pub mod apply;
pub mod figures;
pub mod file;
pub mod merge;
pub mod plans;
pub mod points;
pub mod rng;
pub mod run_point;
pub mod schedule;
pub mod single;
pub mod summary;
pub mod table;

pub use file::{Action, Study};
pub use points::{Design, Shard};
pub use schedule::{run, StudyProgress};
pub use table::StudyOutput;

use std::path::{Path, PathBuf};

/// A study that cannot be run (or shards that cannot be merged): the file, the field and the
/// problem.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: malformed: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: {field}: {problem}")]
    Invalid {
        file: String,
        field: String,
        problem: String,
    },
    #[error(transparent)]
    Robot(#[from] crate::robot_file::ModelError),
    #[error("{file}: gait.file: {source}")]
    Gait {
        file: String,
        #[source]
        source: Box<crate::plan::reference::LoadError>,
    },
    #[error("{file}: the base plan failed: {source}")]
    Plan {
        file: String,
        #[source]
        source: Box<crate::plan::PlanError>,
    },
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

/// Writes a study's files into `dir` (an output directory being built): `study.json`,
/// `study.csv`, `summary.md`, and — for a whole study, not a shard — its figures. Returns the
/// files written.
pub fn write_outputs(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    for (name, text) in [
        ("study.json", o.to_json()),
        ("study.csv", o.to_csv()),
        ("summary.md", summary::text(o)),
    ] {
        let p = dir.join(name);
        crate::io::write_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    if o.shard.is_none() {
        files.extend(figures::write(o, dir)?);
    }
    Ok(files)
}
