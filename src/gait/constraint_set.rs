//! Named constraint sets: which families of [`Family`] a plan is subject to.
//!
//! * `full` (the default): every family gaitlab knows, including the validity of the impact
//!   that the paper does not list (the impulse's centre of pressure in the landing sole, the
//!   former stance foot lifting off, the landing foot approaching the ground) and the swing
//!   leg's knee and ankle clear of the stance leg.
//! * `paper`: eq. (16)–(25) as §3.2 lists them, family by family:
//!   - (16) torque, (17) joint velocity, (18) joint position: `torque`, `joint_velocity`,
//!     `joint_position`;
//!   - (19) hip–foot distance in double support: `hip_foot_distance`;
//!   - (20) the left foot's heel and toe beside the right foot, y ≤ −a: `lateral_clearance`
//!     (gaitlab imposes it at every time of the single support, which §3.2.3's "constraints on
//!     the positions of the four corners of the swing foot … to avoid collisions of the swing
//!     leg with the stance leg" asks for);
//!   - §3.2.3 "collisions … with the ground", the four corners of the swing foot:
//!     `swing_clearance`;
//!   - (21) and (23), the stance reaction in the friction cone and pushing:
//!     `stance_friction`, `stance_unilateral`; (22) and (24), the same for the impact impulse:
//!     `impact_friction`, `impact_unilateral`;
//!   - (25) the CoP in the support polygon: `center_of_pressure`.
//!
//!   Not in the paper, so not in this set: `leg_clearance` (knee and ankle, not the foot's
//!   corners), `impact_cop`, `liftoff` and `touchdown` (the paper checks the impulse only
//!   through (22) and (24)).

use super::constraints::Family;
use serde::{Deserialize, Serialize};

/// A named set of constraint families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintSet {
    /// Every family (the default).
    #[default]
    Full,
    /// Eq. (16)–(25) as the paper lists them.
    Paper,
}

/// The families of the paper's set (see the module docs), in [`Family::ALL`] order.
const PAPER: [Family; 11] = [
    Family::Torque,
    Family::JointVelocity,
    Family::JointPosition,
    Family::StanceFriction,
    Family::StanceUnilateral,
    Family::CenterOfPressure,
    Family::LateralClearance,
    Family::SwingClearance,
    Family::HipFootDistance,
    Family::ImpactFriction,
    Family::ImpactUnilateral,
];

impl ConstraintSet {
    pub const ALL: [ConstraintSet; 2] = [ConstraintSet::Full, ConstraintSet::Paper];

    /// The families of the set, in [`Family::ALL`] order.
    pub fn families(self) -> &'static [Family] {
        match self {
            ConstraintSet::Full => &Family::ALL,
            ConstraintSet::Paper => &PAPER,
        }
    }

    pub fn contains(self, family: Family) -> bool {
        self.families().contains(&family)
    }

    /// Stable name (command line, scenario files, gait.json).
    pub fn key(self) -> &'static str {
        match self {
            ConstraintSet::Full => "full",
            ConstraintSet::Paper => "paper",
        }
    }

    /// The set named `text` (`full` or `paper`).
    pub fn parse(text: &str) -> Result<ConstraintSet, String> {
        ConstraintSet::ALL
            .into_iter()
            .find(|s| s.key() == text)
            .ok_or_else(|| format!("unknown constraint set `{text}` (full or paper)"))
    }
}

impl std::fmt::Display for ConstraintSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}
