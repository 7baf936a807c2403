//! Newton–Euler inverse dynamics with the stance foot as base (paper eq. 1 and 4).
//!
//! The forward pass propagates link velocities and accelerations from the stance foot (link 0)
//! to the swing foot (link 12); the backward pass accumulates the wrenches from link 12 down to
//! link 0. The wrench that link 0 then needs is the ground reaction on the stance foot. Gravity
//! enters as the base acceleration V̇₀ = −g (the paper's initial condition). Everything is in
//! link frames, on the stack: no allocation.

use crate::kinematics::{cross, dh_rot, dh_transform, lift, mat_vec, DhRot, Lever};
use crate::model::{Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// A wrench: force and moment about a stated point, R0 axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<T: Real> {
    pub force: Vector3<T>,
    pub moment: Vector3<T>,
}

impl<T: Real> Wrench<T> {
    pub fn zero() -> Self {
        Wrench {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        }
    }

    /// The wrench as a 6-vector (force; moment).
    pub fn to_array(&self) -> [T; 6] {
        [
            self.force.x,
            self.force.y,
            self.force.z,
            self.moment.x,
            self.moment.y,
            self.moment.z,
        ]
    }

    pub fn from_slice(w: &[T]) -> Self {
        Wrench {
            force: Vector3::new(w[0], w[1], w[2]),
            moment: Vector3::new(w[3], w[4], w[5]),
        }
    }

    /// Centre of pressure on the sole plane x = 0 of the frame the moment is taken about:
    /// (y, z) with M = p × F + Mₙ x̂, i.e. y = −M_z / F_x, z = M_y / F_x.
    pub fn cop(&self) -> (T, T) {
        (-self.moment.z / self.force.x, self.moment.y / self.force.x)
    }
}

/// Motion of the stance foot (link 0): angular velocity ω₀, angular acceleration ω̇₀ and the
/// acceleration of the origin of R0, all in R0 axes. At rest on the ground all are zero.
#[derive(Debug, Clone, Copy)]
pub struct BaseMotion<T: Real> {
    pub omega: Vector3<T>,
    pub domega: Vector3<T>,
    pub dv: Vector3<T>,
}

impl<T: Real> BaseMotion<T> {
    pub fn at_rest() -> Self {
        BaseMotion {
            omega: Vector3::zeros(),
            domega: Vector3::zeros(),
            dv: Vector3::zeros(),
        }
    }
}

/// What Newton–Euler returns: the joint torques Γ and the ground reaction on the stance foot
/// (force and moment about the origin of R0, R0 axes).
#[derive(Debug, Clone, Copy)]
pub struct InverseDynamics<T: Real> {
    pub tau: [T; NJ],
    pub reaction: Wrench<T>,
}

/// Newton–Euler, eq. (1): Γ = f(q, q̇, q̈, F_t), and the stance reaction R_FR of eq. (4).
///
/// * `base` — motion of the stance foot (at rest for single support).
/// * `gravity` — whether to include gravity (false for the unit-acceleration columns of D).
/// * `swing` — optional wrench exerted **by the ground on the swing foot**, R0 axes, moment
///   about the origin of R13.
///
/// The rotations ^{j}R_{j+1} = Rot_x(α) · Rot_z(θ) are applied as two plane rotations (their
/// sines and cosines are all that is stored), the inertial constants are used as `f64` without
/// conversion, and each link's velocity state lives only for its step of the forward pass:
/// the call touches a few hundred bytes of stack and no heap.
pub fn newton_euler<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
    ddq: &[T; NJ],
    base: &BaseMotion<T>,
    gravity: bool,
    swing: Option<&Wrench<T>>,
) -> InverseDynamics<T> {
    newton_euler_impl(robot, q, dq, ddq, base, gravity, swing)
}

