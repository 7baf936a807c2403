//! The links' shapes, each in its own link frame: one definition for the simulator's colliders
//! ([`crate::sim`]'s world builds its foot boxes from [`sole_box`]) and for the shape clearance
//! of a plan ([`crate::gait::dense::shape_clearance`]) and of a replay
//! ([`crate::sim::measure::link_contacts`]), so the two cannot drift.
//!
//! * Links 0 and 12 (the feet): the simulator's collision box, the sole rectangle (width along
//!   y, length along z of the sole frame) times the plate thickness, its bottom face the sole.
//! * Every other link: its bone, the segment from its frame origin to the next frame's origin
//!   (the DH row's translation `(d, −sin α·r, cos α·r)`, independent of q), swept by a sphere of
//!   radius [`link_radius`]: a capsule, or a ball where the segment is shorter than 1 µm (the
//!   ankles and hip links, whose axes intersect). The robot files carry no link geometry
//!   besides the sole, so this radius is a stated assumption, scaled with the robot.
//!
//! Distances are parry3d's (`query::distance`, GJK or the closed forms of each shape pair),
//! signed: the penetration depth (parry's `query::contact`) is returned negative when two
//! shapes overlap.

use crate::kinematics::size::Size;
use crate::kinematics::{dh_transform, Frame};
use crate::model::{Robot, NJ, NL};
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Matrix, Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, HalfSpace, Shape};

/// SPEJBL's link radius (m): its legs are built of standard-size hobby servos (20 × 40 mm
/// cross-section) in brackets about 3 cm across, so a 15 mm radius around each bone.
pub const SPEJBL_LINK_RADIUS: f64 = 0.015;

/// Bones shorter than this (m) are balls.
const MIN_BONE: f64 = 1e-6;

/// Links of the right leg (physical labelling; the stance leg in the model's frame R0).
pub const RIGHT_LEG: [usize; 6] = [0, 1, 2, 3, 4, 5];
/// Links of the left leg (the swing leg in the model's frame R0).
pub const LEFT_LEG: [usize; 6] = [7, 8, 9, 10, 11, 12];

/// The radius of every non-foot link's capsule (m): [`SPEJBL_LINK_RADIUS`] scaled with the
/// robot's leg reach ([`Size::length`]; exactly SPEJBL's for SPEJBL).
pub fn link_radius(robot: &Robot) -> f64 {
    SPEJBL_LINK_RADIUS * Size::of(robot).length
}

/// A foot's collision box: half extents (sole-frame x, y, z), the sole frame in the link frame
/// and the box centre in the sole frame (half a thickness on the foot's side of the sole).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoleBox {
    pub half_extents: Vector3<f64>,
    pub sole_in_link: Frame<f64>,
    pub centre_in_sole: Vector3<f64>,
}

impl SoleBox {
    /// The box's frame in its link frame.
    pub fn in_link(&self) -> Frame<f64> {
        self.sole_in_link.compose(&Frame {
            rot: Matrix3::identity(),
            pos: self.centre_in_sole,
        })
    }
}

/// The collision box of foot `i` (0: link 0, whose sole frame is R0; 1: link 12, whose sole
/// frame is R13 and whose foot lies on the −x13 side).
pub fn sole_box(robot: &Robot, i: usize) -> SoleBox {
    let foot = &robot.foot;
    let (sole_in_link, into_sole) = if i == 0 {
        (Frame::identity(), 1.0)
    } else {
        (dh_transform(robot.dh(NJ), 0.0), -1.0)
    };
    SoleBox {
        half_extents: Vector3::new(0.5 * foot.thickness, 0.5 * foot.width, 0.5 * foot.length),
        sole_in_link,
        centre_in_sole: Vector3::new(
            0.5 * foot.thickness * into_sole,
            foot.center[0],
            foot.center[1],
        ),
    }
}

/// The shape of one link.
#[derive(Debug, Clone, Copy)]
pub enum LinkShape {
    Box(Cuboid),
    Capsule(Capsule),
    Ball(Ball),
}

