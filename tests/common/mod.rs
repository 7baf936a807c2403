//! Test support shared by the URDF tests: a minimal XML scanner and an independent spatial-vector
//! model of a URDF (Featherstone's 6D algebra, Plücker transforms from `<origin xyz rpy>`, spatial
//! inertias from `<inertial>`) with the recursive Newton–Euler algorithm. Nothing of gaitlab is
//! used: the model is built from the URDF text alone. It can be rooted at any link (joints
//! between the root and the URDF root are then traversed backwards) and can hold joints fixed at
//! given values (locked joints).
#![allow(dead_code)]

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use std::collections::HashMap;

// ---------------------------------------------------------------------------------------------
// A minimal XML scanner: enough for URDF (tags, attributes, comments, the XML declaration).

#[derive(Debug, Clone)]
pub struct Element {
    pub name: String,
    pub attrs: HashMap<String, String>,
    pub children: Vec<Element>,
}

impl Element {
    pub fn attr(&self, k: &str) -> &str {
        self.attrs
            .get(k)
            .unwrap_or_else(|| panic!("<{}> has no attribute {k}", self.name))
    }
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    pub fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

pub fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

pub fn parse_xml(text: &str) -> Element {
    let mut stack: Vec<Element> = vec![Element {
        name: "#document".into(),
        attrs: HashMap::new(),
        children: vec![],
    }];
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        rest = &rest[start..];
        if rest.starts_with("<!--") {
            let end = rest.find("-->").expect("unterminated comment");
            rest = &rest[end + 3..];
            continue;
        }
        if rest.starts_with("<?") {
            let end = rest.find("?>").expect("unterminated declaration");
            rest = &rest[end + 2..];
            continue;
        }
        let end = rest.find('>').expect("unterminated tag");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let done = stack.pop().expect("unbalanced closing tag");
            assert_eq!(done.name, name.trim(), "mismatched closing tag");
            stack.last_mut().unwrap().children.push(done);
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let (name, mut a) = match tag.find(char::is_whitespace) {
            Some(i) => (&tag[..i], &tag[i..]),
            None => (tag, ""),
        };
        let mut attrs = HashMap::new();
        loop {
            a = a.trim_start();
            if a.is_empty() {
                break;
            }
            let eq = a.find('=').expect("attribute without =");
            let key = a[..eq].trim().to_string();
            a = a[eq + 1..].trim_start();
            let quote = a.chars().next().expect("attribute without value");
            assert!(quote == '"' || quote == '\'', "unquoted attribute");
            let close = a[1..].find(quote).expect("unterminated attribute") + 1;
            attrs.insert(key, unescape(&a[1..close]));
            a = &a[close + 1..];
        }
        let el = Element {
            name: name.to_string(),
            attrs,
            children: vec![],
        };
        if self_closing {
            stack.last_mut().unwrap().children.push(el);
        } else {
            stack.push(el);
        }
    }
    assert_eq!(stack.len(), 1, "unclosed elements");
    let mut doc = stack.pop().unwrap();
    assert_eq!(doc.children.len(), 1, "one root element");
    doc.children.pop().unwrap()
}

pub fn floats(s: &str) -> Vec<f64> {
    s.split_whitespace()
        .map(|x| x.parse::<f64>().expect("a number"))
        .collect()
}

pub fn vec3(s: &str) -> Vector3<f64> {
    let v = floats(s);
    assert_eq!(v.len(), 3);
    Vector3::new(v[0], v[1], v[2])
}

// ---------------------------------------------------------------------------------------------
// Spatial algebra (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2): motion vectors
// [ω; v], force vectors [n; f], Plücker transforms X = [E 0; −E r× E].

pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// URDF rpy: the child frame's axes in the parent are Rz(y) Ry(p) Rx(r).
pub fn rpy_matrix(rpy: &Vector3<f64>) -> Matrix3<f64> {
    rot_z(rpy.z) * rot_y(rpy.y) * rot_x(rpy.x)
}

/// Rotation by angle `q` about unit axis `u` (Rodrigues).
pub fn axis_angle(u: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let k = skew(u);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// Plücker transform from parent to child coordinates for a child frame with axes `r` and
/// origin `p` in the parent.
pub fn plucker(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix6<f64> {
    let e = r.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(p)));
    x
}

pub fn crm(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = Vector3::new(v[0], v[1], v[2]);
    let u = Vector3::new(v[3], v[4], v[5]);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&u));
    m
}

pub fn crf(v: &Vector6<f64>) -> Matrix6<f64> {
    -crm(v).transpose()
}

/// Spatial inertia about the frame origin of a body of mass m, centre of mass c and rotational
/// inertia ic about c.
pub fn mci(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut i = Matrix6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + cx * cx.transpose() * m));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
    i.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(cx.transpose() * m));
    i.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    i
}

// ---------------------------------------------------------------------------------------------
// The model built from the URDF.

/// A rigid frame (rotation, origin) relative to another.
pub type Rigid = (Matrix3<f64>, Vector3<f64>);

