//! URDF import (`gaitlab import`): a biped described by a URDF becomes a gaitlab robot file.
//!
//! * [`tree`] — the URDF (read with `urdf-rs`) as a tree; the path between two links.
//! * [`chain`] — the right foot → pelvis → left foot path and its twelve joints, everything
//!   else locked and lumped exactly into the link of the path it hangs from.
//! * [`inertia`] — spatial inertias: lumping, moving between frames, mirroring, averaging.
//! * [`sole`] — the soles, from the feet's collision boxes or spheres, or `--sole`.
//! * [`limits`] — joint limits from the URDF and the overrides.
//! * [`biped`] — the geometry in the robot frame W (X forward, Y left, Z up) where the
//!   sagittal mirror is y → −y.
//! * [`symmetry`] — the left–right comparison and `--symmetrize`.
//! * [`mdh`] — axes and soles → modified-DH rows, R0 and R13, link-frame inertials.
//!
//! Joint coordinates keep their URDF meaning: the imported q_k is the URDF joint's angle (same
//! zero, same sign), so a joint traversed from its URDF child to its parent turns about minus
//! its URDF axis. Each joint and link keeps its URDF name.

pub mod biped;
pub mod chain;
pub mod inertia;
pub mod limits;
pub mod mdh;
pub mod sole;
pub mod symmetry;
pub mod tree;

use super::file::{DhFile, FootFile, JointFile, LinkFile, RobotFile};
use super::ModelError;
use crate::model::{Robot, NJ, NL};
use biped::Biped;
pub use limits::{parse_limit_arg, parse_limits_file, LimitOverrides, LimitPatch};
pub use sole::SoleSpec;
use std::collections::BTreeMap;
pub use symmetry::SymmetryReport;

/// What `gaitlab import` was asked.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    pub right_foot: String,
    pub left_foot: String,
    /// Joints locked at a value other than 0 (rad or m); also locks joints of the path.
    pub locks: BTreeMap<String, f64>,
    pub sole: Option<SoleSpec>,
    pub limits: LimitOverrides,
    /// Where each joint's limit overrides came from (the `--limits` file's name, or the
    /// `--limit` option), to name it in errors.
    pub limit_sources: BTreeMap<String, String>,
    pub symmetrize: bool,
    /// Magnitude of gravity (m/s²); along minus the sole normal.
    pub gravity: f64,
}

impl ImportOptions {
    pub fn new(right_foot: &str, left_foot: &str) -> Self {
        ImportOptions {
            right_foot: right_foot.to_string(),
            left_foot: left_foot.to_string(),
            locks: BTreeMap::new(),
            sole: None,
            limits: BTreeMap::new(),
            limit_sources: BTreeMap::new(),
            symmetrize: false,
            gravity: 9.81,
        }
    }
}

/// Why a URDF cannot be imported: the file, the element (joint, link, option) and the problem.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a readable URDF: {message}")]
    Parse { file: String, message: String },
    #[error(
        "{file}: not a valid limits file (TOML: one [JOINT] table with q_min, q_max, dq_max, \
         tau_max): {message}"
    )]
    Limits { file: String, message: String },
    #[error("{file}: {element}: {problem}")]
    Invalid {
        file: String,
        element: String,
        problem: String,
    },
    #[error(
        "{file}: the robot is not left–right symmetric; the largest differences:\n  {}\n\
         gaitlab's cyclic gait relabels the legs at each impact and needs a symmetric robot: \
         rerun with --symmetrize to average each link and joint with its mirror image",
        report.lines().join("\n  ")
    )]
    Asymmetric {
        file: String,
        report: Box<SymmetryReport>,
    },
    #[error("the imported robot does not pass the robot file's checks: {source}")]
    Robot {
        file: String,
        #[source]
        source: ModelError,
    },
}

/// Builds errors that name the URDF file.
pub struct Fail {
    pub file: String,
}

impl Fail {
    pub fn at(&self, element: &str, problem: impl Into<String>) -> ImportError {
        ImportError::Invalid {
            file: self.file.clone(),
            element: element.to_string(),
            problem: problem.into(),
        }
    }
}