impl LinkShape {
    fn shape(&self) -> &dyn Shape {
        match self {
            LinkShape::Box(s) => s,
            LinkShape::Capsule(s) => s,
            LinkShape::Ball(s) => s,
        }
    }
}

/// One link's shape, its pose in the link frame and a bounding sphere (centre in the link
/// frame, radius) for culling.
#[derive(Debug, Clone, Copy)]
pub struct LinkGeometry {
    pub shape: LinkShape,
    pub in_link: Frame<f64>,
    pub bound_centre: Vector3<f64>,
    pub bound_radius: f64,
    /// A capsule's or ball's bone: the segment from the link origin to this point (link frame),
    /// swept by the capsules' radius; `None` for a box.
    pub bone: Option<Vector3<f64>>,
}

/// How far above round-off a lower bound must lie above the nearest distance so far for a pair
/// to be skipped (m): the bounds are closed forms exact to about 1e-15 m, parry's distances
/// agree with them to GJK's tolerance, far below this.
const CULL_MARGIN: f64 = 1e-6;

/// Every link's shape.
#[derive(Debug, Clone)]
pub struct RobotShapes {
    pub links: [LinkGeometry; NL],
    /// The capsules' radius (m).
    pub radius: f64,
}

/// A signed distance and where: the two links (or the link and the ground).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Signed distance (m); ≤ 0 touching or overlapping (then minus the penetration depth).
    pub distance: f64,
    pub link1: usize,
    /// `None`: the ground.
    pub link2: Option<usize>,
}

impl RobotShapes {
    /// The shapes of `robot` (see the module doc).
    pub fn of(robot: &Robot) -> RobotShapes {
        let radius = link_radius(robot);
        let links = std::array::from_fn(|k| {
            if k == 0 || k == NL - 1 {
                let b = sole_box(robot, if k == 0 { 0 } else { 1 });
                let in_link = b.in_link();
                LinkGeometry {
                    shape: LinkShape::Box(Cuboid::new(to_vec(&b.half_extents))),
                    bound_centre: in_link.pos,
                    bound_radius: b.half_extents.norm(),
                    in_link,
                    bone: None,
                }
            } else {
                let end = dh_transform::<f64>(robot.dh(k), 0.0).pos;
                let len = end.norm();
                let shape = if len < MIN_BONE {
                    LinkShape::Ball(Ball::new(radius))
                } else {
                    LinkShape::Capsule(Capsule::new(Vector::ZERO, to_vec(&end), radius))
                };
                LinkGeometry {
                    shape,
                    in_link: Frame::identity(),
                    bound_centre: 0.5 * end,
                    bound_radius: 0.5 * len + radius,
                    bone: Some(if len < MIN_BONE {
                        Vector3::zeros()
                    } else {
                        end
                    }),
                }
            }
        });
        RobotShapes { links, radius }
    }

    /// World (or R0) pose of link k's shape given the link's frame.
    fn pose(&self, k: usize, link_frame: &Frame<f64>) -> Pose {
        to_pose(&link_frame.compose(&self.links[k].in_link))
    }

    /// The signed distance between links `a` and `b` at link frames `frames` (any common
    /// frame), `None` when a lower bound of it (the bones' closed-form distance for two
    /// capsules, the bounding spheres' otherwise) is above `cull`.
    pub fn link_distance(
        &self,
        frames: &[Frame<f64>],
        a: usize,
        b: usize,
        cull: f64,
    ) -> Option<f64> {
        if self.pair_bound(frames, a, b) > cull {
            return None;
        }
        let (ga, gb) = (&self.links[a], &self.links[b]);
        Some(signed_distance(
            &self.pose(a, &frames[a]),
            ga.shape.shape(),
            &self.pose(b, &frames[b]),
            gb.shape.shape(),
        ))
    }

    /// Link k's bone in the frames' coordinates (its two ends), for a capsule or a ball.
    fn bone(&self, frames: &[Frame<f64>], k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.links[k]
            .bone
            .map(|end| (frames[k].pos, frames[k].apply(&end)))
    }

