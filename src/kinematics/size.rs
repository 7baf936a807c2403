//! The robot's size relative to SPEJBL, the robot every size-dependent default was tuned on
//! (the feet's lateral gaps, the planner's row scales, the harness's PD gains and fall
//! clearance). Each ratio is exactly 1.0 for SPEJBL (a value divided by itself), so SPEJBL's
//! defaults, and every result computed from them, are unchanged bit for bit.

use super::dh_transform;
use super::ik::leg_reach;
use crate::model::Robot;

/// SPEJBL's straight-leg reach, ankle to hip (m): `leg_reach(SPEJBL)`, pinned by a test.
pub const SPEJBL_REACH: f64 = 0.24000000000000002;
/// SPEJBL's hip width, the origin of frame 7 from frame 6 (m), pinned by a test.
pub const SPEJBL_HIP_WIDTH: f64 = 0.14;
/// SPEJBL's total mass as `Robot::total_mass` sums it (kg), pinned by a test.
pub const SPEJBL_MASS: f64 = 2.1385000000000005;

/// Size ratios to SPEJBL.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Size {
    /// Leg reach ratio: lengths along the leg (clearances, heights).
    pub length: f64,
    /// Hip width ratio: lateral gaps between the legs and feet.
    pub width: f64,
    /// Total mass ratio.
    pub mass: f64,
}

impl Size {
    pub fn of(robot: &Robot) -> Size {
        let width = dh_transform::<f64>(robot.dh(6), 0.0).pos.norm();
        Size {
            length: leg_reach(robot) / SPEJBL_REACH,
            // Legs whose hip axes share a line (no hip width in the DH rows) keep SPEJBL's gaps.
            width: if width > 0.0 {
                width / SPEJBL_HIP_WIDTH
            } else {
                1.0
            },
            mass: robot.total_mass() / SPEJBL_MASS,
        }
    }

    /// Time ratio at equal Froude number, √(length) (gravity is the same).
    pub fn time(&self) -> f64 {
        self.length.sqrt()
    }

    /// Speed ratio at equal Froude number, √(length).
    pub fn speed(&self) -> f64 {
        self.length.sqrt()
    }

    /// Torque ratio of gravity on the legs, mass × length.
    pub fn torque(&self) -> f64 {
        self.mass * self.length
    }
}