/// The body of [`newton_euler`], inlined into each caller so that constant arguments (base at
/// rest, gravity on, no swing wrench in [`inverse_dynamics`]) fold away.
#[inline(always)]
fn newton_euler_impl<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
    ddq: &[T; NJ],
    base: &BaseMotion<T>,
    gravity: bool,
    swing: Option<&Wrench<T>>,
) -> InverseDynamics<T> {
    let zero = Vector3::<T>::zeros();
    // Local transforms ^{j}R_{j+1}, ^{j}P_{j+1} for j = 0..11.
    let mut rot = [DhRot::identity(); NJ];
    let mut pos = [Lever::zero(); NJ];
    // Inertial wrench of each link in its own frame: F = m a_c and N + c × F (moment about O_j).
    let mut f_in = [zero; NL];
    let mut n_in = [zero; NL];

    let mut w = base.omega;
    let mut dw = base.domega;
    let mut dv = base.dv;
    if gravity {
        dv.x += T::c(robot.gravity);
    }
    (f_in[0], n_in[0]) = inertial(robot, 0, &w, &dw, &dv);

    // Forward pass, links 1..12.
    for j in 0..NJ {
        let (r, p) = dh_rot(robot.dh(j), q[j]);
        rot[j] = r;
        pos[j] = p;
        let (qd, qdd) = (dq[j], ddq[j]);
        // Acceleration of O_{j+1} in frame j, then everything rotated into frame j+1.
        // dω × p + ω × (ω × p) + v̇ with ω × p = −(p × ω).
        let wxp = -p.cross(&w);
        let dvp = cross(&w, &wxp) + dv - p.cross(&dw);
        let wp = r.tmul(&w);
        let dwp = r.tmul(&dw);
        dv = r.tmul(&dvp);
        // ω_{j+1} = ω' + q̇ z,  ω̇_{j+1} = ω̇' + ω' × q̇ z + q̈ z.
        w = Vector3::new(wp.x, wp.y, wp.z + qd);
        dw = Vector3::new(dwp.x + wp.y * qd, dwp.y - wp.x * qd, dwp.z + qdd);
        (f_in[j + 1], n_in[j + 1]) = inertial(robot, j + 1, &w, &dw, &dv);
    }

    // External wrench on link 12, in R12 axes, moment about O12.
    let (mut f, mut n) = (zero, zero);
    if let Some(ext) = swing {
        let mut r0_12 = Matrix3::<T>::identity();
        let mut o12 = zero;
        for j in 0..NJ {
            o12 += r0_12 * pos[j].p;
            r0_12 *= rot[j].matrix();
        }
        let last = dh_transform(robot.dh(NJ), T::zero());
        let o13 = o12 + r0_12 * last.pos;
        let m12 = ext.moment + (o13 - o12).cross(&ext.force);
        f = -(r0_12.tr_mul(&ext.force));
        n = -(r0_12.tr_mul(&m12));
    }

    // Backward pass: f, n = wrench exerted by link j−1 on link j, in frame j, about O_j.
    let mut tau = [T::zero(); NJ];
    f += f_in[NJ];
    n += n_in[NJ];
    tau[NJ - 1] = n.z;
    for j in (1..NJ).rev() {
        let rf = rot[j].mul(&f);
        n = rot[j].mul(&n) + pos[j].cross(&rf) + n_in[j];
        f = rf + f_in[j];
        tau[j - 1] = n.z;
    }
    // Link 0: the ground supplies its inertial wrench plus what it transmits to link 1.
    let f1 = rot[0].mul(&f);
    let force = f1 + f_in[0];
    let moment = rot[0].mul(&n) + pos[0].cross(&f1) + n_in[0];
    InverseDynamics {
        tau,
        reaction: Wrench { force, moment },
    }
}

/// Inertial wrench of link k in its own frame from its angular velocity and acceleration and
/// the acceleration of its origin: F = m a_c and N_c + c × F (moment about the origin).
#[inline(always)]
fn inertial<T: Real>(
    robot: &Robot,
    k: usize,
    w: &Vector3<T>,
    dw: &Vector3<T>,
    dv: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    let l = &robot.links[k];
    let c = lift::<T>(&l.com);
    let dvc = cross(dw, &c) + cross(w, &cross(w, &c)) + dv;
    let f = dvc * T::c(l.mass);
    let n = mat_vec(&l.inertia, dw) + cross(w, &mat_vec(&l.inertia, w)) + cross(&c, &f);
    (f, n)
}

/// Newton–Euler for the single-support phase: stance foot flat and at rest, gravity on.
pub fn inverse_dynamics<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
    ddq: &[T; NJ],
) -> InverseDynamics<T> {
    newton_euler_impl(robot, q, dq, ddq, &BaseMotion::at_rest(), true, None)
}