    /// A lower bound of the signed distance between links `a` and `b`, less [`CULL_MARGIN`]:
    /// for two capsules (or balls) the closed form, the distance between the bones less both
    /// radii; otherwise that of the bounding spheres.
    fn pair_bound(&self, frames: &[Frame<f64>], a: usize, b: usize) -> f64 {
        match (self.bone(frames, a), self.bone(frames, b)) {
            (Some((p1, q1)), Some((p2, q2))) => {
                segment_distance(&p1, &q1, &p2, &q2) - 2.0 * self.radius - CULL_MARGIN
            }
            _ => {
                let (ga, gb) = (&self.links[a], &self.links[b]);
                let ca = frames[a].apply(&ga.bound_centre);
                let cb = frames[b].apply(&gb.bound_centre);
                (ca - cb).norm() - ga.bound_radius - gb.bound_radius
            }
        }
    }

    /// A lower bound of link k's signed distance to the ground plane (through the origin, unit
    /// normal `up`), less [`CULL_MARGIN`]: a capsule's lower bone end less its radius, or the
    /// bounding sphere's lowest point.
    fn ground_bound(&self, frames: &[Frame<f64>], k: usize, up: &Vector3<f64>) -> f64 {
        match self.bone(frames, k) {
            Some((p, q)) => up.dot(&p).min(up.dot(&q)) - self.radius - CULL_MARGIN,
            None => {
                let g = &self.links[k];
                up.dot(&frames[k].apply(&g.bound_centre)) - g.bound_radius
            }
        }
    }

    /// The signed distance from link `k` to the ground plane through the origin with upward
    /// unit normal `up` (frames in that plane's frame).
    pub fn ground_distance(&self, frames: &[Frame<f64>], k: usize, up: &Vector3<f64>) -> f64 {
        let ground = HalfSpace::new(to_vec(up));
        signed_distance(
            &Pose::IDENTITY,
            &ground,
            &self.pose(k, &frames[k]),
            self.links[k].shape.shape(),
        )
    }

    /// The nearest pair of links between `legs.0` and `legs.1` (every link of one against
    /// every link of the other).
    pub fn nearest_between(&self, frames: &[Frame<f64>], a: &[usize], b: &[usize]) -> Nearest {
        let mut best = Nearest {
            distance: f64::INFINITY,
            link1: a[0],
            link2: Some(b[0]),
        };
        for &i in a {
            for &j in b {
                if let Some(d) = self.link_distance(frames, i, j, best.distance) {
                    if d < best.distance {
                        best = Nearest {
                            distance: d,
                            link1: i,
                            link2: Some(j),
                        };
                    }
                }
            }
        }
        best
    }

    /// The link of `links` nearest to the ground (see [`RobotShapes::ground_distance`]).
    pub fn nearest_ground(
        &self,
        frames: &[Frame<f64>],
        links: &[usize],
        up: &Vector3<f64>,
    ) -> Nearest {
        let mut best = Nearest {
            distance: f64::INFINITY,
            link1: links[0],
            link2: None,
        };
        for &k in links {
            // A link whose lower bound is above the nearest so far cannot be nearer: skipped
            // without changing the result.
            if self.ground_bound(frames, k, up) > best.distance {
                continue;
            }
            let d = self.ground_distance(frames, k, up);
            if d < best.distance {
                best = Nearest {
                    distance: d,
                    link1: k,
                    link2: None,
                };
            }
        }
        best
    }
}

/// The nearest pair between two legs along a motion, step after step: each pair's last exact
/// distance, less how far its links may have moved since, is a lower bound carried forward, so
/// a pair that was far is not measured again until it may have come near. A link's points move
/// by at most |Δp| + ‖ΔR‖_F·ρ between two poses, ρ the farthest of its shape's points from its
/// origin (its bounding sphere's), and a distance between two shapes changes by at most the
/// sum of their points' moves. The nearest pair is exact whenever it is at or below the
/// caller's threshold; above it the step is reported as out of reach.
#[derive(Debug, Clone)]
pub struct LegsAlongMotion {
    a: [usize; 6],
    b: [usize; 6],
    /// Each pair's last measured distance less the moves since (a lower bound, m).
    bound: [[f64; 6]; 6],
    prev: Option<[Frame<f64>; NL]>,
    reach: [f64; NL],
}

