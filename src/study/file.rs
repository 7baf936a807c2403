//! Study files (`studies/*.toml`): the base (robot, planner settings, replay settings, model
//! mismatch, push), what varies and how, and what each point does. Unknown keys, unknown paths,
//! empty ranges and values the robot, the planner or the replay would refuse are rejected with
//! the file, the field and the problem — for every point, before any work.

use super::apply::{gait_keys, pin, Change, Config, Kind, MismatchSpec, PushSpec, Target, Value};
use super::points::{point_set, Design, Point, Spec, Variable};
use super::StudyError;
use crate::fingerprint::Fingerprint;
use crate::gait::{GaitKey, GaitSettings};
use crate::model::{Robot, NJ};
use crate::plan::reference::PlannedGait;
use crate::robot_file::RobotFile;
use crate::validate::scenario::{check_name, Mismatch, SimSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What each point does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Plan the optimal gait.
    Plan,
    /// Plan it, and replay every feasible plan in rapier.
    PlanAndValidate,
    /// Replay one gait (a gait directory, or the base plan) on every point.
    Validate,
}

impl Action {
    pub fn plans(self) -> bool {
        self != Action::Validate
    }
    pub fn validates(self) -> bool {
        self != Action::Plan
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyToml {
    name: String,
    #[serde(default)]
    description: String,
    robot: Option<PathBuf>,
    action: Action,
    #[serde(default)]
    design: Design,
    samples: Option<usize>,
    seed: Option<u64>,
    block: Option<usize>,
    #[serde(default)]
    gait: toml::Table,
    #[serde(default)]
    sim: SimSpec,
    mismatch: Option<Mismatch>,
    perturbation: Option<PushToml>,
    #[serde(default)]
    tolerances: BTreeMap<String, f64>,
    #[serde(default)]
    vary: Vec<VaryToml>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PushToml {
    joint_velocity: Option<Vec<f64>>,
    direction: Option<String>,
    size: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VaryToml {
    name: Option<String>,
    path: toml::Value,
    values: Option<toml::Value>,
    scale: Option<toml::Value>,
}

/// Points per block when the study file does not say: planning points warm-start along a block
/// of 8; replay-only points are independent (blocks of 1).
pub const DEFAULT_BLOCK: usize = 8;
/// Iteration cap of each plan (a cap, not a time limit, so that a study is reproducible).
pub const DEFAULT_MAX_ITER: usize = 150;

/// A loaded, checked study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file as given.
    pub path: PathBuf,
    /// Its file name (what the outputs record: the same whatever directory the run starts in).
    pub file_name: String,
    pub name: String,
    pub description: String,
    pub action: Action,
    pub design: Design,
    pub samples: usize,
    pub seed: u64,
    /// Whether the study file gives `seed` (otherwise [`DEFAULT_SEED`] is used).
    pub seed_given: bool,
    pub block: usize,
    /// The robot as the study file names it (`SPEJBL` when embedded).
    pub robot_label: String,
    pub base_robot: Robot,
    pub base: Config,
    /// The gait a `validate` study replays (`None`: the base plan).
    pub gait: Option<PlannedGait>,
    pub gait_label: Option<String>,
    pub max_iter: usize,
    /// The planner settings the study sets (`[gait]` keys, varied ones): the others follow the
    /// point's robot ([`GaitSettings::for_robot`]).
    pub pinned: Vec<GaitKey>,
    /// Push in a random direction per point.
    pub random_push: bool,
    pub tolerances: BTreeMap<String, f64>,
    pub variables: Vec<Variable>,
    /// Hash of the study file, the base robot and the replayed gait.
    pub hash: String,
}

/// How often (in points) [`Study::load_with_progress`] reports its progress.
pub const CHECK_PROGRESS_EVERY: usize = 1000;

impl Study {
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        Study::load_with_progress(path, &|_, _| {})
    }

    /// [`load`](Study::load), calling `progress(checked, total)` while it checks the points
    /// (every [`CHECK_PROGRESS_EVERY`] points and at the end): checking 10⁵ points takes
    /// seconds.
    pub fn load_with_progress(
        path: &Path,
        progress: &dyn Fn(usize, usize),
    ) -> Result<Study, StudyError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            file: file.clone(),
            source,
        })?;
        Study::parse_with_progress(&text, path, progress)
    }

    /// Parses and checks a study file (`path` names it in errors and resolves its relative
    /// paths); checks every point.
    pub fn parse(text: &str, path: &Path) -> Result<Study, StudyError> {
        Study::parse_with_progress(text, path, &|_, _| {})
    }

    /// [`parse`](Study::parse) with the progress of the point check (see
    /// [`load_with_progress`](Study::load_with_progress)). The check stops at the first bad
    /// point; its error names the point's index and values.
    pub fn parse_with_progress(
        text: &str,
        path: &Path,
        progress: &dyn Fn(usize, usize),
    ) -> Result<Study, StudyError> {
        let file = path.display().to_string();
        let raw: StudyToml = toml::from_str(text).map_err(|e| StudyError::Parse {
            file: file.clone(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let bad = |field: &str, problem: String| StudyError::Invalid {
            file: file.clone(),
            field: field.to_string(),
            problem,
        };
        check_name(&raw.name).map_err(|p| bad("name", p))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let gait = GaitBase::parse(&raw.gait, dir).map_err(|(f, p)| bad(&f, p))?;
        if gait.file.is_some() && raw.action != Action::Validate {
            return Err(bad(
                "gait.file",
                "a given gait is replayed by `action = \"validate\"` only".into(),
            ));
        }
        if gait.file.is_some() && raw.robot.is_some() {
            return Err(bad(
                "robot",
                "the gait directory (`gait.file`) holds its robot; give one of them".into(),
            ));
        }
        let (base_robot, robot_label, planned, gait_label) =
            base_robot(&gait, &raw.robot, dir, &file)?;
        // The planner's defaults for this robot, with the `[gait]` keys over them.
        let mut pinned: Vec<GaitKey> = gait.keys.keys().filter_map(|k| GaitKey::parse(k)).collect();
        let mut settings = pin(
            &GaitSettings::for_robot(&base_robot),
            &gait.settings,
            &pinned,
        );
        if let Some(g) = &planned {
            settings.ts = crate::sim::Reference::ts(g);
            pinned.push(GaitKey::Ts);
        }
        settings
            .validate()
            .map_err(|e| bad(&format!("gait.{}", e.field), e.problem))?;
        let mismatch = match &raw.mismatch {
            Some(m) => Some(mismatch_spec(m, &base_robot).map_err(|(f, p)| bad(&f, p))?),
            None => None,
        };
        let (push, random_push) = match &raw.perturbation {
            Some(p) => {
                let (s, r) = push_spec(p).map_err(|(f, p)| bad(&f, p))?;
                (Some(s), r)
            }
            None => (None, false),
        };
        if raw.action == Action::Plan
            && (raw.mismatch.is_some() || raw.perturbation.is_some() || !raw.tolerances.is_empty())
        {
            return Err(bad(
                "action",
                "`plan` does not replay: [mismatch], [perturbation] and [tolerances] need `plan_and_validate` or `validate`".into(),
            ));
        }
        check_tolerances(&raw.tolerances).map_err(|(f, p)| bad(&f, p))?;
        let base = Config {
            robot: RobotFile::from_robot(&base_robot),
            settings,
            speed: gait.speed,
            sim: raw.sim.clone(),
            mismatch,
            push,
        };
        let (samples, seed) = sampling(&raw, random_push).map_err(|(f, p)| bad(&f, p))?;
        let variables = variables(&raw, &base_robot, &base).map_err(|(f, p)| bad(&f, p))?;
        let block = match raw.block {
            Some(0) => return Err(bad("block", "at least 1 point per block".into())),
            Some(b) => b,
            None if raw.action.plans() => DEFAULT_BLOCK,
            None => 1,
        };
        let mut fp = Fingerprint::new();
        fp.add(text.as_bytes());
        fp.add(base_robot.to_toml().as_bytes());
        if let Some(g) = &planned {
            fp.add(
                &g.params
                    .iter()
                    .flat_map(|x| x.to_le_bytes())
                    .collect::<Vec<u8>>(),
            );
        }
        let study =
            Study {
                path: path.to_path_buf(),
                file_name: path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| file.clone()),
                name: raw.name,
                description: raw.description,
                action: raw.action,
                design: raw.design,
                samples,
                seed,
                seed_given: raw.seed.is_some(),
                block,
                robot_label,
                base_robot,
                base,
                gait: planned,
                gait_label,
                max_iter: gait.max_iter,
                pinned: {
                    pinned.extend(variables.iter().flat_map(|v| &v.targets).filter_map(
                        |t| match t {
                            Target::Gait(k) => Some(*k),
                            _ => None,
                        },
                    ));
                    pinned.sort();
                    pinned.dedup();
                    pinned
                },
                random_push,
                tolerances: raw.tolerances,
                variables,
                hash: fp.hex(),
            };
        let points = study.points()?;
        for (k, p) in points.iter().enumerate() {
            if k % CHECK_PROGRESS_EVERY == 0 {
                progress(k, points.len());
            }
            study.build(p).map_err(|(f, problem)| bad(&f, problem))?;
        }
        progress(points.len(), points.len());
        Ok(study)
    }

    /// The study's points in their fixed order.
    pub fn points(&self) -> Result<Vec<Point>, StudyError> {
        point_set(
            self.design,
            &self.variables,
            self.samples,
            self.seed,
            self.block,
        )
        .map_err(|problem| StudyError::Invalid {
            file: self.path.display().to_string(),
            field: if self.design == Design::Random {
                "samples"
            } else {
                "vary"
            }
            .into(),
            problem,
        })
    }

    /// The base configuration with a point's values applied (variables in file order).
    pub fn config(&self, values: &[Value]) -> Result<Config, (String, String)> {
        let mut c = self.base.clone();
        let signs = &self.base_robot.exchange_signs;
        for (i, (var, value)) in self.variables.iter().zip(values).enumerate() {
            let change = match (var.kind, value) {
                (Kind::Value, v) => Change::Set(v.clone()),
                (Kind::Scale, Value::Num(f)) => Change::Scale(*f),
                (Kind::Scale, Value::Text(t)) => {
                    return Err((format!("vary[{i}].scale"), format!("`{t}` is not a factor")))
                }
            };
            for (t, path) in var.targets.iter().zip(&var.paths) {
                t.apply(&mut c, &change, signs).map_err(|p| {
                    (
                        format!("vary[{i}].path"),
                        format!("`{path}` = {value}: {p}"),
                    )
                })?;
            }
        }
        Ok(c)
    }
}

/// The base robot, as the study file names it, and the gait a `validate` study replays (its
/// gait directory holds its robot).
#[allow(clippy::type_complexity)]
fn base_robot(
    gait: &GaitBase,
    robot: &Option<PathBuf>,
    dir: &Path,
    file: &str,
) -> Result<(Robot, String, Option<PlannedGait>, Option<String>), StudyError> {
    Ok(match &gait.file {
        Some(g) => {
            let (pg, _) = PlannedGait::load(&dir.join(g)).map_err(|e| StudyError::Gait {
                file: file.to_string(),
                source: Box::new(e),
            })?;
            (
                pg.robot.clone(),
                pg.robot.name.clone(),
                Some(pg),
                Some(g.display().to_string()),
            )
        }
        None => match robot {
            Some(r) => (
                Robot::load(&dir.join(r))?,
                r.display().to_string(),
                None,
                None,
            ),
            None => (Robot::spejbl(), "SPEJBL".to_string(), None, None),
        },
    })
}

/// The seed of a study file that gives none.
pub const DEFAULT_SEED: u64 = 0;

/// `samples` and `seed`: a random design draws `samples` points from `seed`; a random push
/// direction also uses the seed.
fn sampling(raw: &StudyToml, random_push: bool) -> Result<(usize, u64), (String, String)> {
    let bad = |f: &str, p: &str| Err((f.to_string(), p.to_string()));
    match (raw.design, raw.samples, raw.seed) {
        (Design::Random, Some(n), s) => Ok((n, s.unwrap_or(DEFAULT_SEED))),
        (Design::Random, None, _) => bad("samples", "a random design needs `samples = N`"),
        (_, Some(_), _) => bad("samples", "only a random design draws samples"),
        (_, None, Some(_)) if !random_push => bad(
            "seed",
            "only a random design (or a random push direction) uses a seed",
        ),
        (_, None, s) => Ok((0, s.unwrap_or(DEFAULT_SEED))),
    }
}

/// The `[[vary]]` tables, each checked, their names unique.
fn variables(
    raw: &StudyToml,
    robot: &Robot,
    base: &Config,
) -> Result<Vec<Variable>, (String, String)> {
    if raw.vary.is_empty() {
        return Err((
            "vary".into(),
            "a study varies at least one input ([[vary]] tables)".into(),
        ));
    }
    let mut out: Vec<Variable> = Vec::new();
    for (i, v) in raw.vary.iter().enumerate() {
        let var = variable(v, i, raw.design, robot, base)?;
        if let Some(j) = out.iter().position(|w| w.name == var.name) {
            return Err((
                format!("vary[{i}].name"),
                format!(
                    "`{}` is also the name of vary[{j}]: the names are the table's columns",
                    var.name
                ),
            ));
        }
        out.push(var);
    }
    Ok(out)
}

/// `[gait]`: planner settings (any [`GaitSettings`] key), `speed`, `file` (the gait a
/// `validate` study replays) and `max_iter`.
struct GaitBase {
    /// The defaults with the keys the file gives.
    settings: GaitSettings,
    /// Those keys.
    keys: toml::Table,
    speed: Option<f64>,
    file: Option<PathBuf>,
    max_iter: usize,
}

impl GaitBase {
    fn parse(t: &toml::Table, _dir: &Path) -> Result<GaitBase, (String, String)> {
        let mut rest = t.clone();
        let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        let speed = match rest.remove("speed") {
            Some(v) => {
                let s =
                    num(&v).ok_or(("gait.speed".to_string(), format!("`{v}` is not a number")))?;
                crate::plan::check_speed(s).map_err(|p| ("gait.speed".to_string(), p))?;
                Some(s)
            }
            None => None,
        };
        let file = match rest.remove("file") {
            Some(toml::Value::String(s)) => Some(PathBuf::from(s)),
            Some(v) => return Err(("gait.file".into(), format!("`{v}` is not a path"))),
            None => None,
        };
        let max_iter = match rest.remove("max_iter") {
            Some(toml::Value::Integer(n)) if (1..=10_000).contains(&n) => n as usize,
            Some(v) => {
                return Err((
                    "gait.max_iter".into(),
                    format!("must be a whole number in 1..=10000, got {v}"),
                ))
            }
            None => DEFAULT_MAX_ITER,
        };
        if file.is_some() && !rest.is_empty() {
            let keys: Vec<&String> = rest.keys().collect();
            return Err((
                "gait".into(),
                format!("a given gait (`file`) brings its settings; remove {keys:?}"),
            ));
        }
        let keys = rest.clone();
        let settings: GaitSettings =
            toml::Value::Table(rest)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    (
                        "gait".to_string(),
                        format!(
                            "{} (the keys are: {}, file, max_iter)",
                            e.message(),
                            gait_keys().join(", ")
                        ),
                    )
                })?;
        Ok(GaitBase {
            settings,
            keys,
            speed,
            file,
            max_iter,
        })
    }
}

