//! Cubic splines of eq. (26): for each joint three cubic pieces on [0, T_s], continuous in
//! position, velocity and acceleration, through q_i, q_int1, q_int2, q_f, with prescribed
//! initial and final velocities (a clamped cubic spline).
//!
//! The interior knots sit at fixed fractions of T_s (uniform thirds by default). Slopes at the
//! two interior knots solve the 2×2 C²-continuity system; each piece is then a cubic Hermite
//! polynomial.
//!
//! The duration T_s is a scalar of the spline's type, so it can carry a derivative (T_s as an
//! optimisation variable): a point of the half step is addressed by its fraction s = t/T_s of
//! the duration, and a derivative with respect to T_s keeps s fixed (every piece stretches).

use crate::model::NJ;
use crate::scalar::Real;

/// Number of spline pieces (the paper uses n = 3).
pub const PIECES: usize = 3;

/// Position, velocity and acceleration of all joints at one time.
#[derive(Debug, Clone, Copy)]
pub struct JointState<T: Real> {
    pub q: [T; NJ],
    pub dq: [T; NJ],
    pub ddq: [T; NJ],
}

/// The joint trajectories of one half step.
#[derive(Debug, Clone)]
pub struct Spline<T: Real> {
    /// Knot times t0 = 0 < t1 < t2 < t3 = T_s (at the value of T_s).
    pub knots: [f64; PIECES + 1],
    /// Knot times as fractions of T_s: 0 < s1 < s2 < 1.
    pub fractions: [f64; PIECES + 1],
    /// The duration T_s.
    pub ts: T,
    /// Knot positions (joint-major: `y[k][j]` is joint j at knot k).
    pub y: [[T; NJ]; PIECES + 1],
    /// Knot slopes.
    pub m: [[T; NJ]; PIECES + 1],
}

impl<T: Real> Spline<T> {
    /// The clamped spline of duration `ts` through `points` (q_i, q_int1, q_int2, q_f), at the
    /// knot `fractions` of `ts` (0, s1, s2, 1), with end slopes `dq0`, `dq1` (per second).
    pub fn new(
        fractions: [f64; PIECES + 1],
        ts: T,
        points: [[T; NJ]; PIECES + 1],
        dq0: [T; NJ],
        dq1: [T; NJ],
    ) -> Self {
        let hf: [f64; PIECES] = std::array::from_fn(|k| fractions[k + 1] - fractions[k]);
        let mut m = [[T::zero(); NJ]; PIECES + 1];
        m[0] = dq0;
        m[PIECES] = dq1;
        // C² at knots 1, 2: h_k m_{k−1} + 2(h_{k−1}+h_k) m_k + h_{k−1} m_{k+1} = 3(h_k Δ_{k−1} + h_{k−1} Δ_k)
        let (h0, h1, h2) = (T::c(hf[0]) * ts, T::c(hf[1]) * ts, T::c(hf[2]) * ts);
        let two = T::c(2.0);
        let three = T::c(3.0);
        let a11 = two * (h0 + h1);
        let a12 = h0;
        let a21 = h2;
        let a22 = two * (h1 + h2);
        let det = a11 * a22 - a12 * a21;
        for j in 0..NJ {
            let d0 = (points[1][j] - points[0][j]) / h0;
            let d1 = (points[2][j] - points[1][j]) / h1;
            let d2 = (points[3][j] - points[2][j]) / h2;
            let b1 = three * (h1 * d0 + h0 * d1) - h1 * dq0[j];
            let b2 = three * (h2 * d1 + h1 * d2) - h1 * dq1[j];
            m[1][j] = (a22 * b1 - a12 * b2) / det;
            m[2][j] = (a11 * b2 - a21 * b1) / det;
        }
        let tr = ts.re();
        Spline {
            knots: fractions.map(|s| s * tr),
            fractions,
            ts,
            y: points,
            m,
        }
    }

    /// Duration T_s (its value).
    pub fn duration(&self) -> f64 {
        self.ts.re()
    }

    /// The piece containing the fraction s of the duration (clamped to [0, 1]).
    pub fn piece_at(&self, s: f64) -> usize {
        let mut k = 0;
        while k + 1 < PIECES && s >= self.fractions[k + 1] {
            k += 1;
        }
        k
    }

    /// The piece containing t (clamped to [0, T_s]).
    pub fn piece(&self, t: f64) -> usize {
        self.piece_at(t / self.duration())
    }

    /// q, q̇, q̈ at time t = s·T_s (Hermite form on the piece containing t).
    pub fn eval(&self, t: f64) -> JointState<T> {
        self.eval_at(t / self.duration())
    }

    /// q, q̇, q̈ at the fraction s of the duration (t = s·T_s; a derivative with respect to T_s
    /// keeps s fixed).
    pub fn eval_at(&self, s: f64) -> JointState<T> {
        self.eval_piece(self.piece_at(s), s)
    }

    /// q, q̇, q̈ at time t using piece k (lets the caller pick the side at a knot).
    pub fn eval_on(&self, k: usize, t: f64) -> JointState<T> {
        self.eval_piece(k, t / self.duration())
    }

