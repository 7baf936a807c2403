//! Independent check of the URDF export: the URDF that `to_urdf` writes is parsed here by a
//! minimal XML scanner, turned into a spatial-vector model (Featherstone's 6D motion/force
//! vectors, Plücker transforms built from `<origin xyz rpy>`, spatial inertias from
//! `<inertial>`), and Featherstone's recursive Newton–Euler algorithm (RNEA, as in spatial_v2's
//! `ID.m`) is run on it with gravity (−9.81, 0, 0) in the root frame. Nothing of gaitlab but
//! the URDF text is used to build this second model: its joint torques must equal
//! `gaitlab::dynamics::inverse_dynamics(..).tau` and the root's spatial force must equal the
//! stance-foot reaction `.reaction` (force; moment about the root origin) to round-off.

use gaitlab::dynamics::inverse_dynamics;
use gaitlab::kinematics::forward_kinematics;
use gaitlab::model::{Robot, NJ};
use gaitlab::robot_file::urdf::to_urdf;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

// ---------------------------------------------------------------------------------------------
// A minimal XML scanner: enough for URDF (tags, attributes, comments, the XML declaration).

#[derive(Debug, Clone)]
struct Element {
    name: String,
    attrs: HashMap<String, String>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, k: &str) -> &str {
        self.attrs
            .get(k)
            .unwrap_or_else(|| panic!("<{}> has no attribute {k}", self.name))
    }
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn parse_xml(text: &str) -> Element {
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

fn floats(s: &str) -> Vec<f64> {
    s.split_whitespace()
        .map(|x| x.parse::<f64>().expect("a number"))
        .collect()
}

fn vec3(s: &str) -> Vector3<f64> {
    let v = floats(s);
    assert_eq!(v.len(), 3);
    Vector3::new(v[0], v[1], v[2])
}

// ---------------------------------------------------------------------------------------------
// Spatial algebra (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2): motion vectors
// [ω; v], force vectors [n; f], Plücker transforms X = [E 0; −E r× E].

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// URDF rpy: the child frame's axes in the parent are Rz(y) Ry(p) Rx(r).
fn rpy_matrix(rpy: &Vector3<f64>) -> Matrix3<f64> {
    rot_z(rpy.z) * rot_y(rpy.y) * rot_x(rpy.x)
}

/// Rotation by angle `q` about unit axis `u` (Rodrigues).
fn axis_angle(u: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let k = skew(u);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// Plücker transform from parent to child coordinates for a child frame with axes `r` and
/// origin `p` in the parent.
fn plucker(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix6<f64> {
    let e = r.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(p)));
    x
}

fn crm(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = Vector3::new(v[0], v[1], v[2]);
    let u = Vector3::new(v[3], v[4], v[5]);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&u));
    m
}

fn crf(v: &Vector6<f64>) -> Matrix6<f64> {
    -crm(v).transpose()
}