/// `[mismatch]`, the scenario file's section but for its `detect` search (a study varies
/// `mismatch.mass` instead).
fn mismatch_spec(m: &Mismatch, robot: &Robot) -> Result<MismatchSpec, (String, String)> {
    if !m.detect.is_empty() {
        return Err((
            "mismatch.detect".into(),
            "a scenario's detection search; a study varies `mismatch.mass` instead".into(),
        ));
    }
    let link = m
        .link
        .index(robot)
        .map_err(|p| ("mismatch.link".into(), p))?;
    Ok(MismatchSpec {
        side: m.side,
        link,
        mass: m.mass,
        inertia: m.inertia,
        com: m.com,
    })
}

/// `[perturbation]`: `joint_velocity` (12 rad/s) or `direction = "random"`, and `size`.
fn push_spec(p: &PushToml) -> Result<(PushSpec, bool), (String, String)> {
    let random = match p.direction.as_deref() {
        None => false,
        Some("random") => true,
        Some(d) => {
            return Err((
                "perturbation.direction".into(),
                format!("`{d}`: the only direction is \"random\" (or give `joint_velocity`)"),
            ))
        }
    };
    let jv = match (&p.joint_velocity, random) {
        (Some(_), true) => {
            return Err((
                "perturbation".into(),
                "give `joint_velocity` or `direction = \"random\"`, not both".into(),
            ))
        }
        (None, false) => {
            return Err((
                "perturbation".into(),
                "give `joint_velocity` (12 rad/s) or `direction = \"random\"`".into(),
            ))
        }
        (Some(v), false) => {
            if v.len() != NJ {
                return Err((
                    "perturbation.joint_velocity".into(),
                    format!("need 12 values, got {}", v.len()),
                ));
            }
            Some(std::array::from_fn(|j| v[j]))
        }
        (None, true) => None,
    };
    Ok((
        PushSpec {
            joint_velocity: jv,
            size: p.size,
        },
        random,
    ))
}

