//! The constraints of §3.2, eq. (16)–(25), as smooth functions g ≤ 0 scaled to order one, on a
//! uniform time grid, plus the validity of the impact.
//!
//! Two-sided limits |v − c| ≤ h use one smooth row ((v − c)/h)² − 1 (0 on the limit, −1 at the
//! centre); the CoP rows use the same form multiplied through by F_x so they stay defined when
//! the foot unloads. Every row has a family, a time (or none for once-per-step rows) and a
//! 1-based index (joint, corner, leg), so a report can say which limit binds where.

use super::half_step::HalfStep;
use super::GaitSettings;
use crate::dynamics::newton_euler::{inverse_dynamics, InverseDynamics};
use crate::gait::spline::JointState;
use crate::kinematics::ik::leg_reach;
use crate::kinematics::{forward_kinematics, jacobian_12_r0, swing_sole_corners, Frame};
use crate::model::{Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::Vector3;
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

/// One constraint row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    pub family: Family,
    /// Grid time (s), or `None` for once-per-half-step rows.
    pub time: Option<f64>,
    /// 1-based joint, corner, axis or leg number.
    pub index: usize,
}

impl Row {
    pub fn describe(&self) -> String {
        match self.time {
            Some(t) => format!("{}[{}] t={:.3}s", self.family.key(), self.index, t),
            None => format!("{}[{}]", self.family.key(), self.index),
        }
    }
}

/// The rows, in evaluation order.
#[derive(Debug, Clone)]
pub struct Layout {
    pub rows: Vec<Row>,
}

