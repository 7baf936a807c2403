//! Applying a study point's values: the paths a study varies (a robot-file value such as
//! `link.torso.mass`, `link[6].com[0]`, `foot.width`, `joint.right_knee.dq_max`; a planner
//! setting `gait.ts`, `gait.speed`, `gait.friction`, …; a replay setting `sim.friction`,
//! `sim.kp`, …; the model mismatch `mismatch.mass`; the push `perturbation.size`) and how a value
//! or a scale factor changes them in a [`Config`].
//!
//! The robot must stay left–right symmetric (the cyclic gait relabels the legs after each
//! impact), so a value of one leg changes its mirror partner too: link k and link 12 − k (the
//! mirrored centre of mass and inertia tensor, [`mirror_inertial`]), joint k and joint 13 − k
//! (limits through the exchange signs), DH row j and row 14 − j. `[*]` (or `.*`) addresses every
//! link or joint at once.

use crate::gait::{GaitKey, GaitSettings, Setting};
use crate::kinematics::chain_frames;
use crate::kinematics::mirror::mirror_inertial;
use crate::model::{Dh, Robot, NJ, NL};
use crate::robot_file::RobotFile;
use crate::validate::scenario::{MismatchSide, SimSpec};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A value of a varied input: a number, or a name (a categorical planner setting).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Num(f64),
    Text(String),
}

impl Value {
    pub fn num(&self) -> Option<f64> {
        match self {
            Value::Num(x) => Some(*x),
            Value::Text(_) => None,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Num(x) => write!(f, "{x}"),
            Value::Text(s) => f.write_str(s),
        }
    }
}

/// How a variable's numbers act on its paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The number is the new value.
    Value,
    /// The number multiplies the base value (1 = unchanged).
    Scale,
}

/// Which side of the comparison a model mismatch perturbs, on which link, by which factors.
#[derive(Debug, Clone, PartialEq)]
pub struct MismatchSpec {
    pub side: MismatchSide,
    pub link: usize,
    pub mass: f64,
    pub inertia: f64,
    pub com: f64,
}

/// The push at the start of a replay: added to the initial joint rates (rad/s).
#[derive(Debug, Clone, PartialEq)]
pub struct PushSpec {
    /// The direction and size given (`None`: a random direction per point).
    pub joint_velocity: Option<[f64; NJ]>,
    /// The Euclidean norm of the push (rad/s); rescales `joint_velocity` when both are given.
    pub size: Option<f64>,
}

/// Everything a study point can change.
#[derive(Debug, Clone)]
pub struct Config {
    pub robot: RobotFile,
    pub settings: GaitSettings,
    /// Imposed average speed (m/s).
    pub speed: Option<f64>,
    pub sim: SimSpec,
    pub mismatch: Option<MismatchSpec>,
    pub push: Option<PushSpec>,
}

