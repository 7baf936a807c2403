//! The robot as it is drawn, from the robot file alone: the skeleton's nodes (the joint origins
//! where the chain moves on: frame 0, every frame whose DH row has a length d or r, and the
//! swing sole frame 13), the segments between consecutive nodes, each foot as its sole box
//! (sole rectangle and plate thickness) and the torso as its equivalent-inertia box (the
//! uniform box with the torso's mass and principal moments, centred on its centre of mass).
//! [`Body::pose`] places every drawn point by forward kinematics from the world pose of the
//! right sole R0 and the physical joint angles.

use crate::kinematics::{forward_kinematics, Frame};
use crate::model::{Robot, NJ, NL};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// The torso (link 6), whose frame carries the box.
const TORSO: usize = 6;

/// Which part of the body a segment belongs to (physical labelling: frames 0–6 are the right
/// leg up to the torso, 7–13 the left leg).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    RightLeg,
    /// Between the hips (the segment that crosses the torso's frame).
    Pelvis,
    LeftLeg,
}

impl Part {
    /// 0, 1, 2 in the player's data.
    pub fn code(self) -> u8 {
        match self {
            Part::RightLeg => 0,
            Part::Pelvis => 1,
            Part::LeftLeg => 2,
        }
    }
}

/// A box as 8 corners: corners 0–3 are one face counter-clockwise, 4–7 the opposite face in
/// the same order (corner 4 + i is opposite corner i).
pub type BoxCorners = [Vector3<f64>; 8];

/// What is drawn of a robot, in its link frames.
#[derive(Debug, Clone)]
pub struct Body {
    /// Frame indices (0..=13) whose origins are the skeleton's nodes, in chain order.
    pub nodes: Vec<usize>,
    /// Consecutive node pairs (indices into `nodes`) and their part.
    pub segments: Vec<(usize, usize, Part)>,
    /// Foot boxes: the right one in R0 (link 0), the left one in R13 (link 12). Corners 0–3
    /// are the sole rectangle (counter-clockwise as [`crate::model::Foot::corners`]).
    pub feet: [BoxCorners; 2],
    /// The torso's box in the torso's link frame.
    pub torso: BoxCorners,
}

/// World positions of the drawn points for one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyPose {
    pub nodes: Vec<Vector3<f64>>,
    /// Right, left.
    pub feet: [BoxCorners; 2],
    pub torso: BoxCorners,
}

impl BodyPose {
    /// Every point in the order the player reads them: nodes, right foot, left foot, torso.
    pub fn points(&self) -> impl Iterator<Item = &Vector3<f64>> {
        self.nodes
            .iter()
            .chain(self.feet[0].iter())
            .chain(self.feet[1].iter())
            .chain(self.torso.iter())
    }

    /// The centre of the torso box (the torso's centre of mass).
    pub fn torso_centre(&self) -> Vector3<f64> {
        self.torso.iter().sum::<Vector3<f64>>() / 8.0
    }
}

/// A box from its centre, three orthonormal axes and half extents along them.
fn make_box(c: &Vector3<f64>, axes: &[Vector3<f64>; 3], h: &[f64; 3]) -> BoxCorners {
    let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    std::array::from_fn(|i| {
        let (s1, s2) = signs[i % 4];
        let s0 = if i < 4 { -1.0 } else { 1.0 };
        c + axes[0] * (s0 * h[0]) + axes[1] * (s1 * h[1]) + axes[2] * (s2 * h[2])
    })
}

/// The uniform box with mass `m` and inertia `inertia` about its centre: along principal axis i
/// the full length a_i satisfies a_i² = 6 (I_j + I_k − I_i) / m. Returns (axes, half extents);
/// a degenerate inertia gives a small cube rather than nothing.
pub fn inertia_box(m: f64, inertia: &Matrix3<f64>) -> ([Vector3<f64>; 3], [f64; 3]) {
    let eig = SymmetricEigen::new(*inertia);
    let i = eig.eigenvalues;
    let axes: [Vector3<f64>; 3] = std::array::from_fn(|k| eig.eigenvectors.column(k).into_owned());
    let half = std::array::from_fn(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let sq = 6.0 * (i[a] + i[b] - i[k]) / m.max(1e-12);
        0.5 * sq.max(1e-6).sqrt()
    });
    (axes, half)
}

