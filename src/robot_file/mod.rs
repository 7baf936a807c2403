//! Robot files: the TOML format gaitlab reads and writes, its validation, the embedded SPEJBL
//! robot, the summary `gaitlab model` prints, and the URDF export. Loading checks every value
//! (finite numbers, positive masses, physical inertias, ordered limits, the serial chain, unknown
//! keys, left–right mirror symmetry) and builds the [`Robot`] in one step, leg-exchange signs
//! included; every error names the file, the field and the problem.
//!
//! This module sits above [`crate::kinematics`]: the mirror check and the exchange signs need
//! the forward kinematics of the chain being loaded.

mod file;
pub mod mjcf;
mod summary;
pub mod urdf;
pub mod urdf_import;

use crate::model::Robot;
use std::path::Path;

pub use file::RobotFile;

/// The bounds a robot file's values must lie within (see [`RobotFile::into_robot`]).
pub mod file_bounds {
    pub use super::file::{
        MAX_ANGLE, MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_RATE, MAX_TORQUE,
    };
}

/// The SPEJBL robot file embedded in the binary (the default robot).
pub const SPEJBL_TOML: &str = include_str!("spejbl.toml");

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
        raw.into_robot(file)
    }

    /// The robot as a TOML robot file (for `gaitlab model --write`): the embedded file verbatim
    /// for SPEJBL so the reasons stay with the values, a regenerated file otherwise.
    pub fn to_toml(&self) -> String {
        if *self == Robot::spejbl() {
            SPEJBL_TOML.to_string()
        } else {
            RobotFile::from_robot(self).to_toml()
        }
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
