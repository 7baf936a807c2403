//! Leg inverse kinematics for the double-support posture (paper §3.1).
//!
//! Seven parameters fix the posture: the left foot's position (y_lf, z_lf) and yaw φ_lf on the
//! ground, the middle of the hips (x_h, y_h, z_h) and the pelvis pitch θ_h (pelvis roll and yaw
//! are zero). Each leg is a 6-joint chain between a known sole frame and a known pelvis frame:
//! the right leg R0 → frame 6 (joints 1–6), the left leg frame 6 → R13 (joints 7–12). Each is
//! solved by a damped Newton method on the exact chain (so any robot file's DH rows work),
//! started from a fixed bent-knee posture so the answer does not depend on history.
//!
//! Derivatives for dual-number evaluation come from the implicit-function theorem: after the
//! f64 solve, one Newton step in dual arithmetic, `q = q* − J(q*)⁻¹ r(q*, p)`, carries exact
//! first derivatives (the residual is zero at q*).

use crate::kinematics::{dh_transform, forward_kinematics, Frame};
use crate::model::{Robot, NJ};
use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The seven double-support parameters (paper §4.2, item 3), all in R0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture<T: Real> {
    pub y_lf: T,
    pub z_lf: T,
    pub phi_lf: T,
    pub x_h: T,
    pub y_h: T,
    pub z_h: T,
    pub theta_h: T,
}

impl<T: Real> Posture<T> {
    /// The real parts (drops any derivatives).
    pub fn values(&self) -> Posture<f64> {
        Posture {
            y_lf: self.y_lf.re(),
            z_lf: self.z_lf.re(),
            phi_lf: self.phi_lf.re(),
            x_h: self.x_h.re(),
            y_h: self.y_h.re(),
            z_h: self.z_h.re(),
            theta_h: self.theta_h.re(),
        }
    }

    /// In parameter order (y_lf, z_lf, φ_lf, x_h, y_h, z_h, θ_h).
    pub fn to_array(&self) -> [T; 7] {
        [
            self.y_lf,
            self.z_lf,
            self.phi_lf,
            self.x_h,
            self.y_h,
            self.z_h,
            self.theta_h,
        ]
    }
}

/// Which leg failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leg {
    Right,
    Left,
}

impl std::fmt::Display for Leg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Leg::Right => "right (stance)",
            Leg::Left => "left (swing)",
        })
    }
}

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IkError {
    #[error("{leg} leg cannot reach: the hip is {miss:.4} m beyond the leg's reach")]
    Unreachable { leg: Leg, miss: f64 },
    #[error("{leg} leg: inverse kinematics did not converge (residual {residual:.2e})")]
    NoConvergence { leg: Leg, residual: f64 },
    #[error("posture parameters are not finite")]
    NotFinite,
}

impl IkError {
    /// How far the posture is from reachable (m), for reports.
    pub fn miss(&self) -> f64 {
        match self {
            IkError::Unreachable { miss, .. } => *miss,
            IkError::NoConvergence { residual, .. } => *residual,
            IkError::NotFinite => f64::INFINITY,
        }
    }
}

/// Pelvis and left-sole frames (in R0) that the posture prescribes.
pub fn targets<T: Real>(robot: &Robot, p: &Posture<T>) -> (Frame<T>, Frame<T>) {
    let zero = forward_kinematics::<f64>(robot, &[0.0; NJ]);
    // Pelvis: its orientation at q = 0 (upright), pitched by θ_h about the lateral axis −y0
    // (positive leans the torso forward).
    let (s, c) = p.theta_h.sin_cos();
    let one = T::one();
    let z = T::zero();
    // Rotation about −y0 by θ: x0 → x0 cos θ + z0 sin θ.
    let pitch = Matrix3::new(c, z, -s, z, one, z, s, z, c);
    let r6 = pitch * zero[6].rot.map(T::c);
    // Middle of the hips = O6 + R6 · (p7 / 2) (p7: origin of frame 7 in frame 6).
    let p7 = dh_transform::<f64>(robot.dh(6), 0.0).pos.map(T::c);
    let hips = Vector3::new(p.x_h, p.y_h, p.z_h);
    let pelvis = Frame {
        pos: hips - r6 * p7 * T::c(0.5),
        rot: r6,
    };
    // Left sole: flat (its orientation at q = 0), yawed by φ about x0, at (0, y_lf, z_lf).
    let (s, c) = p.phi_lf.sin_cos();
    let yaw = Matrix3::new(one, z, z, z, c, -s, z, s, c);
    let sole = Frame {
        pos: Vector3::new(z, p.y_lf, p.z_lf),
        rot: yaw * zero[13].rot.map(T::c),
    };
    (pelvis, sole)
}