/// Links or joints a robot path addresses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sel {
    One(usize),
    All,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkField {
    Mass,
    Com(Option<usize>),
    Inertia(Option<(usize, usize)>),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimitField {
    QMin,
    QMax,
    DqMax,
    TauMax,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DhField {
    Alpha,
    ThetaOffset,
    R,
    D,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimField {
    Dt,
    SolverIterations,
    Friction,
    FrictionFractionOfPlan,
    Kp,
    Kd,
    HalfSteps,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MismatchField {
    Mass,
    Inertia,
    Com,
}

/// A path a study varies, parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    Gravity,
    Foot(&'static str, Option<usize>),
    Link(Sel, LinkField),
    Limit(Sel, LimitField),
    /// DH row 0..12 (12 = frame 13) or all of them.
    Dh(Sel, DhField),
    /// A field of [`GaitSettings`], by its key.
    Gait(GaitKey),
    Speed,
    Sim(SimField),
    Mismatch(MismatchField),
    PushSize,
    PushComponent(usize),
}

/// A value change on a target.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    Set(Value),
    Scale(f64),
}

/// Splits `name[3]` into (`name`, Some(3)); `[*]` gives `usize::MAX`.
fn split_index(s: &str) -> Result<(&str, Vec<usize>), String> {
    let Some(open) = s.find('[') else {
        return Ok((s, Vec::new()));
    };
    let (head, mut rest) = s.split_at(open);
    let mut idx = Vec::new();
    while let Some(r) = rest.strip_prefix('[') {
        let close = r.find(']').ok_or_else(|| format!("`{s}`: unclosed `[`"))?;
        let inner = &r[..close];
        idx.push(if inner == "*" {
            usize::MAX
        } else {
            inner
                .parse::<usize>()
                .map_err(|_| format!("`{s}`: `[{inner}]` is not an index"))?
        });
        rest = &r[close + 1..];
    }
    if !rest.is_empty() {
        return Err(format!("`{s}`: unexpected `{rest}` after the index"));
    }
    Ok((head, idx))
}

/// The dotted components of a path, each with its indices.
fn components(path: &str) -> Result<Vec<(&str, Vec<usize>)>, String> {
    path.split('.').map(split_index).collect()
}

const FOOT_FIELDS: [&str; 4] = ["width", "length", "thickness", "center"];
const LINK_FIELDS: &str = "mass, com, com[i], inertia, inertia[i][j]";
const JOINT_FIELDS: &str = "q_min, q_max, dq_max, tau_max, alpha, theta_offset, r, d";
const SIM_FIELDS: &str =
    "dt, solver_iterations, friction, friction_fraction_of_plan, kp, kd, half_steps";

impl Target {
    /// Parses a path against the base robot (link and joint names) and the planner settings.
    pub fn parse(path: &str, robot: &Robot) -> Result<Target, String> {
        let parts = components(path)?;
        let unknown =
            |what: &str, known: &str| Err(format!("`{path}`: unknown {what}; known: {known}"));
        let Some((head, head_idx)) = parts.first().cloned() else {
            return Err("empty path".into());
        };
        let rest = &parts[1..];
        let no_index = |p: &(&str, Vec<usize>)| -> Result<(), String> {
            if p.1.is_empty() {
                Ok(())
            } else {
                Err(format!("`{path}`: `{}` takes no index", p.0))
            }
        };
        match head {
            "gravity" if rest.is_empty() && head_idx.is_empty() => Ok(Target::Gravity),
            "foot" => {
                let [(f, idx)] = rest else {
                    return unknown("foot field", &FOOT_FIELDS.join(", "));
                };
                let Some(&name) = FOOT_FIELDS.iter().find(|n| *n == f) else {
                    return unknown("foot field", &FOOT_FIELDS.join(", "));
                };
                match (name, idx.as_slice()) {
                    ("center", [i]) if *i < 2 => Ok(Target::Foot(name, Some(*i))),
                    ("center", _) => Err(format!("`{path}`: give `foot.center[0]` (y) or `foot.center[1]` (z)")),
                    (_, []) => Ok(Target::Foot(name, None)),
                    _ => Err(format!("`{path}`: `{name}` takes no index")),
                }
            }
            "link" | "joint" => {
                let names: Vec<&str> = if head == "link" {
                    robot.links.iter().map(|l| l.name.as_str()).collect()
                } else {
                    robot.joints.iter().map(|j| j.name.as_str()).collect()
                };
                let (sel, fields) = select(path, head, &head_idx, rest, &names)?;
                let [(field, idx)] = fields else {
                    return unknown(
                        &format!("{head} field"),
                        if head == "link" { LINK_FIELDS } else { JOINT_FIELDS },
                    );
                };
                if head == "link" {
                    link_target(path, sel, field, idx)
                } else {
                    no_index(&(field, idx.clone()))?;
                    joint_target(path, sel, field)
                }
            }
            "frame13" => {
                let [f] = rest else {
                    return unknown("frame13 field", "alpha, theta_offset, r, d");
                };
                no_index(f)?;
                match dh_field(f.0) {
                    Some(d) => Ok(Target::Dh(Sel::One(NJ), d)),
                    None => unknown("frame13 field", "alpha, theta_offset, r, d"),
                }
            }
            "gait" => {
                let [f] = rest else {
                    return unknown("gait setting", &gait_keys().join(", "));
                };
                no_index(f)?;
                if f.0 == "speed" {
                    return Ok(Target::Speed);
                }
                if let Some(k) = GaitKey::parse(f.0) {
                    Ok(Target::Gait(k))
                } else {
                    unknown("gait setting", &gait_keys().join(", "))
                }
            }
            "sim" => {
                let [f] = rest else {
                    return unknown("sim setting", SIM_FIELDS);
                };
                no_index(f)?;
                let field = match f.0 {
                    "dt" => SimField::Dt,
                    "solver_iterations" => SimField::SolverIterations,
                    "friction" => SimField::Friction,
                    "friction_fraction_of_plan" => SimField::FrictionFractionOfPlan,
                    "kp" => SimField::Kp,
                    "kd" => SimField::Kd,
                    "half_steps" => SimField::HalfSteps,
                    _ => return unknown("sim setting", SIM_FIELDS),
                };
                Ok(Target::Sim(field))
            }
            "mismatch" => {
                let [f] = rest else {
                    return unknown("mismatch factor", "mass, inertia, com");
                };
                no_index(f)?;
                match f.0 {
                    "mass" => Ok(Target::Mismatch(MismatchField::Mass)),
                    "inertia" => Ok(Target::Mismatch(MismatchField::Inertia)),
                    "com" => Ok(Target::Mismatch(MismatchField::Com)),
                    _ => unknown("mismatch factor", "mass, inertia, com"),
                }
            }
            "perturbation" => match rest {
                [("size", i)] if i.is_empty() => Ok(Target::PushSize),
                [("joint_velocity", i)] => match i.as_slice() {
                    [k] if *k < NJ => Ok(Target::PushComponent(*k)),
                    _ => Err(format!("`{path}`: give `perturbation.joint_velocity[k]`, k in 0..12")),
                },
                _ => unknown("perturbation field", "size, joint_velocity[k]"),
            },
            _ => unknown(
                "path",
                "gravity, foot.*, link.NAME.* or link[k].*, joint.NAME.* or joint[k].*, frame13.*, gait.*, sim.*, mismatch.*, perturbation.*",
            ),
        }
    }

    /// Whether the target holds a single number (a vector or tensor can only be scaled).
    pub fn is_scalar(&self) -> bool {
        !matches!(
            self,
            Target::Link(_, LinkField::Com(None)) | Target::Link(_, LinkField::Inertia(None))
        )
    }

    /// Whether the target addresses one robot-file value (not `[*]`, not a vector).
    pub fn is_single(&self) -> bool {
        self.is_scalar()
            && !matches!(
                self,
                Target::Link(Sel::All, _) | Target::Limit(Sel::All, _) | Target::Dh(Sel::All, _)
            )
    }

    /// The target's current value in `c` (for `[*]`: the first element's).
    pub fn get(&self, c: &Config) -> Result<Value, String> {
        let first = |s: Sel| match s {
            Sel::One(k) => k,
            Sel::All => 0,
        };
        let r = &c.robot;
        let n = |x: f64| Ok(Value::Num(x));
        match self {
            Target::Gravity => n(r.gravity),
            Target::Foot(f, i) => n(*foot_field(&mut r.clone(), f, *i)),
            Target::Link(s, f) => {
                let l = &r.link[first(*s)];
                match f {
                    LinkField::Mass => n(l.mass),
                    LinkField::Com(Some(i)) => n(l.com[*i]),
                    LinkField::Inertia(Some((i, j))) => n(l.inertia[*i][*j]),
                    _ => Err("a vector or tensor has no single value: vary it with `scale`".into()),
                }
            }
            Target::Limit(s, f) => {
                let j = &r.joint[first(*s)];
                n(match f {
                    LimitField::QMin => j.q_min,
                    LimitField::QMax => j.q_max,
                    LimitField::DqMax => j.dq_max,
                    LimitField::TauMax => j.tau_max,
                })
            }
            Target::Dh(s, f) => n(*dh_value(&mut r.clone(), first(*s), *f)),
            Target::Gait(key) => match c.settings.get(*key) {
                Setting::Num(x) => n(x),
                Setting::Text(t) => Ok(Value::Text(t)),
                Setting::Pair(p) => Err(format!(
                    "gait setting `{}` is {p:?}, not a single value",
                    key.name()
                )),
            },
            Target::Speed => c
                .speed
                .map(Value::Num)
                .ok_or_else(|| "no speed is imposed in the base (`[gait] speed`)".into()),
            Target::Sim(f) => n(sim_value(&c.sim, *f)),
            Target::Mismatch(f) => {
                let m = c
                    .mismatch
                    .as_ref()
                    .ok_or("needs a [mismatch] table (side, link)")?;
                n(match f {
                    MismatchField::Mass => m.mass,
                    MismatchField::Inertia => m.inertia,
                    MismatchField::Com => m.com,
                })
            }
            Target::PushSize => {
                let p = c.push.as_ref().ok_or("needs a [perturbation] table")?;
                match (p.size, p.joint_velocity) {
                    (Some(s), _) => n(s),
                    (None, Some(v)) => n(v.iter().map(|x| x * x).sum::<f64>().sqrt()),
                    (None, None) => Err("the [perturbation] gives no size".into()),
                }
            }
            Target::PushComponent(k) => {
                let p = c.push.as_ref().ok_or("needs a [perturbation] table")?;
                match p.joint_velocity {
                    Some(v) => n(v[*k]),
                    None => Err("the [perturbation] has a random direction: no components".into()),
                }
            }
        }
    }

    /// Applies `change` to `c`; `signs` are the base robot's leg-exchange signs.
    pub fn apply(&self, c: &mut Config, change: &Change, signs: &[f64; NJ]) -> Result<(), String> {
        match self {
            Target::Gravity => set_num(&mut c.robot.gravity, change),
            Target::Foot(f, i) => set_num(foot_field(&mut c.robot, f, *i), change),
            Target::Link(s, f) => apply_link(&mut c.robot, *s, *f, change),
            Target::Limit(s, f) => apply_limit(&mut c.robot, *s, *f, change, signs),
            Target::Dh(s, f) => apply_dh(&mut c.robot, *s, *f, change),
            Target::Gait(key) => apply_gait(&mut c.settings, *key, change),
            Target::Speed => {
                let mut v = c.speed.unwrap_or(f64::NAN);
                if let (Change::Scale(_), None) = (change, c.speed) {
                    return Err("no speed is imposed in the base (`[gait] speed`) to scale".into());
                }
                set_num(&mut v, change)?;
                c.speed = Some(v);
                Ok(())
            }
            Target::Sim(f) => apply_sim(&mut c.sim, *f, change),
            Target::Mismatch(f) => {
                let m = c
                    .mismatch
                    .as_mut()
                    .ok_or("needs a [mismatch] table (side, link)")?;
                set_num(
                    match f {
                        MismatchField::Mass => &mut m.mass,
                        MismatchField::Inertia => &mut m.inertia,
                        MismatchField::Com => &mut m.com,
                    },
                    change,
                )
            }
            Target::PushSize => {
                let base = self.get(c).unwrap_or(f64::NAN.into());
                let p = c.push.as_mut().ok_or("needs a [perturbation] table")?;
                let mut v = base.num().unwrap_or(f64::NAN);
                set_num(&mut v, change)?;
                p.size = Some(v);
                Ok(())
            }
            Target::PushComponent(k) => {
                let p = c.push.as_mut().ok_or("needs a [perturbation] table")?;
                let v = p
                    .joint_velocity
                    .as_mut()
                    .ok_or("the [perturbation] has a random direction: no components")?;
                set_num(&mut v[*k], change)
            }
        }
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Value {
        Value::Num(x)
    }
}

/// The link/joint selector and the fields after it: `link.NAME.f`, `link[k].f`, `link[*].f`,
/// `link.*.f`.
fn select<'a>(
    path: &str,
    head: &str,
    head_idx: &[usize],
    rest: &'a [(&'a str, Vec<usize>)],
    names: &[&str],
) -> Result<(Sel, &'a [(&'a str, Vec<usize>)]), String> {
    let n = names.len();
    match head_idx {
        [usize::MAX] => Ok((Sel::All, rest)),
        [k] if *k < n => Ok((Sel::One(*k), rest)),
        [k] => Err(format!("`{path}`: no {head} {k} (0..{})", n - 1)),
        [] => {
            let Some((name, idx)) = rest.first() else {
                return Err(format!(
                    "`{path}`: name the {head}: `{head}.NAME.field` or `{head}[k].field`"
                ));
            };
            if !idx.is_empty() {
                return Err(format!("`{path}`: `{name}` takes no index"));
            }
            if *name == "*" {
                return Ok((Sel::All, &rest[1..]));
            }
            match names.iter().position(|m| m == name) {
                Some(k) => Ok((Sel::One(k), &rest[1..])),
                None => Err(format!(
                    "`{path}`: no {head} named `{name}`; the {head}s are: {}",
                    names.join(", ")
                )),
            }
        }
        _ => Err(format!("`{path}`: one index after `{head}`")),
    }
}

