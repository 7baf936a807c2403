//! From the URDF tree to gaitlab's chain: the path right foot → pelvis → left foot and its twelve
//! joints, every other joint locked (at zero, at `--lock` values, mimic joints following their
//! master), and each of the 13 links of the chain with everything it carries lumped into it
//! exactly (spatial inertias summed in one frame: masses, centres of mass, rotations and the
//! parallel-axis theorem included). Everything is written in the URDF root frame at the
//! configuration where the twelve joints are at their URDF zero.

use super::inertia::SpatialInertia;
use super::tree::{JointKind, Shape, Tree};
use super::{Fail, ImportError};
use crate::kinematics::Frame;
use crate::model::{NJ, NL};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// One of the twelve joints, in the root frame at the zero configuration.
#[derive(Debug, Clone)]
pub struct PathJoint {
    /// Index in the tree.
    pub joint: usize,
    pub name: String,
    /// Traversed from its URDF child to its URDF parent (most right-leg joints of a URDF rooted
    /// at the pelvis): the MDH axis is minus the URDF axis, so that q keeps its URDF sign.
    pub reversed: bool,
    /// The URDF joint frame's origin, a point of the axis.
    pub point: Vector3<f64>,
    /// The axis as gaitlab turns about it (the URDF axis, negated when reversed).
    pub dir: Vector3<f64>,
}

/// One of the 13 links of gaitlab's chain.
#[derive(Debug, Clone)]
pub struct Body {
    /// The URDF link of the path that names it (the heaviest path link of the group).
    pub name: String,
    /// Every URDF link lumped into it.
    pub links: Vec<String>,
    /// Lumped inertia, root frame.
    pub inertia: SpatialInertia,
}

/// A foot: the link the user named, its frame and the collision shapes of everything rigidly
/// attached to it (root frame).
#[derive(Debug, Clone)]
pub struct FootGroup {
    pub link: String,
    pub frame: Frame<f64>,
    pub shapes: Vec<Shape>,
}

#[derive(Debug, Clone)]
pub struct Chain {
    pub joints: Vec<PathJoint>,
    pub bodies: Vec<Body>,
    /// Right (index 0) and left foot.
    pub feet: [FootGroup; 2],
    /// Every locked joint with a degree of freedom and its value, in tree order.
    pub locked: Vec<(String, f64)>,
}

/// Lock values of every joint (0 for the twelve path joints).
fn lock_values(
    tree: &Tree,
    movable: &[usize],
    locks: &BTreeMap<String, f64>,
    fail: &Fail,
) -> Result<Vec<f64>, ImportError> {
    let mut q = vec![0.0; tree.joints.len()];
    let mut given = vec![false; tree.joints.len()];
    for (name, v) in locks {
        let el = format!("--lock {name}={v}");
        let j = tree
            .joint(name)
            .ok_or_else(|| fail.at(&el, format!("no joint named `{name}` in this URDF")))?;
        match tree.joints[j].kind {
            JointKind::Fixed => return Err(fail.at(&el, "this joint is fixed: nothing to lock")),
            JointKind::Unsupported(k) => {
                return Err(fail.at(&el, format!("a {k} joint cannot be locked at one value")))
            }
            _ => {}
        }
        if !v.is_finite() {
            return Err(fail.at(&el, "the value must be a finite number"));
        }
        let (jt, l) = (&tree.joints[j], &tree.joints[j].limit);
        let ranged = matches!(jt.kind, JointKind::Revolute | JointKind::Prismatic)
            && l.lower.is_finite()
            && l.upper.is_finite()
            && l.upper > l.lower;
        if ranged && !(l.lower..=l.upper).contains(v) {
            return Err(fail.at(
                &el,
                format!(
                    "{v} is outside the joint's limits [{}, {}] (<limit lower upper>)",
                    l.lower, l.upper
                ),
            ));
        }
        q[j] = *v;
        given[j] = true;
    }
    // A mimic joint that mimics itself, or a cycle of mimics (a mimics b, b mimics a), has no
    // value to follow.
    for (j, jt) in tree.joints.iter().enumerate() {
        let mut chain = vec![j];
        let mut cur = j;
        while let Some(m) = tree.joints[cur].mimic.as_ref().filter(|_| !given[cur]) {
            let Some(master) = tree.joint(&m.joint) else {
                break; // named below
            };
            if master == j {
                let names: Vec<String> = chain
                    .iter()
                    .map(|&k| format!("`{}`", tree.joints[k].name))
                    .collect();
                let el = format!("joint `{}` <mimic joint=\"{}\">", jt.name, m.joint);
                return Err(fail.at(
                    &el,
                    if chain.len() == 1 {
                        "the joint mimics itself: it has no value to follow".to_string()
                    } else {
                        format!(
                            "a cycle of mimic joints ({} mimics {}, which mimics `{}`): none \
                             has a value to follow (lock one with --lock NAME=VALUE)",
                            names[0],
                            names[1..].join(", which mimics "),
                            jt.name
                        )
                    },
                ));
            }
            if chain.contains(&master) {
                break; // a cycle further up the chain, named from one of its own joints
            }
            chain.push(master);
            cur = master;
        }
    }
    // Mimic joints follow their master (q = multiplier · q_master + offset), in as many passes
    // as the longest chain of mimics needs.
    for _ in 0..=tree.joints.len() {
        let mut changed = false;
        for (j, jt) in tree.joints.iter().enumerate() {
            let Some(m) = jt.mimic.as_ref().filter(|_| !given[j]) else {
                continue;
            };
            let el = format!("joint `{}` <mimic joint=\"{}\">", jt.name, m.joint);
            let master = tree
                .joint(&m.joint)
                .ok_or_else(|| fail.at(&el, "the mimicked joint is not in this URDF"))?;
            if movable.contains(&master) {
                return Err(fail.at(
                    &el,
                    "it mimics one of the twelve leg joints: gaitlab's joints are independent \
                     (lock it with --lock NAME=VALUE, or lock its master)",
                ));
            }
            let v = m.multiplier * q[master] + m.offset;
            if !v.is_finite() {
                return Err(fail.at(
                    &el,
                    format!(
                        "multiplier {} and offset {} give no finite value",
                        m.multiplier, m.offset
                    ),
                ));
            }
            if v != q[j] {
                q[j] = v;
                changed = true;
            }
        }
        if !changed {
            return Ok(q);
        }
    }
    // Without cycles, each pass settles one more link of the longest mimic chain, and there are
    // fewer links than joints: values still changing cannot happen.
    Err(fail.at(
        "<mimic>",
        "the mimic joints' values did not settle (a cycle of mimics)",
    ))
}

