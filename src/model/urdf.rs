//! URDF export.

use super::Robot;

/// Placeholder until the URDF exporter lands.
pub fn to_urdf(_robot: &Robot) -> String {
    String::new()
}