fn link_target(path: &str, sel: Sel, field: &str, idx: &[usize]) -> Result<Target, String> {
    let f = match (field, idx) {
        ("mass", []) => LinkField::Mass,
        ("com", []) => LinkField::Com(None),
        ("com", [i]) if *i < 3 => LinkField::Com(Some(*i)),
        ("inertia", []) => LinkField::Inertia(None),
        ("inertia", [i, j]) if *i < 3 && *j < 3 => LinkField::Inertia(Some((*i, *j))),
        ("mass" | "com" | "inertia", _) => {
            return Err(format!(
                "`{path}`: bad index (com[0..2], inertia[0..2][0..2])"
            ))
        }
        _ => {
            return Err(format!(
                "`{path}`: unknown link field `{field}`; known: {LINK_FIELDS}"
            ))
        }
    };
    Ok(Target::Link(sel, f))
}

fn dh_field(f: &str) -> Option<DhField> {
    Some(match f {
        "alpha" => DhField::Alpha,
        "theta_offset" => DhField::ThetaOffset,
        "r" => DhField::R,
        "d" => DhField::D,
        _ => return None,
    })
}

fn joint_target(path: &str, sel: Sel, field: &str) -> Result<Target, String> {
    let lim = match field {
        "q_min" => Some(LimitField::QMin),
        "q_max" => Some(LimitField::QMax),
        "dq_max" => Some(LimitField::DqMax),
        "tau_max" => Some(LimitField::TauMax),
        _ => None,
    };
    match (lim, dh_field(field)) {
        (Some(l), _) => Ok(Target::Limit(sel, l)),
        (None, Some(d)) => Ok(Target::Dh(sel, d)),
        _ => Err(format!(
            "`{path}`: unknown joint field `{field}`; known: {JOINT_FIELDS}"
        )),
    }
}