impl Body {
    /// The drawn robot from its description.
    pub fn new(robot: &Robot) -> Body {
        let mut nodes = vec![0];
        for j in 1..=NL {
            let dh = robot.dh(j - 1);
            if dh.d != 0.0 || dh.r != 0.0 || j == NL {
                nodes.push(j);
            }
        }
        let segments = nodes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let part = if w[1] <= TORSO {
                    Part::RightLeg
                } else if w[0] > TORSO {
                    Part::LeftLeg
                } else {
                    Part::Pelvis
                };
                (i, i + 1, part)
            })
            .collect();
        let f = &robot.foot;
        let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
        let half = [0.5 * f.thickness, 0.5 * f.width, 0.5 * f.length];
        // The foot lies on the +x side of R0 and on the −x side of R13 (x13 points into the
        // ground when the foot is flat); corners 0–3 are on the sole.
        let right = make_box(
            &Vector3::new(half[0], f.center[0], f.center[1]),
            &axes,
            &half,
        );
        let left_axes = [-Vector3::x(), Vector3::y(), Vector3::z()];
        let left = make_box(
            &Vector3::new(-half[0], f.center[0], f.center[1]),
            &left_axes,
            &half,
        );
        let torso = &robot.links[TORSO];
        let (taxes, thalf) = inertia_box(torso.mass, &torso.inertia);
        Body {
            nodes,
            segments,
            feet: [right, left],
            torso: make_box(&torso.com, &taxes, &thalf),
        }
    }

    /// Number of points of a pose (see [`BodyPose::points`]).
    pub fn point_count(&self) -> usize {
        self.nodes.len() + 24
    }

    /// The drawn points in the world for the right sole's world pose `right_sole` (the
    /// placement of R0 of link 0) and the physical joint angles `q`.
    pub fn pose(&self, robot: &Robot, right_sole: &Frame<f64>, q: &[f64; NJ]) -> BodyPose {
        let f = forward_kinematics(robot, q);
        let world = |j: usize| right_sole.compose(&f[j]);
        let left_sole = world(NL);
        let torso = world(TORSO);
        BodyPose {
            nodes: self.nodes.iter().map(|&j| world(j).pos).collect(),
            feet: [
                self.feet[0].map(|c| right_sole.apply(&c)),
                self.feet[1].map(|c| left_sole.apply(&c)),
            ],
            torso: self.torso.map(|c| torso.apply(&c)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spejbl_skeleton_and_boxes() {
        let r = Robot::spejbl();
        let b = Body::new(&r);
        // Sole, ankle, knee, hip, other hip, knee, ankle, sole (Table 1's lengths).
        assert_eq!(b.nodes, vec![0, 1, 3, 4, 7, 10, 11, 13]);
        let parts: Vec<Part> = b.segments.iter().map(|s| s.2).collect();
        use Part::*;
        assert_eq!(
            parts,
            vec![RightLeg, RightLeg, RightLeg, Pelvis, LeftLeg, LeftLeg, LeftLeg]
        );
        // The sole rectangle of the right foot is the robot file's.
        let c = r.foot.corners();
        for i in 0..4 {
            assert!((b.feet[0][i] - Vector3::new(0.0, c[i][0], c[i][1])).norm() < 1e-15);
            assert!((b.feet[0][i + 4].x - r.foot.thickness).abs() < 1e-15);
        }
        // A uniform box's inertia gives back its sides: the torso of the SPEJBL file is a
        // 0.16 × 0.06 × 0.10 m box (Ixx = m(b² + c²)/12 …), sides in some order.
        let mut sides = Vec::new();
        let t = &b.torso;
        sides.push((t[1] - t[0]).norm());
        sides.push((t[3] - t[0]).norm());
        sides.push((t[4] - t[0]).norm());
        sides.sort_by(f64::total_cmp);
        let m = r.links[TORSO].mass;
        let [a, bb, cc] = [sides[0], sides[1], sides[2]];
        let expect = {
            let mut v = [
                m * (bb * bb + cc * cc) / 12.0,
                m * (a * a + cc * cc) / 12.0,
                m * (a * a + bb * bb) / 12.0,
            ];
            v.sort_by(f64::total_cmp);
            v
        };
        let mut inertia = [
            r.links[TORSO].inertia[(0, 0)],
            r.links[TORSO].inertia[(1, 1)],
            r.links[TORSO].inertia[(2, 2)],
        ];
        inertia.sort_by(f64::total_cmp);
        for k in 0..3 {
            assert!(
                (expect[k] - inertia[k]).abs() < 1e-9 * inertia[k].max(1e-6),
                "{expect:?} {inertia:?}"
            );
        }
    }

    #[test]
    fn left_sole_box_is_on_the_left_sole() {
        // At q = 0 both soles lie in one plane (the robot stands straight): the left foot's
        // sole corners are at the height of the right ones, and its top face above them.
        let r = Robot::spejbl();
        let b = Body::new(&r);
        let p = b.pose(&r, &Frame::identity(), &[0.0; NJ]);
        for i in 0..4 {
            assert!(p.feet[1][i].x.abs() < 1e-12, "{:?}", p.feet[1][i]);
            assert!((p.feet[1][i + 4].x - r.foot.thickness).abs() < 1e-12);
        }
    }
}
