//! Studies point by point, for any Python scheduler: `study_points`, `run_point` (a JSON string
//! a worker hands back, picklable), `study_merge` (into the files `gaitlab study` writes).

use crate::plan::to_py;
use crate::{chain, detached, input_err};
use gaitlab::io::OutputDir;
use gaitlab::study::run_point::{PlanOutcome, PointResult};
use gaitlab::study::schedule::StudyRun;
use gaitlab::study::{write_outputs, Study, StudyOutput};
use pyo3::prelude::*;
use std::path::PathBuf;

fn load(path: &PathBuf) -> PyResult<(Study, Vec<gaitlab::study::points::Point>)> {
    let study = Study::load(path).map_err(|e| input_err(chain(&e)))?;
    let points = study.points().map_err(|e| input_err(chain(&e)))?;
    Ok((study, points))
}

/// The points of a study file (checked whole, as `gaitlab study` checks it): a list of dicts
/// `index`, `block`, `values` (one per variable) and `varied`.
#[pyfunction]
pub fn study_points<'py>(py: Python<'py>, study: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let (_, points) = load(&study)?;
    to_py(py, &points)
}

/// Runs point `index` of the study file exactly as `gaitlab study` runs it (the base plan
/// first, then the point warm-started as in the unsharded run; see gaitlab::study::single) and
/// returns its result as a JSON string for `study_merge`. The GIL is released.
#[pyfunction]
pub fn run_point(py: Python<'_>, study: PathBuf, index: usize) -> PyResult<String> {
    let (s, points) = load(&study)?;
    let (base, result) = detached(py, || {
        gaitlab::study::single::run_single(&s, &points, index)
    })?
    .map_err(|e| input_err(chain(&e)))?;
    let v = serde_json::json!({ "index": index, "base": base, "point": result });
    serde_json::to_string(&v).map_err(|e| input_err(format!("serialise: {e}")))
}

/// Merges results into a study's output directory `out` (default `study/<name>`), written whole
/// as `gaitlab study` writes it (study.json, study.csv, summary.md, figures):
///
/// * `study_merge(study, results=[...])`: the JSON strings `run_point` returned, each point of
///   the study exactly once, in any order (`seconds` is their sum);
/// * `study_merge(dirs=[...])`: shard directories of `gaitlab study --shard K/N`, as
///   `gaitlab study merge`.
///
/// Returns the files written.
#[pyfunction]
#[pyo3(signature = (study = None, results = None, out = None, dirs = None))]
pub fn study_merge(
    py: Python<'_>,
    study: Option<PathBuf>,
    results: Option<Vec<String>>,
    out: Option<PathBuf>,
    dirs: Option<Vec<PathBuf>>,
) -> PyResult<Vec<PathBuf>> {
    let o: StudyOutput = match (study, results, dirs) {
        (Some(path), Some(results), None) => {
            let (s, points) = load(&path)?;
            let mut base: Option<PlanOutcome> = None;
            let mut seen = vec![false; points.len()];
            let mut list: Vec<PointResult> = Vec::with_capacity(results.len());
            for (k, text) in results.iter().enumerate() {
                let v: serde_json::Value = serde_json::from_str(text)
                    .map_err(|e| input_err(format!("results[{k}]: not a run_point result: {e}")))?;
                let r: PointResult = serde_json::from_value(v["point"].clone())
                    .map_err(|e| input_err(format!("results[{k}]: point: {e}")))?;
                let b: Option<PlanOutcome> = serde_json::from_value(v["base"].clone())
                    .map_err(|e| input_err(format!("results[{k}]: base: {e}")))?;
                match seen.get_mut(r.index) {
                    Some(x) if !*x => *x = true,
                    Some(_) => {
                        return Err(input_err(format!("results[{k}]: point {} twice", r.index)))
                    }
                    None => {
                        return Err(input_err(format!(
                            "results[{k}]: point {} is not in the study ({} points)",
                            r.index,
                            points.len()
                        )))
                    }
                }
                if base.is_none() {
                    base = b;
                }
                list.push(r);
            }
            if let Some(i) = seen.iter().position(|x| !x) {
                return Err(input_err(format!("results: point {i} is missing")));
            }
            list.sort_by_key(|r| r.index);
            let seconds = list.iter().map(|r| r.seconds).sum();
            StudyOutput::new(
                &s,
                &points,
                None,
                StudyRun {
                    base,
                    results: list,
                    seconds,
                },
            )
        }
        (None, None, Some(dirs)) => {
            gaitlab::study::merge::merge(&dirs).map_err(|e| input_err(chain(&e)))?
        }
        _ => {
            return Err(input_err(
                "study_merge: give study= and results=, or dirs= (shard directories)",
            ))
        }
    };
    let out = out.unwrap_or_else(|| PathBuf::from("study").join(&o.name));
    detached(py, || -> Result<Vec<PathBuf>, String> {
        let od = OutputDir::begin(&out).map_err(|e| chain(&e))?;
        let files = write_outputs(&o, od.path()).map_err(|e| chain(&e))?;
        let tmp = od.path().to_path_buf();
        let target = od.commit().map_err(|e| chain(&e))?;
        Ok(files
            .into_iter()
            .map(|f| f.strip_prefix(&tmp).map(|r| target.join(r)).unwrap_or(f))
            .collect())
    })?
    .map_err(input_err)
}
