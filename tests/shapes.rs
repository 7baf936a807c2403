//! The links' shapes and their distances (issue 19, item 6):
//!
//! * parry's signed distance against hand computations (two boxes, a capsule and a box, a
//!   capsule and the ground) and against dense point sampling of the shapes;
//! * the plan's shape clearance against an independent check of the feet's boxes (their
//!   corners and edge samples tested against the other box, by hand), and a deliberately
//!   colliding posture giving ≤ 0;
//! * the replay's link-contact report on legs made to touch, and the shapes the simulator's
//!   foot colliders are built from.

use gaitlab::kinematics::{forward_kinematics, Frame};
use gaitlab::model::{Robot, NJ, NL};
use gaitlab::plan::{optimize, Plan, PlanRequest};
use gaitlab::shapes::{
    placed_frames, signed_distance, sole_box, to_pose, RobotShapes, LEFT_LEG, RIGHT_LEG,
};
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{Capsule, Cuboid, HalfSpace};
use std::sync::OnceLock;

fn plan() -> &'static Plan {
    static P: OnceLock<Plan> = OnceLock::new();
    P.get_or_init(|| optimize(&Robot::spejbl(), &PlanRequest::default(), &mut |_| {}).unwrap())
}

fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Two unit-half-extent boxes: side by side with a 0.5 gap, then the second turned 45° about
/// z so its edge points at the first (gap 3 − √2 − 1 by hand), then overlapping by 0.25
/// (signed distance −0.25: the penetration along x).
#[test]
fn box_distances_match_hand_computations() {
    let b = Cuboid::new(Vector::new(1.0, 1.0, 1.0));
    let at = |x: f64, a: f64| {
        to_pose(&Frame {
            rot: rot_z(a),
            pos: Vector3::new(x, 0.0, 0.0),
        })
    };
    let o = Pose::IDENTITY;
    let d = signed_distance(&o, &b, &at(2.5, 0.0), &b);
    assert!((d - 0.5).abs() < 1e-12, "{d}");
    let d = signed_distance(&o, &b, &at(3.0, std::f64::consts::FRAC_PI_4), &b);
    assert!((d - (3.0 - 2f64.sqrt() - 1.0)).abs() < 1e-9, "{d}");
    let d = signed_distance(&o, &b, &at(1.75, 0.0), &b);
    assert!((d + 0.25).abs() < 1e-9, "{d}");
    // A capsule (radius 0.1, axis along y) above a box face and above the ground.
    let c = Capsule::new(Vector::new(0.0, -0.5, 0.0), Vector::new(0.0, 0.5, 0.0), 0.1);
    let d = signed_distance(&o, &b, &at(1.3, 0.0), &c);
    assert!((d - 0.2).abs() < 1e-9, "{d}");
    let g = HalfSpace::new(Vector::new(1.0, 0.0, 0.0));
    // Turned 0.3 rad about z, the segment's lower end is 0.5·sin 0.3 below its centre.
    let d = signed_distance(&o, &g, &at(0.35, 0.3), &c);
    assert!((d - (0.35 - 0.5 * 0.3f64.sin() - 0.1)).abs() < 1e-9, "{d}");
}

