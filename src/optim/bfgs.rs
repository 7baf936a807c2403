//! Dense Powell-damped BFGS approximation of the Hessian of the Lagrangian.

use nalgebra::DMatrix;

/// What [`DampedBfgs::update`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BfgsUpdate {
    /// Plain BFGS update (sᵀy ≥ 0.2 sᵀBs).
    Full,
    /// Powell-damped update with this θ ∈ (0, 1).
    Damped(f64),
    /// No update: the step was too small or the data not finite.
    Skipped,
}

/// Dense damped BFGS matrix B ≈ ∇²ₓₓL (NW §18.3, Procedure 18.2), row-major n×n.
///
/// `y` is the change of the gradient of the Lagrangian at fixed multipliers. If
/// `sᵀy < 0.2 sᵀBs`, `y` is replaced by `r = θy + (1−θ)Bs`, `θ = 0.8 sᵀBs/(sᵀBs − sᵀy)`, which
/// keeps B positive definite. After a reset the first update first rescales B to
/// `(yᵀy/sᵀy) I` (NW eq. (6.20)).
#[derive(Debug, Clone)]
pub struct DampedBfgs {
    n: usize,
    b: Vec<f64>,
    bs: Vec<f64>,
    r: Vec<f64>,
    fresh: bool,
    /// Rescale to (yᵀy/sᵀy) I at the first update (after [`DampedBfgs::reset`], not after
    /// [`DampedBfgs::set`]).
    rescale: bool,
}

impl DampedBfgs {
    /// B = I of size n.
    pub fn new(n: usize) -> Self {
        let mut q = DampedBfgs {
            n,
            b: vec![0.0; n * n],
            bs: vec![0.0; n],
            r: vec![0.0; n],
            fresh: true,
            rescale: true,
        };
        q.reset();
        q
    }

    /// Back to B = I; the next update rescales (NW eq. (6.20)).
    pub fn reset(&mut self) {
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..self.n {
            self.b[k * self.n + k] = 1.0;
        }
        self.fresh = true;
        self.rescale = true;
    }

    /// B = `b` (row-major n×n, symmetric positive definite); no rescaling at the next update.
    pub fn set(&mut self, b: &[f64]) {
        self.b.copy_from_slice(b);
        self.fresh = true;
        self.rescale = false;
    }

    /// B += `delta` (row-major n×n, symmetric), keeping the update history (structured
    /// quasi-Newton: the known part of the Hessian moved with x).
    pub fn shift(&mut self, delta: &[f64]) {
        for (b, d) in self.b.iter_mut().zip(delta) {
            *b += d;
        }
    }

    /// True if B is positive definite (Cholesky succeeds) and finite.
    pub fn is_positive_definite(&self) -> bool {
        if self.b.iter().any(|v| !v.is_finite()) {
            return false;
        }
        DMatrix::from_row_slice(self.n, self.n, &self.b)
            .cholesky()
            .is_some()
    }

    /// True if no update has been applied since the last reset.
    pub fn is_fresh(&self) -> bool {
        self.fresh
    }

    /// B, row-major n×n, symmetric.
    pub fn matrix(&self) -> &[f64] {
        &self.b
    }

    /// `sᵀBs` with B s left in an internal buffer.
    fn apply(&mut self, s: &[f64]) -> f64 {
        let n = self.n;
        let mut sbs = 0.0;
        for i in 0..n {
            let row = &self.b[i * n..(i + 1) * n];
            let v: f64 = row.iter().zip(s).map(|(a, b)| a * b).sum();
            self.bs[i] = v;
            sbs += s[i] * v;
        }
        sbs
    }

    /// Damped BFGS update with step `s` and Lagrangian-gradient change `y` (Procedure 18.2).
    pub fn update(&mut self, s: &[f64], y: &[f64]) -> BfgsUpdate {
        let n = self.n;
        let ss: f64 = s.iter().map(|v| v * v).sum();
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        let yy: f64 = y.iter().map(|v| v * v).sum();
        if !(ss > 0.0) || !sy.is_finite() || !yy.is_finite() {
            return BfgsUpdate::Skipped;
        }
        if self.fresh && self.rescale && sy > 0.0 {
            let gamma = yy / sy;
            if gamma.is_finite() && gamma > 0.0 {
                for k in 0..n {
                    self.b[k * n + k] = gamma;
                }
            }
        }
        let sbs = self.apply(s);
        if !(sbs > f64::MIN_POSITIVE) || !sbs.is_finite() {
            return BfgsUpdate::Skipped;
        }
        let (theta, kind) = if sy >= 0.2 * sbs {
            (1.0, BfgsUpdate::Full)
        } else {
            let t = 0.8 * sbs / (sbs - sy);
            (t, BfgsUpdate::Damped(t))
        };
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr: f64 = s.iter().zip(&self.r).map(|(a, b)| a * b).sum();
        if !(sr > 0.0) || !sr.is_finite() {
            return BfgsUpdate::Skipped;
        }
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] += self.r[i] * self.r[j] / sr - self.bs[i] * self.bs[j] / sbs;
            }
        }
        // Keep exact symmetry against round-off.
        for i in 0..n {
            for j in 0..i {
                let v = 0.5 * (self.b[i * n + j] + self.b[j * n + i]);
                self.b[i * n + j] = v;
                self.b[j * n + i] = v;
            }
        }
        self.fresh = false;
        kind
    }

    /// Spectral condition number of B (∞ if B is not positive definite or not finite).
    pub fn condition_number(&self) -> f64 {
        if self.b.iter().any(|v| !v.is_finite()) {
            return f64::INFINITY;
        }
        let m = DMatrix::from_row_slice(self.n, self.n, &self.b);
        let eig = m.symmetric_eigenvalues();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for &e in eig.iter() {
            lo = lo.min(e);
            hi = hi.max(e);
        }
        if self.n == 0 {
            return 1.0;
        }
        if !(lo > 0.0) {
            return f64::INFINITY;
        }
        hi / lo
    }
}
