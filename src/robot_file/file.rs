//! The robot file format (TOML) and its validation.

use super::ModelError;
use crate::kinematics::mirror::{check_symmetry, exchange_signs, MirrorError};
use crate::model::{Dh, Foot, Joint, Limits, Link, Robot, NJ, NL};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// The robot file as written on disk. Unknown keys are rejected.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub name: String,
    pub gravity: f64,
    pub foot: FootFile,
    pub joint: Vec<JointFile>,
    pub frame13: DhFile,
    pub link: Vec<LinkFile>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootFile {
    pub width: f64,
    pub length: f64,
    pub center: [f64; 2],
    pub thickness: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    pub name: String,
    pub parent: usize,
    pub alpha: f64,
    pub theta_offset: f64,
    pub r: f64,
    pub d: f64,
    pub q_min: f64,
    pub q_max: f64,
    pub dq_max: f64,
    pub tau_max: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhFile {
    pub alpha: f64,
    pub theta_offset: f64,
    pub r: f64,
    pub d: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    pub name: String,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [[f64; 3]; 3],
}

/// Largest |length| accepted in a robot file (m): DH offsets, foot dimensions, centres of mass.
/// A walking robot is metres, not kilometres; beyond this the kinematics lose their precision.
pub const MAX_LENGTH: f64 = 10.0;
/// Smallest mass of one link (kg): a gram. The lightest SPEJBL link weighs 55.8 g; a link that
/// carries a joint's bearing and a motor shaft weighs more than a gram. Below it the torques and
/// J (∝ mass²) fall to round-off size and the planner stalls instead of converging.
pub const MIN_MASS: f64 = 1e-3;
/// Largest mass of one link (kg).
pub const MAX_MASS: f64 = 1e4;
/// Largest |inertia entry| (kg·m²).
pub const MAX_INERTIA: f64 = 1e4;
/// Largest |angle| (rad): DH angles, offsets and joint limits, two turns.
pub const MAX_ANGLE: f64 = 2.0 * std::f64::consts::TAU;
/// Largest joint-velocity limit (rad/s) and torque limit (N·m).
pub const MAX_RATE: f64 = 1e3;
pub const MAX_TORQUE: f64 = 1e5;
/// Largest gravity (m/s²).
pub const MAX_GRAVITY: f64 = 100.0;

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, problem: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            file: self.file.to_string(),
            field: field.into(),
            problem: problem.into(),
        }
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a finite number, got {v}")))
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ModelError> {
        self.finite(field, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be positive, got {v}")))
        }
    }

    /// Finite and |v| ≤ `max` (`unit` for the message).
    fn bounded(&self, field: &str, v: f64, max: f64, unit: &str) -> Result<f64, ModelError> {
        self.finite(field, v)?;
        if v.abs() <= max {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!(
                    "{} is out of range (|value| ≤ {max} {unit})",
                    crate::scalar::show(v)
                ),
            ))
        }
    }

    fn positive_bounded(
        &self,
        field: &str,
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ModelError> {
        self.positive(field, v)?;
        self.bounded(field, v, max, unit)
    }

    fn dh(&self, field: &str, alpha: f64, theta: f64, r: f64, d: f64) -> Result<Dh, ModelError> {
        Ok(Dh::new(
            self.bounded(&format!("{field}.alpha"), alpha, MAX_ANGLE, "rad")?,
            self.bounded(&format!("{field}.theta_offset"), theta, MAX_ANGLE, "rad")?,
            self.bounded(&format!("{field}.r"), r, MAX_LENGTH, "m")?,
            self.bounded(&format!("{field}.d"), d, MAX_LENGTH, "m")?,
        ))
    }

    /// Names are non-empty and unique within their kind (URDF element names).
    fn names<'n>(
        &self,
        kind: &str,
        names: impl Iterator<Item = &'n str>,
    ) -> Result<(), ModelError> {
        let names: Vec<&str> = names.collect();
        for (i, n) in names.iter().enumerate() {
            if n.trim().is_empty() {
                return Err(self.err(format!("{kind}[{i}].name"), "must not be empty"));
            }
            if let Some(j) = names[..i].iter().position(|m| m == n) {
                return Err(self.err(
                    format!("{kind}[{i}].name"),
                    format!("`{n}` is also the name of {kind}[{j}]: names must be unique"),
                ));
            }
        }
        Ok(())
    }

    /// Symmetric, positive definite, and the principal moments obey the triangle inequality
    /// (each is at most the sum of the other two) — the conditions for a physical rigid body.
    fn inertia(&self, field: &str, m: &[[f64; 3]; 3]) -> Result<Matrix3<f64>, ModelError> {
        for (i, row) in m.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                self.bounded(&format!("{field}[{i}][{j}]"), *v, MAX_INERTIA, "kg·m²")?;
            }
        }
        let t = Matrix3::from_fn(|i, j| m[i][j]);
        let scale = t.abs().max().max(f64::MIN_POSITIVE);
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if (t[(i, j)] - t[(j, i)]).abs() > 1e-12 * scale {
                return Err(self.err(
                    field,
                    format!(
                        "inertia tensor is not symmetric: [{i}][{j}] = {} but [{j}][{i}] = {}",
                        t[(i, j)],
                        t[(j, i)]
                    ),
                ));
            }
        }
        let eig = SymmetricEigen::new(t);
        let ev = eig.eigenvalues;
        let min = ev.min();
        if min <= 0.0 {
            return Err(self.err(
                field,
                format!(
                    "inertia tensor is not positive definite (principal moments {:.4e}, {:.4e}, {:.4e})",
                    ev[0], ev[1], ev[2]
                ),
            ));
        }
        for k in 0..3 {
            let others = ev[(k + 1) % 3] + ev[(k + 2) % 3];
            if ev[k] > others * (1.0 + 1e-9) {
                return Err(self.err(
                    field,
                    format!(
                        "principal moments {:.4e}, {:.4e}, {:.4e} violate the triangle inequality \
                         ({:.4e} > {:.4e} + {:.4e}): no rigid body has this inertia",
                        ev[0],
                        ev[1],
                        ev[2],
                        ev[k],
                        ev[(k + 1) % 3],
                        ev[(k + 2) % 3]
                    ),
                ));
            }
        }
        Ok(t)
    }
}

