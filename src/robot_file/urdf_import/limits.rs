//! Joint limits of the twelve joints: from the URDF's `<limit>` (lower, upper, velocity,
//! effort), overridden by an override file (`--limits FILE`) and then by `--limit
//! JOINT.FIELD=VALUE`. A limit that is absent everywhere is an error naming the joint and what
//! is missing. Limits keep the URDF's sign: q is the URDF joint's own angle.

use super::tree::{JointKind, JointNode};
use super::{Fail, ImportError};
use crate::model::Limits;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Limits given for one joint outside the URDF; absent fields keep the URDF's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitPatch {
    pub q_min: Option<f64>,
    pub q_max: Option<f64>,
    pub dq_max: Option<f64>,
    pub tau_max: Option<f64>,
}

impl LimitPatch {
    /// Fields of `o` replace those of `self`.
    pub fn then(self, o: &LimitPatch) -> LimitPatch {
        LimitPatch {
            q_min: o.q_min.or(self.q_min),
            q_max: o.q_max.or(self.q_max),
            dq_max: o.dq_max.or(self.dq_max),
            tau_max: o.tau_max.or(self.tau_max),
        }
    }

    /// Sets one field by name.
    pub fn set(&mut self, field: &str, v: f64) -> Result<(), String> {
        let slot = match field {
            "q_min" => &mut self.q_min,
            "q_max" => &mut self.q_max,
            "dq_max" => &mut self.dq_max,
            "tau_max" => &mut self.tau_max,
            _ => {
                return Err(format!(
                    "unknown limit `{field}` (q_min, q_max, dq_max, tau_max)"
                ))
            }
        };
        if let Some(problem) = value_problem(field, v) {
            return Err(format!("{field} = {v}: {problem}"));
        }
        *slot = Some(v);
        Ok(())
    }

    /// The fields given, by name.
    fn fields(&self) -> [(&'static str, Option<f64>); 4] {
        [
            ("q_min", self.q_min),
            ("q_max", self.q_max),
            ("dq_max", self.dq_max),
            ("tau_max", self.tau_max),
        ]
    }
}

/// What is wrong with `v` as the limit `field`, if anything: position limits are finite,
/// velocity and effort limits finite and positive.
fn value_problem(field: &str, v: f64) -> Option<&'static str> {
    let rate = field == "dq_max" || field == "tau_max";
    if !v.is_finite() {
        Some("a limit must be a finite number")
    } else if rate && v <= 0.0 {
        Some("a velocity or effort limit must be positive")
    } else {
        None
    }
}

/// Joint name → limits given outside the URDF.
pub type LimitOverrides = BTreeMap<String, LimitPatch>;

/// Reads an override file: one TOML table per joint, `[JOINT] q_min = …, q_max = …, dq_max =
/// …, tau_max = …` (any subset).
pub fn parse_limits_file(text: &str, file: &str) -> Result<LimitOverrides, ImportError> {
    let limits: LimitOverrides = toml::from_str(text).map_err(|e| ImportError::Limits {
        file: file.to_string(),
        message: e.to_string().trim_end().replace('\n', "\n  "),
    })?;
    for (joint, patch) in &limits {
        for (field, v) in patch.fields() {
            if let Some(problem) = v.and_then(|v| value_problem(field, v)) {
                return Err(ImportError::Invalid {
                    file: file.to_string(),
                    element: format!("[{joint}] {field} = {}", v.unwrap_or_default()),
                    problem: problem.to_string(),
                });
            }
        }
    }
    Ok(limits)
}

/// Parses `JOINT.FIELD=VALUE` (the form of `--limit`).
pub fn parse_limit_arg(s: &str) -> Result<(String, String, f64), String> {
    let (key, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected JOINT.FIELD=VALUE"))?;
    let (joint, field) = key
        .rsplit_once('.')
        .ok_or_else(|| format!("`{s}`: expected JOINT.FIELD=VALUE"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: `{v}` is not a number"))?;
    LimitPatch::default()
        .set(field, v)
        .map_err(|e| format!("{s}: {e}"))?;
    Ok((joint.to_string(), field.to_string(), v))
}

/// The limits of the twelve joints, or one error listing every missing limit.
/// `sources` says where each joint's overrides came from (the `--limits` file, or `--limit
/// …`): an override of a joint that is not one of the twelve is named there; without a source
/// it is named in the URDF's error.
pub fn joint_limits(
    joints: &[&JointNode],
    overrides: &LimitOverrides,
    sources: &BTreeMap<String, String>,
    fail: &Fail,
) -> Result<Vec<Limits>, ImportError> {
    for name in overrides.keys() {
        if !joints.iter().any(|j| &j.name == name) {
            let problem = "not one of the twelve leg joints";
            return Err(match sources.get(name) {
                Some(source) => ImportError::Invalid {
                    file: source.clone(),
                    element: format!("limits of `{name}`"),
                    problem: problem.into(),
                },
                None => fail.at(&format!("limits of `{name}`"), problem),
            });
        }
    }
    let mut out = Vec::with_capacity(joints.len());
    let mut missing = vec![];
    for j in joints {
        let l = &j.limit;
        let positive = |v: f64| (v.is_finite() && v > 0.0).then_some(v);
        let has_range = j.kind == JointKind::Revolute
            && l.lower.is_finite()
            && l.upper.is_finite()
            && l.upper > l.lower;
        let urdf = LimitPatch {
            q_min: has_range.then_some(l.lower),
            q_max: has_range.then_some(l.upper),
            dq_max: positive(l.velocity),
            tau_max: positive(l.effort),
        };
        let p = overrides.get(&j.name).map_or(urdf, |o| urdf.then(o));
        let mut lack = vec![];
        if p.q_min.is_none() || p.q_max.is_none() {
            lack.push(if j.kind == JointKind::Continuous {
                "position limits (q_min, q_max: a continuous joint has none in URDF)"
            } else {
                "position limits (q_min, q_max: <limit lower upper>)"
            });
        }
        if p.dq_max.is_none() {
            lack.push("velocity limit (dq_max: <limit velocity>)");
        }
        if p.tau_max.is_none() {
            lack.push("effort limit (tau_max: <limit effort>)");
        }
        if !lack.is_empty() {
            missing.push(format!("`{}` has no {}", j.name, lack.join(", nor ")));
            continue;
        }
        out.push(Limits {
            q_min: p.q_min.unwrap_or_default(),
            q_max: p.q_max.unwrap_or_default(),
            dq_max: p.dq_max.unwrap_or_default(),
            tau_max: p.tau_max.unwrap_or_default(),
        });
    }
    if !missing.is_empty() {
        return Err(fail.at(
            "joint limits",
            format!(
                "{}; give them in an override file (--limits FILE, a [JOINT] table with q_min, \
                 q_max, dq_max, tau_max) or with --limit JOINT.FIELD=VALUE",
                missing.join("; ")
            ),
        ));
    }
    Ok(out)
}
