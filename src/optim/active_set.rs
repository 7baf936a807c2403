//! The QP subproblem solved on a guessed active set and kept only when its KKT conditions
//! certify it (NW Theorem 16.4: for a strictly convex QP the KKT conditions are sufficient,
//! so a certified step is *the* QP's solution, the one Clarabel would converge to).
//!
//! With the rows A believed active (equalities, the working-set rows at their limit, the
//! step-box bounds at theirs), each written `a_jᵀd = b_j`, the equality-constrained QP is
//! solved by the range-space method (NW §16.2, eq. (16.16)–(16.17)): with B = LLᵀ,
//! Y = L⁻¹Aᵀ and w = L⁻¹g,
//!
//! ```text
//! (YᵀY) μ = −b − Yᵀw,     d = −L⁻ᵀ(w + Yμ),
//! ```
//!
//! so that `Bd + g + Aᵀμ = 0` (Clarabel's sign: `Pz + q + Aᵀy = 0`). The step is kept when
//! every other row and bound holds at d and every held inequality's μ is non-negative. If
//! not, the guess is corrected one row at a time, as an active-set method does (NW §16.5):
//! the held row or bound with the most negative multiplier is released, or, when none is
//! negative, the most violated row or bound is held; after [`CORRECTIONS`] corrections (or
//! when the held rows are too close to dependent) the caller solves the QP with Clarabel,
//! which needs no guess. From the last QP's active set, the SQP's later iterations need no
//! correction or a few, each a 43 × 43 solve instead of a dozen interior-point iterations on
//! the whole working set.

use super::qp::{QpData, QpSolution, QpStatus};
use nalgebra::{DMatrix, DVector};

/// Feasibility slack for the rows and bounds the guess leaves out, on rows scaled to order
/// one: below Clarabel's own tolerance (1e-8), so a certified step is at least as feasible as
/// one of its solutions.
const TOL_PRIMAL: f64 = 1e-9;
/// An inequality's multiplier may be this far below zero, relative to the largest one, and
/// still count as non-negative (rounding on a degenerate row); it is then reported as 0.
const TOL_DUAL: f64 = 1e-10;
/// A held row counts as dependent on the others when the part of its column of Y orthogonal
/// to theirs is below this fraction of its norm (it is then left out of the solve), and the
/// Schur complement YᵀY of the rest as singular when a pivot of its Cholesky factor falls
/// below this fraction of the largest (the QP then goes to Clarabel).
const TOL_PIVOT: f64 = 1e-7;

/// Which rows and bounds a QP solution has at their limits (the next QP's guess).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct ActiveSet {
    /// Working-set rows (indices into all the NLP's inequality rows, ascending) at their
    /// limit.
    pub rows: Vec<usize>,
    /// Step-box bounds at their limit: (variable, true for the upper bound), ascending.
    pub bounds: Vec<(usize, bool)>,
}

/// How many single-row corrections a guess gets before the QP goes to Clarabel: about the
/// number of variables. On the default gait 18 of the 73 QPs need none and three quarters at
/// most 11; with 80 allowed, two more were certified after 62 and 80, at about the cost of a
/// Clarabel solve.
const CORRECTIONS: usize = 40;

/// Solves the QP `data` (not elastic) from the active set `guess`, corrected at most
/// [`CORRECTIONS`] times; `Some` only when the KKT conditions certify the step (see the
/// module doc). Rows of `guess` outside the working set are ignored.
pub(crate) fn solve_on_active_set(data: &QpData, guess: &ActiveSet) -> Option<QpSolution> {
    if data.elastic.is_some() {
        return None;
    }
    let mut set = ActiveSet {
        rows: guess
            .rows
            .iter()
            .copied()
            .filter(|i| data.rows.binary_search(i).is_ok())
            .collect(),
        bounds: guess.bounds.clone(),
    };
    let factor = DMatrix::from_row_slice(data.n, data.n, data.hess).cholesky()?;
    let l = factor.l_dirty();
    // w = L⁻¹g does not change with the held set.
    let w = l.solve_lower_triangular(&DVector::from_column_slice(data.grad))?;
    for _ in 0..=CORRECTIONS {
        let (d, mu) = equality_qp(data, l, &w, &set)?;
        if !equalities_hold(data, &d) {
            // An equality left out as dependent is not consistent with the others: no
            // correction of the inequalities mends that.
            return None;
        }
        match verdict(data, &set, &d, &mu) {
            Verdict::Certified(sol) => return Some(sol),
            Verdict::Corrected(next) => set = next,
        }
    }
    None
}

