//! Tolerances from the simulator's floor: `gaitlab calibrate`.
//!
//! For every calibrated metric (the metric table's `k`), the tolerance is
//! `k · max(floor, clean)`, rounded up to three significant digits: `clean` is the metric on the
//! clean model (the scenario without its mismatch), `floor` the simulator's own share of it
//! ([`super::floor`]; absent for the drop test and the behaviour metrics). A model error then
//! fails a verdict once it adds more than (k − 1) clean errors — and never because of what the
//! simulator does alone. The file records k, the clean value and the floor beside each
//! tolerance, and a header with the command and gaitlab's version (no date: the same inputs
//! write the same bytes). gaitlab only overwrites a file that starts with its own header.

use super::floor::Floors;
use super::metric_table;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The first line of every calibration file gaitlab writes (how it recognises its own).
pub const HEADER: &str = "# gaitlab calibration file";

/// The basis of one tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Basis {
    pub k: f64,
    pub clean: f64,
    pub floor: Option<f64>,
}

/// A scenario's calibrated tolerances.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The scenario it was calibrated on.
    pub scenario: String,
    pub tolerances: BTreeMap<String, f64>,
    #[serde(default)]
    pub basis: BTreeMap<String, Basis>,
}

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("{file}: cannot read: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a calibration file gaitlab wrote: {problem}")]
    Malformed { file: String, problem: String },
    #[error(
        "{file}: exists and was not written by gaitlab (its first line is not `{HEADER}`): \
         refusing to overwrite it; move it away or pass -o DIR"
    )]
    Foreign { file: String },
    #[error("{file}: cannot write: {source}")]
    Write {
        file: String,
        #[source]
        source: std::io::Error,
    },
}

/// Rounds up to three significant digits (a tolerance is never below what it was computed as).
pub fn round_up_3(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let e = x.log10().floor() - 2.0;
    let scale = 10f64.powf(e);
    let r = (x / scale - 1e-9).ceil() * scale;
    // Print-stable: through the 3-digit decimal form.
    format!("{r:.3e}").parse().unwrap_or(r)
}

impl Calibration {
    /// The tolerances of the clean run's `metrics` and `floors` (see the module doc). Metrics
    /// the run did not measure, or measured as exactly 0 with no floor, get no tolerance.
    pub fn from_run(
        scenario: &str,
        metrics: &BTreeMap<String, Option<f64>>,
        floors: Option<&Floors>,
    ) -> Calibration {
        let mut tolerances = BTreeMap::new();
        let mut basis = BTreeMap::new();
        for info in metric_table::METRICS {
            let (Some(k), Some(clean)) = (info.k, metrics.get(info.name).copied().flatten()) else {
                continue;
            };
            let floor = floors.and_then(|f| f.get(info.name)).map(|f| f.floor);
            let tol = round_up_3(k * clean.max(floor.unwrap_or(0.0)));
            if !(tol > 0.0) {
                continue;
            }
            tolerances.insert(info.name.to_string(), tol);
            // The basis to four digits (what a reader needs; the tolerance is computed first).
            let r4 = |x: f64| format!("{x:.3e}").parse().unwrap_or(x);
            basis.insert(
                info.name.to_string(),
                Basis {
                    k,
                    clean: r4(clean),
                    floor: floor.map(r4),
                },
            );
        }
        Calibration {
            scenario: scenario.to_string(),
            tolerances,
            basis,
        }
    }

    /// The file's text: the header (gaitlab's version and `command`, no date), then the
    /// tolerances and their basis.
    pub fn to_toml(&self, command: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{HEADER}: the tolerances of scenario `{}`, written by gaitlab {}.",
            self.scenario,
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(s, "# Regenerate with: {command}");
        let _ = writeln!(
            s,
            "# Do not edit: `gaitlab calibrate --check` compares it with what it would write."
        );
        let _ = writeln!(
            s,
            "# tolerance = k · max(floor, clean), rounded up to 3 digits: clean = the metric on the clean model,"
        );
        let _ = writeln!(
            s,
            "# floor = the simulator's own share of it (src/validate/floor.rs), k per metric (src/validate/metric_table.rs)."
        );
        let body = toml::to_string(self).unwrap_or_default();
        s.push_str(&body);
        s
    }

    /// Reads a calibration file gaitlab wrote.
    pub fn parse(text: &str, file: &str) -> Result<Calibration, CalibrationError> {
        if !text.starts_with(HEADER) {
            return Err(CalibrationError::Malformed {
                file: file.into(),
                problem: format!("its first line is not `{HEADER}`"),
            });
        }
        let c: Calibration = toml::from_str(text).map_err(|e| CalibrationError::Malformed {
            file: file.into(),
            problem: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let known = super::metrics::metric_names();
        for (k, v) in &c.tolerances {
            if !known.iter().any(|m| m == k) {
                return Err(CalibrationError::Malformed {
                    file: file.into(),
                    problem: format!("tolerances.{k}: unknown metric"),
                });
            }
            if !(v.is_finite() && *v >= 0.0) {
                return Err(CalibrationError::Malformed {
                    file: file.into(),
                    problem: format!("tolerances.{k}: must be a non-negative number, got {v}"),
                });
            }
        }
        Ok(c)
    }

    /// Reads `path`; `Ok(None)` when it does not exist (the scenario is not calibrated yet).
    pub fn load(path: &Path) -> Result<Option<Calibration>, CalibrationError> {
        let file = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => Self::parse(&text, &file).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(CalibrationError::Read { file, source }),
        }
    }
}

/// Writes `text` to `path` whole (a temporary file renamed over it), refusing to replace a
/// file that gaitlab did not write (one whose first line is not [`HEADER`]).
pub fn write_file(path: &Path, text: &str) -> Result<(), CalibrationError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(old) if !old.starts_with(HEADER) => return Err(CalibrationError::Foreign { file }),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) if e.kind() == std::io::ErrorKind::InvalidData => {
            return Err(CalibrationError::Foreign { file })
        }
        Err(source) => return Err(CalibrationError::Read { file, source }),
    }
    let werr = |source| CalibrationError::Write {
        file: file.clone(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(werr)?;
    }
    let tmp = path.with_extension("toml.tmp");
    std::fs::write(&tmp, text).map_err(werr)?;
    std::fs::rename(&tmp, path).map_err(werr)
}

/// A line-by-line difference of two texts (`-` old, `+` new), for `calibrate --check`.
pub fn diff(old: &str, new: &str) -> String {
    let (a, b): (Vec<&str>, Vec<&str>) = (old.lines().collect(), new.lines().collect());
    let mut out = String::new();
    for i in 0..a.len().max(b.len()) {
        match (a.get(i), b.get(i)) {
            (Some(x), Some(y)) if x == y => {}
            (x, y) => {
                if let Some(x) = x {
                    let _ = writeln!(out, "-{x}");
                }
                if let Some(y) = y {
                    let _ = writeln!(out, "+{y}");
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_up_keeps_three_digits_and_never_lowers() {
        for x in [0.00128, 0.0123456, 1.0, 123.456, 9.9999] {
            let r = round_up_3(x);
            assert!(r >= x && r <= x * 1.01, "{x} -> {r}");
        }
        assert_eq!(round_up_3(0.00128), 0.00128);
        assert_eq!(round_up_3(0.0123456), 0.0124);
    }
}