/// An imported robot.
#[derive(Debug, Clone)]
pub struct Import {
    pub robot: Robot,
    pub file: RobotFile,
    /// Left–right differences of the URDF robot.
    pub asymmetry: SymmetryReport,
    /// With `--symmetrize`: how far each value moved.
    pub moved: Option<SymmetryReport>,
    /// Locked joints and their values.
    pub locked: Vec<(String, f64)>,
    /// Gaitlab link index → the URDF links lumped into it.
    pub lumped: Vec<Vec<String>>,
    /// Joints traversed against their URDF direction.
    pub reversed: Vec<String>,
}

/// Reads a URDF file and imports it.
pub fn import_file(path: &std::path::Path, opts: &ImportOptions) -> Result<Import, ImportError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        file: file.clone(),
        source,
    })?;
    import_urdf(&text, &file, opts)
}

/// Imports URDF text; `file` names it in errors.
pub fn import_urdf(text: &str, file: &str, opts: &ImportOptions) -> Result<Import, ImportError> {
    let fail = Fail {
        file: file.to_string(),
    };
    if let Some(s) = &opts.sole {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(s.width)
            && ok(s.length)
            && [s.offset_y, s.offset_z, s.depth]
                .iter()
                .all(|v| v.is_finite()))
        {
            return Err(fail.at(
                "--sole",
                "WIDTH and LENGTH must be positive, the offsets finite",
            ));
        }
    }
    if !(opts.gravity.is_finite() && opts.gravity > 0.0) {
        return Err(fail.at("gravity", "must be positive"));
    }
    let tree = tree::Tree::parse(text, &fail)?;
    let chain = chain::build(
        &tree,
        (&opts.right_foot, &opts.left_foot),
        &opts.locks,
        &fail,
    )?;
    let nodes: Vec<&tree::JointNode> = chain.joints.iter().map(|j| &tree.joints[j.joint]).collect();
    let limits = limits::joint_limits(&nodes, &opts.limits, &opts.limit_sources, &fail)?;
    // Up: from the ankles to the hips; left: from the right ankle to the left one.
    let p = |k: usize| chain.joints[k].point;
    let hips = 0.5 * (p(5) + p(6));
    let up_r = (hips - p(0)).normalize();
    let up_l = (hips - p(NJ - 1)).normalize();
    let up = (up_r + up_l).normalize();
    let d = p(NJ - 1) - p(0);
    let left = (d - up * d.dot(&up)).normalize();
    let soles = [
        sole::sole(&chain.feet[0], opts.sole.as_ref(), &up_r, &left, 1.0, &fail)?,
        sole::sole(
            &chain.feet[1],
            opts.sole.as_ref(),
            &up_l,
            &left,
            -1.0,
            &fail,
        )?,
    ];
    let biped = Biped::new(&chain, soles, limits);
    for b in &biped.bodies {
        if b.inertia.mass <= 0.0 {
            return Err(fail.at(
                &format!("link `{}`", b.name),
                format!(
                    "has no mass (URDF links {}): each of gaitlab's 13 links needs a mass and \
                     an inertia",
                    b.links.join(", ")
                ),
            ));
        }
    }
    let asymmetry = symmetry::compare(&biped);
    let (biped, moved) = if opts.symmetrize {
        let (b, m) = symmetry::symmetrize(&biped);
        (b, Some(m))
    } else {
        let length = biped
            .joints
            .iter()
            .map(|a| a.point.norm())
            .fold(1e-3, f64::max);
        let inertia = biped
            .bodies
            .iter()
            .map(|b| b.inertia.inertia_at_com().abs().max())
            .fold(0.0, f64::max);
        if !asymmetry.is_symmetric(length, biped.mass(), inertia) {
            return Err(ImportError::Asymmetric {
                file: file.to_string(),
                report: Box::new(asymmetry),
            });
        }
        (biped, None)
    };
    let m = mdh::mdh(&biped, &fail)?;
    let rf = robot_file(&tree.name, &biped, &m, opts.gravity);
    let robot = rf
        .clone()
        .into_robot(file)
        .map_err(|source| ImportError::Robot {
            file: file.to_string(),
            source,
        })?;
    Ok(Import {
        robot,
        file: rf,
        asymmetry,
        moved,
        locked: chain.locked.clone(),
        lumped: chain.bodies.iter().map(|b| b.links.clone()).collect(),
        reversed: chain
            .joints
            .iter()
            .filter(|j| j.reversed)
            .map(|j| j.name.clone())
            .collect(),
    })
}