/// The step and multipliers of the QP with the rows and bounds of `set` held at their limits
/// (the range-space equations of the module doc), with `l` the Cholesky factor of B (its
/// strict upper triangle unread) and `w = L⁻¹g`. The multipliers are in the order equalities, `set.rows`,
/// `set.bounds`. `None` when the held rows are too close to dependent to give multipliers.
fn equality_qp(
    data: &QpData,
    l: &DMatrix<f64>,
    w: &DVector<f64>,
    set: &ActiveSet,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let (n, q) = (data.n, data.h.len());
    let na = q + set.rows.len() + set.bounds.len();
    // The held rows as columns a_j of Aᵀ, with a_jᵀd = b_j.
    let mut at = DMatrix::<f64>::zeros(n, na);
    let mut b = DVector::<f64>::zeros(na);
    for j in 0..q {
        at.column_mut(j)
            .copy_from_slice(&data.jh[j * n..(j + 1) * n]);
        b[j] = -data.h[j];
    }
    for (k, &i) in set.rows.iter().enumerate() {
        at.column_mut(q + k)
            .copy_from_slice(&data.jc[i * n..(i + 1) * n]);
        b[q + k] = -data.c[i];
    }
    for (k, &(v, upper)) in set.bounds.iter().enumerate() {
        let col = q + set.rows.len() + k;
        at[(v, col)] = if upper { 1.0 } else { -1.0 };
        b[col] = if upper { data.d_hi[v] } else { -data.d_lo[v] };
    }
    let y_all = l.solve_lower_triangular(&at)?;
    // Held rows that depend on the others (a degenerate vertex) are left out of the solve:
    // with μ = 0 they keep the KKT conditions if the step satisfies them, which the verdict
    // requires of every row.
    let keep = independent_columns(&y_all);
    let y = y_all.select_columns(&keep);
    let mu_kept = if keep.is_empty() {
        DVector::zeros(0)
    } else {
        let schur = y.tr_mul(&y).cholesky()?;
        let diag = schur.l_dirty().diagonal();
        let (lo, hi) = diag
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, c), &v| (a.min(v), c.max(v)));
        if !(lo > TOL_PIVOT * hi) {
            return None;
        }
        schur.solve(&(-b.select_rows(&keep) - y.tr_mul(w)))
    };
    let d = l.tr_solve_lower_triangular(&(-(w + &y * &mu_kept)))?;
    let mut mu = DVector::<f64>::zeros(na);
    for (k, &j) in keep.iter().enumerate() {
        mu[j] = mu_kept[k];
    }
    d.iter()
        .chain(mu.iter())
        .all(|v| v.is_finite())
        .then_some((d, mu))
}

/// Every equality row holds at `d` to [`TOL_PRIMAL`] (those left out of the solve as
/// dependent included).
fn equalities_hold(data: &QpData, d: &DVector<f64>) -> bool {
    let n = data.n;
    (0..data.h.len()).all(|j| {
        let lin: f64 = (0..n).map(|k| data.jh[j * n + k] * d[k]).sum();
        (data.h[j] + lin).abs() <= TOL_PRIMAL
    })
}

/// The columns of `y`, in order, that are linearly independent of the ones kept before them
/// (modified Gram–Schmidt, twice: a column whose part orthogonal to the kept ones is below
/// [`TOL_PIVOT`] of its norm depends on them).
fn independent_columns(y: &DMatrix<f64>) -> Vec<usize> {
    let mut basis: Vec<DVector<f64>> = Vec::with_capacity(y.ncols());
    let mut keep = Vec::with_capacity(y.ncols());
    for j in 0..y.ncols() {
        let mut v = y.column(j).into_owned();
        let norm = v.norm();
        for _ in 0..2 {
            for e in &basis {
                let c = e.dot(&v);
                v.axpy(-c, e, 1.0);
            }
        }
        let rest = v.norm();
        if rest > TOL_PIVOT * norm && rest > 0.0 {
            basis.push(v / rest);
            keep.push(j);
        }
    }
    keep
}

/// What the KKT conditions say of a step on a held set.
enum Verdict {
    /// They hold: the QP's solution.
    Certified(QpSolution),
    /// They do not: the set with one row or bound released or held (module doc).
    Corrected(ActiveSet),
}

