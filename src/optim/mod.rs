//! Nonlinear programming: the NLP interface (paper eq. (28)) and an SQP solver whose QP
//! subproblems are solved by Clarabel (paper §4.4).
//!
//! - [`problem`]: the [`Problem`] trait, forward-difference derivatives, a derivative checker.
//! - [`sqp`]: the SQP method ([`solve`], [`SqpSettings`], [`SqpStatus`], [`SqpResult`]).
//! - [`bfgs`]: the damped BFGS Hessian approximation.
//! - `qp`: the Clarabel QP subproblem (internal).
//! - `active_set`: the QP on a guessed active set, kept when its KKT conditions certify it
//!   (internal).
//! - [`synthetic`]: a dense 43×400 test problem shaped like the gait NLP.

// `!(a > 0.0)` is deliberate throughout: it is true for NaN. Index loops mirror the maths.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod active_set;
pub mod bfgs;
pub mod problem;
mod qp;
pub mod sqp;
pub mod synthetic;

pub use problem::{
    check_derivatives, DerivativeCheck, EvalError, ForwardDifference, Problem, ValueProblem,
};
pub use sqp::{
    solve, solve_warm, IterationLog, SqpResult, SqpSettings, SqpSettingsError, SqpStatus,
};