/// The keys of [`GaitSettings`] ([`GaitKey`]), plus `speed`.
pub fn gait_keys() -> Vec<String> {
    let mut keys: Vec<String> = GaitKey::ALL.iter().map(|k| k.name().to_string()).collect();
    keys.push("speed".into());
    keys
}

fn set_num(x: &mut f64, change: &Change) -> Result<(), String> {
    match change {
        Change::Set(Value::Num(v)) => *x = *v,
        Change::Set(Value::Text(s)) => return Err(format!("`{s}` is not a number")),
        Change::Scale(f) => *x *= f,
    }
    Ok(())
}

fn foot_field<'a>(r: &'a mut RobotFile, f: &str, i: Option<usize>) -> &'a mut f64 {
    match (f, i) {
        ("width", _) => &mut r.foot.width,
        ("length", _) => &mut r.foot.length,
        ("thickness", _) => &mut r.foot.thickness,
        (_, i) => &mut r.foot.center[i.unwrap_or(0)],
    }
}

fn indices(s: Sel, n: usize) -> Vec<usize> {
    match s {
        Sel::One(k) => vec![k],
        Sel::All => (0..n).collect(),
    }
}

/// A link value; a single link's mirror partner gets the mirrored value.
fn apply_link(r: &mut RobotFile, s: Sel, f: LinkField, change: &Change) -> Result<(), String> {
    for k in indices(s, NL) {
        let l = &mut r.link[k];
        match f {
            LinkField::Mass => set_num(&mut l.mass, change)?,
            LinkField::Com(Some(i)) => set_num(&mut l.com[i], change)?,
            LinkField::Inertia(Some((i, j))) => {
                set_num(&mut l.inertia[i][j], change)?;
                l.inertia[j][i] = l.inertia[i][j]; // the tensor stays symmetric
            }
            LinkField::Com(None) | LinkField::Inertia(None) => {
                let Change::Scale(x) = change else {
                    return Err("a vector or tensor can only be scaled (`scale = …`)".into());
                };
                if matches!(f, LinkField::Com(None)) {
                    l.com.iter_mut().for_each(|c| *c *= x);
                } else {
                    l.inertia.iter_mut().flatten().for_each(|c| *c *= x);
                }
            }
        }
    }
    let Sel::One(k) = s else {
        return Ok(()); // the same change on every link keeps the symmetry
    };
    let m = NL - 1 - k;
    if m == k {
        return Ok(());
    }
    if f == LinkField::Mass {
        r.link[m].mass = r.link[k].mass;
        return Ok(());
    }
    mirror_link(
        r,
        k,
        matches!(f, LinkField::Com(_)),
        !matches!(f, LinkField::Com(_)),
    );
    Ok(())
}