/// Checks `d`, `μ` against the QP's KKT conditions: every working-set row and every bound
/// satisfied (to [`TOL_PRIMAL`]), every held inequality's multiplier non-negative (to
/// [`TOL_DUAL`]).
fn verdict(data: &QpData, set: &ActiveSet, d: &DVector<f64>, mu: &DVector<f64>) -> Verdict {
    let (n, q, nr) = (data.n, data.h.len(), set.rows.len());
    let mu_max = mu.iter().skip(q).fold(1.0f64, |a, v| a.max(v.abs()));
    let most_negative = (q..mu.len())
        .filter(|&j| mu[j] < -TOL_DUAL * mu_max)
        .min_by(|&a, &b| mu[a].total_cmp(&mu[b]));
    let mut next = set.clone();
    if let Some(j) = most_negative {
        if j < q + nr {
            next.rows.remove(j - q);
        } else {
            next.bounds.remove(j - q - nr);
        }
        return Verdict::Corrected(next);
    }
    let row_excess =
        |i: usize| -> f64 { data.c[i] + (0..n).map(|k| data.jc[i * n + k] * d[k]).sum::<f64>() };
    let worst_row = data
        .rows
        .iter()
        .map(|&i| (row_excess(i), i))
        .filter(|&(e, _)| e > TOL_PRIMAL)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let worst_bound = (0..n)
        .map(|k| {
            let (above, below) = (d[k] - data.d_hi[k], data.d_lo[k] - d[k]);
            if above >= below {
                (above, (k, true))
            } else {
                (below, (k, false))
            }
        })
        .filter(|&(e, _)| e > TOL_PRIMAL)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match (worst_row, worst_bound) {
        (None, None) => Verdict::Certified(solution(data, set, d, mu)),
        (Some((er, i)), bound) if bound.is_none_or(|(eb, _)| er >= eb) => {
            let at = next.rows.partition_point(|&r| r < i);
            next.rows.insert(at, i);
            Verdict::Corrected(next)
        }
        (_, Some((_, (k, upper)))) => {
            next.bounds.retain(|&(v, _)| v != k);
            let at = next.bounds.partition_point(|&(v, _)| v < k);
            next.bounds.insert(at, (k, upper));
            Verdict::Corrected(next)
        }
        (Some(_), None) => unreachable!("a row with no violated bound is held above"),
    }
}

/// The QP's solution from a certified step: the held rows' multipliers in the working set's
/// order (clipped at 0), the equalities', and the held set as the active set.
fn solution(data: &QpData, set: &ActiveSet, d: &DVector<f64>, mu: &DVector<f64>) -> QpSolution {
    let q = data.h.len();
    let mut lam = vec![0.0; data.rows.len()];
    for (k, &i) in set.rows.iter().enumerate() {
        let t = data
            .rows
            .binary_search(&i)
            .expect("held rows are in the working set");
        lam[t] = mu[q + k].max(0.0);
    }
    QpSolution {
        status: QpStatus::Solved,
        d: d.iter().copied().collect(),
        lam,
        nu: mu.iter().take(q).copied().collect(),
        slack_sum: 0.0,
        active: set.clone(),
    }
}

#[cfg(test)]
mod tests {
    //! Random strictly convex QPs, with Clarabel's solution (`qp::solve_qp`, an
    //! interior-point method that needs no guess) as the independent reference.

    use super::*;
    use crate::optim::qp::solve_qp;
    use crate::seeded::SplitMix64;

    /// A QP with n variables, m inequality rows (some violated at d = 0), q equalities, a
    /// step box of ±0.5 and B = MᵀM + 0.1 I.
    struct Qp {
        n: usize,
        hess: Vec<f64>,
        grad: Vec<f64>,
        c: Vec<f64>,
        jc: Vec<f64>,
        rows: Vec<usize>,
        h: Vec<f64>,
        jh: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    impl Qp {
        fn random(g: &mut SplitMix64, n: usize, m: usize, q: usize) -> Qp {
            let mm: Vec<f64> = (0..n * n).map(|_| g.uniform(-1.0, 1.0)).collect();
            let mut hess = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    hess[i * n + j] = (0..n).map(|k| mm[k * n + i] * mm[k * n + j]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            Qp {
                n,
                hess,
                grad: (0..n).map(|_| 3.0 * g.uniform(-1.0, 1.0)).collect(),
                c: (0..m).map(|_| 0.3 * g.uniform(-1.0, 1.0) - 0.1).collect(),
                jc: (0..m * n).map(|_| g.uniform(-1.0, 1.0)).collect(),
                rows: (0..m).collect(),
                h: (0..q).map(|_| 0.1 * g.uniform(-1.0, 1.0)).collect(),
                jh: (0..q * n).map(|_| g.uniform(-1.0, 1.0)).collect(),
                lo: vec![-0.5; n],
                hi: vec![0.5; n],
            }
        }

        /// ½dᵀBd + gᵀd.
        fn objective(&self, d: &[f64]) -> f64 {
            let n = self.n;
            let bd = |i: usize| (0..n).map(|j| self.hess[i * n + j] * d[j]).sum::<f64>();
            (0..n).map(|i| d[i] * (0.5 * bd(i) + self.grad[i])).sum()
        }

        fn data(&self) -> QpData<'_> {
            QpData {
                n: self.n,
                hess: &self.hess,
                grad: &self.grad,
                c: &self.c,
                jc: &self.jc,
                rows: &self.rows,
                h: &self.h,
                jh: &self.jh,
                d_lo: &self.lo,
                d_hi: &self.hi,
                elastic: None,
                max_iter: 200,
                time_limit: 10.0,
            }
        }
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    }