/// Frame at the end of joints `range` (DH rows a..b, 0-based) starting from `start`, and the
/// joint frames along the way (for the Jacobian).
fn subchain<T: Real>(
    robot: &Robot,
    start: &Frame<T>,
    rows: std::ops::Range<usize>,
    q: &[T],
) -> (Frame<T>, [Frame<T>; 7]) {
    let mut f = *start;
    let mut joints = [Frame::identity(); 7];
    for (k, j) in rows.enumerate() {
        let qj = if j < NJ { q[k] } else { T::zero() };
        f = f.compose(&dh_transform(robot.dh(j), qj));
        joints[k] = f;
    }
    (f, joints)
}

/// Residual of reaching `target` with the end frame: position error and the rotation error
/// ½ vee(R Rₜᵀ − Rₜ Rᵀ), whose derivative at the solution is the angular Jacobian.
fn residual<T: Real>(end: &Frame<T>, target: &Frame<T>) -> Vector6<T> {
    let e = end.rot * target.rot.transpose();
    let half = T::c(0.5);
    let dp = end.pos - target.pos;
    Vector6::new(
        dp.x,
        dp.y,
        dp.z,
        (e[(2, 1)] - e[(1, 2)]) * half,
        (e[(0, 2)] - e[(2, 0)]) * half,
        (e[(1, 0)] - e[(0, 1)]) * half,
    )
}

/// Derivative of `residual` with respect to the six joints of the subchain (f64).
fn residual_jacobian(
    end: &Frame<f64>,
    target: &Frame<f64>,
    joints: &[Frame<f64>; 7],
    n: usize,
) -> Matrix6<f64> {
    // d(½ vee(E − Eᵀ)) for δR = ω̂ R: E = R Rₜᵀ, δE = ω̂ E, ½ vee(ω̂E + Eᵀω̂) = ½ (tr(E) I − E) ω.
    let e = end.rot * target.rot.transpose();
    let g = (Matrix3::identity() * e.trace() - e) * 0.5;
    let mut j = Matrix6::zeros();
    for k in 0..n {
        let z = joints[k].rot.column(2).into_owned();
        let v = z.cross(&(end.pos - joints[k].pos));
        let w = g * z;
        j.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, k).copy_from(&w);
    }
    j
}

struct LegChain {
    leg: Leg,
    rows: std::ops::Range<usize>,
    guess: [f64; 6],
}

fn solve_leg(
    robot: &Robot,
    chain: &LegChain,
    start: &Frame<f64>,
    target: &Frame<f64>,
) -> Result<[f64; 6], IkError> {
    let mut q = chain.guess;
    let mut best = f64::INFINITY;
    for _ in 0..60 {
        let (end, joints) = subchain(robot, start, chain.rows.clone(), &q);
        let r = residual(&end, target);
        let norm = r.norm();
        best = best.min(norm);
        if norm < 1e-13 {
            return Ok(q);
        }
        let j = residual_jacobian(&end, target, &joints, 6);
        // Levenberg–Marquardt step, damped more when far from the solution.
        let lambda = (norm * norm * 1e-2).min(1e-2);
        let jt = j.transpose();
        let a = jt * j + Matrix6::identity() * lambda;
        let Some(step) = a.cholesky().map(|c| c.solve(&(jt * r))) else {
            break;
        };
        let scale = (0.5 / step.amax()).min(1.0);
        for k in 0..6 {
            q[k] -= step[k] * scale;
        }
    }
    Err(IkError::NoConvergence {
        leg: chain.leg,
        residual: best,
    })
}