/// Points sampled densely on a box's surface and a capsule's axis: the smallest point-to-shape
/// distance (by hand: box point to the capsule's segment, minus the radius) bounds parry's
/// from above and comes within the sampling's resolution of it.
#[test]
fn sampled_points_bound_the_distance() {
    let half = Vector3::new(0.01, 0.055, 0.085);
    let b = Cuboid::new(Vector::new(half.x, half.y, half.z));
    let (a, e, r) = (
        Vector3::new(0.03, -0.02, 0.01),
        Vector3::new(0.12, 0.07, -0.03),
        0.015,
    );
    let c = Capsule::new(Vector::new(a.x, a.y, a.z), Vector::new(e.x, e.y, e.z), r);
    let rot = rot_z(0.4) * Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.8, -0.6, 0.0, 0.6, 0.8);
    let pb = Frame {
        rot,
        pos: Vector3::new(-0.01, 0.005, 0.0),
    };
    let d = signed_distance(&to_pose(&pb), &b, &Pose::IDENTITY, &c);
    let seg = |p: &Vector3<f64>| {
        let t = ((p - a).dot(&(e - a)) / (e - a).norm_squared()).clamp(0.0, 1.0);
        (p - (a + t * (e - a))).norm() - r
    };
    let n = 60;
    let mut best = f64::INFINITY;
    for i in 0..=n {
        for j in 0..=n {
            let (u, v) = (
                2.0 * i as f64 / n as f64 - 1.0,
                2.0 * j as f64 / n as f64 - 1.0,
            );
            for face in 0..6 {
                let s = if face % 2 == 0 { 1.0 } else { -1.0 };
                let local = match face / 2 {
                    0 => Vector3::new(s, u, v),
                    1 => Vector3::new(u, s, v),
                    _ => Vector3::new(u, v, s),
                };
                best = best.min(seg(&pb.apply(&local.component_mul(&half))));
            }
        }
    }
    // The samples are at most (2·0.085/60)·√2/2 ≈ 2 mm apart on the largest face.
    assert!(
        d > 0.0 && best >= d - 1e-12 && best - d < 2.1e-3,
        "parry {d}, sampled {best}"
    );
}

/// The foot boxes of the shared definition are the sole rectangle times the plate, on the
/// foot's side of each sole: at q = 0 their bottom faces lie in the sole planes and link 12's
/// box is the mirror of link 0's (its centre `thickness/2` above R13, with R13's x pointing
/// down at q = 0 for SPEJBL's left leg).
#[test]
fn foot_boxes_sit_on_their_soles() {
    let r = Robot::spejbl();
    let f = forward_kinematics(&r, &[0.0; NJ]);
    for (i, link) in [(0usize, 0usize), (1, NL - 1)] {
        let b = sole_box(&r, i);
        assert_eq!(b.half_extents, Vector3::new(0.01, 0.055, 0.085));
        let centre = f[link].compose(&b.in_link()).pos;
        let sole = if i == 0 { f[0] } else { f[NL] };
        // Half a thickness above its own sole plane (up = R0's x at q = 0).
        assert!((centre.x - sole.pos.x - 0.01).abs() < 1e-12, "{centre}");
    }
}

/// The swing foot's box against the stance foot's, checked by hand: the stance box is
/// [0, t] × [−w/2, w/2] × [−L/2, L/2] in R0; each point of a 9 × 9 × 3 grid on the swing box
/// (its corners, edges and faces) is tested for being inside it, and its depth there (the
/// smallest distance to a face) gives the overlap. The plan's reported swing-to-stance minimum
/// must agree in sign with this check and, when the boxes overlap, be within the grid's
/// resolution of the deepest sampled point.
#[test]
fn plan_clearance_agrees_with_a_hand_check_of_the_feet() {
    let p = plan();
    let r = Robot::spejbl();
    let rec = p
        .record
        .shape_clearance
        .as_ref()
        .expect("gait.json has shape_clearance");
    let ts = p.evaluation.ts;
    let f = p
        .evaluation
        .half_step
        .spline
        .eval_at(rec.swing_to_stance.time / ts);
    let frames = forward_kinematics(&r, &f.q);
    let b = sole_box(&r, 1);
    let swing = frames[NL - 1].compose(&b.in_link());
    let (t, hw, hl) = (r.foot.thickness, 0.5 * r.foot.width, 0.5 * r.foot.length);
    let mut deepest = f64::NEG_INFINITY;
    let n = 8;
    for i in 0..=n {
        for j in 0..=n {
            for k in 0..=2 {
                let local = Vector3::new(
                    (k as f64 - 1.0) * b.half_extents.x,
                    (2.0 * i as f64 / n as f64 - 1.0) * b.half_extents.y,
                    (2.0 * j as f64 / n as f64 - 1.0) * b.half_extents.z,
                );
                let q = swing.apply(&local);
                let depth = [q.x, t - q.x, q.y + hw, hw - q.y, q.z + hl, hl - q.z]
                    .into_iter()
                    .fold(f64::INFINITY, f64::min);
                deepest = deepest.max(depth);
            }
        }
    }
    let d = rec.swing_to_stance.distance;
    eprintln!(
        "plan swing-to-stance {d:.6} m at {:.4} s; sampled deepest {deepest:.6} m",
        rec.swing_to_stance.time
    );
    if deepest > 0.0 {
        assert!(
            d < 0.0 && (-d - deepest).abs() < 2e-3,
            "parry {d}, sampled depth {deepest}"
        );
    } else if rec.swing_to_stance.links == ["left_foot", "right_foot"] {
        assert!(d >= -1e-12);
    }
    // The reported time is the minimum: no sample of the dense grid is nearer.
    let shapes = RobotShapes::of(&r);
    for k in 0..=200 {
        let fr = placed_frames(
            &r,
            &p.evaluation.half_step.spline.eval_at(k as f64 / 200.0).q,
            &Frame::identity(),
        );
        let n = shapes.nearest_between(&fr, &LEFT_LEG, &RIGHT_LEG);
        assert!(
            n.distance >= d - 1e-12,
            "{} < {d} at sample {k}",
            n.distance
        );
    }
}

