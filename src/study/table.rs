//! The results of a study (or of a shard of it) and their files: `study.json` (everything,
//! including what a merge needs: the study's and the point set's hashes, the shard, the
//! variables), `study.csv` (one row per point, no wall-clock values) and `summary.md`.

use super::apply::{Kind, Value};
use super::file::{Action, Study};
use super::points::{Design, Point, Shard};
use super::run_point::{PlanOutcome, PointResult};
use super::schedule::StudyRun;
use super::summary::Summary;
use crate::fingerprint::Fingerprint;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// A variable as the outputs record it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariableInfo {
    pub name: String,
    pub paths: Vec<String>,
    pub kind: Kind,
    /// The number at the base (1 for a factor); `null` when the base has none.
    pub base: Option<Value>,
    /// Range of the numeric values (a normal distribution: mean ± 2σ).
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyOutput {
    /// The gaitlab version that ran it.
    pub gaitlab: String,
    pub name: String,
    pub description: String,
    /// The study file's name.
    pub study_file: String,
    pub robot: String,
    /// The gait directory a `validate` study replays, as the study file names it.
    pub gait: Option<String>,
    pub action: Action,
    pub design: Design,
    pub samples: usize,
    pub seed: u64,
    pub block: usize,
    /// Fingerprints of the study's inputs (file, base robot, replayed gait) and of its points.
    pub study_hash: String,
    pub points_hash: String,
    /// The shard these results are (`null`: the whole study).
    pub shard: Option<Shard>,
    pub total_points: usize,
    pub variables: Vec<VariableInfo>,
    pub base: Option<PlanOutcome>,
    pub summary: Summary,
    pub points: Vec<PointResult>,
    /// Wall time (s): of the run, or the sum over the merged shards'.
    pub seconds: f64,
}

/// The fingerprint of a point set.
pub fn points_hash(points: &[Point]) -> String {
    let mut fp = Fingerprint::new();
    fp.add(serde_json::to_string(points).unwrap_or_default().as_bytes());
    fp.hex()
}

impl StudyOutput {
    pub fn new(
        study: &Study,
        points: &[Point],
        shard: Option<Shard>,
        run: StudyRun,
    ) -> StudyOutput {
        let variables: Vec<VariableInfo> = study
            .variables
            .iter()
            .map(|v| {
                let r = v.range();
                VariableInfo {
                    name: v.name.clone(),
                    paths: v.paths.clone(),
                    kind: v.kind,
                    base: Some(v.base.clone()).filter(|b| b.num().is_none_or(|x| x.is_finite())),
                    min: r.map(|r| r.0),
                    max: r.map(|r| r.1),
                }
            })
            .collect();
        let summary = Summary::of(study.design, &variables, &run.results);
        StudyOutput {
            gaitlab: env!("CARGO_PKG_VERSION").to_string(),
            name: study.name.clone(),
            description: study.description.clone(),
            study_file: study.file_name.clone(),
            robot: study.robot_label.clone(),
            gait: study.gait_label.clone(),
            action: study.action,
            design: study.design,
            samples: study.samples,
            seed: study.seed,
            block: study.block,
            study_hash: study.hash.clone(),
            points_hash: points_hash(points),
            shard,
            total_points: points.len(),
            variables,
            base: run.base,
            summary,
            points: run.results,
            seconds: run.seconds,
        }
    }

    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("study output serialises");
        s.push('\n');
        s
    }

    /// One row per point, in order: the inputs, the plan, the replay (metrics by name).
    pub fn to_csv(&self) -> String {
        let metrics: BTreeSet<&str> = self
            .points
            .iter()
            .filter_map(|p| p.replay.as_ref())
            .flat_map(|r| r.metrics.keys().map(String::as_str))
            .filter(|m| *m != "half_steps_completed") // a column of its own
            .collect();
        let replays = self.action.validates();
        let mut header: Vec<String> = vec!["point".into(), "block".into()];
        header.extend(self.variables.iter().map(|v| v.name.clone()));
        for h in [
            "status",
            "feasible",
            "criterion",
            "step_length",
            "speed",
            "max_violation",
            "dense_max_violation",
            "iterations",
            "warm_start",
            "retried_cold",
            "limiting",
            "active",
        ] {
            header.push(h.into());
        }
        if replays {
            for h in [
                "walked",
                "fell",
                "half_steps_completed",
                "passed",
                "friction",
                "push_norm",
            ] {
                header.push(h.into());
            }
            header.extend(metrics.iter().map(|m| m.to_string()));
            header.push("fall_reason".into());
        }
        header.push("error".into());
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record(&header);
        let num = |x: Option<f64>| {
            x.filter(|v| v.is_finite())
                .map_or(String::new(), |v| v.to_string())
        };
        for p in &self.points {
            let mut row: Vec<String> = vec![p.index.to_string(), p.block.to_string()];
            row.extend(p.values.iter().map(|v| v.to_string()));
            match &p.plan {
                Some(o) => row.extend([
                    o.status.clone(),
                    o.feasible.to_string(),
                    num(o.criterion),
                    num(o.step_length),
                    num(o.speed),
                    o.max_violation.map_or(String::new(), |v| format!("{v:e}")),
                    o.dense_max_violation
                        .map_or(String::new(), |v| format!("{v:e}")),
                    o.iterations.to_string(),
                    o.start_label(),
                    o.retried_cold.to_string(),
                    o.limiting.clone().unwrap_or_default(),
                    o.active.join(";"),
                ]),
                None => {
                    let status = if p.error.is_some() {
                        "error"
                    } else if self.action.plans() {
                        "not planned"
                    } else {
                        "given"
                    };
                    row.push(status.into());
                    row.push(p.feasible().to_string());
                    row.extend(std::iter::repeat_n(String::new(), 10));
                }
            }
            if replays {
                match &p.replay {
                    Some(r) => {
                        let norm = r
                            .push
                            .as_ref()
                            .map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt());
                        row.extend([
                            r.walked.to_string(),
                            r.fell.to_string(),
                            r.half_steps_completed.to_string(),
                            r.passed.map_or(String::new(), |b| b.to_string()),
                            num(Some(r.friction)),
                            num(norm),
                        ]);
                        row.extend(
                            metrics
                                .iter()
                                .map(|m| num(r.metrics.get(*m).copied().flatten())),
                        );
                        row.push(r.fall_reason.clone().unwrap_or_default());
                    }
                    None => row.extend(std::iter::repeat_n(String::new(), 7 + metrics.len())),
                }
            }
            row.push(p.error.clone().unwrap_or_default());
            let _ = w.write_record(&row);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }
}
