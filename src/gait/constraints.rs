//! The constraints of §3.2, eq. (16)–(25), as smooth functions g ≤ 0 scaled to order one, on a
//! uniform time grid (plus the refinement times a dense check asks for), plus the validity of
//! the impact.
//!
//! Two-sided limits |v − c| ≤ h use one smooth row ((v − c)/h)² − 1 (0 on the limit, −1 at the
//! centre); the CoP rows use the same form multiplied through by F_x so they stay defined when
//! the foot unloads. Every row has a family, a time (or none for once-per-step rows) and a
//! 1-based index (joint, corner, leg), so a report can say which limit binds where.

use super::constraint_set::ConstraintSet;
use super::half_step::HalfStep;
use super::GaitSettings;
use crate::dynamics::newton_euler::{inverse_dynamics, InverseDynamics};
use crate::gait::spline::JointState;
use crate::kinematics::ik::leg_reach;
use crate::kinematics::{forward_kinematics, jacobian_12_r0, swing_sole_corners, Frame};
use crate::model::{Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::Vector3;
use num_dual::Dual2_64;
use serde::Serialize;

/// Constraint families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Torque,
    JointVelocity,
    JointPosition,
    StanceFriction,
    StanceUnilateral,
    CenterOfPressure,
    LateralClearance,
    LegClearance,
    SwingClearance,
    HipFootDistance,
    ImpactFriction,
    ImpactUnilateral,
    ImpactCop,
    Liftoff,
    Touchdown,
}

impl Family {
    pub const ALL: [Family; 15] = [
        Family::Torque,
        Family::JointVelocity,
        Family::JointPosition,
        Family::StanceFriction,
        Family::StanceUnilateral,
        Family::CenterOfPressure,
        Family::LateralClearance,
        Family::LegClearance,
        Family::SwingClearance,
        Family::HipFootDistance,
        Family::ImpactFriction,
        Family::ImpactUnilateral,
        Family::ImpactCop,
        Family::Liftoff,
        Family::Touchdown,
    ];

    /// Number of families.
    pub const COUNT: usize = 15;

    /// Position in [`Family::ALL`] (for per-family arrays).
    pub fn ordinal(self) -> usize {
        self as usize
    }

    /// A path constraint (evaluated at times of the half step), as opposed to a once-per-step
    /// row (double-support geometry, impact).
    pub fn is_path(self) -> bool {
        PATH_FAMILIES.iter().any(|(f, _)| *f == self)
    }

    /// The family named `key`.
    pub fn from_key(key: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.key() == key)
    }

    /// Stable key (used in gait.json).
    pub fn key(self) -> &'static str {
        match self {
            Family::Torque => "torque",
            Family::JointVelocity => "joint_velocity",
            Family::JointPosition => "joint_position",
            Family::StanceFriction => "stance_friction",
            Family::StanceUnilateral => "stance_unilateral",
            Family::CenterOfPressure => "center_of_pressure",
            Family::LateralClearance => "lateral_clearance",
            Family::LegClearance => "leg_clearance",
            Family::SwingClearance => "swing_clearance",
            Family::HipFootDistance => "hip_foot_distance",
            Family::ImpactFriction => "impact_friction",
            Family::ImpactUnilateral => "impact_unilateral",
            Family::ImpactCop => "impact_cop",
            Family::Liftoff => "liftoff",
            Family::Touchdown => "touchdown",
        }
    }

    /// What the family means, with the paper's equation.
    pub fn description(self) -> &'static str {
        match self {
            Family::Torque => "torque limit |Γᵢ| ≤ Γᵢmax (16)",
            Family::JointVelocity => "joint velocity limit |q̇ᵢ| ≤ q̇ᵢmax (17)",
            Family::JointPosition => "joint limits qᵢmin ≤ qᵢ ≤ qᵢmax (18)",
            Family::StanceFriction => "friction cone of the stance foot (21)",
            Family::StanceUnilateral => "stance foot pushes on the ground, F_x ≥ 0 (23)",
            Family::CenterOfPressure => "CoP inside the stance sole (25); index 1 = y, 2 = z",
            Family::LateralClearance => {
                "swing sole clear of the stance sole laterally (20); index = corner"
            }
            Family::LegClearance => {
                "swing knee (1) and ankle (2) clear of the stance leg laterally"
            }
            Family::SwingClearance => {
                "swing sole corners above the ground in single support; index = corner"
            }
            Family::HipFootDistance => "hip–ankle distance in double support (19); index = leg",
            Family::ImpactFriction => "friction cone of the impact impulse (22)",
            Family::ImpactUnilateral => "impact impulse pushes, I_x ≥ 0 (24)",
            Family::ImpactCop => "impulse centre of pressure inside the landing sole; 1 = y, 2 = z",
            Family::Liftoff => "former stance sole corners leave the ground after impact",
            Family::Touchdown => "landing sole corners move toward the ground before impact",
        }
    }
}

