//! The scalar type the model is generic over: `f64` for evaluation, forward-mode dual numbers
//! (num-dual) for exact Jacobians of the gait with respect to its parameters.

use nalgebra::RealField;

/// A real scalar: `f64`, or a dual number carrying derivatives.
pub trait Real: RealField + Copy + 'static {
    /// Lifts a constant.
    #[inline(always)]
    fn c(x: f64) -> Self {
        nalgebra::convert(x)
    }
    /// The real (value) part.
    fn re(self) -> f64;
}

impl Real for f64 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
}

/// First and second derivatives in one direction (the time of a peak row's maximum).
impl Real for num_dual::Dual2_64 {
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
}

impl<const N: usize> Real for num_dual::DualSVec64<N> {
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
}

/// A number for an error message: plain when moderate, in scientific notation when huge or tiny
/// (`1e300`, not three hundred digits).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