/// A deliberately colliding posture: the swing hip rolled inward until the swing shin crosses
/// the stance leg gives a negative swing-to-stance distance, and a swing knee folded back
/// until the shin points down into the ground gives a negative ground distance.
#[test]
fn colliding_postures_give_negative_distances() {
    let r = Robot::spejbl();
    let shapes = RobotShapes::of(&r);
    let up = Vector3::x();
    let mut q = [0.0; NJ];
    let at = |q: &[f64; NJ]| placed_frames(&r, q, &Frame::identity());
    let nominal = shapes
        .nearest_between(&at(&q), &LEFT_LEG, &RIGHT_LEG)
        .distance;
    // At q = 0 the feet are (0.14 − 0.11) m apart: the nearest pair is the feet, 30 mm.
    assert!((nominal - 0.03).abs() < 1e-9, "{nominal}");
    let mut crossed = None;
    for k in 1..=60 {
        for s in [1.0, -1.0] {
            q[7] = s * 0.01 * k as f64; // left hip roll (joint 8)
            let d = shapes
                .nearest_between(&at(&q), &LEFT_LEG, &RIGHT_LEG)
                .distance;
            if d < 0.0 && crossed.is_none() {
                crossed = Some(d);
            }
        }
    }
    assert!(
        crossed.is_some_and(|d| d < 0.0),
        "rolling the hip never crossed the legs"
    );
    let ground = |q: &[f64; NJ]| {
        shapes
            .nearest_ground(&at(q), &[7, 8, 9, 10, 11], &up)
            .distance
    };
    let q0 = [0.0; NJ];
    // At q = 0 the lowest swing link is the ankle ball: 42 mm up, radius 15 mm.
    assert!((ground(&q0) - 0.027).abs() < 1e-9);
    // Rolled 0.3 rad about the stance ankle's forward axis (joint 1), the swing ankle 0.14 m
    // to the side drops by 0.14·sin 0.3 = 41 mm one way: 14 mm into the ground.
    let rolled = [0.3, -0.3].map(|a| {
        let mut q = q0;
        q[0] = a;
        ground(&q)
    });
    let low = rolled[0].min(rolled[1]);
    assert!(low < 0.0 && low > -0.03, "{rolled:?}");
}