/// The path families and their number of rows at one time, in evaluation order.
pub const PATH_FAMILIES: [(Family, usize); 9] = [
    (Family::Torque, NJ),
    (Family::JointVelocity, NJ),
    (Family::JointPosition, NJ),
    (Family::StanceFriction, 1),
    (Family::StanceUnilateral, 1),
    (Family::CenterOfPressure, 2),
    (Family::LateralClearance, 4),
    (Family::LegClearance, 2),
    (Family::SwingClearance, 4),
];

/// Path rows at one time (all families): the sum over [`PATH_FAMILIES`].
pub const NPATH: usize = rows(&PATH_FAMILIES);

/// The once-per-half-step families and their number of rows, in evaluation order.
pub const ONCE_FAMILIES: [(Family, usize); 6] = [
    (Family::HipFootDistance, 2),
    (Family::ImpactFriction, 1),
    (Family::ImpactUnilateral, 1),
    (Family::ImpactCop, 2),
    (Family::Liftoff, 4),
    (Family::Touchdown, 4),
];

/// Once-per-half-step rows (all families): the sum over [`ONCE_FAMILIES`].
pub const NONCE: usize = rows(&ONCE_FAMILIES);

/// The number of rows of a family list.
const fn rows(table: &[(Family, usize)]) -> usize {
    let (mut i, mut n) = (0, 0);
    while i < table.len() {
        n += table[i].1;
        i += 1;
    }
    n
}

// The slot bit masks (`path_mask`, `once_mask`) are u64.
const _: () = assert!(NPATH <= 64 && NONCE <= 64);

/// Family and 1-based index of path slot `k` (0..NPATH), the order of [`path_values`].
pub fn path_slot(k: usize) -> (Family, usize) {
    (PATH_SLOT_FAMILY[k], slot(&PATH_FAMILIES, k).1)
}

/// The family of each path slot (a table: the evaluation loop looks it up per row).
const PATH_SLOT_FAMILY: [Family; NPATH] = {
    let mut out = [Family::Torque; NPATH];
    let (mut i, mut k) = (0, 0);
    while i < PATH_FAMILIES.len() {
        let mut n = 0;
        while n < PATH_FAMILIES[i].1 {
            out[k] = PATH_FAMILIES[i].0;
            k += 1;
            n += 1;
        }
        i += 1;
    }
    out
};

/// Family and 1-based index of once-per-step slot `k` (0..NONCE).
pub fn once_slot(k: usize) -> (Family, usize) {
    slot(&ONCE_FAMILIES, k)
}

fn slot(table: &[(Family, usize)], mut k: usize) -> (Family, usize) {
    for &(f, n) in table {
        if k < n {
            return (f, k + 1);
        }
        k -= n;
    }
    panic!("constraint slot out of range")
}

/// Bit mask of the path slots of the families in `set`.
pub fn path_mask(set: ConstraintSet) -> u64 {
    (0..NPATH)
        .filter(|&k| set.contains(path_slot(k).0))
        .fold(0, |m, k| m | 1 << k)
}

/// One constraint row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    pub family: Family,
    /// Time (s), or `None` for once-per-half-step rows.
    pub time: Option<f64>,
    /// 1-based joint, corner, axis or leg number.
    pub index: usize,
    /// For a refinement (peak) row: the bracket [t_lo, t_hi] (s) it maximises over; `time` is
    /// then its middle.
    pub span: Option<[f64; 2]>,
}

impl Row {
    pub fn describe(&self) -> String {
        match (self.span, self.time) {
            (Some([a, b]), _) => format!(
                "{}[{}] max over t∈[{:.4},{:.4}]s",
                self.family.key(),
                self.index,
                a,
                b
            ),
            (None, Some(t)) => format!("{}[{}] t={:.3}s", self.family.key(), self.index, t),
            (None, None) => format!("{}[{}]", self.family.key(), self.index),
        }
    }
}