    /// q, q̇, q̈ at the fraction `frac` of the duration, using piece k.
    pub fn eval_piece(&self, k: usize, frac: f64) -> JointState<T> {
        let hf = self.fractions[k + 1] - self.fractions[k];
        let [b, d, e] = hermite_basis((frac - self.fractions[k]) / hf);
        // The piece's duration h = (s_{k+1} − s_k)·T_s carries T_s's derivative.
        let hh = T::c(hf) * self.ts;
        let ih = T::one() / hh;
        let ih2 = ih * ih;
        let mut out = JointState {
            q: [T::zero(); NJ],
            dq: [T::zero(); NJ],
            ddq: [T::zero(); NJ],
        };
        for j in 0..NJ {
            let (y0, y1) = (self.y[k][j], self.y[k + 1][j]);
            let (m0, m1) = (self.m[k][j] * hh, self.m[k + 1][j] * hh);
            let comb =
                |w: [f64; 4]| y0 * T::c(w[0]) + m0 * T::c(w[1]) + y1 * T::c(w[2]) + m1 * T::c(w[3]);
            out.q[j] = comb(b);
            out.dq[j] = comb(d) * ih;
            out.ddq[j] = comb(e) * ih2;
        }
        out
    }
}

/// The cubic Hermite basis h00, h10, h01, h11 at s ∈ [0, 1] and its first and second
/// derivatives with respect to s.
fn hermite_basis<S: Real>(s: S) -> [[S; 4]; 3] {
    let c = S::c;
    let (s2, s3) = (s * s, s * s * s);
    [
        [
            c(2.0) * s3 - c(3.0) * s2 + S::one(),
            s3 - c(2.0) * s2 + s,
            c(-2.0) * s3 + c(3.0) * s2,
            s3 - s2,
        ],
        [
            c(6.0) * s2 - c(6.0) * s,
            c(3.0) * s2 - c(4.0) * s + S::one(),
            c(-6.0) * s2 + c(6.0) * s,
            c(3.0) * s2 - c(2.0) * s,
        ],
        [
            c(12.0) * s - c(6.0),
            c(6.0) * s - c(4.0),
            c(-12.0) * s + c(6.0),
            c(6.0) * s - c(2.0),
        ],
    ]
}

impl Spline<f64> {
    /// q, q̇, q̈ at a fraction of the duration that carries derivatives (e.g. a [`Dual2_64`]
    /// for the first and second time derivatives of a constraint along the motion).
    ///
    /// [`Dual2_64`]: num_dual::Dual2_64
    pub fn eval_at_scalar<S: Real>(&self, frac: S) -> JointState<S> {
        let k = self.piece_at(frac.re());
        let hf = self.fractions[k + 1] - self.fractions[k];
        let [b, d, e] = hermite_basis((frac - S::c(self.fractions[k])) / S::c(hf));
        let hh = hf * self.ts;
        let (ih, ih2) = (S::c(1.0 / hh), S::c(1.0 / (hh * hh)));
        let mut out = JointState {
            q: [S::zero(); NJ],
            dq: [S::zero(); NJ],
            ddq: [S::zero(); NJ],
        };
        for j in 0..NJ {
            let w = [
                self.y[k][j],
                self.m[k][j] * hh,
                self.y[k + 1][j],
                self.m[k + 1][j] * hh,
            ];
            let comb = |v: [S; 4]| (0..4).fold(S::zero(), |a, i| a + v[i] * S::c(w[i]));
            out.q[j] = comb(b);
            out.dq[j] = comb(d) * ih;
            out.ddq[j] = comb(e) * ih2;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Spline<f64> {
        let pts: [[f64; NJ]; 4] = std::array::from_fn(|k| {
            std::array::from_fn(|j| ((k * 7 + j * 3) % 5) as f64 * 0.1 - 0.2)
        });
        let dq0 = std::array::from_fn(|j| 0.3 - 0.05 * j as f64);
        let dq1 = std::array::from_fn(|j| -0.2 + 0.04 * j as f64);
        Spline::new([0.0, 0.2 / 0.58, 0.41 / 0.58, 1.0], 0.58, pts, dq0, dq1)
    }

    #[test]
    fn interpolates_and_is_c2_with_clamped_ends() {
        let s = sample();
        let mut worst = 0.0f64;
        for k in 0..PIECES {
            let a = s.eval_on(k, s.knots[k]);
            let b = s.eval_on(k, s.knots[k + 1]);
            for j in 0..NJ {
                worst = worst
                    .max((a.q[j] - s.y[k][j]).abs())
                    .max((b.q[j] - s.y[k + 1][j]).abs());
            }
            if k + 1 < PIECES {
                let c = s.eval_on(k + 1, s.knots[k + 1]);
                for j in 0..NJ {
                    worst = worst
                        .max((b.q[j] - c.q[j]).abs())
                        .max((b.dq[j] - c.dq[j]).abs())
                        .max((b.ddq[j] - c.ddq[j]).abs() * 1e-2);
                }
            }
        }
        let (a, b) = (s.eval(0.0), s.eval(s.duration()));
        for j in 0..NJ {
            worst = worst
                .max((a.dq[j] - s.m[0][j]).abs())
                .max((b.dq[j] - s.m[3][j]).abs());
        }
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let s = sample();
        for &t in &[0.05, 0.3, 0.5] {
            let h = 1e-6;
            let (p, m, c) = (s.eval(t + h), s.eval(t - h), s.eval(t));
            for j in 0..NJ {
                assert!(((p.q[j] - m.q[j]) / (2.0 * h) - c.dq[j]).abs() < 1e-7);
                assert!(((p.dq[j] - m.dq[j]) / (2.0 * h) - c.ddq[j]).abs() < 1e-6);
            }
        }
    }
}