impl RobotFile {
    /// Validates the file and builds the robot, leg-exchange signs derived from its geometry,
    /// then checks its mirror symmetry.
    pub fn into_robot(self, file: &str) -> Result<Robot, ModelError> {
        let c = Checker { file };
        if self.joint.len() != NJ {
            return Err(c.err(
                "joint",
                format!(
                    "expected {NJ} [[joint]] rows (Table 1), found {}",
                    self.joint.len()
                ),
            ));
        }
        if self.link.len() != NL {
            return Err(c.err(
                "link",
                format!(
                    "expected {NL} [[link]] entries (links 0..12), found {}",
                    self.link.len()
                ),
            ));
        }
        c.names("joint", self.joint.iter().map(|j| j.name.as_str()))?;
        c.names("link", self.link.iter().map(|l| l.name.as_str()))?;
        let gravity = c.positive_bounded("gravity", self.gravity, MAX_GRAVITY, "m/s²")?;
        let f = &self.foot;
        let len = |field: &str, v: f64| c.positive_bounded(field, v, MAX_LENGTH, "m");
        let foot = Foot {
            width: len("foot.width", f.width)?,
            length: len("foot.length", f.length)?,
            center: [
                c.bounded("foot.center[0]", f.center[0], MAX_LENGTH, "m")?,
                c.bounded("foot.center[1]", f.center[1], MAX_LENGTH, "m")?,
            ],
            thickness: len("foot.thickness", f.thickness)?,
        };
        let mut joints = Vec::with_capacity(NJ);
        for (j, jf) in self.joint.iter().enumerate() {
            let field = format!("joint[{j}] ({})", jf.name);
            if jf.parent != j {
                return Err(c.err(
                    format!("{field}.parent"),
                    format!(
                        "gaitlab models the serial chain of Table 1 (a(j) = j − 1): expected {j}, got {}",
                        jf.parent
                    ),
                ));
            }
            let dh = c.dh(&field, jf.alpha, jf.theta_offset, jf.r, jf.d)?;
            let q_min = c.bounded(&format!("{field}.q_min"), jf.q_min, MAX_ANGLE, "rad")?;
            let q_max = c.bounded(&format!("{field}.q_max"), jf.q_max, MAX_ANGLE, "rad")?;
            if q_min >= q_max {
                return Err(c.err(
                    format!("{field}.q_min"),
                    format!("limits not ordered: q_min = {q_min} must be below q_max = {q_max}"),
                ));
            }
            let limits = Limits {
                q_min,
                q_max,
                dq_max: c.positive_bounded(
                    &format!("{field}.dq_max"),
                    jf.dq_max,
                    MAX_RATE,
                    "rad/s",
                )?,
                tau_max: c.positive_bounded(
                    &format!("{field}.tau_max"),
                    jf.tau_max,
                    MAX_TORQUE,
                    "N·m",
                )?,
            };
            joints.push(Joint {
                name: jf.name.clone(),
                dh,
                limits,
            });
        }
        let fr = &self.frame13;
        let frame13 = c.dh("frame13", fr.alpha, fr.theta_offset, fr.r, fr.d)?;
        let mut links = Vec::with_capacity(NL);
        for (k, lf) in self.link.iter().enumerate() {
            let field = format!("link[{k}] ({})", lf.name);
            let mass = c.positive_bounded(&format!("{field}.mass"), lf.mass, MAX_MASS, "kg")?;
            if mass < MIN_MASS {
                return Err(c.err(
                    format!("{field}.mass"),
                    format!(
                        "{mass:e} kg is lighter than a link can be ({MIN_MASS} kg, a gram: a link carries at least a joint's bearing); such a robot's torques vanish and the planner cannot converge"
                    ),
                ));
            }
            for (i, v) in lf.com.iter().enumerate() {
                c.bounded(&format!("{field}.com[{i}]"), *v, MAX_LENGTH, "m")?;
            }
            let inertia = c.inertia(&format!("{field}.inertia"), &lf.inertia)?;
            links.push(Link {
                name: lf.name.clone(),
                mass,
                com: Vector3::from(lf.com),
                inertia,
            });
        }
        let joints: [Joint; NJ] = joints.try_into().expect("NJ rows (checked above)");
        let links: [Link; NL] = links.try_into().expect("NL entries (checked above)");
        let mirror_err = |e: MirrorError| c.err(e.field, e.problem);
        let exchange_signs = exchange_signs(&joints, &frame13).map_err(mirror_err)?;
        let robot = Robot {
            name: self.name,
            joints,
            frame13,
            links,
            foot,
            gravity,
            exchange_signs,
        };
        check_symmetry(&robot).map_err(mirror_err)?;
        Ok(robot)
    }