/// A time of the half step (as a fraction of T_s) and which path slots are imposed there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimePoint {
    /// t / T_s in [0, 1].
    pub fraction: f64,
    /// Bit k set: path slot k ([`path_slot`]) is a row at this time.
    pub mask: u64,
}

/// A refinement row: the largest value of one path slot over a bracket of the half step,
/// max_{s ∈ [lo, hi]} g_k(s). Its location s* is found in `f64` by golden-section search at
/// every evaluation; its derivative is the derivative of g_k at s* (Danskin's theorem: at an
/// interior maximum ∂g/∂s = 0, so the moving s* adds nothing; at a bracket end the maximum is
/// that end's value), exact with the dual numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakRow {
    /// Path slot ([`path_slot`]).
    pub slot: usize,
    /// The bracket, as fractions of T_s.
    pub lo: f64,
    pub hi: f64,
}

/// A refinement row at one end of the half step: the vertical velocity of swing-sole corner
/// `corner` (1-based) as it leaves the ground at t = 0 (must be ≥ 0) or reaches it at t = T_s
/// (must be ≤ 0). Both ends have the sole on the ground, so this is the derivative form of
/// `swing_clearance` there: a corner with the wrong velocity is below the ground just after
/// lift-off or just before touchdown. Family `swing_clearance`, scaled by 0.1 m/s.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EndRow {
    pub corner: usize,
    /// `true`: at t = T_s (touchdown); `false`: at t = 0 (lift-off).
    pub at_impact: bool,
}

/// Largest number of peak rows of a layout (their located times live in a stack array).
pub const MAX_PEAKS: usize = 96;

/// The rows, in evaluation order: the path rows of the uniform grid time by time, the peak
/// rows, then the once-per-step rows.
#[derive(Debug, Clone)]
pub struct Layout {
    pub rows: Vec<Row>,
    /// The uniform grid, ascending.
    pub points: Vec<TimePoint>,
    /// Refinement rows, at most [`MAX_PEAKS`].
    pub peaks: Vec<PeakRow>,
    /// Refinement rows at the ends of the half step.
    pub ends: Vec<EndRow>,
    /// Bit k set: once-per-step slot k ([`once_slot`]) is a row.
    pub once_mask: u32,
}

impl Layout {
    /// The uniform-grid layout for these settings.
    pub fn new(settings: &GaitSettings) -> Layout {
        Layout::refined(settings, &[], &[])
    }

