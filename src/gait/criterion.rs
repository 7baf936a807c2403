//! The criterion of eq. (27): J = (1/d) ∫₀^{T_s} ΓᵀΓ dt, by Gauss–Legendre quadrature on each
//! spline piece (the torques are smooth inside a piece, so the rule converges fast).

use super::half_step::HalfStep;
use super::spline::PIECES;
use crate::dynamics::newton_euler::inverse_dynamics;
use crate::model::Robot;
use crate::scalar::Real;

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton's method on the Legendre polynomial P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Quadrature nodes (t, weight) over [0, T_s]: `n` Gauss points on each spline piece.
pub fn nodes(knots: &[f64; PIECES + 1], n: usize) -> Vec<(f64, f64)> {
    let (x, w) = gauss_legendre(n);
    let mut out = Vec::with_capacity(PIECES * n);
    for k in 0..PIECES {
        let (a, b) = (knots[k], knots[k + 1]);
        for i in 0..n {
            out.push((0.5 * (a + b) + 0.5 * (b - a) * x[i], 0.5 * (b - a) * w[i]));
        }
    }
    out
}

/// ∫₀^{T_s} ΓᵀΓ dt on the given nodes.
pub fn torque_integral<T: Real>(robot: &Robot, hs: &HalfStep<T>, nodes: &[(f64, f64)]) -> T {
    let mut acc = T::zero();
    for &(t, w) in nodes {
        let s = hs.spline.eval(t);
        let tau = inverse_dynamics(robot, &s.q, &s.dq, &s.ddq).tau;
        let mut sq = T::zero();
        for v in tau {
            sq += v * v;
        }
        acc += sq * T::c(w);
    }
    acc
}

/// ∫₀^{T_s} ΓᵀΓ dt = T_s ∫₀¹ ΓᵀΓ ds on nodes (s, weight) over the fractions [0, 1] of the half
/// step (so that a derivative with respect to T_s is exact).
pub fn torque_integral_fractions<T: Real>(
    robot: &Robot,
    hs: &HalfStep<T>,
    nodes: &[(f64, f64)],
) -> T {
    let mut acc = T::zero();
    for &(s, w) in nodes {
        let st = hs.spline.eval_at(s);
        let tau = inverse_dynamics(robot, &st.q, &st.dq, &st.ddq).tau;
        let mut sq = T::zero();
        for v in tau {
            sq += v * v;
        }
        acc += sq * T::c(w);
    }
    acc * hs.spline.ts
}

/// J = (1/d) ∫ ΓᵀΓ dt, eq. (27) (N²·m²·s/m), on quadrature nodes over the fractions [0, 1]
/// of the half step (`nodes(&[0, s1, s2, 1], n)`).
pub fn criterion<T: Real>(robot: &Robot, hs: &HalfStep<T>, nodes: &[(f64, f64)]) -> T {
    torque_integral_fractions(robot, hs, nodes) / hs.step_length
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..=8 {
            let (x, w) = gauss_legendre(n);
            for deg in 0..(2 * n) {
                let exact = if deg % 2 == 0 {
                    2.0 / (deg as f64 + 1.0)
                } else {
                    0.0
                };
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                assert!((q - exact).abs() < 1e-13, "n={n} deg={deg}: {q} vs {exact}");
            }
        }
    }
}
