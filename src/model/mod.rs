//! Robot description (paper §2.1–2.2, Tables 1–2): the modified-DH chain from the stance foot
//! (link 0) to the swing foot (link 12), link inertial parameters, the foot sole, the joint
//! limits and the signs of the leg exchange E. [`Robot`] is the constant description every
//! algorithm reads. This module is the bottom layer: it depends on nothing else in gaitlab.
//! Robots are read, validated and built (complete, in one step) by [`crate::robot_file`].

use nalgebra::{Matrix3, SMatrix, Vector3};

/// Number of actuated joints.
pub const NJ: usize = 12;
/// Number of links (0 = stance foot … 12 = swing foot).
pub const NL: usize = 13;

/// One row of Table 1: Khalil–Kleinfinger modified DH parameters. The transform from frame
/// j−1 to frame j is `Rot_x(α) · Trans_x(d) · Rot_z(q + θ_offset) · Trans_z(r)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// α (private: cos α and sin α are derived from it; read it with [`Dh::alpha`]).
    alpha: f64,
    pub theta_offset: f64,
    pub r: f64,
    pub d: f64,
    /// cos α, sin α, derived from α when the row is made (private, so that they cannot drift
    /// from it: a row with another α is a new row, [`Dh::new`]).
    ca: f64,
    sa: f64,
}

impl Dh {
    pub fn new(alpha: f64, theta_offset: f64, r: f64, d: f64) -> Self {
        Dh {
            alpha,
            theta_offset,
            r,
            d,
            ca: alpha.cos(),
            sa: alpha.sin(),
        }
    }

    /// The twist α (rad).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// cos α.
    pub fn ca(&self) -> f64 {
        self.ca
    }

    /// sin α.
    pub fn sa(&self) -> f64 {
        self.sa
    }
}

/// Joint limits used by the constraints (16)–(18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub q_min: f64,
    pub q_max: f64,
    pub dq_max: f64,
    pub tau_max: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub dh: Dh,
    pub limits: Limits,
}

/// Inertial parameters of one rigid link, in the link's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, link-frame axes (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// The flat sole shared (by symmetry) by both feet, described in R0 (and identically in R13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// l_p, along y of the sole frame (m).
    pub width: f64,
    /// L_p, along z of the sole frame (m).
    pub length: f64,
    /// (y, z) of the sole centre in the sole frame.
    pub center: [f64; 2],
    /// Plate thickness, used only for the simulator's collision box.
    pub thickness: f64,
}

impl Foot {
    /// Corners of the sole rectangle (y, z) in the sole frame, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (hy, hz) = (0.5 * self.width, 0.5 * self.length);
        let [cy, cz] = self.center;
        [
            [cy - hy, cz - hz],
            [cy + hy, cz - hz],
            [cy + hy, cz + hz],
            [cy - hy, cz + hz],
        ]
    }
}

/// The constant description of the biped.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub name: String,
    /// Joints 1..12 (index 0 is joint 1).
    pub joints: [Joint; NJ],
    /// The fixed frame 13 on link 12 (sole of the swing foot).
    pub frame13: Dh,
    /// Links 0..12.
    pub links: [Link; NL],
    pub foot: Foot,
    /// Magnitude of gravity (m/s²); in R0 gravity is (−g, 0, 0).
    pub gravity: f64,
    /// Signs of the leg exchange E (eq. 14): `(E q)_k = s_k q_{13−k}` (1-based), derived from
    /// the geometry when the robot is built (see [`crate::kinematics::mirror`]); read them with
    /// [`Robot::exchange_signs`] (only the robot's builder sets them).
    pub(crate) exchange_signs: [f64; NJ],
}

impl Robot {
    /// The signs of the leg exchange E (eq. 14): `(E q)_k = s_k q_{13−k}` (1-based).
    pub fn exchange_signs(&self) -> &[f64; NJ] {
        &self.exchange_signs
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }

    /// Weight m·g (N).
    pub fn weight(&self) -> f64 {
        self.total_mass() * self.gravity
    }

    /// Gravity vector in R0.
    pub fn gravity_vector(&self) -> Vector3<f64> {
        Vector3::new(-self.gravity, 0.0, 0.0)
    }

    /// DH rows 1..13 (joints then frame 13).
    pub fn dh(&self, j: usize) -> &Dh {
        if j < NJ {
            &self.joints[j].dh
        } else {
            &self.frame13
        }
    }

    /// Returns a copy with one link's mass, inertia tensor and centre-of-mass offset multiplied
    /// by the given factors (model-mismatch studies).
    pub fn scaled(&self, link: usize, mass: f64, inertia: f64, com: f64) -> Robot {
        let mut r = self.clone();
        let l = &mut r.links[link];
        l.mass *= mass;
        l.inertia *= inertia;
        l.com *= com;
        r
    }
}

/// The leg-exchange matrix E (eq. 14): an anti-diagonal of signs, `E q = (s_k q_{13−k})_k`.
pub fn exchange_matrix(robot: &Robot) -> SMatrix<f64, NJ, NJ> {
    let mut e = SMatrix::<f64, NJ, NJ>::zeros();
    for k in 0..NJ {
        e[(k, NJ - 1 - k)] = robot.exchange_signs[k];
    }
    e
}

/// Applies E to a joint vector (eq. 14–15).
pub fn exchange<T: crate::scalar::Real>(robot: &Robot, q: &[T; NJ]) -> [T; NJ] {
    std::array::from_fn(|k| q[NJ - 1 - k] * T::c(robot.exchange_signs[k]))
}