/// Sets link 12 − k's centre of mass (`com`) and/or inertia tensor (`inertia`) to the mirror
/// images of link k's, for the robot file's geometry.
fn mirror_link(r: &mut RobotFile, k: usize, com: bool, inertia: bool) {
    let frames = chain_frames(dh_rows(r).each_ref(), &[0.0; NJ]);
    let l = &r.link[k];
    let c = Vector3::from(l.com);
    let i = Matrix3::from_fn(|a, b| l.inertia[a][b]);
    let (cm, im) = mirror_inertial(&frames, k, &c, &i);
    // Rounding leaves 1e-18 where the mirror has 0.
    let tidy = |x: f64, scale: f64| if x.abs() <= 1e-15 * scale { 0.0 } else { x };
    let lm = &mut r.link[NL - 1 - k];
    if com {
        let s = cm.amax().max(f64::MIN_POSITIVE);
        lm.com = [tidy(cm.x, s), tidy(cm.y, s), tidy(cm.z, s)];
    }
    if inertia {
        let s = im.amax().max(f64::MIN_POSITIVE);
        lm.inertia = std::array::from_fn(|a| std::array::from_fn(|b| tidy(im[(a, b)], s)));
    }
}

/// After a change of the geometry: the left leg's links (7..12) mirror the right leg's again
/// (a centre of mass given from one end of a longer shin is not where it was from the other),
/// and the torso, its own mirror partner, is made symmetric about the new middle plane: its
/// centre of mass and inertia become the mean of theirs and their mirror images (a torso midway
/// between the hips stays midway when the hips move apart).
fn remirror_left_leg(r: &mut RobotFile) {
    for k in 0..NL / 2 {
        mirror_link(r, k, true, true);
    }
    let k = NL / 2;
    let frames = chain_frames(dh_rows(r).each_ref(), &[0.0; NJ]);
    let l = &r.link[k];
    let c = Vector3::from(l.com);
    let i = Matrix3::from_fn(|a, b| l.inertia[a][b]);
    let (cm, im) = mirror_inertial(&frames, k, &c, &i);
    let (c, i) = ((c + cm) * 0.5, (i + im) * 0.5);
    let tidy = |x: f64, scale: f64| if x.abs() <= 1e-15 * scale { 0.0 } else { x };
    let (sc, si) = (
        c.amax().max(f64::MIN_POSITIVE),
        i.amax().max(f64::MIN_POSITIVE),
    );
    let l = &mut r.link[k];
    l.com = [tidy(c.x, sc), tidy(c.y, sc), tidy(c.z, sc)];
    l.inertia = std::array::from_fn(|a| std::array::from_fn(|b| tidy(i[(a, b)], si)));
}