/// Spatial inertia about the frame origin of a body of mass m, centre of mass c and rotational
/// inertia ic about c.
fn mci(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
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

struct Body {
    /// Index of the parent body (the root is body 0, with no joint).
    parent: usize,
    /// Fixed part of the joint transform (parent → joint frame), as a child frame r, p.
    r_tree: Matrix3<f64>,
    p_tree: Vector3<f64>,
    /// Joint axis in the joint frame; None for a fixed joint.
    axis: Option<Vector3<f64>>,
    joint_name: String,
    inertia: Matrix6<f64>,
    lower: f64,
    upper: f64,
    velocity: f64,
    effort: f64,
}

struct Model {
    root_inertia: Matrix6<f64>,
    /// Bodies 1.. in topological order (parents before children); index 0 is the root.
    bodies: Vec<Body>,
    names: Vec<String>,
    total_mass: f64,
}

fn link_inertia(link: &Element) -> (f64, Matrix6<f64>) {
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

fn build_model(urdf: &str) -> Model {
    let robot = parse_xml(urdf);
    assert_eq!(robot.name, "robot");
    let links: HashMap<&str, &Element> = robot.all("link").map(|l| (l.attr("name"), l)).collect();
    let joints: Vec<&Element> = robot.all("joint").collect();
    let children: Vec<&str> = joints
        .iter()
        .map(|j| j.child("child").unwrap().attr("link"))
        .collect();
    let roots: Vec<&str> = robot
        .all("link")
        .map(|l| l.attr("name"))
        .filter(|n| !children.contains(n))
        .collect();
    assert_eq!(roots.len(), 1, "one root link");
    let mut total_mass = 0.0;
    let (m0, root_inertia) = link_inertia(links[roots[0]]);
    total_mass += m0;
    let mut names = vec![roots[0].to_string()];
    let mut bodies = vec![];
    // Breadth-first from the root: parents come before children.
    let mut k = 0;
    while k < names.len() {
        let pname = names[k].clone();
        for j in joints
            .iter()
            .filter(|j| j.child("parent").unwrap().attr("link") == pname)
        {
            let cname = j.child("child").unwrap().attr("link");
            let o = j.child("origin").unwrap();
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
            let lim = j.child("limit");
            let l = |key: &str| -> f64 {
                lim.and_then(|l| l.attrs.get(key))
                    .map(|v| v.parse().unwrap())
                    .unwrap_or(f64::NAN)
            };
            let (m, inertia) = link_inertia(links[cname]);
            total_mass += m;
            bodies.push(Body {
                parent: k,
                r_tree: rpy_matrix(&vec3(o.attr("rpy"))),
                p_tree: vec3(o.attr("xyz")),
                axis,
                joint_name: j.attr("name").to_string(),
                inertia,
                lower: l("lower"),
                upper: l("upper"),
                velocity: l("velocity"),
                effort: l("effort"),
            });
            names.push(cname.to_string());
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
fn rnea(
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
fn rnea_moving_root(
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
        let u = b.axis.unwrap_or(Vector3::z());
        let rj = axis_angle(&u, qi);
        let r = b.r_tree * rj;
        xup[i] = plucker(&r, &b.p_tree);
        let (rp, pp) = frames[b.parent];
        frames[i] = (rp * r, pp + rp * b.p_tree);
        let s = if b.axis.is_some() {
            Vector6::new(u.x, u.y, u.z, 0.0, 0.0, 0.0)
        } else {
            Vector6::zeros()
        };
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

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

#[test]
fn urdf_model_structure_matches_the_robot() {
    let robot = Robot::spejbl();
    let model = build_model(&to_urdf(&robot));
    assert_eq!(
        model.names[0], robot.links[0].name,
        "root is the stance foot"
    );
    assert_eq!(model.total_mass, robot.total_mass());
    let revolute: Vec<&Body> = model.bodies.iter().filter(|b| b.axis.is_some()).collect();
    assert_eq!(revolute.len(), NJ);
    for (j, b) in revolute.iter().enumerate() {
        let jt = &robot.joints[j];
        assert_eq!(b.joint_name, jt.name, "chain order");
        assert_eq!(model.names[b.parent], robot.links[j].name);
        assert_eq!(b.lower, jt.limits.q_min);
        assert_eq!(b.upper, jt.limits.q_max);
        assert_eq!(b.velocity, jt.limits.dq_max);
        assert_eq!(b.effort, jt.limits.tau_max);
    }
    assert_eq!(model.names.last().unwrap(), "sole13");
}

#[test]
fn urdf_rnea_reproduces_gaitlab_torques_and_reaction() {
    let robot = Robot::spejbl();
    let urdf = to_urdf(&robot);
    let model = build_model(&urdf);
    let gravity = Vector3::new(-9.81, 0.0, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut worst_tau, mut worst_force, mut worst_moment, mut worst_frame) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for trial in 0..200 {
        let q = random_vec(&mut rng, 1.0);
        let (dq, ddq) = if trial == 0 {
            ([0.0; NJ], [0.0; NJ])
        } else {
            (random_vec(&mut rng, 3.0), random_vec(&mut rng, 20.0))
        };
        let by_name: HashMap<String, (f64, f64, f64)> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| (jt.name.clone(), (q[j], dq[j], ddq[j])))
            .collect();
        let (tau, root, frames) = rnea(&model, &by_name, &gravity);
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);

        let tau_scale = id.tau.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for (j, jt) in robot.joints.iter().enumerate() {
            worst_tau = worst_tau.max((tau[&jt.name] - id.tau[j]).abs() / tau_scale);
        }
        let force = Vector3::new(root[3], root[4], root[5]);
        let moment = Vector3::new(root[0], root[1], root[2]);
        worst_force = worst_force
            .max((force - id.reaction.force).norm() / id.reaction.force.norm().max(1e-3));
        worst_moment = worst_moment
            .max((moment - id.reaction.moment).norm() / id.reaction.moment.norm().max(1e-3));

        // Frames from the URDF tree (joint frames are the link frames) against gaitlab's FK.
        let fk = forward_kinematics(&robot, &q);
        for (i, name) in model.names.iter().enumerate() {
            let k = if name == "sole13" {
                NJ + 1
            } else {
                robot.links.iter().position(|l| &l.name == name).unwrap()
            };
            let (r, p) = frames[i];
            worst_frame = worst_frame
                .max((r - fk[k].rot).abs().max())
                .max((p - fk[k].pos).abs().max());
        }
    }
    println!(
        "URDF RNEA vs gaitlab: torques {worst_tau:.2e}, reaction force {worst_force:.2e}, \
         reaction moment {worst_moment:.2e} (relative); frames {worst_frame:.2e}"
    );
    assert!(worst_tau < 1e-10, "torques differ: {worst_tau:e}");
    assert!(
        worst_force < 1e-10,
        "reaction force differs: {worst_force:e}"
    );
    assert!(
        worst_moment < 1e-10,
        "reaction moment differs: {worst_moment:e}"
    );
    assert!(worst_frame < 1e-12, "frames differ: {worst_frame:e}");
}

#[test]
fn urdf_of_a_modified_robot_follows_the_modification() {
    // Off-diagonal inertia, general twists and r ≠ 0 (Trans_z along the joint axis): the export
    // must carry them all (the URDF writer takes any Robot, symmetric or not).
    let robot = general_robot();
    let model = build_model(&to_urdf(&robot));
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let q = random_vec(&mut rng, 1.0);
        let dq = random_vec(&mut rng, 3.0);
        let ddq = random_vec(&mut rng, 20.0);
        let by_name: HashMap<String, (f64, f64, f64)> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| (jt.name.clone(), (q[j], dq[j], ddq[j])))
            .collect();
        let (tau, root, _) = rnea(&model, &by_name, &Vector3::new(-9.81, 0.0, 0.0));
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);
        let scale = id.tau.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for (j, jt) in robot.joints.iter().enumerate() {
            worst = worst.max((tau[&jt.name] - id.tau[j]).abs() / scale);
        }
        let w = id.reaction.to_array();
        let got = [root[3], root[4], root[5], root[0], root[1], root[2]];
        let wscale = w.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for k in 0..6 {
            worst = worst.max((got[k] - w[k]).abs() / wscale);
        }
    }
    println!("modified robot: URDF RNEA vs gaitlab worst relative residual {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// A robot that uses every branch of the DH steps: general twists α, r ≠ 0, off-diagonal
/// inertia and a centre of mass off the link axes.
fn general_robot() -> Robot {
    let mut robot = Robot::spejbl();
    robot.links[6].inertia[(0, 1)] = 1.0e-5;
    robot.links[6].inertia[(1, 0)] = 1.0e-5;
    robot.links[6].inertia[(1, 2)] = -2.0e-5;
    robot.links[6].inertia[(2, 1)] = -2.0e-5;
    robot.links[3].com = Vector3::new(0.05, 0.004, -0.003);
    robot.joints[3].dh = gaitlab::model::Dh::new(0.3, 0.2, 0.015, 0.12);
    robot.joints[8].dh = gaitlab::model::Dh::new(-1.2, -0.4, -0.01, 0.01);
    robot.joints[0].dh = gaitlab::model::Dh::new(0.0, 0.1, 0.02, 0.042);
    robot
}

/// The 18×18 D of eq. (4) from the URDF model: column k is [root force; root moment; τ] for a
/// unit acceleration of coordinate k of [⁰V̇₀, ⁰ω̇₀, q̈], at rest, without gravity.
#[test]
fn urdf_mass_matrix_matches_crba() {
    for robot in [Robot::spejbl(), general_robot()] {
        let model = build_model(&to_urdf(&robot));
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let q = random_vec(&mut rng, 1.0);
            let d = gaitlab::dynamics::crba_full(&robot, &q);
            let ds = gaitlab::dynamics::crba(&robot, &q);
            let scale = d.abs().max();
            for k in 0..18 {
                let mut a_root = Vector6::zeros();
                let mut ddq = [0.0; NJ];
                match k {
                    0..=2 => a_root[3 + k] = 1.0,
                    3..=5 => a_root[k - 3] = 1.0,
                    _ => ddq[k - 6] = 1.0,
                }
                let by_name: HashMap<String, (f64, f64, f64)> = robot
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(j, jt)| (jt.name.clone(), (q[j], 0.0, ddq[j])))
                    .collect();
                let (tau, root, _) = rnea_moving_root(&model, &by_name, &Vector3::zeros(), &a_root);
                let mut col = [0.0; 18];
                col[..3].copy_from_slice(&[root[3], root[4], root[5]]);
                col[3..6].copy_from_slice(&[root[0], root[1], root[2]]);
                for (j, jt) in robot.joints.iter().enumerate() {
                    col[6 + j] = tau[&jt.name];
                }
                for r in 0..18 {
                    worst = worst.max((col[r] - d[(r, k)]).abs() / scale);
                    if r >= 6 && k >= 6 {
                        worst = worst.max((col[r] - ds[(r - 6, k - 6)]).abs() / scale);
                    }
                }
            }
        }
        println!(
            "{}: URDF mass matrix vs crba_full: worst relative {worst:.2e}",
            robot.name
        );
        assert!(worst < 1e-10, "{worst:e}");
    }
}

/// Writes the fixture that `tests/pinocchio_check.py` reads: the URDF and a few random states
/// with gaitlab's torques, reaction and mass matrix. Not part of the default suite:
/// `cargo test --release --test urdf -- --ignored write_pinocchio_fixture`.
#[test]
#[ignore]
fn write_pinocchio_fixture() {
    let dir = std::env::var("GAITLAB_PINOCCHIO_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target/pinocchio-check").into());
    std::fs::create_dir_all(&dir).unwrap();
    let robot = Robot::spejbl();
    std::fs::write(format!("{dir}/spejbl.urdf"), to_urdf(&robot)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut cases = vec![];
    for _ in 0..20 {
        let q = random_vec(&mut rng, 1.0);
        let dq = random_vec(&mut rng, 3.0);
        let ddq = random_vec(&mut rng, 20.0);
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);
        let d = gaitlab::dynamics::crba(&robot, &q);
        let m: Vec<Vec<f64>> = (0..NJ)
            .map(|r| (0..NJ).map(|c| d[(r, c)]).collect())
            .collect();
        cases.push(serde_json::json!({
            "q": q, "dq": dq, "ddq": ddq, "tau": id.tau,
            "reaction_force": [id.reaction.force.x, id.reaction.force.y, id.reaction.force.z],
            "reaction_moment": [id.reaction.moment.x, id.reaction.moment.y, id.reaction.moment.z],
            "mass_matrix": m,
        }));
    }
    let joints: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    let doc = serde_json::json!({ "gravity": [-robot.gravity, 0.0, 0.0], "joints": joints, "cases": cases });
    std::fs::write(
        format!("{dir}/cases.json"),
        serde_json::to_string_pretty(&doc).unwrap(),
    )
    .unwrap();
    println!("wrote {dir}/spejbl.urdf and {dir}/cases.json");
}
