//! The SQP's quadratic subproblem, solved by Clarabel's interior-point method.
//!
//! ```text
//! min ½dᵀBd + ∇fᵀd (+ μ Σ slacks)
//! s.t. h + J_h d (− w⁺ + w⁻) = 0,   c_W + J_W d (− v) ≤ 0,   d_lo ≤ d ≤ d_hi,   (v, w± ≥ 0)
//! ```
//! Without slacks it is the SQP subproblem of NW eq. (18.11); with them it is the elastic
//! (Sℓ1QP) subproblem of NW eq. (18.52), which is always feasible.
//!
//! Clarabel form: `min ½zᵀPz + qᵀz s.t. Az + s = b, s ∈ K`, KKT `Pz + q + Aᵀy = 0`, so the
//! multipliers of the rows above are exactly the Lagrange multipliers of `L = f + λᵀc + νᵀh`.

use super::active_set::ActiveSet;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolution, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Data of one QP subproblem. Row-major Jacobians over all rows of the NLP; `rows` selects
/// the inequality rows in the QP (the working set after screening).
pub(crate) struct QpData<'a> {
    pub n: usize,
    /// B, row-major n×n symmetric positive definite.
    pub hess: &'a [f64],
    pub grad: &'a [f64],
    /// Inequality values (all rows) and Jacobian (row-major, all rows × n).
    pub c: &'a [f64],
    pub jc: &'a [f64],
    pub rows: &'a [usize],
    /// Equality values and Jacobian (row-major).
    pub h: &'a [f64],
    pub jh: &'a [f64],
    /// Step box (finite): bounds ∩ trust region.
    pub d_lo: &'a [f64],
    pub d_hi: &'a [f64],
    /// `Some(μ)`: elastic mode with ℓ1 penalty μ on the slacks.
    pub elastic: Option<f64>,
    pub max_iter: u32,
    pub time_limit: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum QpStatus {
    Solved,
    Infeasible,
    Failed(String),
}

#[derive(Debug, Clone)]
pub(crate) struct QpSolution {
    pub status: QpStatus,
    pub d: Vec<f64>,
    /// Multipliers of the selected inequality rows, in the order of `rows`.
    pub lam: Vec<f64>,
    /// Multipliers of the equality rows.
    pub nu: Vec<f64>,
    /// Σv + Σw⁺ + Σw⁻ (elastic mode), else 0.
    pub slack_sum: f64,
    /// The rows and step-box bounds at their limits (an interior-point solution's: those
    /// whose multiplier exceeds their slack); empty in elastic mode, whose rows are relaxed
    /// and whose active set no next QP starts from.
    pub active: ActiveSet,
}

impl QpSolution {
    fn failed(n: usize, r: usize, q: usize, msg: String) -> Self {
        QpSolution {
            status: QpStatus::Failed(msg),
            d: vec![0.0; n],
            lam: vec![0.0; r],
            nu: vec![0.0; q],
            slack_sum: 0.0,
            active: ActiveSet::default(),
        }
    }
}

/// Builds and solves the QP. Never panics: dimension errors, non-finite data and
/// solver failures come back as [`QpStatus::Failed`].
pub(crate) fn solve_qp(data: &QpData) -> QpSolution {
    let (n, r, q) = (data.n, data.rows.len(), data.h.len());
    let shape = Shape::of(data);
    if !is_finite(data) {
        return QpSolution::failed(n, r, q, "non-finite QP data".into());
    }
    let p = hessian_matrix(data, &shape);
    let mu = data.elastic.unwrap_or(0.0);
    let mut qv = Vec::with_capacity(shape.nz);
    qv.extend_from_slice(data.grad);
    qv.extend(std::iter::repeat_n(mu, shape.nslack));
    let a = constraint_matrix(data, &shape);
    let b = constraint_rhs(data, &shape);

    let mut cones = Vec::with_capacity(2);
    if q > 0 {
        cones.push(SupportedConeT::ZeroConeT(q));
    }
    cones.push(SupportedConeT::NonnegativeConeT(shape.m_rows - q));

    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter: data.max_iter,
        time_limit: data.time_limit.max(1e-3),
        presolve_enable: false,
        ..Default::default()
    };

    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut solver = DefaultSolver::new(&p, &qv, &a, &b, &cones, settings)
            .map_err(|e| format!("Clarabel setup: {e}"))?;
        solver.solve();
        Ok::<_, String>(solver.solution)
    }));
    match run {
        Ok(Ok(sol)) => solution(&sol, data, &shape),
        Ok(Err(msg)) => QpSolution::failed(n, r, q, msg),
        Err(_) => QpSolution::failed(n, r, q, "Clarabel panicked".into()),
    }
}

/// Sizes of the Clarabel problem.
struct Shape {
    /// Slack variables (elastic mode): r + 2q, else 0.
    nslack: usize,
    /// Variables: n + nslack.
    nz: usize,
    /// Rows: [eq q][ineq r][d ≤ d_hi: n][−d ≤ −d_lo: n][−slack ≤ 0: nslack].
    m_rows: usize,
}

impl Shape {
    fn of(data: &QpData) -> Self {
        let (n, r, q) = (data.n, data.rows.len(), data.h.len());
        let nslack = if data.elastic.is_some() { r + 2 * q } else { 0 };
        Shape {
            nslack,
            nz: n + nslack,
            m_rows: q + r + 2 * n + nslack,
        }
    }
}

