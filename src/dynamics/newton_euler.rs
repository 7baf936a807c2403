//! Newton–Euler inverse dynamics with the stance foot as base (paper eq. 1 and 4).
//!
//! The forward pass propagates link velocities and accelerations from the stance foot (link 0)
//! to the swing foot (link 12); the backward pass accumulates the wrenches from link 12 down to
//! link 0. The wrench that link 0 then needs is the ground reaction on the stance foot. Gravity
//! enters as the base acceleration V̇₀ = −g (the paper's initial condition). Everything is in
//! link frames, on the stack: no allocation.

use crate::kinematics::dh_transform;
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
pub fn newton_euler<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
    ddq: &[T; NJ],
    base: &BaseMotion<T>,
    gravity: bool,
    swing: Option<&Wrench<T>>,
) -> InverseDynamics<T> {
    let zero = Vector3::<T>::zeros();
    // Local transforms ^{j}R_{j+1}, ^{j}P_{j+1} for j = 0..12 (the last is link 12 → R13).
    let mut rot = [Matrix3::<T>::identity(); NL];
    let mut pos = [zero; NL];
    // Link velocities/accelerations and the inertial wrenches F, N (link frames, N about COM).
    let mut w = [zero; NL];
    let mut dw = [zero; NL];
    let mut dv = [zero; NL];
    let mut f_in = [zero; NL];
    let mut n_in = [zero; NL];

    w[0] = base.omega;
    dw[0] = base.domega;
    dv[0] = base.dv;
    if gravity {
        dv[0] += Vector3::new(T::c(robot.gravity), T::zero(), T::zero());
    }
    {
        let l = &robot.links[0];
        let c = l.com.map(T::c);
        let dvc = dw[0].cross(&c) + w[0].cross(&w[0].cross(&c)) + dv[0];
        f_in[0] = dvc * T::c(l.mass);
        let iw = l.inertia.map(T::c) * w[0];
        n_in[0] = l.inertia.map(T::c) * dw[0] + w[0].cross(&iw);
    }

    // Forward pass, links 1..12.
    for j in 0..NJ {
        let fr = dh_transform(robot.dh(j), q[j]);
        rot[j] = fr.rot;
        pos[j] = fr.pos;
        let rt = fr.rot.transpose();
        let wp = rt * w[j];
        let z = Vector3::new(T::zero(), T::zero(), T::one());
        w[j + 1] = wp + z * dq[j];
        dw[j + 1] = rt * dw[j] + wp.cross(&(z * dq[j])) + z * ddq[j];
        dv[j + 1] = rt * (dw[j].cross(&fr.pos) + w[j].cross(&w[j].cross(&fr.pos)) + dv[j]);
        let l = &robot.links[j + 1];
        let c = l.com.map(T::c);
        let (wj, dwj) = (w[j + 1], dw[j + 1]);
        let dvc = dwj.cross(&c) + wj.cross(&wj.cross(&c)) + dv[j + 1];
        f_in[j + 1] = dvc * T::c(l.mass);
        let inertia = l.inertia.map(T::c);
        n_in[j + 1] = inertia * dwj + wj.cross(&(inertia * wj));
    }
    let last = dh_transform(robot.dh(NJ), T::zero());
    rot[NJ] = last.rot;
    pos[NJ] = last.pos;

    // External wrench on link 12, in R12 axes, moment about O12.
    let (mut f, mut n) = (zero, zero);
    if let Some(ext) = swing {
        let mut r0_12 = Matrix3::<T>::identity();
        let mut o12 = zero;
        for j in 0..NJ {
            o12 += r0_12 * pos[j];
            r0_12 *= rot[j];
        }
        let o13 = o12 + r0_12 * pos[NJ];
        let m12 = ext.moment + (o13 - o12).cross(&ext.force);
        f = -(r0_12.transpose() * ext.force);
        n = -(r0_12.transpose() * m12);
    }

    // Backward pass: f, n = wrench exerted by link j−1 on link j, in frame j, about O_j.
    let mut tau = [T::zero(); NJ];
    for j in (1..NL).rev() {
        let c = robot.links[j].com.map(T::c);
        let (rf, rn) = if j < NJ {
            (rot[j] * f, rot[j] * n + pos[j].cross(&(rot[j] * f)))
        } else {
            (f, n)
        };
        f = rf + f_in[j];
        n = rn + n_in[j] + c.cross(&f_in[j]);
        tau[j - 1] = n.z;
    }
    // Link 0: the ground supplies its inertial wrench plus what it transmits to link 1.
    let c0 = robot.links[0].com.map(T::c);
    let f1 = rot[0] * f;
    let force = f1 + f_in[0];
    let moment = rot[0] * n + pos[0].cross(&f1) + n_in[0] + c0.cross(&f_in[0]);
    InverseDynamics {
        tau,
        reaction: Wrench { force, moment },
    }
}

/// Newton–Euler for the single-support phase: stance foot flat and at rest, gravity on.
pub fn inverse_dynamics<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
    ddq: &[T; NJ],
) -> InverseDynamics<T> {
    newton_euler(robot, q, dq, ddq, &BaseMotion::at_rest(), true, None)
}