impl LegsAlongMotion {
    /// Pairs of `a`'s links with `b`'s, nothing measured yet.
    pub fn new(shapes: &RobotShapes, a: [usize; 6], b: [usize; 6]) -> Self {
        LegsAlongMotion {
            a,
            b,
            bound: [[f64::NEG_INFINITY; 6]; 6],
            prev: None,
            reach: shapes.links.map(|g| g.bound_centre.norm() + g.bound_radius),
        }
    }

    /// [`RobotShapes::nearest_between`] at `frames`, the next pose of the motion, when it is at
    /// or below `threshold` (the same pair and distance); `None` when every pair is provably
    /// above it.
    pub fn nearest(
        &mut self,
        shapes: &RobotShapes,
        frames: &[Frame<f64>; NL],
        threshold: f64,
    ) -> Option<Nearest> {
        if let Some(prev) = &self.prev {
            let moved: [f64; NL] = std::array::from_fn(|k| {
                (frames[k].pos - prev[k].pos).norm()
                    + (frames[k].rot - prev[k].rot).norm() * self.reach[k]
            });
            for (i, &la) in self.a.iter().enumerate() {
                for (j, &lb) in self.b.iter().enumerate() {
                    self.bound[i][j] -= moved[la] + moved[lb];
                }
            }
        }
        self.prev = Some(*frames);
        let mut best = Nearest {
            distance: f64::INFINITY,
            link1: self.a[0],
            link2: Some(self.b[0]),
        };
        for (i, &la) in self.a.iter().enumerate() {
            for (j, &lb) in self.b.iter().enumerate() {
                // Skipped pairs lie above min(best, threshold) by CULL_MARGIN: the nearest pair,
                // if at or below the threshold, is the one nearest_between finds.
                let cut = best.distance.min(threshold);
                if self.bound[i][j] - CULL_MARGIN > cut {
                    continue;
                }
                if let Some(d) = shapes.link_distance(frames, la, lb, cut) {
                    self.bound[i][j] = d;
                    if d < best.distance {
                        best = Nearest {
                            distance: d,
                            link1: la,
                            link2: Some(lb),
                        };
                    }
                }
            }
        }
        (best.distance <= threshold).then_some(best)
    }
}

/// The distance between segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection §5.1.9:
/// the closest points' parameters clamped to the segments; a segment may be a point).
fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    const EPS: f64 = 1e-24;
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// parry's distance, or minus the penetration depth when the shapes overlap.
pub fn signed_distance(p1: &Pose, s1: &dyn Shape, p2: &Pose, s2: &dyn Shape) -> f64 {
    let d = query::distance(p1, s1, p2, s2).map_or(f64::NAN, |d| d.distance);
    if d > 0.0 {
        return d;
    }
    match query::contact(p1, s1, p2, s2, 0.0) {
        Ok(Some(c)) => c.dist.min(0.0),
        _ => d.min(0.0),
    }
}

fn to_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A rigid frame (proper rotation) as a parry pose.
pub fn to_pose(f: &Frame<f64>) -> Pose {
    let r = &f.rot;
    let m = Matrix::from_cols(
        Vector::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
        Vector::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
        Vector::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
    );
    Pose::from_parts(to_vec(&f.pos), Rotation::from_mat3(&m).normalize())
}

/// Link frames 0–12 of `q` (physical or model labelling) placed by R0's frame `r0`.
pub fn placed_frames(robot: &Robot, q: &[f64; NJ], r0: &Frame<f64>) -> [Frame<f64>; NL] {
    let f = crate::kinematics::forward_kinematics(robot, q);
    std::array::from_fn(|k| r0.compose(&f[k]))
}
