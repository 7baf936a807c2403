//! Robot description (paper §2.1–2.2, Tables 1–2): the modified-DH chain from the stance foot
//! (link 0) to the swing foot (link 12), link inertial parameters, the foot sole and the joint
//! limits. [`Robot`] is the constant description every algorithm reads; it is built only through
//! [`Robot::from_toml_str`] / [`Robot::load`], which validate everything.

mod file;
mod mirror;
mod summary;
pub mod urdf;

use nalgebra::{Matrix3, Vector3};
use std::path::Path;

pub use file::RobotFile;
pub use mirror::{exchange, exchange_matrix};

/// Number of actuated joints.
pub const NJ: usize = 12;
/// Number of links (0 = stance foot … 12 = swing foot).
pub const NL: usize = 13;

/// The SPEJBL robot file embedded in the binary (the default robot).
pub const SPEJBL_TOML: &str = include_str!("spejbl.toml");

/// One row of Table 1: Khalil–Kleinfinger modified DH parameters. The transform from frame
/// j−1 to frame j is `Rot_x(α) · Trans_x(d) · Rot_z(q + θ_offset) · Trans_z(r)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    pub alpha: f64,
    pub theta_offset: f64,
    pub r: f64,
    pub d: f64,
    /// cos α, sin α (precomputed).
    pub ca: f64,
    pub sa: f64,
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
    pub joints: Vec<Joint>,
    /// The fixed frame 13 on link 12 (sole of the swing foot).
    pub frame13: Dh,
    /// Links 0..12.
    pub links: Vec<Link>,
    pub foot: Foot,
    /// Magnitude of gravity (m/s²); in R0 gravity is (−g, 0, 0).
    pub gravity: f64,
    /// Signs of the leg exchange E (eq. 14): `(E q)_k = s_k q_{13−k}` (1-based), derived from
    /// the geometry on load (see [`mirror`]).
    pub exchange_signs: [f64; NJ],
}

/// A robot file that could not be read or is not physical. Names the file, the field and the
/// problem.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: malformed robot file: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: {field}: {problem}")]
    Invalid {
        file: String,
        field: String,
        problem: String,
    },
}

impl Robot {
    /// The embedded SPEJBL robot.
    pub fn spejbl() -> Robot {
        Robot::from_toml_str(SPEJBL_TOML, "<embedded SPEJBL>")
            .expect("the embedded SPEJBL robot file is valid (checked by tests)")
    }

    /// Reads and validates a robot file.
    pub fn load(path: &Path) -> Result<Robot, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            file: file.clone(),
            source,
        })?;
        Robot::from_toml_str(&text, &file)
    }

    /// Loads `path`, or the embedded SPEJBL when `None`.
    pub fn load_or_default(path: Option<&Path>) -> Result<Robot, ModelError> {
        match path {
            Some(p) => Robot::load(p),
            None => Ok(Robot::spejbl()),
        }
    }

    /// Parses and validates robot TOML; `file` names the source in error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Robot, ModelError> {
        let raw: RobotFile = toml::from_str(text).map_err(|e| ModelError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let mut robot = raw.into_robot(file)?;
        robot.exchange_signs = mirror::exchange_signs(&robot, file)?;
        mirror::check_symmetry(&robot, file)?;
        Ok(robot)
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

    /// The robot as a TOML robot file (for `gaitlab model --write`): the embedded file verbatim
    /// for SPEJBL so the reasons stay with the values, a regenerated file otherwise.
    pub fn to_toml(&self) -> String {
        if *self == Robot::spejbl() {
            SPEJBL_TOML.to_string()
        } else {
            file::RobotFile::from_robot(self).to_toml()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spejbl_total_mass_matches_table_2() {
        let r = Robot::spejbl();
        assert!((r.total_mass() - 2.1385).abs() < 1e-12);
    }
}