/// A joint limit; a single joint's mirror partner gets the mirrored limit.
fn apply_limit(
    r: &mut RobotFile,
    s: Sel,
    f: LimitField,
    change: &Change,
    signs: &[f64; NJ],
) -> Result<(), String> {
    for k in indices(s, NJ) {
        let j = &mut r.joint[k];
        set_num(
            match f {
                LimitField::QMin => &mut j.q_min,
                LimitField::QMax => &mut j.q_max,
                LimitField::DqMax => &mut j.dq_max,
                LimitField::TauMax => &mut j.tau_max,
            },
            change,
        )?;
    }
    if let Sel::One(k) = s {
        let p = NJ - 1 - k;
        let a = r.joint[k].clone();
        let b = &mut r.joint[p];
        b.dq_max = a.dq_max;
        b.tau_max = a.tau_max;
        if signs[k] > 0.0 {
            (b.q_min, b.q_max) = (a.q_min, a.q_max);
        } else {
            (b.q_min, b.q_max) = (-a.q_max, -a.q_min);
        }
    }
    Ok(())
}

/// The 13 DH rows of a robot file (joints 1..12, frame 13).
fn dh_rows(r: &RobotFile) -> [Dh; NL] {
    std::array::from_fn(|j| {
        if j < NJ {
            let x = &r.joint[j];
            Dh::new(x.alpha, x.theta_offset, x.r, x.d)
        } else {
            let x = &r.frame13;
            Dh::new(x.alpha, x.theta_offset, x.r, x.d)
        }
    })
}