    /// The uniform grid plus refinement `peaks` (those of families outside the constraint set,
    /// exact duplicates and any beyond [`MAX_PEAKS`] are left out). Every slot is restricted to
    /// the settings' constraint set; the swing sole's clearance is not imposed at the two grid
    /// ends (both feet are on the ground there).
    pub fn refined(settings: &GaitSettings, peaks: &[PeakRow], ends: &[EndRow]) -> Layout {
        let set = settings.constraints;
        let full = path_mask(set);
        let swing: u64 = (0..NPATH)
            .filter(|&k| path_slot(k).0 == Family::SwingClearance)
            .fold(0, |m, k| m | 1 << k);
        let points: Vec<TimePoint> = (0..=settings.grid)
            .map(|k| TimePoint {
                fraction: k as f64 / settings.grid as f64,
                mask: if k == 0 || k == settings.grid {
                    full & !swing
                } else {
                    full
                },
            })
            .collect();
        let mut kept: Vec<PeakRow> = Vec::new();
        for p in peaks {
            if full >> p.slot & 1 == 1 && !kept.contains(p) && kept.len() < MAX_PEAKS {
                kept.push(PeakRow {
                    slot: p.slot,
                    lo: p.lo.clamp(0.0, 1.0),
                    hi: p.hi.clamp(p.lo.clamp(0.0, 1.0), 1.0),
                });
            }
        }
        let once_mask = (0..NONCE)
            .filter(|&k| set.contains(once_slot(k).0))
            .fold(0u32, |m, k| m | 1 << k);
        let mut kept_ends: Vec<EndRow> = Vec::new();
        if set.contains(Family::SwingClearance) {
            for e in ends {
                if (1..=4).contains(&e.corner) && !kept_ends.contains(e) {
                    kept_ends.push(*e);
                }
            }
        }
        let mut rows = Vec::new();
        for p in &points {
            for k in (0..NPATH).filter(|k| p.mask >> k & 1 == 1) {
                let (family, index) = path_slot(k);
                rows.push(Row {
                    family,
                    time: Some(p.fraction * settings.ts),
                    index,
                    span: None,
                });
            }
        }
        for p in &kept {
            let (family, index) = path_slot(p.slot);
            rows.push(Row {
                family,
                time: Some(0.5 * (p.lo + p.hi) * settings.ts),
                index,
                span: Some([p.lo * settings.ts, p.hi * settings.ts]),
            });
        }
        for e in &kept_ends {
            let t = if e.at_impact { settings.ts } else { 0.0 };
            rows.push(Row {
                family: Family::SwingClearance,
                time: Some(t),
                index: e.corner,
                span: Some([t, t]),
            });
        }
        for k in (0..NONCE).filter(|k| once_mask >> k & 1 == 1) {
            let (family, index) = once_slot(k);
            rows.push(Row {
                family,
                time: None,
                index,
                span: None,
            });
        }
        Layout {
            rows,
            points,
            peaks: kept,
            ends: kept_ends,
            once_mask,
        }
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// The state of the robot at one instant of the half step: joint state, Newton–Euler torques
/// and stance reaction, and the frames.
pub struct Instant<T: Real> {
    pub state: JointState<T>,
    pub dynamics: InverseDynamics<T>,
    pub frames: [Frame<T>; NL + 1],
}

impl<T: Real> Instant<T> {
    /// At time t (s).
    pub fn at(robot: &Robot, hs: &HalfStep<T>, t: f64) -> Self {
        Self::at_fraction(robot, hs, t / hs.spline.duration())
    }

    /// At the fraction s of the half step (t = s·T_s).
    pub fn at_fraction(robot: &Robot, hs: &HalfStep<T>, s: f64) -> Self {
        let state = hs.spline.eval_at(s);
        Instant {
            dynamics: inverse_dynamics(robot, &state.q, &state.dq, &state.ddq),
            frames: forward_kinematics(robot, &state.q),
            state,
        }
    }
}

/// `((v − c) / h)² − 1`.
#[inline]
fn band<T: Real>(v: T, c: f64, h: f64) -> T {
    let u = (v - T::c(c)) / T::c(h);
    u * u - T::one()
}

/// CoP row without division by the normal force: ((m − c·Fₙ)² − (h·Fₙ)²) / (h·W)², where the
/// CoP coordinate is m / Fₙ.
#[inline]
fn cop_band<T: Real>(m: T, fn_: T, c: f64, h: f64, scale: f64) -> T {
    let a = m - fn_ * T::c(c);
    let b = fn_ * T::c(h);
    (a * a - b * b) / T::c(h * h * scale * scale)
}

/// Path slots that need the Newton–Euler pass (torques, stance reaction).
const DYNAMIC_SLOTS: u64 = slot_mask(&[
    Family::Torque,
    Family::StanceFriction,
    Family::StanceUnilateral,
    Family::CenterOfPressure,
]);
/// Path slots that need forward kinematics (clearances).
const GEOMETRIC_SLOTS: u64 = slot_mask(&[
    Family::LateralClearance,
    Family::LegClearance,
    Family::SwingClearance,
]);

/// Bit mask of the path slots of `families`, from [`PATH_FAMILIES`] (a `const` form of
/// [`path_mask`]).
const fn slot_mask(families: &[Family]) -> u64 {
    let (mut i, mut k, mut mask) = (0, 0, 0u64);
    while i < PATH_FAMILIES.len() {
        let (f, n) = PATH_FAMILIES[i];
        let mut hit = false;
        let mut j = 0;
        while j < families.len() {
            hit |= families[j] as usize == f as usize;
            j += 1;
        }
        let mut r = 0;
        while r < n {
            if hit {
                mask |= 1 << k;
            }
            k += 1;
            r += 1;
        }
        i += 1;
    }
    mask
}

/// Every path row (eq. 16–18, 20, 21, 23, 25, the leg and swing-sole clearances) at one
/// instant, in slot order ([`path_slot`]).
pub fn path_values<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    ins: &Instant<T>,
) -> [T; NPATH] {
    let mut v = [T::zero(); NPATH];
    joint_rows(robot, &ins.state, &mut v);
    dynamic_rows(robot, settings, &ins.dynamics, &mut v);
    geometric_rows(robot, settings, &ins.frames, &mut v);
    v
}

/// The path rows of the slots in `mask` at the fraction s of the half step (the others are 0):
/// only the parts of the model those slots need are evaluated.
pub fn path_values_at<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<T>,
    s: f64,
    mask: u64,
) -> [T; NPATH] {
    path_values_of_state(robot, settings, &hs.spline.eval_at(s), mask)
}

