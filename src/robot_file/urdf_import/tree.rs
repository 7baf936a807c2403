//! The URDF as a kinematic tree (read with `urdf-rs`): links with their inertials and collision
//! shapes, joints with their origins, axes, limits and mimic tags, the checks that it is a tree,
//! and the path between two links.

use super::inertia::{unphysical, SpatialInertia};
use super::Fail;
use crate::kinematics::Frame;
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::collections::BTreeMap;

/// What a joint does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    /// floating, planar, spherical: several degrees of freedom, not lockable.
    Unsupported(&'static str),
}

impl JointKind {
    /// Revolute or continuous: the kind gaitlab's twelve joints are.
    pub fn is_rotary(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }
}

/// A collision shape the sole can be taken from, in its link's frame.
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    Box { frame: Frame<f64>, size: [f64; 3] },
    Sphere { centre: Vector3<f64>, radius: f64 },
}

#[derive(Debug, Clone)]
pub struct LinkNode {
    pub name: String,
    /// The link's inertial in its own frame.
    pub inertia: SpatialInertia,
    pub shapes: Vec<Shape>,
    /// Joint whose child this link is (None for the root).
    pub parent: Option<usize>,
}

/// The raw `<limit>` of a joint (urdf-rs gives 0 for absent attributes before URDF 1.2 and ±∞
/// from 1.2 on; both mean "not given" here for velocity and effort).
#[derive(Debug, Clone, Copy)]
pub struct RawLimit {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

#[derive(Debug, Clone)]
pub struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

#[derive(Debug, Clone)]
pub struct JointNode {
    pub name: String,
    pub kind: JointKind,
    pub parent: usize,
    pub child: usize,
    /// Joint frame in the parent link's frame.
    pub origin: Frame<f64>,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    pub limit: RawLimit,
    pub mimic: Option<Mimic>,
}

impl JointNode {
    /// The joint's motion at coordinate `q` (rotation about, or translation along, the axis).
    pub fn motion(&self, q: f64) -> Frame<f64> {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => Frame {
                rot: Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(self.axis), q)
                    .into_inner(),
                pos: Vector3::zeros(),
            },
            JointKind::Prismatic => Frame {
                rot: Matrix3::identity(),
                pos: self.axis * q,
            },
            _ => Frame::identity(),
        }
    }
}

/// The URDF's tree.
#[derive(Debug, Clone)]
pub struct Tree {
    pub name: String,
    pub links: Vec<LinkNode>,
    pub joints: Vec<JointNode>,
    by_link: BTreeMap<String, usize>,
    by_joint: BTreeMap<String, usize>,
    pub root: usize,
    /// Joints in an order where every joint's parent link is placed before it (from the root).
    pub order: Vec<usize>,
}

/// URDF rpy → rotation, R = Rz(yaw) · Ry(pitch) · Rx(roll).
pub fn rpy_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

fn pose(p: &urdf_rs::Pose) -> Frame<f64> {
    Frame {
        rot: rpy_matrix(&p.rpy),
        pos: Vector3::from(p.xyz.0),
    }
}