/// True if all the data the QP uses are finite.
fn is_finite(data: &QpData) -> bool {
    let n = data.n;
    data.hess.iter().all(|v| v.is_finite())
        && data.grad.iter().all(|v| v.is_finite())
        && data.rows.iter().all(|&i| {
            data.c[i].is_finite() && data.jc[i * n..(i + 1) * n].iter().all(|v| v.is_finite())
        })
        && data.h.iter().all(|v| v.is_finite())
        && data.jh.iter().all(|v| v.is_finite())
        && data.d_lo.iter().chain(data.d_hi).all(|v| v.is_finite())
}

/// P: upper triangle of B, dense, explicit zeros kept (a fixed pattern); zero on the slacks.
fn hessian_matrix(data: &QpData, shape: &Shape) -> CscMatrix<f64> {
    let (n, nz) = (data.n, shape.nz);
    let mut pcol = Vec::with_capacity(nz + 1);
    let mut prow = Vec::with_capacity(n * (n + 1) / 2);
    let mut pval = Vec::with_capacity(n * (n + 1) / 2);
    pcol.push(0);
    for j in 0..n {
        for i in 0..=j {
            prow.push(i);
            pval.push(data.hess[i * n + j]);
        }
        pcol.push(prow.len());
    }
    for _ in n..nz {
        pcol.push(prow.len());
    }
    CscMatrix::new(nz, nz, pcol, prow, pval)
}

/// A, column by column: the Jacobian rows of the equalities and of the working set, the
/// step box, and in elastic mode the slack columns.
fn constraint_matrix(data: &QpData, shape: &Shape) -> CscMatrix<f64> {
    let (n, r, q, nslack) = (data.n, data.rows.len(), data.h.len(), shape.nslack);
    // Row layout: [eq q][ineq r][d ≤ d_hi: n][−d ≤ −d_lo: n][−slack ≤ 0: nslack].
    let box_hi = q + r;
    let box_lo = q + r + n;
    let slack_nn = q + r + 2 * n;
    let mut acol = Vec::with_capacity(shape.nz + 1);
    let mut arow = Vec::with_capacity(n * (q + r + 2) + 2 * nslack);
    let mut aval = Vec::with_capacity(n * (q + r + 2) + 2 * nslack);
    acol.push(0);
    for k in 0..n {
        for j in 0..q {
            arow.push(j);
            aval.push(data.jh[j * n + k]);
        }
        for (t, &i) in data.rows.iter().enumerate() {
            arow.push(q + t);
            aval.push(data.jc[i * n + k]);
        }
        arow.push(box_hi + k);
        aval.push(1.0);
        arow.push(box_lo + k);
        aval.push(-1.0);
        acol.push(arow.len());
    }
    if data.elastic.is_some() {
        // v_t: c + Jd − v ≤ 0.
        for t in 0..r {
            arow.push(q + t);
            aval.push(-1.0);
            arow.push(slack_nn + t);
            aval.push(-1.0);
            acol.push(arow.len());
        }
        // w⁺_j: h + J_h d − w⁺ + w⁻ = 0.
        for j in 0..q {
            arow.push(j);
            aval.push(-1.0);
            arow.push(slack_nn + r + j);
            aval.push(-1.0);
            acol.push(arow.len());
        }
        for j in 0..q {
            arow.push(j);
            aval.push(1.0);
            arow.push(slack_nn + r + q + j);
            aval.push(-1.0);
            acol.push(arow.len());
        }
    }
    CscMatrix::new(shape.m_rows, shape.nz, acol, arow, aval)
}

/// b = (−h, −c_W, d_hi, −d_lo, 0).
fn constraint_rhs(data: &QpData, shape: &Shape) -> Vec<f64> {
    let mut b = Vec::with_capacity(shape.m_rows);
    b.extend(data.h.iter().map(|v| -v));
    b.extend(data.rows.iter().map(|&i| -data.c[i]));
    b.extend_from_slice(data.d_hi);
    b.extend(data.d_lo.iter().map(|v| -v));
    b.extend(std::iter::repeat_n(0.0, shape.nslack));
    b
}

/// The step and multipliers from Clarabel's solution, or the failure.
fn solution(sol: &DefaultSolution<f64>, data: &QpData, shape: &Shape) -> QpSolution {
    let (n, r, q) = (data.n, data.rows.len(), data.h.len());
    let status = match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            QpStatus::Infeasible
        }
        s => QpStatus::Failed(format!("Clarabel status {s:?}")),
    };
    let ok = status == QpStatus::Solved
        && sol.x.len() == shape.nz
        && sol.z.len() == shape.m_rows
        && sol.s.len() == shape.m_rows
        && sol.x.iter().chain(&sol.z).all(|v| v.is_finite());
    if !ok {
        let mut out = QpSolution::failed(n, r, q, String::new());
        out.status = match status {
            QpStatus::Solved => QpStatus::Failed("non-finite QP solution".into()),
            s => s,
        };
        return out;
    }
    let at_limit = |row: usize| sol.z[row] > sol.s[row];
    let active = if data.elastic.is_some() {
        ActiveSet::default()
    } else {
        ActiveSet {
            rows: (0..r)
                .filter(|&t| at_limit(q + t))
                .map(|t| data.rows[t])
                .collect(),
            bounds: (0..n)
                .filter_map(|k| {
                    if at_limit(q + r + k) {
                        Some((k, true))
                    } else if at_limit(q + r + n + k) {
                        Some((k, false))
                    } else {
                        None
                    }
                })
                .collect(),
        }
    };
    QpSolution {
        status,
        d: sol.x[..n].to_vec(),
        lam: sol.z[q..q + r].to_vec(),
        nu: sol.z[..q].to_vec(),
        slack_sum: sol.x[n..].iter().map(|v| v.max(0.0)).sum(),
        active,
    }
}