/// The path's movable joints, or the error naming what the path holds.
fn path_joints(
    tree: &Tree,
    path: &[(usize, bool)],
    locks: &BTreeMap<String, f64>,
    ends: (&str, &str),
    fail: &Fail,
) -> Result<Vec<(usize, bool)>, ImportError> {
    let el = format!("path {} → {}", ends.0, ends.1);
    let mut movable = vec![];
    for &(j, rev) in path {
        let jt = &tree.joints[j];
        let locked = locks.contains_key(&jt.name);
        match jt.kind {
            JointKind::Unsupported(k) => {
                return Err(fail.at(
                    &format!("joint `{}`", jt.name),
                    format!(
                        "a {k} joint on the leg path: gaitlab's legs have revolute joints only"
                    ),
                ))
            }
            JointKind::Prismatic if !locked => {
                return Err(fail.at(
                    &format!("joint `{}`", jt.name),
                    "a prismatic joint on the leg path: gaitlab's legs have revolute joints only \
                     (lock it with --lock NAME=VALUE)",
                ))
            }
            k if k.is_rotary() && !locked => movable.push((j, rev)),
            _ => {}
        }
    }
    // Locking rotary joints of the path leaves too few: those are leg joints.
    let locked_rotary: Vec<&str> = path
        .iter()
        .map(|&(j, _)| &tree.joints[j])
        .filter(|jt| jt.kind.is_rotary() && locks.contains_key(&jt.name))
        .map(|jt| jt.name.as_str())
        .collect();
    if movable.len() < NJ && !locked_rotary.is_empty() {
        let v = locks[locked_rotary[0]];
        let names: Vec<String> = locked_rotary.iter().map(|n| format!("`{n}`")).collect();
        return Err(fail.at(
            &format!("--lock {}={v}", locked_rotary[0]),
            format!(
                "{} {} a leg joint (on the {el}): gaitlab's twelve leg joints cannot be locked; \
                 with {} locked the path keeps {} revolute or continuous joints, gaitlab needs \
                 exactly {NJ}",
                names.join(", "),
                if names.len() == 1 { "is" } else { "are" },
                if names.len() == 1 { "it" } else { "them" },
                movable.len()
            ),
        ));
    }
    if movable.len() != NJ {
        let names: Vec<String> = movable
            .iter()
            .map(|&(j, _)| format!("`{}`", tree.joints[j].name))
            .collect();
        return Err(fail.at(
            &el,
            format!(
                "has {} revolute or continuous joints ({}); gaitlab needs exactly {NJ}, six per \
                 leg (lock the others with --lock NAME=VALUE)",
                movable.len(),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    }
    Ok(movable)
}

/// Builds the chain between the two feet.
pub fn build(
    tree: &Tree,
    feet: (&str, &str),
    locks: &BTreeMap<String, f64>,
    fail: &Fail,
) -> Result<Chain, ImportError> {
    let find = |name: &str, opt: &str| {
        tree.link(name).ok_or_else(|| {
            fail.at(
                &format!("{opt} {name}"),
                format!("no link named `{name}` in this URDF"),
            )
        })
    };
    let (r, l) = (find(feet.0, "--right-foot")?, find(feet.1, "--left-foot")?);
    if r == l {
        return Err(fail.at("--left-foot", "the two feet are the same link"));
    }
    let path = tree.path(r, l);
    let movable = path_joints(tree, &path, locks, feet, fail)?;
    let movable_idx: Vec<usize> = movable.iter().map(|m| m.0).collect();
    if let Some(j) = tree
        .joints
        .iter()
        .find(|j| matches!(j.kind, JointKind::Unsupported(_)))
    {
        let JointKind::Unsupported(k) = j.kind else {
            unreachable!()
        };
        return Err(fail.at(
            &format!("joint `{}`", j.name),
            format!("a {k} joint cannot be locked: gaitlab lumps everything off the leg path"),
        ));
    }
    let q = lock_values(tree, &movable_idx, locks, fail)?;
    let poses = tree.poses(&q);

    // Groups: the components of the tree without the twelve joints, numbered along the path.
    let n = tree.links.len();
    let mut group = vec![usize::MAX; n];
    let mut link = r;
    let mut g = 0;
    let mut seeds = vec![(r, 0usize)];
    for &(j, rev) in &path {
        let jt = &tree.joints[j];
        link = if rev { jt.parent } else { jt.child };
        if movable_idx.contains(&j) {
            g += 1;
        }
        seeds.push((link, g));
    }
    debug_assert_eq!(link, l);
    let mut adj: Vec<Vec<usize>> = vec![vec![]; n];
    for (j, jt) in tree.joints.iter().enumerate() {
        if !movable_idx.contains(&j) {
            adj[jt.parent].push(jt.child);
            adj[jt.child].push(jt.parent);
        }
    }
    for (s, gi) in seeds {
        if group[s] != usize::MAX {
            continue; // a path link joined to the previous one by a fixed or locked joint
        }
        group[s] = gi;
        let mut stack = vec![s];
        while let Some(k) = stack.pop() {
            for &o in &adj[k] {
                if group[o] == usize::MAX {
                    group[o] = gi;
                    stack.push(o);
                }
            }
        }
    }
    let path_links: Vec<usize> = std::iter::once(r)
        .chain(path.iter().map(|&(j, rev)| {
            let jt = &tree.joints[j];
            if rev {
                jt.parent
            } else {
                jt.child
            }
        }))
        .collect();
    let mut bodies = Vec::with_capacity(NL);
    for gi in 0..NL {
        let members: Vec<usize> = (0..n).filter(|&k| group[k] == gi).collect();
        let mut inertia = SpatialInertia::zero();
        for &k in &members {
            inertia = inertia.add(&tree.links[k].inertia.transformed(&poses[k]));
        }
        let name_link = path_links
            .iter()
            .filter(|&&k| group[k] == gi)
            .fold(None, |best: Option<usize>, &k| match best {
                Some(b) if tree.links[b].inertia.mass >= tree.links[k].inertia.mass => Some(b),
                _ => Some(k),
            })
            .expect("every group holds a path link");
        bodies.push(Body {
            name: tree.links[name_link].name.clone(),
            links: members
                .iter()
                .map(|&k| tree.links[k].name.clone())
                .collect(),
            inertia,
        });
    }
    let joints = movable
        .iter()
        .map(|&(j, reversed)| {
            let jt = &tree.joints[j];
            let f = poses[jt.parent].compose(&jt.origin);
            let u = f.rot * jt.axis;
            PathJoint {
                joint: j,
                name: jt.name.clone(),
                reversed,
                point: f.pos,
                dir: if reversed { -u } else { u },
            }
        })
        .collect();
    let poses = &poses;
    let group = &group;
    let foot = |link: usize, gi: usize| FootGroup {
        link: tree.links[link].name.clone(),
        frame: poses[link],
        shapes: (0..n)
            .filter(|&k| group[k] == gi)
            .flat_map(|k| {
                tree.links[k].shapes.iter().map(move |s| match s {
                    Shape::Box { frame, size } => Shape::Box {
                        frame: poses[k].compose(frame),
                        size: *size,
                    },
                    Shape::Sphere { centre, radius } => Shape::Sphere {
                        centre: poses[k].apply(centre),
                        radius: *radius,
                    },
                })
            })
            .collect(),
    };
    let locked = tree
        .order
        .iter()
        .filter(|&&j| {
            let k = tree.joints[j].kind;
            k != JointKind::Fixed && !movable_idx.contains(&j)
        })
        .map(|&j| (tree.joints[j].name.clone(), q[j]))
        .collect();
    Ok(Chain {
        joints,
        bodies,
        feet: [foot(r, 0), foot(l, NL - 1)],
        locked,
    })
}