/// The path rows of the slots in `mask` at one joint state (the others are 0).
pub fn path_values_of_state<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    state: &JointState<T>,
    mask: u64,
) -> [T; NPATH] {
    let state = *state;
    let mut v = [T::zero(); NPATH];
    joint_rows(robot, &state, &mut v);
    if mask & DYNAMIC_SLOTS != 0 {
        let dynamics = inverse_dynamics(robot, &state.q, &state.dq, &state.ddq);
        dynamic_rows(robot, settings, &dynamics, &mut v);
    }
    if mask & GEOMETRIC_SLOTS != 0 {
        geometric_rows(
            robot,
            settings,
            &forward_kinematics(robot, &state.q),
            &mut v,
        );
    }
    v
}

/// Torque, joint-velocity and joint-position rows need only the joint state (but the torque
/// rows are filled by [`dynamic_rows`]).
fn joint_rows<T: Real>(robot: &Robot, state: &JointState<T>, v: &mut [T; NPATH]) {
    for j in 0..NJ {
        let l = &robot.joints[j].limits;
        v[NJ + j] = band(state.dq[j], 0.0, l.dq_max);
        v[2 * NJ + j] = band(
            state.q[j],
            0.5 * (l.q_max + l.q_min),
            0.5 * (l.q_max - l.q_min),
        );
    }
}

/// Torque rows (16) and the stance reaction's rows (21, 23, 25).
fn dynamic_rows<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    dynamics: &InverseDynamics<T>,
    v: &mut [T; NPATH],
) {
    let w = robot.weight();
    let mu = T::c(settings.friction);
    let eps = T::c(1e-6 * w * w);
    let foot = &robot.foot;
    let (hy, hz) = (0.5 * foot.width, 0.5 * foot.length);
    let [cy, cz] = foot.center;
    for j in 0..NJ {
        v[j] = band(dynamics.tau[j], 0.0, robot.joints[j].limits.tau_max);
    }
    let k = 3 * NJ;
    let f = dynamics.reaction.force;
    let m = dynamics.reaction.moment;
    let tangential = (f.y * f.y + f.z * f.z + eps).sqrt();
    v[k] = (tangential - mu * f.x) / T::c(w);
    v[k + 1] = -f.x / T::c(w);
    // CoP: y = −M_z / F_x, z = M_y / F_x.
    v[k + 2] = cop_band(-m.z, f.x, cy, hy, w);
    v[k + 3] = cop_band(m.y, f.x, cz, hz, w);
}

/// Row scales tuned on SPEJBL (5 cm lateral, 1 cm height, 0.1 m/s corner speed), scaled to the
/// robot's size ([`crate::kinematics::size::Size`]; exactly those values for SPEJBL).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowScales {
    pub lateral: f64,
    pub height: f64,
    pub speed: f64,
}

impl RowScales {
    pub fn of(robot: &Robot) -> RowScales {
        let size = crate::kinematics::size::Size::of(robot);
        RowScales {
            lateral: 0.05 * size.width,
            height: 0.01 * size.length,
            speed: 0.1 * size.speed(),
        }
    }
}

/// Lateral (20), leg and swing-sole clearance rows (the swing rows with the settings' swing
/// clearance margin, which the grid enforces on its interior points).
fn geometric_rows<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    frames: &[Frame<T>; NL + 1],
    v: &mut [T; NPATH],
) {
    let foot = &robot.foot;
    let scale = RowScales::of(robot);
    // The swing sole's corners must stay at y ≤ cy − hy − gap (the stance sole's inner edge).
    let y_edge = foot.center[0] - 0.5 * foot.width - settings.foot_gap;
    let mut k = 3 * NJ + 4;
    let corners = swing_sole_corners(robot, frames);
    for (c, p) in corners.iter().enumerate() {
        v[k + c] = (p.y - T::c(y_edge)) / T::c(scale.lateral);
    }
    k += 4;
    // Knee (frame 10 vs frame 3) and ankle (frame 11 vs frame 1) origins.
    for (i, (swing, stance)) in [(10usize, 3usize), (11, 1)].iter().enumerate() {
        let gap = frames[*swing].pos.y - frames[*stance].pos.y + T::c(settings.leg_gap);
        v[k + i] = gap / T::c(scale.lateral);
    }
    k += 2;
    for (c, p) in corners.iter().enumerate() {
        v[k + c] = (T::c(settings.swing_clearance) - p.x) / T::c(scale.height);
    }
    debug_assert_eq!(k + 4, NPATH);
}