fn dh_value(r: &mut RobotFile, row: usize, f: DhField) -> &mut f64 {
    if row < NJ {
        let j = &mut r.joint[row];
        match f {
            DhField::Alpha => &mut j.alpha,
            DhField::ThetaOffset => &mut j.theta_offset,
            DhField::R => &mut j.r,
            DhField::D => &mut j.d,
        }
    } else {
        let j = &mut r.frame13;
        match f {
            DhField::Alpha => &mut j.alpha,
            DhField::ThetaOffset => &mut j.theta_offset,
            DhField::R => &mut j.r,
            DhField::D => &mut j.d,
        }
    }
}

/// A DH value; a single row's mirror partner (row 14 − j, 1-based) changes by the same factor,
/// or takes the same value with the sign that keeps the robot symmetric (both are tried).
fn apply_dh(r: &mut RobotFile, s: Sel, f: DhField, change: &Change) -> Result<(), String> {
    for k in indices(s, NL) {
        set_num(dh_value(r, k, f), change)?;
    }
    let Sel::One(k) = s else {
        remirror_left_leg(r);
        return Ok(());
    };
    let p = NL - 1 - k;
    if p == k {
        remirror_left_leg(r);
        return Ok(());
    }
    if let Change::Scale(x) = change {
        *dh_value(r, p, f) *= x;
        remirror_left_leg(r);
        return Ok(());
    }
    let Change::Set(Value::Num(new)) = change else {
        return Err("not a number".into());
    };
    // Mirror partners hold equal or opposite values (d7 = d7, d11 = d3, r13 = −r1, …).
    for v in [*new, -*new] {
        let mut trial = r.clone();
        *dh_value(&mut trial, p, f) = v;
        remirror_left_leg(&mut trial);
        if trial.clone().into_robot("<study>").is_ok() {
            *r = trial;
            return Ok(());
        }
    }
    Err(format!(
        "no value of its mirror partner (DH row {}) keeps the robot left–right symmetric",
        p + 1
    ))
}