    /// From Clarabel's own active set the step is certified and is Clarabel's step (to its
    /// tolerance, 1e-8 on data of order one); from no guess, or from a guess that is wrong,
    /// a certified step is Clarabel's too. Counts how often each guess was certified, so
    /// that the test cannot pass by certifying nothing.
    #[test]
    fn a_certified_step_is_the_interior_point_solution() {
        let mut g = SplitMix64(7);
        let (mut from_own, mut from_empty, mut from_wrong, mut solved) = (0, 0, 0, 0);
        for trial in 0..200 {
            let (n, m, q) = (4 + trial % 9, 6 + trial % 23, trial % 3);
            let qp = Qp::random(&mut g, n, m, q);
            let data = qp.data();
            let reference = solve_qp(&data);
            if reference.status != QpStatus::Solved {
                continue;
            }
            solved += 1;
            let wrong = ActiveSet {
                rows: (0..m).filter(|i| i % 3 == trial % 3).collect(),
                bounds: (0..n)
                    .filter(|k| k % 4 == 0)
                    .map(|k| (k, k % 8 == 0))
                    .collect(),
            };
            for (guess, count) in [
                (reference.active.clone(), &mut from_own),
                (ActiveSet::default(), &mut from_empty),
                (wrong, &mut from_wrong),
            ] {
                if let Some(sol) = solve_on_active_set(&data, &guess) {
                    *count += 1;
                    // The certified step is the exact minimiser: its objective is at most
                    // Clarabel's, whose duality gap is within 1e-8 (relative).
                    let (fs, fr) = (qp.objective(&sol.d), qp.objective(&reference.d));
                    assert!(
                        fs <= fr + 1e-8 * (1.0 + fr.abs()),
                        "trial {trial}: {fs} > {fr}"
                    );
                    // Steps: within Clarabel's accuracy on the step (measured ≤ 1.5e-6 on
                    // these QPs, whose B have condition numbers up to about 1e4).
                    let dd = max_diff(&sol.d, &reference.d);
                    assert!(dd < 1e-5, "trial {trial}: step off by {dd:.1e}");
                    let dl = max_diff(&sol.lam, &reference.lam);
                    let scale = reference.lam.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                    assert!(
                        dl < 1e-5 * scale,
                        "trial {trial}: multipliers off by {dl:.1e}"
                    );
                }
            }
        }
        assert!(solved >= 100, "only {solved} of 200 QPs solved by Clarabel");
        assert!(
            from_own >= solved * 9 / 10,
            "{from_own} of {solved} from the QP's own set"
        );
        assert!(
            from_empty > 0 && from_wrong > 0,
            "{from_empty}, {from_wrong}"
        );
    }

    /// The certificate is what keeps a wrong step out: a set holding a row whose multiplier
    /// comes out negative (the row pulls the step back instead of pushing it out) is
    /// corrected by releasing it, and the step then found at the box is certified.
    #[test]
    fn a_step_holding_a_row_that_pulls_is_corrected() {
        // min ½d² + d  s.t.  −d ≤ 0 (row 0), box ±1: d = 0 with λ₀ = 1. With the gradient −2
        // instead, d = 1 at the box and row 0 inactive: holding row 0 gives μ₀ = −2.
        let (hess, c, jc, rows) = (vec![1.0], vec![0.0], vec![-1.0], vec![0usize]);
        let (lo, hi) = (vec![-1.0], vec![1.0]);
        let data = |grad: &'static [f64]| QpData {
            n: 1,
            hess: &hess,
            grad,
            c: &c,
            jc: &jc,
            rows: &rows,
            h: &[],
            jh: &[],
            d_lo: &lo,
            d_hi: &hi,
            elastic: None,
            max_iter: 50,
            time_limit: 1.0,
        };
        let held = ActiveSet {
            rows: vec![0],
            bounds: vec![],
        };
        let pushed = solve_on_active_set(&data(&[1.0]), &held).expect("certified");
        assert_eq!((pushed.d[0], pushed.lam[0]), (0.0, 1.0));
        let d = DVector::from_vec(vec![0.0]);
        let mu = DVector::from_vec(vec![-2.0]);
        let gd = data(&[-2.0]);
        assert!(matches!(verdict(&gd, &held, &d, &mu), Verdict::Corrected(s) if s.rows.is_empty()));
        let pulled = solve_on_active_set(&gd, &held).expect("certified after corrections");
        assert_eq!((pulled.d[0], pulled.lam[0]), (1.0, 0.0));
        assert_eq!(pulled.active.bounds, vec![(0, true)]);
    }
}