    /// The file form of a robot.
    pub fn from_robot(r: &Robot) -> RobotFile {
        RobotFile {
            name: r.name.clone(),
            gravity: r.gravity,
            foot: FootFile {
                width: r.foot.width,
                length: r.foot.length,
                center: r.foot.center,
                thickness: r.foot.thickness,
            },
            joint: r
                .joints
                .iter()
                .enumerate()
                .map(|(j, jt)| JointFile {
                    name: jt.name.clone(),
                    parent: j,
                    alpha: jt.dh.alpha(),
                    theta_offset: jt.dh.theta_offset,
                    r: jt.dh.r,
                    d: jt.dh.d,
                    q_min: jt.limits.q_min,
                    q_max: jt.limits.q_max,
                    dq_max: jt.limits.dq_max,
                    tau_max: jt.limits.tau_max,
                })
                .collect(),
            frame13: DhFile {
                alpha: r.frame13.alpha(),
                theta_offset: r.frame13.theta_offset,
                r: r.frame13.r,
                d: r.frame13.d,
            },
            link: r
                .links
                .iter()
                .map(|l| LinkFile {
                    name: l.name.clone(),
                    mass: l.mass,
                    com: [l.com.x, l.com.y, l.com.z],
                    inertia: [
                        [l.inertia[(0, 0)], l.inertia[(0, 1)], l.inertia[(0, 2)]],
                        [l.inertia[(1, 0)], l.inertia[(1, 1)], l.inertia[(1, 2)]],
                        [l.inertia[(2, 0)], l.inertia[(2, 1)], l.inertia[(2, 2)]],
                    ],
                })
                .collect(),
        }
    }

    pub fn to_toml(&self) -> String {
        let mut s = String::from(
            "# gaitlab robot file (modified DH, Table 1; SI units; R0 on the stance sole, x0 up).\n",
        );
        s.push_str(&toml::to_string_pretty(self).expect("robot file serialises to TOML"));
        s
    }
}