fn apply_gait(settings: &mut GaitSettings, key: GaitKey, change: &Change) -> Result<(), String> {
    let new = match (change, settings.get(key)) {
        (Change::Scale(f), Setting::Num(x)) => Setting::Num(x * f),
        (Change::Scale(_), Setting::Text(t)) => return Err(format!("`{t}` cannot be scaled")),
        (Change::Scale(_), Setting::Pair(p)) => return Err(format!("`{p:?}` cannot be scaled")),
        (Change::Set(Value::Num(x)), _) => Setting::Num(*x),
        (Change::Set(Value::Text(t)), _) => Setting::Text(t.clone()),
    };
    settings.set(key, &new)
}

/// `defaults` with the `keys` of `given` (the settings a study sets; the others follow the robot).
pub fn pin(defaults: &GaitSettings, given: &GaitSettings, keys: &[GaitKey]) -> GaitSettings {
    let mut out = defaults.clone();
    for &k in keys {
        // A value read from valid settings is valid for the same key.
        let _ = out.set(k, &given.get(k));
    }
    out
}

/// A `[sim]` value, or the harness default when the study does not set it.
fn sim_value(s: &SimSpec, f: SimField) -> f64 {
    let d = crate::sim::SimSettings::default();
    match f {
        SimField::Dt => s.dt.unwrap_or(d.dt),
        SimField::SolverIterations => s.solver_iterations.unwrap_or(d.solver_iterations) as f64,
        SimField::Friction => s.friction.unwrap_or(d.friction),
        SimField::FrictionFractionOfPlan => s.friction_fraction_of_plan.unwrap_or(f64::NAN),
        SimField::Kp => s.kp.unwrap_or(d.kp[0]),
        SimField::Kd => s.kd.unwrap_or(d.kd[0]),
        SimField::HalfSteps => s.half_steps.unwrap_or(d.half_steps) as f64,
    }
}

fn apply_sim(s: &mut SimSpec, f: SimField, change: &Change) -> Result<(), String> {
    let mut v = sim_value(s, f);
    if v.is_nan() && matches!(change, Change::Scale(_)) {
        return Err("the base sets no `friction_fraction_of_plan` to scale".into());
    }
    set_num(&mut v, change)?;
    let whole = |v: f64| -> Result<usize, String> {
        if v.fract() == 0.0 && (1.0..=1e9).contains(&v) {
            Ok(v as usize)
        } else {
            Err(format!("must be a whole number ≥ 1, got {v}"))
        }
    };
    match f {
        SimField::Dt => s.dt = Some(v),
        SimField::SolverIterations => s.solver_iterations = Some(whole(v)?),
        SimField::Friction => {
            s.friction = Some(v);
            s.friction_fraction_of_plan = None;
        }
        SimField::FrictionFractionOfPlan => {
            s.friction_fraction_of_plan = Some(v);
            s.friction = None;
        }
        SimField::Kp => s.kp = Some(v),
        SimField::Kd => s.kd = Some(v),
        SimField::HalfSteps => s.half_steps = Some(whole(v)?),
    }
    Ok(())
}