fn link_inertia(l: &urdf_rs::Link, fail: &Fail) -> Result<SpatialInertia, super::ImportError> {
    let inl = &l.inertial;
    let el = format!("link `{}` <inertial>", l.name);
    let m = inl.mass.value;
    let t = &inl.inertia;
    let vals = [m, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if vals
        .iter()
        .chain(inl.origin.xyz.iter())
        .chain(inl.origin.rpy.iter())
        .any(|v| !v.is_finite())
    {
        return Err(fail.at(&el, "has a non-finite value"));
    }
    if m < 0.0 {
        return Err(fail.at(&el, format!("negative mass {m}")));
    }
    let local = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if let Some(why) = unphysical(&local, 1e-9) {
        return Err(fail.at(&el, format!("not a physical inertia: {why}")));
    }
    let o = pose(&inl.origin);
    let i_c = o.rot * local * o.rot.transpose();
    Ok(SpatialInertia::from_com(m, &o.pos, &i_c))
}

fn shapes(l: &urdf_rs::Link) -> Vec<Shape> {
    l.collision
        .iter()
        .filter_map(|c| {
            let f = pose(&c.origin);
            match &c.geometry {
                urdf_rs::Geometry::Box { size } => Some(Shape::Box {
                    frame: f,
                    size: size.0,
                }),
                urdf_rs::Geometry::Sphere { radius } => Some(Shape::Sphere {
                    centre: f.pos,
                    radius: *radius,
                }),
                _ => None,
            }
        })
        .collect()
}

fn kind(k: &urdf_rs::JointType) -> JointKind {
    match k {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Floating => JointKind::Unsupported("floating"),
        urdf_rs::JointType::Planar => JointKind::Unsupported("planar"),
        urdf_rs::JointType::Spherical => JointKind::Unsupported("spherical"),
    }
}

impl Tree {
    /// Reads URDF text.
    pub fn parse(text: &str, fail: &Fail) -> Result<Tree, super::ImportError> {
        let u = urdf_rs::read_from_string(text).map_err(|e| super::ImportError::Parse {
            file: fail.file.clone(),
            message: e.to_string(),
        })?;
        // Names are written into the robot file (and its comments) and into messages: a
        // control character (a newline, a tab, an escape) would break them.
        let named = |what: &str, name: &str| {
            if name.chars().any(char::is_control) {
                Err(fail.at(
                    &format!("{what} {name:?}"),
                    "the name holds a control character (newline, tab, …): rename it",
                ))
            } else {
                Ok(())
            }
        };
        named("<robot name>", &u.name)?;
        let mut by_link = BTreeMap::new();
        let mut links = Vec::with_capacity(u.links.len());
        for l in &u.links {
            named("link", &l.name)?;
            if by_link.insert(l.name.clone(), links.len()).is_some() {
                return Err(fail.at(&format!("link `{}`", l.name), "defined twice"));
            }
            links.push(LinkNode {
                name: l.name.clone(),
                inertia: link_inertia(l, fail)?,
                shapes: shapes(l),
                parent: None,
            });
        }
        let mut by_joint = BTreeMap::new();
        let mut joints = Vec::with_capacity(u.joints.len());
        for j in &u.joints {
            named("joint", &j.name)?;
            let el = format!("joint `{}`", j.name);
            if by_joint.insert(j.name.clone(), joints.len()).is_some() {
                return Err(fail.at(&el, "defined twice"));
            }
            let link = |n: &str, role: &str| {
                by_link.get(n).copied().ok_or_else(|| {
                    fail.at(
                        &el,
                        format!("its {role} link `{n}` is not a link of this URDF"),
                    )
                })
            };
            let (parent, child) = (
                link(&j.parent.link, "parent")?,
                link(&j.child.link, "child")?,
            );
            if let Some(other) = links[child].parent {
                let other: &JointNode = &joints[other];
                return Err(fail.at(
                    &el,
                    format!(
                        "link `{}` is the child of two joints (`{}` and `{}`): not a tree",
                        j.child.link, other.name, j.name
                    ),
                ));
            }
            links[child].parent = Some(joints.len());
            let kind = kind(&j.joint_type);
            let mut axis = Vector3::from(j.axis.xyz.0);
            if kind != JointKind::Fixed {
                let n = axis.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(fail.at(&el, format!("axis {axis:?} has no direction")));
                }
                axis /= n;
            }
            let o = pose(&j.origin);
            if o.pos.iter().chain(o.rot.iter()).any(|v| !v.is_finite()) {
                return Err(fail.at(&format!("{el} <origin>"), "has a non-finite value"));
            }
            joints.push(JointNode {
                name: j.name.clone(),
                kind,
                parent,
                child,
                origin: o,
                axis,
                limit: RawLimit {
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                },
                mimic: j.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }),
            });
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&k| links[k].parent.is_none())
            .collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&k| links[k].name.as_str()).collect();
            return Err(fail.at(
                "<robot>",
                format!(
                    "a URDF has exactly one root link, found {} ({})",
                    roots.len(),
                    names.join(", ")
                ),
            ));
        }
        let root = roots[0];
        // Order joints from the root; a link never reached lies on a cycle.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        for (k, j) in joints.iter().enumerate() {
            children[j.parent].push(k);
        }
        let mut order = Vec::with_capacity(joints.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            for &j in children[l].iter().rev() {
                order.push(j);
                stack.push(joints[j].child);
            }
        }
        if order.len() != joints.len() {
            return Err(fail.at("<robot>", "the joints form a cycle: not a tree"));
        }
        Ok(Tree {
            name: u.name.clone(),
            links,
            joints,
            by_link,
            by_joint,
            root,
            order,
        })
    }

    pub fn link(&self, name: &str) -> Option<usize> {
        self.by_link.get(name).copied()
    }

    pub fn joint(&self, name: &str) -> Option<usize> {
        self.by_joint.get(name).copied()
    }

    /// Joints from `from` up to the common ancestor (traversed child → parent: `true`, reversed)
    /// and down to `to` (parent → child: `false`).
    pub fn path(&self, from: usize, to: usize) -> Vec<(usize, bool)> {
        let up = |mut l: usize| {
            let mut v = vec![];
            while let Some(j) = self.links[l].parent {
                v.push(j);
                l = self.joints[j].parent;
            }
            v
        };
        let (a, b) = (up(from), up(to));
        // Drop the common tail (joints above the common ancestor).
        let common = a
            .iter()
            .rev()
            .zip(b.iter().rev())
            .take_while(|(x, y)| x == y)
            .count();
        let mut p: Vec<(usize, bool)> = a[..a.len() - common].iter().map(|&j| (j, true)).collect();
        p.extend(b[..b.len() - common].iter().rev().map(|&j| (j, false)));
        p
    }

    /// Every link's frame in the root frame with joint coordinates `q` (by joint index).
    pub fn poses(&self, q: &[f64]) -> Vec<Frame<f64>> {
        let mut f = vec![Frame::identity(); self.links.len()];
        for &j in &self.order {
            let jt = &self.joints[j];
            f[jt.child] = f[jt.parent].compose(&jt.origin).compose(&jt.motion(q[j]));
        }
        f
    }
}