impl Layout {
    /// The row layout for these settings (the order `evaluate_rows` produces).
    pub fn new(settings: &GaitSettings) -> Layout {
        let mut rows = Vec::new();
        let mut push = |family, time, n: usize| {
            for index in 1..=n {
                rows.push(Row {
                    family,
                    time,
                    index,
                });
            }
        };
        for k in 0..=settings.grid {
            let t = Some(settings.grid_time(k));
            push(Family::Torque, t, NJ);
            push(Family::JointVelocity, t, NJ);
            push(Family::JointPosition, t, NJ);
            push(Family::StanceFriction, t, 1);
            push(Family::StanceUnilateral, t, 1);
            push(Family::CenterOfPressure, t, 2);
            push(Family::LateralClearance, t, 4);
            push(Family::LegClearance, t, 2);
            if k > 0 && k < settings.grid {
                push(Family::SwingClearance, t, 4);
            }
        }
        push(Family::HipFootDistance, None, 2);
        push(Family::ImpactFriction, None, 1);
        push(Family::ImpactUnilateral, None, 1);
        push(Family::ImpactCop, None, 2);
        push(Family::Liftoff, None, 4);
        push(Family::Touchdown, None, 4);
        Layout { rows }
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
    pub fn at(robot: &Robot, hs: &HalfStep<T>, t: f64) -> Self {
        let state = hs.spline.eval(t);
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

/// Evaluates every row in layout order, handing each to `sink(family, time, index, value)`.
pub fn evaluate_rows<T: Real>(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<T>,
    mut sink: impl FnMut(Family, Option<f64>, usize, T),
) {
    let w = robot.weight();
    // Row scales tuned on SPEJBL, scaled to this robot's size (exactly 1 for SPEJBL).
    let size = crate::kinematics::size::Size::of(robot);
    let (lateral, height, speed) = (0.05 * size.width, 0.01 * size.length, 0.1 * size.speed());
    let mu = T::c(settings.friction);
    let eps = T::c(1e-6 * w * w);
    let foot = &robot.foot;
    let (hy, hz) = (0.5 * foot.width, 0.5 * foot.length);
    let [cy, cz] = foot.center;
    // The swing sole's corners must stay at y ≤ cy − hy − gap (the stance sole's inner edge).
    let y_edge = cy - hy - settings.foot_gap;
    for k in 0..=settings.grid {
        let t = settings.grid_time(k);
        let ins = Instant::at(robot, hs, t);
        let ts = Some(t);
        for j in 0..NJ {
            sink(
                Family::Torque,
                ts,
                j + 1,
                band(ins.dynamics.tau[j], 0.0, robot.joints[j].limits.tau_max),
            );
        }
        for j in 0..NJ {
            sink(
                Family::JointVelocity,
                ts,
                j + 1,
                band(ins.state.dq[j], 0.0, robot.joints[j].limits.dq_max),
            );
        }
        for j in 0..NJ {
            let l = &robot.joints[j].limits;
            sink(
                Family::JointPosition,
                ts,
                j + 1,
                band(
                    ins.state.q[j],
                    0.5 * (l.q_max + l.q_min),
                    0.5 * (l.q_max - l.q_min),
                ),
            );
        }
        let f = ins.dynamics.reaction.force;
        let m = ins.dynamics.reaction.moment;
        let tangential = (f.y * f.y + f.z * f.z + eps).sqrt();
        sink(
            Family::StanceFriction,
            ts,
            1,
            (tangential - mu * f.x) / T::c(w),
        );
        sink(Family::StanceUnilateral, ts, 1, -f.x / T::c(w));
        // CoP: y = −M_z / F_x, z = M_y / F_x.
        sink(
            Family::CenterOfPressure,
            ts,
            1,
            cop_band(-m.z, f.x, cy, hy, w),
        );
        sink(
            Family::CenterOfPressure,
            ts,
            2,
            cop_band(m.y, f.x, cz, hz, w),
        );
        let corners = swing_sole_corners(robot, &ins.frames);
        for (c, p) in corners.iter().enumerate() {
            sink(
                Family::LateralClearance,
                ts,
                c + 1,
                (p.y - T::c(y_edge)) / T::c(lateral),
            );
        }
        // Knee (frame 10 vs frame 3) and ankle (frame 11 vs frame 1) origins.
        for (i, (swing, stance)) in [(10usize, 3usize), (11, 1)].iter().enumerate() {
            let gap = ins.frames[*swing].pos.y - ins.frames[*stance].pos.y + T::c(settings.leg_gap);
            sink(Family::LegClearance, ts, i + 1, gap / T::c(lateral));
        }
        if k > 0 && k < settings.grid {
            for (c, p) in corners.iter().enumerate() {
                let low = if settings.swing_clearance == 0.0 {
                    -p.x
                } else {
                    T::c(settings.swing_clearance) - p.x
                };
                sink(Family::SwingClearance, ts, c + 1, low / T::c(height));
            }
        }
    }

    // Eq. (19) at the initial double support (the final one is its mirror image).
    let reach = leg_reach(robot) * settings.hip_reach;
    let f0 = forward_kinematics(robot, &hs.q_i);
    for (leg, (hip, ankle)) in [(4usize, 1usize), (9, 12)].iter().enumerate() {
        let d = (f0[*hip].pos - f0[*ankle].pos).norm();
        sink(
            Family::HipFootDistance,
            None,
            leg + 1,
            d / T::c(reach) - T::one(),
        );
    }

    // The impact impulse on the landing foot (ground on foot, R0 axes, moment about O13).
    let imp = &hs.impact;
    let mscale = robot.total_mass(); // impulse of the whole robot changing speed by 1 m/s
    let i = imp.impulse.force;
    let tangential = (i.y * i.y + i.z * i.z + T::c(1e-6 * mscale * mscale)).sqrt();
    sink(
        Family::ImpactFriction,
        None,
        1,
        (tangential - mu * i.x) / T::c(mscale),
    );
    sink(Family::ImpactUnilateral, None, 1, -i.x / T::c(mscale));
    // Impulse CoP in the landing sole's own axes: r·I_x = (0, −M_z, M_y) in R0, rotated into R13.
    let ff = forward_kinematics(robot, &hs.q_f);
    let r13 = ff[NL].rot;
    let mi = imp.impulse.moment;
    let u = r13.transpose() * Vector3::new(T::zero(), -mi.z, mi.y);
    sink(
        Family::ImpactCop,
        None,
        1,
        cop_band(u.y, i.x, cy, hy, mscale),
    );
    sink(
        Family::ImpactCop,
        None,
        2,
        cop_band(u.z, i.x, cz, hz, mscale),
    );
    // The former stance sole's corners must rise after the impact.
    for (c, yz) in foot.corners().iter().enumerate() {
        let p = Vector3::new(T::zero(), T::c(yz[0]), T::c(yz[1]));
        let v = imp.v0 + imp.w0.cross(&p);
        sink(Family::Liftoff, None, c + 1, -v.x / T::c(speed));
    }
    // The landing sole's corners must approach the ground just before the impact.
    let j12 = jacobian_12_r0(robot, &hs.q_f);
    let mut twist = [T::zero(); 6];
    for (r, tw) in twist.iter_mut().enumerate() {
        for c in 0..NJ {
            *tw += j12[(r, c)] * hs.dq_minus[c];
        }
    }
    let v12 = Vector3::new(twist[0], twist[1], twist[2]);
    let w12 = Vector3::new(twist[3], twist[4], twist[5]);
    for (c, p) in swing_sole_corners(robot, &ff).iter().enumerate() {
        let v = v12 + w12.cross(&(p - ff[NJ].pos));
        sink(Family::Touchdown, None, c + 1, v.x / T::c(speed));
    }
}
