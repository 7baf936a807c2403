//! Validation scenarios (`scenarios/*.toml`): which robot, which gait (a gait directory, or
//! "plan it" with T_s and an optional speed), simulator settings, an optional model mismatch and
//! initial perturbation, and the tolerance of each metric. Unknown keys and bad values are
//! rejected with the file, the key and the reason.

use crate::sim::SimSettings;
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

impl Expect {
    /// Whether a scenario that `passed` (or not) gives the expected verdict.
    pub fn holds(self, passed: bool) -> bool {
        match self {
            Expect::Pass => passed,
            Expect::Fail => !passed,
            Expect::Report => true,
        }
    }
}

impl ScenarioFile {
    /// Whether a run that `passed` (or not), with these `failed` verdicts (metric names), gives
    /// the expected verdict: [`Expect::holds`], and with `expect_fail` every listed verdict
    /// among the failed ones.
    pub fn as_expected(&self, passed: bool, failed: &[&str]) -> bool {
        self.expect.holds(passed)
            && self
                .expect_fail
                .iter()
                .all(|m| failed.contains(&m.as_str()))
    }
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
    /// With `expect = "fail"`: the verdicts (metric names, each with a tolerance) that must
    /// fail; the scenario gives its expected verdict only if every one of them fails (others
    /// may too). Empty: any failing verdict will do.
    #[serde(default)]
    pub expect_fail: Vec<String>,
    pub gait: GaitSpec,
    #[serde(default)]
    pub sim: SimSpec,
    pub mismatch: Option<Mismatch>,
    pub perturbation: Option<Perturbation>,
    /// Metric name → largest acceptable value (hand-written; each overrides the calibration's
    /// tolerance of that metric).
    #[serde(default)]
    pub tolerances: BTreeMap<String, f64>,
    /// The calibration file (relative to this file) holding the scenario's tolerances, written
    /// by `gaitlab calibrate` on the clean scenario whose `name` is the file's stem; a scenario
    /// with a mismatch or a push names its clean scenario's file.
    pub calibration: Option<PathBuf>,
    /// Only these metrics of the calibration are judged (all of them when absent).
    pub judge: Option<Vec<String>>,
    /// Time-step convergence study: the same run at each of these steps (s).
    #[serde(default)]
    pub convergence: Vec<f64>,
    /// A drop test of the impact map alone instead of a walk (see [`DropSpec`]).
    pub drop: Option<DropSpec>,
    /// The detection table: model errors of every link tried against the verdicts.
    pub sensitivity: Option<super::sensitivity::SensitivitySpec>,
}

/// The drop test (see `validate::drop`): `states` seeded landings from touchdown postures near
/// the gait's (its seven posture parameters moved by up to `posture_spread` of the leg reach,
/// and by up to `posture_spread` rad for the angles), the landing sole flat, moving down at a
/// speed in `approach_speed` and sideways at up to `tangential_speed`, the old stance sole
/// rising at a speed in `rise_speed`, neither rotating, plus joint motion (up to `joint_rate`)
/// that moves neither sole. The robot is passive (no joint torque) and flies `flight` seconds
/// before the landing.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropSpec {
    pub states: usize,
    pub seed: u64,
    /// [lowest, highest] approach speed of the landing sole (m/s).
    pub approach_speed: [f64; 2],
    #[serde(default)]
    pub tangential_speed: f64,
    /// [lowest, highest] speed at which the old stance sole rises (m/s).
    pub rise_speed: [f64; 2],
    /// Largest seeded joint-rate offset before its projection (rad/s).
    #[serde(default)]
    pub joint_rate: f64,
    #[serde(default)]
    pub posture_spread: f64,
    /// Time in flight before the landing (s); at least the post-impact fit's duration.
    pub flight: f64,
    /// Turn the robot at release so that the landing sole meets the ground flat (default; see
    /// `sim::drop`): released flat, every landing of the humanoid's drop test began on a corner.
    #[serde(default = "level_landing_default")]
    pub level_landing: bool,
}

fn level_landing_default() -> bool {
    true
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
    /// … and swing-foot clearance (m; default `GaitSettings::for_robot`'s) …
    pub swing_clearance: Option<f64>,
    /// … and constraint set (`full`, the default, or `paper`).
    pub constraints: Option<crate::gait::ConstraintSet>,
}