/// The once-per-half-step rows (eq. 19, 22, 24 and the impact's validity), in slot order
/// ([`once_slot`]).
pub fn once_values<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<T>,
) -> [T; NONCE] {
    let mut v = [T::zero(); NONCE];
    let speed = RowScales::of(robot).speed;
    let mu = T::c(settings.friction);
    let foot = &robot.foot;
    let (hy, hz) = (0.5 * foot.width, 0.5 * foot.length);
    let [cy, cz] = foot.center;
    // Eq. (19) at the initial double support (the final one is its mirror image).
    let reach = leg_reach(robot) * settings.hip_reach;
    let f0 = forward_kinematics(robot, &hs.q_i);
    // Each hip is the frame of the hip joint next to the pelvis (6 right, 7 left), as in
    // `leg_reach` and the posture's IK: frames 9 and 4 lie on the hip yaw axes, at the knee end
    // for the left leg's chain (0.34 m from the ankle on G1 at q = 0), so they measure a hip
    // only where the hip axes meet.
    for (leg, (hip, ankle)) in [(6usize, 1usize), (7, 12)].iter().enumerate() {
        let d = (f0[*hip].pos - f0[*ankle].pos).norm();
        v[leg] = d / T::c(reach) - T::one();
    }
    // The impact impulse on the landing foot (ground on foot, R0 axes, moment about O13).
    let imp = &hs.impact;
    let mscale = robot.total_mass(); // impulse of the whole robot changing speed by 1 m/s
    let i = imp.impulse.force;
    let tangential = (i.y * i.y + i.z * i.z + T::c(1e-6 * mscale * mscale)).sqrt();
    v[2] = (tangential - mu * i.x) / T::c(mscale);
    v[3] = -i.x / T::c(mscale);
    // Impulse CoP in the landing sole's own axes: r·I_x = (0, −M_z, M_y) in R0, rotated into R13.
    let ff = forward_kinematics(robot, &hs.q_f);
    let r13 = ff[NL].rot;
    let mi = imp.impulse.moment;
    let u = r13.transpose() * Vector3::new(T::zero(), -mi.z, mi.y);
    v[4] = cop_band(u.y, i.x, cy, hy, mscale);
    v[5] = cop_band(u.z, i.x, cz, hz, mscale);
    // The former stance sole's corners must rise after the impact.
    for (c, yz) in foot.corners().iter().enumerate() {
        let p = Vector3::new(T::zero(), T::c(yz[0]), T::c(yz[1]));
        let vel = imp.v0 + imp.w0.cross(&p);
        v[6 + c] = -vel.x / T::c(speed);
    }
    // The landing sole's corners must approach the ground just before the impact.
    let down = swing_corner_vertical_velocity(robot, &hs.q_f, &hs.dq_minus);
    for c in 0..4 {
        v[10 + c] = down[c] / T::c(speed);
    }
    v
}

/// Vertical velocity (x0) of the four swing-sole corners at joint state (q, q̇), stance foot at
/// rest (m/s).
pub fn swing_corner_vertical_velocity<T: Real>(robot: &Robot, q: &[T; NJ], dq: &[T; NJ]) -> [T; 4] {
    let f = forward_kinematics(robot, q);
    let j12 = jacobian_12_r0(robot, q);
    let mut twist = [T::zero(); 6];
    for (r, tw) in twist.iter_mut().enumerate() {
        for c in 0..NJ {
            *tw += j12[(r, c)] * dq[c];
        }
    }
    let v12 = Vector3::new(twist[0], twist[1], twist[2]);
    let w12 = Vector3::new(twist[3], twist[4], twist[5]);
    let corners = swing_sole_corners(robot, &f);
    std::array::from_fn(|c| (v12 + w12.cross(&(corners[c] - f[NJ].pos))).x)
}