/// The replay's contact report: on the default gait's walk (two half steps) the first contact
/// is the feet's boxes, as the plan's shape clearance predicts (the simulator lets the feet
/// pass through each other), and the replay's minimum is within 1 mm of the plan's; the same
/// first half step's steps re-posed at q = 0 on the same right sole (feet 30 mm apart) report none, and re-posed
/// with the left hip rolled 0.6 rad inward (the legs crossed) report a contact at every step.
#[test]
fn replay_reports_link_contacts() {
    use gaitlab::plan::reference::PlannedGait;
    use gaitlab::sim::measure::link_contacts;
    use gaitlab::sim::SimSettings;
    let r = Robot::spejbl();
    let gait = PlannedGait::from_plan(&r, plan());
    let settings = SimSettings {
        half_steps: 2,
        ..SimSettings::default()
    };
    let v =
        gaitlab::validate::replay_and_compare(&r, &r, &gait, &settings, &mut |_, _| {}).unwrap();
    let recs = &v.replay.records;
    let c = &v.link_contacts;
    let plan_min = plan()
        .record
        .shape_clearance
        .as_ref()
        .unwrap()
        .min_distance();
    eprintln!(
        "replay: {} steps in contact, first {:?}, min {:.6} m (plan {plan_min:.6} m)",
        c.steps, c.first, c.min_clearance
    );
    if plan_min < 0.0 {
        let (_, a, b) = c.first.clone().expect("the feet's overlap is reported");
        assert_eq!([a.as_str(), b.as_str()], ["left_foot", "right_foot"]);
    }
    assert!((c.min_clearance - plan_min).abs() < 1e-3);
    assert_eq!(v.comparison.metrics.link_contacts, Some(c.steps as f64));
    // The first half step's records, whose right sole is the stance sole on the ground.
    let first: Vec<_> = recs.iter().filter(|s| s.half_step == 0).copied().collect();
    let mut standing = first.clone();
    for s in &mut standing {
        s.q = [0.0; NJ];
    }
    let none = link_contacts(&r, &standing);
    assert_eq!((none.steps, none.first.clone()), (0, None));
    let mut crossed = first.clone();
    let roll = [0.6, -0.6]
        .into_iter()
        .find(|&a| {
            let mut q = [0.0; NJ];
            q[7] = a;
            RobotShapes::of(&r)
                .nearest_between(
                    &placed_frames(&r, &q, &Frame::identity()),
                    &LEFT_LEG,
                    &RIGHT_LEG,
                )
                .distance
                < 0.0
        })
        .expect("one way the legs cross");
    for s in &mut crossed {
        s.q = [0.0; NJ];
        s.q[7] = roll;
    }
    let all = link_contacts(&r, &crossed);
    assert_eq!(all.steps, crossed.len());
    assert_eq!(all.first.unwrap().0, crossed[0].t);
}

/// The nearest pair and the nearest link to the ground skip pairs by a lower bound (the bones'
/// closed-form distance for capsules, bounding spheres for the feet): on random postures,
/// legs crossed and links in the ground included, they give exactly the minimum over every
/// pair computed with parry, and the same pair.
#[test]
fn culled_nearest_pairs_are_the_brute_force_minimum() {
    let r = Robot::spejbl();
    let shapes = RobotShapes::of(&r);
    let up = Vector3::x();
    let mut rng = gaitlab::seeded::SplitMix64(7);
    let brute = |frames: &[Frame<f64>], a: &[usize], b: &[usize]| {
        let mut best = (f64::INFINITY, 0, 0);
        for &i in a {
            for &j in b {
                let d = signed_distance(
                    &to_pose(&frames[i].compose(&shapes.links[i].in_link)),
                    &*shape_of(&shapes, i),
                    &to_pose(&frames[j].compose(&shapes.links[j].in_link)),
                    &*shape_of(&shapes, j),
                );
                if d < best.0 {
                    best = (d, i, j);
                }
            }
        }
        best
    };
    let mut touching = 0;
    for _ in 0..400 {
        let q: [f64; NJ] = std::array::from_fn(|_| rng.uniform(-1.2, 1.2));
        let frames = placed_frames(&r, &q, &Frame::identity());
        let n = shapes.nearest_between(&frames, &LEFT_LEG, &RIGHT_LEG);
        let b = brute(&frames, &LEFT_LEG, &RIGHT_LEG);
        assert_eq!(
            (n.distance, n.link1, n.link2),
            (b.0, b.1, Some(b.2)),
            "{q:?}"
        );
        touching += usize::from(n.distance <= 0.0);
        let links = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
        let g = shapes.nearest_ground(&frames, &links, &up);
        let mut gb = (f64::INFINITY, 0);
        for &k in &links {
            let d = shapes.ground_distance(&frames, k, &up);
            if d < gb.0 {
                gb = (d, k);
            }
        }
        assert_eq!((g.distance, g.link1), gb, "{q:?}");
    }
    assert!(touching > 0, "no posture crossed the legs");
}