fn compose(a: &Rigid, b: &Rigid) -> Rigid {
    (a.0 * b.0, a.1 + a.0 * b.1)
}

fn invert(a: &Rigid) -> Rigid {
    let rt = a.0.transpose();
    (rt, -(rt * a.1))
}

pub struct Body {
    /// Index of the parent body (the root is body 0, with no joint).
    pub parent: usize,
    /// The body's frame in its parent's: `before · Rot(axis, sign · q) · after`.
    pub before: Rigid,
    pub after: Rigid,
    /// Joint axis; None for a fixed (or locked) joint.
    pub axis: Option<Vector3<f64>>,
    /// −1 when the joint is traversed from its URDF child to its URDF parent.
    pub sign: f64,
    pub joint_name: String,
    pub inertia: Matrix6<f64>,
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl Body {
    /// The body's frame in its parent's at joint coordinate q.
    fn frame(&self, q: f64) -> Rigid {
        let u = self.axis.unwrap_or(Vector3::z());
        compose(
            &compose(
                &self.before,
                &(axis_angle(&u, self.sign * q), Vector3::zeros()),
            ),
            &self.after,
        )
    }

    /// The motion subspace in body coordinates: the rotation about `sign · axis` through the
    /// origin of the frame `before` places.
    fn subspace(&self) -> Vector6<f64> {
        let Some(u) = self.axis else {
            return Vector6::zeros();
        };
        let rt = self.after.0.transpose();
        let w = rt * u * self.sign;
        let c = -(rt * self.after.1);
        let v = c.cross(&w);
        Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
    }
}

pub struct Model {
    pub root_inertia: Matrix6<f64>,
    /// Bodies 1.. in topological order (parents before children); index 0 is the root.
    pub bodies: Vec<Body>,
    pub names: Vec<String>,
    pub total_mass: f64,
}

pub fn link_inertia(link: &Element) -> (f64, Matrix6<f64>) {
    let Some(inl) = link.child("inertial") else {
        return (0.0, Matrix6::zeros());
    };
    let m: f64 = inl.child("mass").unwrap().attr("value").parse().unwrap();
    let (c, r) = match inl.child("origin") {
        Some(o) => (
            vec3(o.attrs.get("xyz").map(String::as_str).unwrap_or("0 0 0")),
            rpy_matrix(&vec3(
                o.attrs.get("rpy").map(String::as_str).unwrap_or("0 0 0"),
            )),
        ),
        None => (Vector3::zeros(), Matrix3::identity()),
    };
    let t = inl.child("inertia").unwrap();
    let g = |k: &str| -> f64 { t.attr(k).parse().unwrap() };
    let ic_local = Matrix3::new(
        g("ixx"),
        g("ixy"),
        g("ixz"),
        g("ixy"),
        g("iyy"),
        g("iyz"),
        g("ixz"),
        g("iyz"),
        g("izz"),
    );
    (m, mci(m, &c, &(r * ic_local * r.transpose())))
}

/// The URDF as a model rooted at its own root link, every joint free.
pub fn build_model(urdf: &str) -> Model {
    build_model_rooted(urdf, None, &HashMap::new())
}

/// The URDF as a model rooted at link `root` (the URDF's root when None), with the joints named
/// in `locked` fixed at the given values. Joints between `root` and the URDF's root are
/// traversed backwards: the body on the URDF parent's side moves by `Rot(axis, −q)` relative to
/// the one on the child's side, so q keeps its URDF meaning.
pub fn build_model_rooted(urdf: &str, root: Option<&str>, locked: &HashMap<String, f64>) -> Model {
    let robot = parse_xml(urdf);
    assert_eq!(robot.name, "robot");
    let links: HashMap<&str, &Element> = robot.all("link").map(|l| (l.attr("name"), l)).collect();
    let joints: Vec<&Element> = robot.all("joint").collect();
    let end = |j: &Element, which: &str| j.child(which).unwrap().attr("link").to_string();
    let root = match root {
        Some(r) => r.to_string(),
        None => {
            let children: Vec<String> = joints.iter().map(|j| end(j, "child")).collect();
            let roots: Vec<&str> = robot
                .all("link")
                .map(|l| l.attr("name"))
                .filter(|n| !children.iter().any(|c| c == n))
                .collect();
            assert_eq!(roots.len(), 1, "one root link");
            roots[0].to_string()
        }
    };
    let mut total_mass = 0.0;
    let (m0, root_inertia) = link_inertia(links[root.as_str()]);
    total_mass += m0;
    let mut names = vec![root];
    let mut bodies = vec![];
    let mut used = vec![false; joints.len()];
    // Breadth-first from the root over the undirected tree: parents come before children.
    let mut k = 0;
    while k < names.len() {
        let here = names[k].clone();
        for (ji, j) in joints.iter().enumerate() {
            let (p, c) = (end(j, "parent"), end(j, "child"));
            if used[ji] || (p != here && c != here) {
                continue;
            }
            used[ji] = true;
            let forward = p == here;
            let o = j.child("origin").unwrap();
            let origin: Rigid = (rpy_matrix(&vec3(o.attr("rpy"))), vec3(o.attr("xyz")));
            let name = j.attr("name").to_string();
            let axis = match j.attr("type") {
                "fixed" => None,
                "revolute" | "continuous" => Some(
                    j.child("axis")
                        .map(|a| vec3(a.attr("xyz")))
                        .unwrap_or(Vector3::x())
                        .normalize(),
                ),
                t => panic!("unsupported joint type {t}"),
            };
            let (axis, fixed) = match (axis, locked.get(&name)) {
                (Some(u), Some(v)) => (None, (axis_angle(&u, *v), Vector3::zeros())),
                (a, _) => (a, (Matrix3::identity(), Vector3::zeros())),
            };
            let (before, after, sign) = if forward {
                (
                    compose(&origin, &fixed),
                    (Matrix3::identity(), Vector3::zeros()),
                    1.0,
                )
            } else {
                (
                    (Matrix3::identity(), Vector3::zeros()),
                    invert(&compose(&origin, &fixed)),
                    -1.0,
                )
            };
            let lim = j.child("limit");
            let l = |key: &str| -> f64 {
                lim.and_then(|l| l.attrs.get(key))
                    .map(|v| v.parse().unwrap())
                    .unwrap_or(f64::NAN)
            };
            let other = if forward { c } else { p };
            let (m, inertia) = link_inertia(links[other.as_str()]);
            total_mass += m;
            bodies.push(Body {
                parent: k,
                before,
                after,
                axis,
                sign,
                joint_name: name,
                inertia,
                lower: l("lower"),
                upper: l("upper"),
                velocity: l("velocity"),
                effort: l("effort"),
            });
            names.push(other);
        }
        k += 1;
    }
    assert_eq!(names.len(), links.len(), "every link reached from the root");
    Model {
        root_inertia,
        bodies,
        names,
        total_mass,
    }
}

/// Featherstone's RNEA with the root fixed: returns each joint's torque (by joint name) and
/// the root's spatial force [moment about the root origin; force] in root coordinates, i.e.
/// the wrench the world must exert on the root. `q`, `qd`, `qdd` by joint name; `gravity` in
/// root coordinates. Also returns every body's frame in the root (rotation, origin).
#[allow(clippy::type_complexity)]
pub fn rnea(
    m: &Model,
    q: &HashMap<String, (f64, f64, f64)>,
    gravity: &Vector3<f64>,
) -> (
    HashMap<String, f64>,
    Vector6<f64>,
    Vec<(Matrix3<f64>, Vector3<f64>)>,
) {
    rnea_moving_root(m, q, gravity, &Vector6::zeros())
}

/// [`rnea`] with the root (at rest) given a spatial acceleration `a_root` = [ω̇; v̇ of its
/// origin] besides gravity.
#[allow(clippy::type_complexity)]
pub fn rnea_moving_root(
    m: &Model,
    q: &HashMap<String, (f64, f64, f64)>,
    gravity: &Vector3<f64>,
    a_root: &Vector6<f64>,
) -> (
    HashMap<String, f64>,
    Vector6<f64>,
    Vec<(Matrix3<f64>, Vector3<f64>)>,
) {
    let n = m.bodies.len() + 1;
    let mut v = vec![Vector6::zeros(); n];
    let mut a = vec![Vector6::zeros(); n];
    let mut f = vec![Vector6::zeros(); n];
    let mut xup = vec![Matrix6::identity(); n];
    let mut frames = vec![(Matrix3::identity(), Vector3::zeros()); n];
    // The root's spatial acceleration is −a_gravity (gravity as a fictitious base acceleration).
    a[0] = Vector6::new(0.0, 0.0, 0.0, -gravity.x, -gravity.y, -gravity.z) + a_root;
    f[0] = m.root_inertia * a[0];
    let mut s_of = vec![Vector6::zeros(); n];
    for (bi, b) in m.bodies.iter().enumerate() {
        let i = bi + 1;
        let (qi, qdi, qddi) = match b.axis {
            Some(_) => q[&b.joint_name],
            None => (0.0, 0.0, 0.0),
        };
        let (r, p) = b.frame(qi);
        xup[i] = plucker(&r, &p);
        frames[i] = compose(&frames[b.parent], &(r, p));
        let s = b.subspace();
        s_of[i] = s;
        let vj = s * qdi;
        v[i] = xup[i] * v[b.parent] + vj;
        a[i] = xup[i] * a[b.parent] + s * qddi + crm(&v[i]) * vj;
        f[i] = b.inertia * a[i] + crf(&v[i]) * b.inertia * v[i];
    }
    let mut tau = HashMap::new();
    for i in (1..n).rev() {
        let b = &m.bodies[i - 1];
        if b.axis.is_some() {
            tau.insert(b.joint_name.clone(), s_of[i].dot(&f[i]));
        }
        let fp = xup[i].transpose() * f[i];
        f[b.parent] += fp;
    }
    (tau, f[0], frames)
}