/// Simulator settings; absent keys take the harness defaults.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    pub dt: Option<f64>,
    /// The step inside impact windows (s; `SimSettings::impact_dt`); `= dt`: a fixed step.
    pub impact_dt: Option<f64>,
    pub solver_iterations: Option<usize>,
    /// Ground friction coefficient μ.
    pub friction: Option<f64>,
    /// Or μ as this fraction of the largest friction ratio |F_t|/F_n the plan needs.
    pub friction_fraction_of_plan: Option<f64>,
    pub kp: Option<f64>,
    pub kd: Option<f64>,
    pub half_steps: Option<usize>,
    /// Measure impacts with the passive controller (the default) or track through them.
    pub passive_impacts: Option<bool>,
}

impl SimSpec {
    /// The harness defaults, scaled to the robot's `size` ([`SimSettings::scaled`]), with these
    /// keys applied (absolute); `plan_friction_ratio` (the largest |F_t|/F_n the plan needs)
    /// scales `friction_fraction_of_plan`.
    pub fn settings(
        &self,
        plan_friction_ratio: f64,
        size: &crate::kinematics::size::Size,
    ) -> SimSettings {
        let mut settings = SimSettings::default().scaled(size);
        let s = self;
        if let Some(v) = s.dt {
            settings = settings.with_dt(v);
        }
        if let Some(v) = s.impact_dt {
            settings.impact_dt = v;
        }
        if let Some(v) = s.solver_iterations {
            settings.solver_iterations = v;
        }
        if let Some(v) = s.half_steps {
            settings.half_steps = v;
        }
        if let Some(v) = s.passive_impacts {
            settings.passive_impacts = v;
        }
        settings.friction = match (s.friction, s.friction_fraction_of_plan) {
            (Some(mu), _) => mu,
            (None, Some(f)) => f * plan_friction_ratio,
            (None, None) => settings.friction,
        };
        if s.kp.is_some() || s.kd.is_some() {
            settings = settings.clone().with_gains(
                s.kp.unwrap_or(settings.kp[0]),
                s.kd.unwrap_or(settings.kd[0]),
            );
        }
        settings
    }
}

/// Which side of the comparison is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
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