fn check_tolerances(t: &BTreeMap<String, f64>) -> Result<(), (String, String)> {
    let known = crate::validate::metrics::metric_names();
    for (k, v) in t {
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

/// One `[[vary]]` table.
fn variable(
    v: &VaryToml,
    i: usize,
    design: Design,
    robot: &Robot,
    base: &Config,
) -> Result<Variable, (String, String)> {
    let field = |f: &str| format!("vary[{i}].{f}");
    let paths: Vec<String> = match &v.path {
        toml::Value::String(s) => vec![s.clone()],
        toml::Value::Array(a) if !a.is_empty() => a
            .iter()
            .map(|x| x.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or((
                field("path"),
                "a path or a list of paths (strings)".to_string(),
            ))?,
        _ => {
            return Err((
                field("path"),
                "a path or a non-empty list of paths (strings)".into(),
            ))
        }
    };
    let targets: Vec<Target> = paths
        .iter()
        .map(|p| Target::parse(p, robot))
        .collect::<Result<_, _>>()
        .map_err(|p| (field("path"), p))?;
    let (kind, spec_value, key) = match (&v.values, &v.scale) {
        (Some(x), None) => (Kind::Value, x, "values"),
        (None, Some(x)) => (Kind::Scale, x, "scale"),
        _ => {
            return Err((
                field("values"),
                "give `values` or `scale` (factors of the base value), one of them".into(),
            ))
        }
    };
    let spec = parse_spec(spec_value, design).map_err(|p| (field(key), p))?;
    if kind == Kind::Scale {
        let factors_ok = match &spec {
            Spec::List(l) => l.iter().all(|x| matches!(x, Value::Num(_))),
            _ => true,
        };
        if !factors_ok {
            return Err((field("scale"), "scale factors are numbers".into()));
        }
    } else if let Some(t) = targets.iter().find(|t| !t.is_scalar()) {
        let _ = t;
        return Err((
            field("values"),
            "a vector or tensor (com, inertia) can only be scaled: use `scale`".into(),
        ));
    }
    // The base value: 1 for a factor; the base's value (the same at every path) otherwise.
    let base_value = match kind {
        Kind::Scale => Value::Num(1.0),
        Kind::Value => {
            let vals: Vec<Result<Value, String>> = targets.iter().map(|t| t.get(base)).collect();
            match vals.first() {
                Some(Ok(first)) if vals.iter().all(|v| v.as_ref().ok() == Some(first)) => {
                    first.clone()
                }
                // A base with no single value (a speed not imposed, different values at the
                // paths): one-at-a-time needs it, the other designs do not.
                _ if design == Design::OneAtATime => {
                    let why = vals
                        .iter()
                        .find_map(|v| v.as_ref().err().cloned())
                        .unwrap_or_else(|| {
                            "its paths hold different values in the base".to_string()
                        });
                    return Err((
                        field("values"),
                        format!("one at a time needs the base value: {why}; use `scale`"),
                    ));
                }
                _ => Value::Num(f64::NAN),
            }
        }
    };
    let name = match &v.name {
        Some(n) => n.clone(),
        None => paths.join("+"),
    };
    if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
        return Err((
            field("name"),
            format!(
                "`{name}` must be non-empty without commas, quotes or line breaks (a CSV column)"
            ),
        ));
    }
    Ok(Variable {
        name,
        paths,
        targets,
        kind,
        spec,
        base: base_value,
    })
}

/// `values`/`scale`: `"from:to:step"`, a list, or (random designs) `{ uniform = [a, b] }`,
/// `{ log_uniform = [a, b] }`, `{ normal = [mean, sd] }`.
fn parse_spec(v: &toml::Value, design: Design) -> Result<Spec, String> {
    let num = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
    match v {
        toml::Value::String(s) if s.contains(':') => {
            if design == Design::Random {
                return Err(format!(
                    "`{s}`: a random design draws from a distribution, e.g. {{ uniform = [a, b] }}"
                ));
            }
            Ok(Spec::List(
                parse_range(s)?.into_iter().map(Value::Num).collect(),
            ))
        }
        toml::Value::Array(a) => {
            if a.is_empty() {
                return Err("the list is empty".into());
            }
            let vals: Vec<Value> = a
                .iter()
                .map(|x| match x {
                    toml::Value::String(s) => Some(Value::Text(s.clone())),
                    x => num(x).map(Value::Num),
                })
                .collect::<Option<_>>()
                .ok_or("a list of numbers (or of names)")?;
            if let Some(x) = vals
                .iter()
                .find(|x| x.num().is_some_and(|n| !n.is_finite()))
            {
                return Err(format!("{x} is not a finite number"));
            }
            Ok(Spec::List(vals))
        }
        toml::Value::Table(t) if design == Design::Random => {
            let [(k, val)] = t.iter().collect::<Vec<_>>()[..] else {
                return Err("one distribution: { uniform = [a, b] }, { log_uniform = [a, b] } or { normal = [mean, sd] }".into());
            };
            let pair = val
                .as_array()
                .filter(|a| a.len() == 2)
                .and_then(|a| Some((num(&a[0])?, num(&a[1])?)))
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .ok_or(format!("`{k}` takes two finite numbers, [a, b]"))?;
            let (a, b) = pair;
            match k.as_str() {
                "uniform" if a < b => Ok(Spec::Uniform(a, b)),
                "log_uniform" if 0.0 < a && a < b => Ok(Spec::LogUniform(a, b)),
                "normal" if b > 0.0 => Ok(Spec::Normal(a, b)),
                "uniform" | "log_uniform" => Err(format!(
                    "`{k} = [{a}, {b}]` is empty: need a < b{}",
                    if k == "log_uniform" { " and a > 0" } else { "" }
                )),
                "normal" => Err(format!(
                    "`normal = [{a}, {b}]`: the standard deviation must be > 0"
                )),
                _ => Err(format!(
                    "unknown distribution `{k}` (uniform, log_uniform, normal)"
                )),
            }
        }
        toml::Value::Table(_) => Err(
            "a distribution needs `design = \"random\"`; give a range \"from:to:step\" or a list"
                .into(),
        ),
        other => Err(format!(
            "`{other}`: give \"from:to:step\", a list{}",
            if design == Design::Random {
                " or a distribution"
            } else {
                ""
            }
        )),
    }
}

/// Most values of one range.
const MAX_RANGE: usize = 100_000;

/// `from:to:step`, inclusive (to within half a step); the step may be negative. The values are
/// rounded to the decimals written, so `1:0.4:-0.1` gives 0.7, not 0.7000000000000001.
pub fn parse_range(text: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [a, b, h] = parts[..] else {
        return Err(format!("`{text}`: expected from:to:step"));
    };
    let num = |s: &str| -> Result<f64, String> {
        s.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or(format!("`{text}`: `{s}` is not a finite number"))
    };
    let (x0, x1, step) = (num(a)?, num(b)?, num(h)?);
    if step == 0.0 {
        return Err(format!("`{text}`: the step must not be 0"));
    }
    let n = (x1 - x0) / step;
    if n < -0.5 {
        return Err(format!(
            "`{text}` is empty: from {x0} the step {step} moves away from {x1}"
        ));
    }
    let n = (n + 0.5).floor() as usize;
    if n >= MAX_RANGE {
        return Err(format!("`{text}` has more than {MAX_RANGE} values"));
    }
    let decimals = [a, b, h]
        .iter()
        .map(|s| match (s.contains(['e', 'E']), s.split_once('.')) {
            (true, _) => None,
            (false, Some((_, f))) => Some(f.len()),
            (false, None) => Some(0),
        })
        .try_fold(0usize, |m, d| d.map(|d| m.max(d)));
    Ok((0..=n)
        .map(|k| {
            let x = x0 + step * k as f64;
            match decimals {
                Some(d) if d <= 12 => {
                    let m = 10f64.powi(d as i32);
                    (x * m).round() / m
                }
                _ => x,
            }
        })
        .collect())
}
