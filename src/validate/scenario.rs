//! Validation scenarios (`scenarios/*.toml`): which robot, which gait (a gait directory, or
//! "plan it" with T_s and an optional speed), simulator settings, an optional model mismatch and
//! initial perturbation, and the tolerance of each metric. Unknown keys and bad values are
//! rejected with the file, the key and the reason.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which verdict the scenario is expected to give (the test suite checks it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    Pass,
    Fail,
    /// The scenario reports, it does not judge (e.g. whether a push is recovered).
    Report,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Robot file, relative to the scenario file; the embedded SPEJBL when absent.
    pub robot: Option<PathBuf>,
    pub expect: Expect,
    pub gait: GaitSpec,
    #[serde(default)]
    pub sim: SimSpec,
    pub mismatch: Option<Mismatch>,
    pub perturbation: Option<Perturbation>,
    /// Metric name → largest acceptable value.
    #[serde(default)]
    pub tolerances: BTreeMap<String, f64>,
    /// Time-step convergence study: the same run at each of these steps (s).
    #[serde(default)]
    pub convergence: Vec<f64>,
}

/// The gait to replay.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// A gait directory (relative to the scenario file).
    pub file: Option<PathBuf>,
    /// Or plan it: half-step duration (s) …
    pub ts: Option<f64>,
    /// … and optional average speed (m/s) …
    pub speed: Option<f64>,
    /// … and constraint set (`full`, the default, or `paper`).
    pub constraints: Option<crate::gait::ConstraintSet>,
}

/// Simulator settings; absent keys take the harness defaults.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    pub dt: Option<f64>,
    pub solver_iterations: Option<usize>,
    /// Ground friction coefficient μ.
    pub friction: Option<f64>,
    /// Or μ as this fraction of the largest friction ratio |F_t|/F_n the plan needs.
    pub friction_fraction_of_plan: Option<f64>,
    pub kp: Option<f64>,
    pub kd: Option<f64>,
    pub half_steps: Option<usize>,
}

