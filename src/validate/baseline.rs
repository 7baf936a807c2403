//! Baselines for regressions: every metric of a validation run stored (`baseline.json`), and a
//! later run's metrics compared with it, metric by metric, so that a developer sees "normal
//! force error 0.13 % → 0.25 %" while the tolerances still pass.
//!
//! Errors get worse when they grow; the counts and the clearances when they shrink (the
//! direction is the metric's [`super::metric_table::Worse`]). A change is flagged when it is
//! worse by more than the
//! stated relative amount, or when a value appears or disappears.

use super::run::ScenarioOutcome;
use crate::io::{write_atomic, WriteError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The file a baseline directory holds.
pub const BASELINE_FILE: &str = "baseline.json";
/// Default relative amount by which a metric may get worse before it is flagged.
pub const DEFAULT_WORSE_BY: f64 = 0.1;

/// Stored metrics: scenario name → metric → value (`null` when nothing was measured).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// gaitlab's version that wrote it.
    pub gaitlab: String,
    pub scenarios: BTreeMap<String, BTreeMap<String, Option<f64>>>,
}

#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    #[error("{file}: cannot read the baseline: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a gaitlab baseline: {message}")]
    Parse { file: String, message: String },
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// One metric against the baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub scenario: String,
    pub metric: String,
    pub before: Option<f64>,
    pub after: Option<f64>,
    /// (after − before) / |before| when both exist and before ≠ 0.
    pub relative: Option<f64>,
    /// Worse by more than the stated amount (or measured on one side only).
    pub worse: bool,
}

impl Baseline {
    /// The metrics of a run's outcomes.
    pub fn of(outcomes: &[&ScenarioOutcome]) -> Baseline {
        Baseline {
            gaitlab: env!("CARGO_PKG_VERSION").to_string(),
            scenarios: outcomes
                .iter()
                .map(|o| (o.name.clone(), o.metrics.clone()))
                .collect(),
        }
    }

    /// Writes `DIR/baseline.json` (atomically); returns its path.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, BaselineError> {
        let path = dir.join(BASELINE_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| BaselineError::Parse {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        write_atomic(&path, format!("{text}\n").as_bytes())?;
        Ok(path)
    }

    /// Reads `DIR/baseline.json` (or the file itself if `dir` is one).
    pub fn load(dir: &Path) -> Result<Baseline, BaselineError> {
        let path = if dir.is_dir() {
            dir.join(BASELINE_FILE)
        } else {
            dir.to_path_buf()
        };
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|source| BaselineError::Io {
            file: file.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| BaselineError::Parse {
            file,
            message: e.to_string(),
        })
    }

    /// Every metric of `now` against this baseline (scenarios absent from the baseline are
    /// skipped: there is nothing to compare with).
    pub fn compare(&self, now: &Baseline, worse_by: f64) -> Vec<Change> {
        let mut out = Vec::new();
        for (name, metrics) in &now.scenarios {
            let Some(old) = self.scenarios.get(name) else {
                continue;
            };
            let keys: std::collections::BTreeSet<&String> =
                metrics.keys().chain(old.keys()).collect();
            for key in keys {
                let before = old.get(key).copied().flatten();
                let after = metrics.get(key).copied().flatten();
                out.push(change(name, key, before, after, worse_by));
            }
        }
        out
    }
}

fn change(
    scenario: &str,
    metric: &str,
    before: Option<f64>,
    after: Option<f64>,
    worse_by: f64,
) -> Change {
    let more_is_better = super::metric_table::worse_when_lower(metric);
    let (relative, worse) = match (before, after) {
        (Some(b), Some(a)) => {
            let rel = (b != 0.0).then(|| (a - b) / b.abs());
            let growth = if more_is_better { b - a } else { a - b };
            // Worse by more than `worse_by` of the old value (of the new one when the old is 0).
            let scale = if b != 0.0 { b.abs() } else { a.abs() };
            (rel, growth > worse_by * scale && growth > 0.0)
        }
        (None, None) => (None, false),
        _ => (None, true),
    };
    Change {
        scenario: scenario.to_string(),
        metric: metric.to_string(),
        before,
        after,
        relative,
        worse,
    }
}

/// The changes as a table (one line per metric, grouped by scenario); unchanged metrics are
/// listed too, so the table shows every metric.
pub fn change_table(changes: &[Change], worse_by: f64) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let mut last = "";
    let fmt = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.6}"));
    for c in changes {
        if c.scenario != last {
            let _ = writeln!(s, "baseline: scenario {}", c.scenario);
            last = &c.scenario;
        }
        let rel = match c.relative {
            Some(r) if r == 0.0 => "unchanged".to_string(),
            Some(r) => format!("{:+.1} %", 100.0 * r),
            None if c.before == c.after => "unchanged".to_string(),
            None => "new or gone".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<40} {:>12} → {:<12} {:>11}{}",
            c.metric,
            fmt(c.before),
            fmt(c.after),
            rel,
            if c.worse {
                format!("  WORSE (by more than {:.0} %)", 100.0 * worse_by)
            } else {
                String::new()
            }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_get_worse_upwards_and_counts_downwards() {
        let c = change(
            "s",
            "normal_force_rms_frac_weight",
            Some(0.0013),
            Some(0.0025),
            0.1,
        );
        assert!(c.worse && (c.relative.unwrap() - 0.923).abs() < 1e-3);
        assert!(!change("s", "cop_rms_mm", Some(10.0), Some(10.9), 0.1).worse);
        assert!(!change("s", "cop_rms_mm", Some(10.0), Some(5.0), 0.1).worse);
        assert!(change("s", "half_steps_completed", Some(10.0), Some(3.0), 0.1).worse);
        assert!(!change("s", "half_steps_completed", Some(3.0), Some(10.0), 0.1).worse);
        assert!(change("s", "impact_impulse_rel_err", None, Some(0.2), 0.1).worse);
        assert!(!change("s", "impact_impulse_rel_err", None, None, 0.1).worse);
        assert!(change("s", "torque_rms_nm", Some(0.0), Some(0.1), 0.1).worse);
    }
}
