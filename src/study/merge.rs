//! Merging shards: the `study.json` of each shard directory, checked to be shards of one study
//! (same gaitlab version, study and point-set hashes, shard count) that together hold every
//! point exactly once, combined into the output an unsharded run writes.

use super::summary::Summary;
use super::table::StudyOutput;
use super::StudyError;
use std::path::{Path, PathBuf};

/// Reads a shard's (or a whole run's) `study.json`.
pub fn read_output(dir: &Path) -> Result<StudyOutput, StudyError> {
    let path = if dir.extension().is_some_and(|e| e == "json") {
        dir.to_path_buf()
    } else {
        dir.join("study.json")
    };
    let file = path.display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|source| StudyError::Io {
        file: file.clone(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| StudyError::Parse {
        file,
        message: e.to_string(),
    })
}

/// Combines shard outputs (in any order) into the whole study's.
pub fn merge(dirs: &[PathBuf]) -> Result<StudyOutput, StudyError> {
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.join("study.json").display().to_string(), read_output(d)?));
    }
    let Some((first_file, first)) = shards.first() else {
        return Err(StudyError::Invalid {
            file: "study merge".into(),
            field: "DIR".into(),
            problem: "no shard directory given".into(),
        });
    };
    let bad = |file: &str, field: &str, problem: String| StudyError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        problem,
    };
    let Some(count) = first.shard.map(|s| s.count) else {
        return Err(bad(
            first_file,
            "shard",
            "not a shard (the output of an unsharded run)".into(),
        ));
    };
    let mut seen = vec![None::<&str>; count];
    for (file, o) in &shards {
        for (field, a, b) in [
            ("gaitlab", &o.gaitlab, &first.gaitlab),
            ("study_hash", &o.study_hash, &first.study_hash),
            ("points_hash", &o.points_hash, &first.points_hash),
        ] {
            if a != b {
                return Err(bad(
                    file,
                    field,
                    format!("`{a}` differs from {first_file}'s `{b}`: these are shards of different studies (or gaitlab versions)"),
                ));
            }
        }
        let Some(s) = o.shard else {
            return Err(bad(
                file,
                "shard",
                "not a shard (the output of an unsharded run)".into(),
            ));
        };
        if s.count != count {
            return Err(bad(
                file,
                "shard",
                format!(
                    "shard {}/{} of {} shards, but {first_file} is one of {count}",
                    s.index, s.count, s.count
                ),
            ));
        }
        if let Some(other) = seen[s.index - 1].replace(file) {
            return Err(bad(
                file,
                "shard",
                format!("shard {}/{count} is also {other}", s.index),
            ));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(bad(
            first_file,
            "shard",
            format!("shard {}/{count} is missing", k + 1),
        ));
    }
    let mut points: Vec<_> = shards
        .iter()
        .flat_map(|(_, o)| o.points.iter().cloned())
        .collect();
    points.sort_by_key(|p| p.index);
    let complete =
        points.len() == first.total_points && points.iter().enumerate().all(|(i, p)| p.index == i);
    if !complete {
        return Err(bad(
            first_file,
            "points",
            format!(
                "the shards hold {} points, the study has {} (each exactly once)",
                points.len(),
                first.total_points
            ),
        ));
    }
    let mut out = first.clone();
    out.shard = None;
    out.summary = Summary::of(out.design, &out.variables, &points);
    out.points = points;
    out.seconds = shards.iter().map(|(_, o)| o.seconds).sum();
    Ok(out)
}