/// The joints of one leg that bend it in its sagittal plane: the knee (joint 3 of the right leg,
/// 10 of the left, 0-based 2 and 9), the ankle pitch next to it on the foot's side, and among
/// the hip joints the one whose axis is most nearly parallel to the knee's (hip pitch; joint 4
/// or 9 for SPEJBL's order). A bent knee with a flat foot and an upright pelvis turns the
/// ankle and hip by minus half the knee angle each, signs following the axes' directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchJoints {
    pub ankle: usize,
    pub knee: usize,
    pub hip: usize,
    /// ±1: the knee flexes toward the side its limits allow more of.
    pub knee_bend: f64,
    /// −sign(z_ankle · z_knee), −sign(z_hip · z_knee) at q = 0: ankle and hip angles that
    /// compensate a knee angle of +1.
    pub ankle_sign: f64,
    pub hip_sign: f64,
}

/// The [`PitchJoints`] of a leg.
pub fn pitch_joints(robot: &Robot, leg: Leg) -> PitchJoints {
    let f = forward_kinematics::<f64>(robot, &[0.0; NJ]);
    let z = |j: usize| f[j + 1].rot.column(2).into_owned();
    let (ankle, knee, hips) = match leg {
        Leg::Right => (1, 2, [3, 4, 5]),
        Leg::Left => (10, 9, [8, 7, 6]),
    };
    let zk = z(knee);
    let hip = hips
        .iter()
        .copied()
        .fold((hips[0], -1.0), |best, h| {
            let c = z(h).dot(&zk).abs();
            if c > best.1 + 1e-9 {
                (h, c)
            } else {
                best
            }
        })
        .0;
    let l = &robot.joints[knee].limits;
    let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
    PitchJoints {
        ankle,
        knee,
        hip,
        knee_bend: if l.q_max.abs() >= l.q_min.abs() {
            1.0
        } else {
            -1.0
        },
        ankle_sign: -sign(z(ankle).dot(&zk)),
        hip_sign: -sign(z(hip).dot(&zk)),
    }
}

/// Straight-leg reach: distance from the ankle (frame 1) to the hip (frame 6, on the axis of
/// the hip joint next to the pelvis) at q = 0, the distance [`solve_posture`] checks. Where the
/// three hip axes meet in one point (SPEJBL, the shipped humanoid) frames 4, 5 and 6 share
/// their origin bit for bit; where they do not (Unitree G1: 2.5 cm apart), frame 4's origin
/// (on the hip yaw axis) is not the hip, and a reach measured to it is shorter than the leg.
pub fn leg_reach(robot: &Robot) -> f64 {
    let f = forward_kinematics::<f64>(robot, &[0.0; NJ]);
    (f[6].pos - f[1].pos).norm()
}

