//! URDF export.