impl LinkRef {
    /// The link's index on `robot`, or what is wrong (for the `mismatch.link` key).
    pub fn index(&self, robot: &crate::model::Robot) -> Result<usize, String> {
        match self {
            LinkRef::Index(i) if *i < robot.links.len() => Ok(*i),
            LinkRef::Index(i) => Err(format!("no link {i} (0..12)")),
            LinkRef::Name(n) => robot
                .links
                .iter()
                .position(|l| l.name == *n)
                .ok_or_else(|| {
                    let names: Vec<_> = robot.links.iter().map(|l| l.name.as_str()).collect();
                    format!("no link named `{n}` (links: {})", names.join(", "))
                }),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Added to the initial joint rates (rad/s), joints 1..12, model labelling. The stance
    /// foot stays at rest; the targets are not perturbed, so PD tracking must absorb it.
    pub joint_velocity: Vec<f64>,
}

/// The bounds of the `[mismatch]`, `[drop]`, `[sensitivity]`, `[perturbation]` and `[tolerances]`
/// sections: (key, problem) of the first value out of them.
fn check_sections(spec: &ScenarioFile) -> Result<(), (String, String)> {
    if let Some(m) = &spec.mismatch {
        let (lo, hi) = MISMATCH_FACTOR_RANGE;
        let factor_ok = |v: f64| v.is_finite() && (lo..=hi).contains(&v);
        for (key, v) in [
            ("mismatch.mass", m.mass),
            ("mismatch.inertia", m.inertia),
            ("mismatch.com", m.com),
        ] {
            if !factor_ok(v) {
                return Err((
                    key.into(),
                    format!("scale factor must be in [{lo}, {hi}], got {v}"),
                ));
            }
        }
        for (k, v) in m.detect.iter().enumerate() {
            if !factor_ok(*v) {
                return Err((
                    format!("mismatch.detect[{k}]"),
                    format!("scale factor must be in [{lo}, {hi}], got {v}"),
                ));
            }
        }
    }
    if let Some(d) = &spec.drop {
        check_drop(d).map_err(|(key, problem)| (format!("drop.{key}"), problem))?;
    }
    if let Some(d) = &spec.sensitivity {
        super::sensitivity::check(d)
            .map_err(|(key, problem)| (format!("sensitivity.{key}"), problem))?;
    }
    if let Some(p) = &spec.perturbation {
        let v = &p.joint_velocity;
        if v.len() != 12 {
            return Err((
                "perturbation.joint_velocity".into(),
                format!("need 12 values, got {}", v.len()),
            ));
        }
        if let Some((k, x)) = v
            .iter()
            .enumerate()
            .find(|(_, x)| !(x.is_finite() && x.abs() <= MAX_PUSH))
        {
            return Err((
                format!("perturbation.joint_velocity[{k}]"),
                format!("{x} is not a finite rate within ±{MAX_PUSH} rad/s"),
            ));
        }
    }
    let known = crate::validate::metrics::metric_names();
    if !spec.expect_fail.is_empty() && spec.expect != Expect::Fail {
        return Err((
            "expect_fail".into(),
            "only meaningful with expect = \"fail\"".into(),
        ));
    }
    for (i, k) in spec.judge.iter().flatten().enumerate() {
        if !known.iter().any(|m| m == k) {
            return Err((
                format!("judge[{i}]"),
                format!(
                    "unknown metric `{k}`; the metrics are: {}",
                    known.join(", ")
                ),
            ));
        }
    }
    for (k, m) in spec.expect_fail.iter().enumerate() {
        if !known.iter().any(|x| x == m) {
            return Err((
                format!("expect_fail[{k}]"),
                format!(
                    "`{m}` is not a metric; the metrics are: {}",
                    known.join(", ")
                ),
            ));
        }
        // With a calibration file the tolerances are read at run time; a metric it does not
        // bound gives no verdict, and the scenario is then not as expected.
        if spec.calibration.is_none() && !spec.tolerances.contains_key(m) {
            return Err((
                format!("expect_fail[{k}]"),
                format!("`{m}` has no tolerance in [tolerances], so no verdict on it can fail"),
            ));
        }
    }
    if let Some(c) = &spec.calibration {
        if c.extension().and_then(|e| e.to_str()) != Some("toml") {
            return Err((
                "calibration".into(),
                format!("`{}` must name a .toml file", c.display()),
            ));
        }
    }
    for (k, v) in &spec.tolerances {
        if !known.iter().any(|m| m == k) {
            return Err((
                format!("tolerances.{k}"),
                format!("unknown metric; the metrics are: {}", known.join(", ")),
            ));
        }
        if !(v.is_finite() && *v >= 0.0) {
            return Err((
                format!("tolerances.{k}"),
                format!("must be a non-negative number, got {v}"),
            ));
        }
    }
    Ok(())
}

/// Bounds of a drop test: (field, problem) of the first value out of them.
fn check_drop(d: &DropSpec) -> Result<(), (&'static str, String)> {
    if !(1..=1000).contains(&d.states) {
        return Err(("states", format!("must be in 1..=1000, got {}", d.states)));
    }
    let [lo, hi] = d.approach_speed;
    if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi && hi <= 10.0) {
        return Err((
            "approach_speed",
            format!("need 0 < lowest ≤ highest ≤ 10 m/s, got [{lo}, {hi}]"),
        ));
    }
    for (key, v, max) in [
        ("tangential_speed", d.tangential_speed, 10.0),
        ("joint_rate", d.joint_rate, 100.0),
        ("posture_spread", d.posture_spread, 0.2),
    ] {
        if !(v.is_finite() && (0.0..=max).contains(&v)) {
            return Err((key, format!("must be in [0, {max}], got {v}")));
        }
    }
    if !(d.flight.is_finite() && d.flight > 0.0 && d.flight <= 1.0) {
        return Err(("flight", format!("must be in (0, 1] s, got {}", d.flight)));
    }
    let [lo, hi] = d.rise_speed;
    // Free fall over the flight takes g·flight from the rise; the old stance foot must still
    // move up at the landing.
    let fall = 9.81 * d.flight;
    if !(lo.is_finite() && hi.is_finite() && fall < lo && lo <= hi && hi <= 10.0) {
        return Err((
            "rise_speed",
            format!(
                "need g·flight = {fall:.3} < lowest ≤ highest ≤ 10 m/s (the old stance foot \
                 must still rise at the landing), got [{lo}, {hi}]"
            ),
        ));
    }
    Ok(())
}

/// Accepted model-mismatch scale factors (mass, inertia, centre of mass, `detect`).
pub const MISMATCH_FACTOR_RANGE: (f64, f64) = (0.01, 100.0);
/// Largest |initial joint-rate perturbation| (rad/s).
pub const MAX_PUSH: f64 = 100.0;

/// A scenario name is its report directory's name: letters, digits, `_` and `-`, not empty, at
/// most 100 characters (so a report can never be written outside the report root).
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty (it names the report directory)".into());
    }
    if name.len() > 100 {
        return Err(format!("{} characters, at most 100", name.len()));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(format!(
            "`{name}` contains `{}`: a name is letters, digits, `_` and `-` (it names the report directory)",
            c.escape_default()
        ));
    }
    Ok(())
}