fn shape_of(shapes: &RobotShapes, k: usize) -> Box<dyn parry3d_f64::shape::Shape> {
    use gaitlab::shapes::LinkShape;
    match shapes.links[k].shape {
        LinkShape::Box(s) => Box::new(s),
        LinkShape::Capsule(s) => Box::new(s),
        LinkShape::Ball(s) => Box::new(s),
    }
}

/// Along a smooth motion (every joint on its own sinusoid, the base turning and moving), the
/// nearest pair carried forward with motion bounds is the brute-force nearest pair at every
/// step where it is at or below the threshold (the clearance so far, as the replay's link
/// contacts use it, or a fixed 3 cm), and out of reach exactly where the brute force is above.
#[test]
fn nearest_legs_along_a_motion_are_the_brute_force_minimum() {
    use gaitlab::shapes::LegsAlongMotion;
    let r = Robot::spejbl();
    let shapes = RobotShapes::of(&r);
    let mut rng = gaitlab::seeded::SplitMix64(11);
    let amp: [f64; NJ] = std::array::from_fn(|_| rng.uniform(0.2, 1.2));
    let freq: [f64; NJ] = std::array::from_fn(|_| rng.uniform(0.5, 3.0));
    let phase: [f64; NJ] = std::array::from_fn(|_| rng.uniform(0.0, 6.3));
    let mut running = LegsAlongMotion::new(&shapes, LEFT_LEG, RIGHT_LEG);
    let mut fixed = LegsAlongMotion::new(&shapes, LEFT_LEG, RIGHT_LEG);
    let mut min_so_far = f64::INFINITY;
    let (mut reached, mut out_of_reach) = (0, 0);
    for step in 0..3000 {
        let t = step as f64 * 1e-3;
        let q: [f64; NJ] = std::array::from_fn(|j| {
            amp[j] * (std::f64::consts::TAU * freq[j] * t + phase[j]).sin()
        });
        let base = Frame {
            rot: *nalgebra::Rotation3::from_euler_angles(0.3 * t, -0.2 * t, 0.5 * t).matrix(),
            pos: Vector3::new(0.1 * t, -0.05 * t, 0.02 * t),
        };
        let frames = placed_frames(&r, &q, &base);
        let brute = shapes.nearest_between(&frames, &LEFT_LEG, &RIGHT_LEG);
        let threshold = min_so_far.max(0.0);
        let expect = (brute.distance <= threshold).then_some(brute);
        assert_eq!(
            running.nearest(&shapes, &frames, threshold),
            expect,
            "step {step}"
        );
        let expect = (brute.distance <= 0.03).then_some(brute);
        let got = fixed.nearest(&shapes, &frames, 0.03);
        assert_eq!(got, expect, "step {step}, fixed threshold");
        if got.is_some() {
            reached += 1;
        } else {
            out_of_reach += 1;
        }
        min_so_far = min_so_far.min(brute.distance);
    }
    assert!(
        reached > 0 && out_of_reach > 0,
        "{reached} steps within 3 cm, {out_of_reach} beyond"
    );
}