fn arr(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The robot file of the converted biped.
fn robot_file(name: &str, b: &Biped, m: &mdh::Mdh, gravity: f64) -> RobotFile {
    let r0 = &m.frames[0];
    let s = &b.soles[0];
    let c = r0.rot.transpose() * (s.centre - r0.pos);
    RobotFile {
        name: if name.is_empty() {
            "imported".into()
        } else {
            name.to_string()
        },
        gravity,
        foot: FootFile {
            width: s.width,
            length: s.length,
            center: [c.y, c.z],
            thickness: s.thickness,
        },
        joint: (0..NJ)
            .map(|k| {
                let (dh, l) = (&m.rows[k], &b.joints[k].limits);
                JointFile {
                    name: b.joints[k].name.clone(),
                    parent: k,
                    alpha: dh.alpha(),
                    theta_offset: dh.theta_offset,
                    r: dh.r,
                    d: dh.d,
                    q_min: l.q_min,
                    q_max: l.q_max,
                    dq_max: l.dq_max,
                    tau_max: l.tau_max,
                }
            })
            .collect(),
        frame13: DhFile {
            alpha: m.frame13.alpha(),
            theta_offset: m.frame13.theta_offset,
            r: m.frame13.r,
            d: m.frame13.d,
        },
        link: (0..NL)
            .map(|k| {
                let f = &m.frames[k];
                let inv = crate::kinematics::Frame {
                    rot: f.rot.transpose(),
                    pos: -(f.rot.transpose() * f.pos),
                };
                let local = b.bodies[k].inertia.transformed(&inv);
                let com = local.com();
                LinkFile {
                    name: b.bodies[k].name.clone(),
                    mass: local.mass,
                    com: [com.x, com.y, com.z],
                    inertia: arr(&local.inertia_at_com()),
                }
            })
            .collect(),
    }
}

/// `s` for a comment line: control characters (a newline would end the comment) escaped.
fn comment_text(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

impl Import {
    /// [`Import::to_toml`], read back by the robot file loader before it is returned: the
    /// text loads and gives this very robot (an error otherwise, naming `source`).
    pub fn checked_toml(&self, source: &str, command: &str) -> Result<String, ImportError> {
        let text = self.to_toml(source, command);
        let back = Robot::from_toml_str(&text, "the imported robot file").map_err(|e| {
            ImportError::Invalid {
                file: source.to_string(),
                element: "the robot file written from it".into(),
                problem: format!("does not load back: {e}"),
            }
        })?;
        if back != self.robot {
            return Err(ImportError::Invalid {
                file: source.to_string(),
                element: "the robot file written from it".into(),
                problem: "loads back as a different robot".into(),
            });
        }
        Ok(text)
    }

    /// The robot file with a header saying where it came from.
    pub fn to_toml(&self, source: &str, command: &str) -> String {
        let (source, command) = (comment_text(source), comment_text(command));
        let mut h = format!(
            "# Imported from the URDF {source} by gaitlab:\n#   {command}\n# Joint coordinates are \
             the URDF joints' own angles (same zero, same sign).\n"
        );
        if !self.reversed.is_empty() {
            h.push_str(&format!(
                "# Traversed against their URDF direction (axis negated, angle kept): {}.\n",
                self.reversed.join(", ")
            ));
        }
        if !self.locked.is_empty() {
            let l: Vec<String> = self
                .locked
                .iter()
                .map(|(n, v)| format!("{n} = {v}"))
                .collect();
            h.push_str(&format!("# Locked joints: {}.\n", l.join(", ")));
        }
        for (k, links) in self.lumped.iter().enumerate() {
            if links.len() > 1 {
                h.push_str(&format!(
                    "# Link {k} lumps the URDF links {}.\n",
                    links.join(", ")
                ));
            }
        }
        h.push_str("# Left–right differences of the URDF robot:\n");
        for l in self.asymmetry.lines() {
            h.push_str(&format!("#   {l}\n"));
        }
        if let Some(m) = &self.moved {
            h.push_str("# Symmetrised (--symmetrize); largest changes:\n");
            for l in m.lines() {
                h.push_str(&format!("#   {l}\n"));
            }
        }
        h.push_str(&self.file.to_toml());
        h
    }
}