/// Solves the double-support posture for q (12 joints), right foot at R0.
pub fn solve_posture<T: Real>(robot: &Robot, p: &Posture<T>) -> Result<[T; NJ], IkError> {
    let pf = p.values();
    if pf.to_array().iter().any(|v| !v.is_finite()) {
        return Err(IkError::NotFinite);
    }
    let (pelvis, sole) = targets(robot, &pf);
    // Reachability: hip centres against the ankles.
    let reach = leg_reach(robot);
    let zero = forward_kinematics::<f64>(robot, &[0.0; NJ]);
    let ankle_r = zero[1].pos;
    let hip_r = pelvis.pos;
    let hip_l = pelvis.apply(&dh_transform::<f64>(robot.dh(6), 0.0).pos);
    // Left ankle: frame 12 origin = sole frame minus frame-13 offset.
    let f13 = dh_transform::<f64>(robot.dh(NJ), 0.0);
    let ankle_l = sole.pos - sole.rot * f13.rot.transpose() * f13.pos;
    for (leg, hip, ankle) in [(Leg::Right, hip_r, ankle_r), (Leg::Left, hip_l, ankle_l)] {
        let miss = (hip - ankle).norm() - reach;
        if miss > 0.0 {
            return Err(IkError::Unreachable { leg, miss });
        }
    }
    let a = 0.3;
    let guess = |leg: Leg, first: usize| {
        let p = pitch_joints(robot, leg);
        let mut g = [0.0; 6];
        g[p.knee - first] = 2.0 * a * p.knee_bend;
        g[p.ankle - first] = a * p.knee_bend * p.ankle_sign;
        g[p.hip - first] = a * p.knee_bend * p.hip_sign;
        g
    };
    let right = LegChain {
        leg: Leg::Right,
        rows: 0..6,
        guess: guess(Leg::Right, 0),
    };
    let left = LegChain {
        leg: Leg::Left,
        rows: 6..13,
        guess: guess(Leg::Left, 6),
    };
    let qr = solve_leg(robot, &right, &Frame::identity(), &pelvis)?;
    // The left chain starts at frame 6, which the right leg's solution places exactly.
    let (f6, _) = subchain(robot, &Frame::identity(), 0..6, &qr);
    let ql = solve_leg(robot, &left, &f6, &sole)?;
    let mut q = [0.0; NJ];
    q[..6].copy_from_slice(&qr);
    q[6..].copy_from_slice(&ql);
    Ok(lift_derivatives(robot, p, &q))
}

/// Implicit-function step carrying the parameters' derivatives into q (identity for f64).
fn lift_derivatives<T: Real>(robot: &Robot, p: &Posture<T>, q: &[f64; NJ]) -> [T; NJ] {
    let mut out: [T; NJ] = std::array::from_fn(|i| T::c(q[i]));
    if std::any::TypeId::of::<T>() == std::any::TypeId::of::<f64>() {
        return out;
    }
    let (pelvis_t, sole_t) = targets(robot, p);
    let lift = |f: &Frame<f64>| Frame {
        rot: f.rot.map(T::c),
        pos: f.pos.map(T::c),
    };
    let (pelvis_f, sole_f) = targets(robot, &p.values());
    // Right leg: r(q_r, p) with the end frame constant at q_r*.
    let (end_r, joints_r) = subchain(robot, &Frame::identity(), 0..6, &q[..6]);
    let jr = residual_jacobian(&end_r, &pelvis_f, &joints_r, 6);
    let rr = residual(&lift(&end_r), &pelvis_t);
    let jr_inv = jr.try_inverse().unwrap_or_else(Matrix6::zeros).map(T::c);
    let dqr = jr_inv * rr;
    // Left leg: its start frame (frame 6) moves with q_r; both effects enter the residual.
    let (f6, _) = subchain(robot, &Frame::identity(), 0..6, &q[..6]);
    let qr_dual: [T; 6] = std::array::from_fn(|k| T::c(q[k]) - dqr[k]);
    let (f6_dual, _) = subchain(robot, &Frame::identity(), 0..6, &qr_dual);
    let (end_l_rel, _) = subchain(robot, &Frame::identity(), 6..13, &q[6..]);
    let end_l_dual = f6_dual.compose(&lift(&end_l_rel));
    let (end_l, joints_l) = subchain(robot, &f6, 6..13, &q[6..]);
    let jl = residual_jacobian(&end_l, &sole_f, &joints_l, 6);
    let rl = residual(&end_l_dual, &sole_t);
    let jl_inv = jl.try_inverse().unwrap_or_else(Matrix6::zeros).map(T::c);
    let dql = jl_inv * rl;
    for k in 0..6 {
        out[k] = qr_dual[k];
        out[6 + k] = T::c(q[6 + k]) - dql[k];
    }
    out
}