/// Locates each peak row's maximum (the fraction s* of its bracket where its slot is largest),
/// in `f64`, into `out` (at least `layout.peaks.len()` long): [`locate_max`].
pub fn locate_peaks(
    robot: &Robot,
    settings: &GaitSettings,
    layout: &Layout,
    hs: &HalfStep<f64>,
    out: &mut [f64],
) {
    for (o, p) in out.iter_mut().zip(&layout.peaks) {
        *o = locate_max(robot, settings, hs, p.slot, p.lo, p.hi).0;
    }
}

/// Golden-section stopping width before the Newton steps, as a fraction of T_s.
const SEARCH_WIDTH: f64 = 1e-7;

/// The maximum of path slot `k` over the fractions [lo, hi] of the half step: golden-section
/// search to 1e-7 of T_s, then Newton steps on ∂g/∂s = 0 with the exact first and second
/// derivatives along the motion (second-order dual numbers in time). Function values alone
/// cannot place a smooth maximum closer than about √ε of its width (the function is flat
/// there), and the peak row's derivative, taken at s*, would carry that error; the Newton steps
/// place s* to round-off. Returns (s*, g(s*)).
pub fn locate_max(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<f64>,
    k: usize,
    lo: f64,
    hi: f64,
) -> (f64, f64) {
    let mask = 1u64 << k;
    let (mut x, _) = golden_max(|s| path_values_at(robot, settings, hs, s, mask)[k], lo, hi);
    let mut best = (x, f64::NEG_INFINITY);
    for _ in 0..6 {
        let sd = Dual2_64::from_re(x).derivative();
        let v = path_values_of_state(robot, settings, &hs.spline.eval_at_scalar(sd), mask)[k];
        if v.re > best.1 {
            best = (x, v.re);
        }
        if !(v.v2 < 0.0) {
            break;
        }
        let xn = (x - v.v1 / v.v2).clamp(lo, hi);
        if (xn - x).abs() <= 1e-15 {
            break;
        }
        x = xn;
    }
    best
}

/// Golden-section search for the maximum of `f` on [a, b] (a local maximum if `f` is not
/// unimodal there) to a width of 1e-7; returns the best point seen, the ends included, and
/// its value.
pub fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_9;
    let (fa, fb_) = (f(a), f(b));
    let (mut xb, mut fb) = if fa >= fb_ { (a, fa) } else { (b, fb_) };
    if b - a <= SEARCH_WIDTH {
        return (xb, fb);
    }
    let mut x1 = b - R * (b - a);
    let mut x2 = a + R * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for (x, v) in [(x1, f1), (x2, f2)] {
        if v > fb {
            (xb, fb) = (x, v);
        }
    }
    while b - a > SEARCH_WIDTH {
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - R * (b - a);
            f1 = f(x1);
            if f1 > fb {
                (xb, fb) = (x1, f1);
            }
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + R * (b - a);
            f2 = f(x2);
            if f2 > fb {
                (xb, fb) = (x2, f2);
            }
        }
    }
    (xb, fb)
}

/// Evaluates every row of `layout` in order, handing each to `sink(family, value)`; the peak
/// rows at the fractions `peaks` ([`locate_peaks`]).
pub fn evaluate_rows<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    layout: &Layout,
    hs: &HalfStep<T>,
    peaks: &[f64],
    mut sink: impl FnMut(Family, T),
) {
    for p in &layout.points {
        let v = path_values_at(robot, settings, hs, p.fraction, p.mask);
        for (k, vk) in v.iter().enumerate() {
            if p.mask >> k & 1 == 1 {
                sink(PATH_SLOT_FAMILY[k], *vk);
            }
        }
    }
    for (p, &s) in layout.peaks.iter().zip(peaks) {
        let v = path_values_at(robot, settings, hs, s, 1u64 << p.slot);
        sink(PATH_SLOT_FAMILY[p.slot], v[p.slot]);
    }
    if !layout.ends.is_empty() {
        let speed = RowScales::of(robot).speed;
        let start = swing_corner_vertical_velocity(robot, &hs.q_i, &hs.dq_i);
        let end = swing_corner_vertical_velocity(robot, &hs.q_f, &hs.dq_minus);
        for e in &layout.ends {
            let v = if e.at_impact {
                end[e.corner - 1] / T::c(speed)
            } else {
                -start[e.corner - 1] / T::c(speed)
            };
            sink(Family::SwingClearance, v);
        }
    }
    let v = once_values(robot, settings, hs);
    for (k, vk) in v.iter().enumerate() {
        if layout.once_mask >> k & 1 == 1 {
            sink(once_slot(k).0, *vk);
        }
    }
}