/// Which side of the comparison is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MismatchSide {
    /// The analytic model differs from the simulated robot (which stays true).
    Model,
    /// The simulated robot differs from the analytic model.
    Simulator,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mismatch {
    pub side: MismatchSide,
    /// Link index (0..12) or link name.
    pub link: LinkRef,
    #[serde(default = "one")]
    pub mass: f64,
    #[serde(default = "one")]
    pub inertia: f64,
    #[serde(default = "one")]
    pub com: f64,
    /// Also search for the smallest detectable mass error among these factors.
    #[serde(default)]
    pub detect: Vec<f64>,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum LinkRef {
    Index(usize),
    Name(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Added to the initial joint rates (rad/s), joints 1..12, model labelling. The stance
    /// foot stays at rest; the targets are not perturbed, so PD tracking must absorb it.
    pub joint_velocity: Vec<f64>,
}

/// A scenario file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: malformed scenario: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: {key}: {problem}")]
    Invalid {
        file: String,
        key: String,
        problem: String,
    },
}

/// A loaded, checked scenario with paths resolved against its file.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub path: PathBuf,
    pub spec: ScenarioFile,
    pub robot_path: Option<PathBuf>,
    pub gait_path: Option<PathBuf>,
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let spec: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: file.clone(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let bad = |key: &str, problem: String| ScenarioError::Invalid {
            file: file.clone(),
            key: key.to_string(),
            problem,
        };
        let base = path.parent().unwrap_or(Path::new("."));
        match (&spec.gait.file, spec.gait.ts) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    "gait",
                    "give either `file` or `ts` (plan it), not both".into(),
                ))
            }
            (None, None) => {
                return Err(bad(
                    "gait",
                    "give `file` (a gait directory) or `ts` (plan it)".into(),
                ))
            }
            (Some(_), None) if spec.gait.speed.is_some() => {
                return Err(bad(
                    "gait.speed",
                    "only meaningful when the gait is planned (`ts`)".into(),
                ))
            }
            (Some(_), None) if spec.gait.constraints.is_some() => {
                return Err(bad(
                    "gait.constraints",
                    "only meaningful when the gait is planned (`ts`)".into(),
                ))
            }
            _ => {}
        }
        let positive = |key: &str, v: Option<f64>| -> Result<(), ScenarioError> {
            match v {
                Some(x) if !(x.is_finite() && x > 0.0) => {
                    Err(bad(key, format!("must be a positive number, got {x}")))
                }
                _ => Ok(()),
            }
        };
        positive("gait.ts", spec.gait.ts)?;
        positive("gait.speed", spec.gait.speed)?;
        let s = &spec.sim;
        positive("sim.dt", s.dt)?;
        positive("sim.friction", s.friction)?;
        positive("sim.friction_fraction_of_plan", s.friction_fraction_of_plan)?;
        positive("sim.kp", s.kp)?;
        if let Some(kd) = s.kd {
            if !(kd.is_finite() && kd >= 0.0) {
                return Err(bad("sim.kd", format!("must be ≥ 0, got {kd}")));
            }
        }
        if s.friction.is_some() && s.friction_fraction_of_plan.is_some() {
            return Err(bad(
                "sim",
                "give `friction` or `friction_fraction_of_plan`, not both".into(),
            ));
        }
        if s.solver_iterations == Some(0) {
            return Err(bad("sim.solver_iterations", "must be at least 1".into()));
        }
        if s.half_steps == Some(0) {
            return Err(bad("sim.half_steps", "must be at least 1".into()));
        }
        if let Some(dt) = s.dt {
            if dt > 0.01 {
                return Err(bad(
                    "sim.dt",
                    format!("{dt} s is too coarse for contact (at most 0.01 s)"),
                ));
            }
        }
        for (k, dt) in spec.convergence.iter().enumerate() {
            if !(dt.is_finite() && *dt > 0.0 && *dt <= 0.01) {
                return Err(bad(
                    &format!("convergence[{k}]"),
                    format!("time step must be in (0, 0.01] s, got {dt}"),
                ));
            }
        }
        if let Some(m) = &spec.mismatch {
            for (key, v) in [
                ("mismatch.mass", m.mass),
                ("mismatch.inertia", m.inertia),
                ("mismatch.com", m.com),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(key, format!("scale factor must be positive, got {v}")));
                }
            }
            for (k, v) in m.detect.iter().enumerate() {
                if !(v.is_finite() && *v > 0.0) {
                    return Err(bad(
                        &format!("mismatch.detect[{k}]"),
                        format!("scale factor must be positive, got {v}"),
                    ));
                }
            }
        }
        if let Some(p) = &spec.perturbation {
            let v = &p.joint_velocity;
            if v.len() != 12 {
                return Err(bad(
                    "perturbation.joint_velocity",
                    format!("need 12 values, got {}", v.len()),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(bad(
                    "perturbation.joint_velocity",
                    format!("{x} is not finite"),
                ));
            }
        }
        for (k, v) in &spec.tolerances {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(bad(
                    &format!("tolerances.{k}"),
                    format!("must be a non-negative number, got {v}"),
                ));
            }
        }
        Ok(Scenario {
            path: path.to_path_buf(),
            robot_path: spec.robot.as_ref().map(|r| base.join(r)),
            gait_path: spec.gait.file.as_ref().map(|g| base.join(g)),
            spec,
        })
    }

    /// Resolves the mismatch link to an index, checking it exists on `robot`.
    pub fn mismatch_link(
        &self,
        robot: &crate::model::Robot,
    ) -> Result<Option<usize>, ScenarioError> {
        let Some(m) = &self.spec.mismatch else {
            return Ok(None);
        };
        let file = self.path.display().to_string();
        let idx = match &m.link {
            LinkRef::Index(i) if *i < robot.links.len() => *i,
            LinkRef::Index(i) => {
                return Err(ScenarioError::Invalid {
                    file,
                    key: "mismatch.link".into(),
                    problem: format!("no link {i} (0..12)"),
                })
            }
            LinkRef::Name(n) => robot
                .links
                .iter()
                .position(|l| l.name == *n)
                .ok_or_else(|| ScenarioError::Invalid {
                    file,
                    key: "mismatch.link".into(),
                    problem: format!(
                        "no link named `{n}` (links: {})",
                        robot
                            .links
                            .iter()
                            .map(|l| l.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?,
        };
        Ok(Some(idx))
    }
}