/// Scenarios of one run must have different names (each writes `<root>/<name>/`).
pub fn check_unique_names(scenarios: &[Scenario]) -> Result<(), ScenarioError> {
    for (i, a) in scenarios.iter().enumerate() {
        if let Some(b) = scenarios[..i].iter().find(|b| b.spec.name == a.spec.name) {
            return Err(ScenarioError::Invalid {
                file: a.path.display().to_string(),
                key: "name".into(),
                problem: format!(
                    "`{}` is also the name of {}: each scenario writes the report directory of its name",
                    a.spec.name,
                    b.path.display()
                ),
            });
        }
    }
    Ok(())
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
    /// The calibration file the scenario names, resolved against its file.
    pub calibration_path: Option<PathBuf>,
    /// Its contents (`None`: not written yet).
    pub calibration: Option<super::calibrate::Calibration>,
    /// Tolerances calibrated in memory from this run's clean model (`gaitlab validate
    /// --robot`): the run sets them from its own metrics and floors before judging.
    pub self_calibrate: bool,
}

impl Scenario {
    /// Every file of `paths` loaded, in order; the first that cannot be is the error.
    pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Scenario>, ScenarioError> {
        paths.iter().map(|p| Scenario::load(p)).collect()
    }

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
        if let Err(problem) = check_name(&spec.name) {
            return Err(bad("name", problem));
        }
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
            (Some(_), None) if spec.gait.swing_clearance.is_some() => {
                return Err(bad(
                    "gait.swing_clearance",
                    "only meaningful when the gait is planned (`ts`)".into(),
                ))
            }
            (Some(_), None) if spec.gait.constraints.is_some() => {
                return Err(bad(
                    "gait.constraints",
                    "only meaningful when the gait is planned (`ts`)".into(),
                ))
            }
            (Some(_), None) if spec.gait.speed.is_some() => {
                return Err(bad(
                    "gait.speed",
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
        if let Some(ts) = spec.gait.ts {
            let settings = crate::gait::GaitSettings {
                ts,
                ..Default::default()
            };
            settings.validate().map_err(|e| bad("gait.ts", e.problem))?;
        }
        if let Some(v) = spec.gait.speed {
            crate::plan::check_speed(v).map_err(|e| bad("gait.speed", e))?;
        }
        if let Some(c) = spec.gait.swing_clearance {
            if !(c.is_finite() && c >= 0.0) {
                return Err(bad(
                    "gait.swing_clearance",
                    format!("must be ≥ 0 (m), got {c}"),
                ));
            }
        }
        let s = &spec.sim;
        positive("sim.dt", s.dt)?;
        positive("sim.impact_dt", s.impact_dt)?;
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
        use crate::sim::settings::{MAX_CONTACT_DT, MIN_DT};
        if let Some(dt) = s.dt {
            if dt > MAX_CONTACT_DT {
                return Err(bad(
                    "sim.dt",
                    format!("{dt} s is too coarse for contact (at most {MAX_CONTACT_DT} s)"),
                ));
            }
        }
        for (k, dt) in spec.convergence.iter().enumerate() {
            if !(dt.is_finite() && *dt >= MIN_DT && *dt <= MAX_CONTACT_DT) {
                return Err(bad(
                    &format!("convergence[{k}]"),
                    format!("time step must be in [{MIN_DT:e}, {MAX_CONTACT_DT}] s, got {dt}"),
                ));
            }
        }
        check_sections(&spec).map_err(|(key, problem)| bad(&key, problem))?;
        let calibration_path = spec.calibration.as_ref().map(|c| base.join(c));
        let calibration = match &calibration_path {
            Some(c) => super::calibrate::Calibration::load(c)
                .map_err(|e| bad("calibration", e.to_string()))?,
            None => None,
        };
        let scn = Scenario {
            path: path.to_path_buf(),
            robot_path: spec.robot.as_ref().map(|r| base.join(r)),
            gait_path: spec.gait.file.as_ref().map(|g| base.join(g)),
            calibration_path,
            calibration,
            self_calibrate: false,
            spec,
        };
        // A verdict `expect_fail` names must exist: a tolerance in [tolerances] or in the
        // calibration file (checked here once that file is read; a file not written yet leaves
        // the scenario without tolerances, which fails with the calibrate hint).
        if scn.calibration.is_some() {
            let t = scn.tolerances();
            if let Some((k, m)) = scn
                .spec
                .expect_fail
                .iter()
                .enumerate()
                .find(|(_, m)| !t.contains_key(*m))
            {
                return Err(bad(
                    &format!("expect_fail[{k}]"),
                    format!("`{m}` has no tolerance in [tolerances] or the calibration file, so no verdict on it can fail"),
                ));
            }
        }
        // Every simulator bound (friction, gains, half steps, …) as the replay will check it,
        // with the largest friction ratio a plan can need standing in for the plan's.
        // Gains at SPEJBL's size: the robot is not loaded yet; scaled defaults stay far inside the
        // bounds for any biped (k_p ≤ 1e6 N·m/rad is a 7-tonne robot with 3 m legs).
        let unit = crate::kinematics::size::Size {
            length: 1.0,
            width: 1.0,
            mass: 1.0,
        };
        scn.sim_settings(1.0, &unit)
            .validate()
            .map_err(|e| match e {
                crate::sim::SimError::Settings { field, problem } => {
                    bad(&format!("sim.{field}"), problem)
                }
                other => bad("sim", other.to_string()),
            })?;
        Ok(scn)
    }

    /// The simulator settings of the scenario: the harness defaults with the `[sim]` keys
    /// applied; `plan_friction_ratio` (the largest |F_t|/F_n the plan needs) scales
    /// `friction_fraction_of_plan`.
    /// The defaults are scaled to the robot's `size` ([`SimSettings::scaled`]); `[sim]` keys
    /// are absolute.
    pub fn sim_settings(
        &self,
        plan_friction_ratio: f64,
        size: &crate::kinematics::size::Size,
    ) -> SimSettings {
        self.spec.sim.settings(plan_friction_ratio, size)
    }

    /// The tolerances the scenario is judged with: its calibration's (only the `judge` metrics
    /// when it lists them), each overridden by a hand-written `[tolerances]` entry.
    pub fn tolerances(&self) -> BTreeMap<String, f64> {
        let mut t: BTreeMap<String, f64> = match &self.calibration {
            Some(c) => c
                .tolerances
                .iter()
                .filter(|(k, _)| self.spec.judge.as_ref().is_none_or(|j| j.contains(k)))
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            None => BTreeMap::new(),
        };
        t.extend(self.spec.tolerances.iter().map(|(k, v)| (k.clone(), *v)));
        t
    }

    /// Whether `gaitlab calibrate` writes this scenario's calibration file: it names one, and
    /// it is the clean scenario of that file (its `name` is the file's stem; no mismatch, no
    /// push).
    pub fn is_calibration_source(&self) -> bool {
        let stem = self
            .calibration_path
            .as_deref()
            .and_then(|p| p.file_stem())
            .and_then(|s| s.to_str());
        stem == Some(self.spec.name.as_str())
            && self.spec.mismatch.is_none()
            && self.spec.perturbation.is_none()
    }

    /// How to calibrate the scenario (the hint `validate` prints when it has no tolerances).
    pub fn calibrate_hint(&self) -> String {
        let file = self.path.display();
        match &self.calibration_path {
            Some(c) if self.is_calibration_source() => format!(
                "{file} has no tolerances: its calibration file {} does not exist yet; write it with `gaitlab calibrate {file}`",
                c.display()
            ),
            Some(c) => format!(
                "{file} has no tolerances: it is judged with {}, which does not exist yet; write it with `gaitlab calibrate` on the clean scenario named `{}`",
                c.display(),
                c.file_stem().and_then(|s| s.to_str()).unwrap_or("?")
            ),
            None => format!(
                "{file} has no tolerances: add `calibration = \"calibration/{name}.toml\"` to it and run `gaitlab calibrate {file}` (tolerances from the simulator's floor and the clean model's error)",
                name = self.spec.name
            ),
        }
    }

    /// Resolves the mismatch link to an index, checking it exists on `robot`.
    pub fn mismatch_link(
        &self,
        robot: &crate::model::Robot,
    ) -> Result<Option<usize>, ScenarioError> {
        let Some(m) = &self.spec.mismatch else {
            return Ok(None);
        };
        m.link
            .index(robot)
            .map(Some)
            .map_err(|problem| ScenarioError::Invalid {
                file: self.path.display().to_string(),
                key: "mismatch.link".into(),
                problem,
            })
    }
}
