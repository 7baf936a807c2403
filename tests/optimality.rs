//! Optimality of the default plan checked outside the solver (issue 20, item 12). "Optimal" is
//! otherwise the SQP's own word, from its own multipliers and dual-number derivatives; here the
//! first-order (KKT) conditions of eq. (28) are recomputed from values alone:
//!
//! 1. The default plan (`PlanRequest::default()`, SPEJBL, T_s = 0.58 s) and its final row layout
//!    (uniform grid plus refinement rows) as a [`GaitProblem`] in its scaled variables, the
//!    objective f = J/J* (J* the optimum's criterion).
//! 2. Active set from the rows' values: c_i(x*) ≥ −[`ACTIVE`], and the variable bounds within
//!    [`ACTIVE`] (scaled units). Measured: 21 rows and 4 bounds (rank 21), 6 further rows in
//!    [−[`INACTIVE`], −[`ACTIVE`]) — grid samples next to an active peak row.
//! 3. ∇f and the active rows' Jacobian A by central differences (step [`H`]), not the dual
//!    numbers the solver uses.
//! 4. Multipliers from an independent least-squares solve of Aᵀλ = −∇f (nalgebra SVD), and from
//!    a non-negative least-squares solve (Lawson–Hanson, written here).
//! 5. The checks: the KKT residual ‖∇f + Aᵀλ‖∞ within the solver's own stopping bound
//!    translated into these units (`SqpSettings::tol_stationarity` = 1e-6 times its scale, see
//!    the test) plus the FD error [`FD_ERR`]·‖∇f‖∞; the least-squares multipliers of the
//!    inequality rows ≥ −(that bound / σ_min(Aᵀ)), the error in λ the bound allows.
//!    Measured: residual 1.70e-5·‖∇f‖∞ = 1.0e-5 against the bound 1.69e-5; most negative
//!    multiplier +6.1e-5 (all positive).
//! 6. Second order: random directions in the null space of A (and of the near-active rows'
//!    gradients), a step [`T`], brought back into the feasible set by Gauss–Newton steps on the
//!    active rows; f must not fall by more than the first-order slack tol·t. Measured:
//!    (f − f*)/t² between 0.83 and 5.5 (positive curvature on every direction tried).
//! 7. Control: the same residual at a feasible point 2e-3 away from x* along such a direction
//!    is 7.5e-3, 440× the tolerance — the check sees a point that is not optimal.

use gaitlab::gait::evaluation::GaitModel;
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::nlp::GaitProblem;
use gaitlab::model::Robot;
use gaitlab::optim::Problem;
use gaitlab::plan::{optimize, PlanRequest, PlanStatus};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};

/// A row is active when c_i ≥ −ACTIVE. The solver's feasibility tolerance is 1e-6
/// (`SqpSettings::tol_feasibility`, absolute in the rows' units); its stationarity tolerance
/// 1e-6 relative to ‖∇f‖ leaves rows with λ ≈ 0 anywhere in [−ACTIVE, 0], so the threshold is
/// 10× the feasibility tolerance.
const ACTIVE: f64 = 1e-5;
/// Rows between −INACTIVE and −ACTIVE would make the active set ambiguous: there must be none.
const INACTIVE: f64 = 1e-3;
/// Central-difference step in the scaled variables (order one): truncation h²/6·f‴ ≈ 2e-11,
/// rounding ε·|f|/h ≈ 2e-11 for f ≈ 1 (ε = 2.2e-16) — FD error ~1e-10 relative.
const H: f64 = 1e-5 * 1.0;
/// FD error of the gradient at [`H`], relative to ‖∇f‖∞: measured 2.2e-8 between H = 1e-5 and
/// 1e-6 (2.1e-6 at 1e-4, 2.2e-4 at 1e-3: the h² law), so 1e-7 with margin.
const FD_ERR: f64 = 1e-7;

/// Step of the second-order moves (scaled units): small enough that no inactive row (slack
/// ≥ 1e-3) is reached, large enough that the rise ½t²·dᵀ∇²L d (~1e-8) stands far above the
/// first-order slack the KKT residual allows (tol·t ~ 2e-9) and f's rounding (~1e-15).
const T: f64 = 1e-4;

fn eval(p: &mut GaitProblem, x: &[f64], c: &mut [f64]) -> f64 {
    let mut h = [0.0; 0];
    p.eval(x, c, &mut h).expect("evaluation near the optimum")
}

/// Lawson–Hanson non-negative least squares: min ‖M λ − b‖ s.t. λ ≥ 0.
fn nnls(m: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let n = m.ncols();
    let mut x = DVector::zeros(n);
    let mut passive = vec![false; n];
    for _outer in 0..3 * n {
        let w = m.transpose() * (b - m * &x);
        let cand = (0..n)
            .filter(|&j| !passive[j])
            .max_by(|&a, &c| w[a].total_cmp(&w[c]));
        match cand {
            Some(j) if w[j] > 1e-14 * w.amax().max(1.0) => passive[j] = true,
            _ => break,
        }
        loop {
            let idx: Vec<usize> = (0..n).filter(|&j| passive[j]).collect();
            let mp = DMatrix::from_fn(m.nrows(), idx.len(), |r, c| m[(r, idx[c])]);
            let z = mp.clone().svd(true, true).solve(b, 1e-14).unwrap();
            if z.iter().all(|v| *v > 0.0) {
                for (k, &j) in idx.iter().enumerate() {
                    x[j] = z[k];
                }
                break;
            }
            let mut alpha = f64::INFINITY;
            for (k, &j) in idx.iter().enumerate() {
                if z[k] <= 0.0 {
                    alpha = alpha.min(x[j] / (x[j] - z[k]));
                }
            }
            for (k, &j) in idx.iter().enumerate() {
                x[j] += alpha * (z[k] - x[j]);
                if x[j] <= 1e-15 {
                    x[j] = 0.0;
                    passive[j] = false;
                }
            }
        }
    }
    x
}

/// The least-squares KKT residual ‖∇f + Aᵀλ‖∞ at x (absolute) and ‖∇f‖∞, with the active set,
/// ∇f and A found as in the main test (values, ACTIVE, central differences, SVD).
fn ls_residual(prob: &mut GaitProblem, x: &[f64], lo: &[f64], hi: &[f64]) -> (f64, f64) {
    let (n, m) = (prob.num_vars(), prob.num_ineq());
    let mut c = vec![0.0; m];
    eval(prob, x, &mut c);
    let active: Vec<usize> = (0..m).filter(|&i| c[i] >= -ACTIVE).collect();
    let bound: Vec<(usize, f64)> = (0..n)
        .filter_map(|k| {
            (hi[k] - x[k] <= ACTIVE)
                .then_some((k, 1.0))
                .or_else(|| (x[k] - lo[k] <= ACTIVE).then_some((k, -1.0)))
        })
        .collect();
    let mut grad = DVector::zeros(n);
    let mut at = DMatrix::zeros(n, active.len() + bound.len());
    let (mut cp, mut cm) = (vec![0.0; m], vec![0.0; m]);
    for k in 0..n {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[k] += H;
        xm[k] -= H;
        grad[k] = (eval(prob, &xp, &mut cp) - eval(prob, &xm, &mut cm)) / (2.0 * H);
        for (r, &i) in active.iter().enumerate() {
            at[(k, r)] = (cp[i] - cm[i]) / (2.0 * H);
        }
    }
    for (r, &(k, s)) in bound.iter().enumerate() {
        at[(k, active.len() + r)] = s;
    }
    let svd = at.clone().svd(true, true);
    let lam = svd
        .solve(&(-&grad), 1e-10 * svd.singular_values.max())
        .unwrap();
    ((&grad + &at * &lam).amax(), grad.amax())
}

#[test]
fn the_default_optimum_satisfies_kkt_by_finite_differences_outside_the_solver() {
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).expect("default plan");
    assert_eq!(
        plan.status(),
        PlanStatus::Optimal,
        "{}",
        plan.result.message
    );
    let model = GaitModel::with_layout(
        robot.clone(),
        plan.settings.clone(),
        plan.evaluation.layout.clone(),
    );
    let mut prob = GaitProblem::new(model, None, plan.evaluation.params);
    let n = prob.num_vars();
    let m = prob.num_ineq();
    assert_eq!(n, 43);
    let mut x = vec![0.0; n];
    prob.initial_point(&mut x); // the optimum, scaled
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    prob.bounds(&mut lo, &mut hi);
    let mut c = vec![0.0; m];
    let f0 = eval(&mut prob, &x, &mut c);
    assert!((f0 - 1.0).abs() < 1e-12, "f = J/J* = {f0}");

    // 2. Active set from the values.
    let max_c = c.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(max_c <= 1e-6, "a row is violated: {max_c:e}");
    let active: Vec<usize> = (0..m).filter(|&i| c[i] >= -ACTIVE).collect();
    let ambiguous: Vec<(String, f64)> = (0..m)
        .filter(|&i| c[i] < -ACTIVE && c[i] >= -INACTIVE)
        .map(|i| (prob.ineq_name(i), c[i]))
        .collect();
    // Bounds: +1 for an active upper bound (x_k − u_k ≤ 0), −1 for a lower one.
    let bound: Vec<(usize, f64)> = (0..n)
        .filter_map(|k| {
            if hi[k] - x[k] <= ACTIVE {
                Some((k, 1.0))
            } else if x[k] - lo[k] <= ACTIVE {
                Some((k, -1.0))
            } else {
                None
            }
        })
        .collect();
    println!(
        "{m} rows, {} active (c ≥ −{ACTIVE:e}): {:?}; {} bounds active; rows in [−{INACTIVE:e}, −{ACTIVE:e}): {ambiguous:?}",
        active.len(),
        active
            .iter()
            .map(|&i| format!("{} = {:.1e}", prob.ineq_name(i), c[i]))
            .collect::<Vec<_>>(),
        bound.len()
    );

    // 3. Central differences.
    let na = active.len() + bound.len();
    let gap: Vec<usize> = (0..m)
        .filter(|&i| c[i] < -ACTIVE && c[i] >= -INACTIVE)
        .collect();
    let mut grad = DVector::zeros(n);
    let mut a = DMatrix::zeros(na, n);
    let mut a_gap = DMatrix::zeros(gap.len(), n);
    let (mut cp, mut cm) = (vec![0.0; m], vec![0.0; m]);
    for k in 0..n {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[k] += H;
        xm[k] -= H;
        let fp = eval(&mut prob, &xp, &mut cp);
        let fm = eval(&mut prob, &xm, &mut cm);
        grad[k] = (fp - fm) / (2.0 * H);
        for (r, &i) in active.iter().enumerate() {
            a[(r, k)] = (cp[i] - cm[i]) / (2.0 * H);
        }
        for (r, &i) in gap.iter().enumerate() {
            a_gap[(r, k)] = (cp[i] - cm[i]) / (2.0 * H);
        }
    }
    for (r, &(k, s)) in bound.iter().enumerate() {
        a[(active.len() + r, k)] = s;
    }
    let gnorm = grad.amax();
    // The solver's stopping bound in these units. Its stationarity test is
    // ‖∇f_s + Aᵀλ‖∞ ≤ tol_stationarity · max(1, ‖∇f_s(x₀)‖∞), f_s = J/J₀ with J₀ and x₀ the
    // first solve's start (the initial guess); the refinement rounds keep that scale
    // (`plan::refine`: the tolerance times kkt0 / kkt_scale). In f = J/J* units that is
    // tol · max(J₀/J*, ‖∇f(x₀)‖∞).
    let p0 = initial_guess(&robot, &plan.settings).unwrap();
    let mut prob0 = GaitProblem::new(
        GaitModel::new(robot.clone(), plan.settings.clone()),
        None,
        p0,
    );
    let j0_over_jstar = prob0.objective_scale() / prob.objective_scale();
    let mut x0 = vec![0.0; n];
    prob0.initial_point(&mut x0);
    let mut c0 = vec![0.0; prob0.num_ineq()];
    let mut g0max = 0.0f64;
    for k in 0..n {
        let (mut xp, mut xm) = (x0.clone(), x0.clone());
        xp[k] += H;
        xm[k] -= H;
        let d = (eval(&mut prob0, &xp, &mut c0) - eval(&mut prob0, &xm, &mut c0)) / (2.0 * H);
        g0max = g0max.max(d.abs());
    }
    let solver_bound =
        PlanRequest::default().sqp.tol_stationarity * j0_over_jstar.max(g0max * j0_over_jstar);
    println!(
        "solver's stationarity bound in J/J* units: {solver_bound:.3e} (J₀/J* = {j0_over_jstar:.3}, ‖∇(J/J₀)(x₀)‖∞ = {g0max:.3e}); ‖∇f(x*)‖∞ = {gnorm:.3e}"
    );
    // 4. Multipliers: least squares (SVD) and NNLS on Aᵀλ = −∇f.
    let at = a.transpose();
    let svd = at.clone().svd(true, true);
    let rank = svd.rank(1e-10 * svd.singular_values.max());
    let lam = svd
        .solve(&(-&grad), 1e-10 * svd.singular_values.max())
        .unwrap();
    let res_ls = (&grad + &at * &lam).amax() / gnorm;
    let lam_nn = nnls(&at, &(-&grad));
    let res_nn = (&grad + &at * &lam_nn).amax() / gnorm;
    let most_negative = lam.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "‖∇f‖∞ = {gnorm:.3e}; {na} active constraints, rank {rank}; least squares: residual \
         {res_ls:.2e} of ‖∇f‖∞, most negative multiplier {most_negative:.2e} (‖λ‖∞ {:.3e}); \
         NNLS: residual {res_nn:.2e}; solver's own KKT error {:.2e}",
        lam.amax(),
        plan.result.kkt_error
    );
    // The residual is checked against the solver's own stopping bound (plus the FD error): a
    // point the solver calls optimal must fit it whatever multipliers the solver used.
    let tol = solver_bound + FD_ERR * gnorm;
    assert!(
        res_ls * gnorm <= tol,
        "KKT residual {:e} > {tol:e}",
        res_ls * gnorm
    );
    assert!(
        res_nn * gnorm <= tol,
        "NNLS KKT residual {:e} > {tol:e}",
        res_nn * gnorm
    );
    // Multipliers: the stationarity bound allows an error in λ of at most bound / σ_min (the
    // smallest non-zero singular value of Aᵀ); a multiplier below minus that would mean J falls
    // by releasing its row.
    let sigma_min = svd
        .singular_values
        .iter()
        .cloned()
        .filter(|s| *s > 1e-10 * svd.singular_values.max())
        .fold(f64::INFINITY, f64::min);
    let sign_tol = tol / sigma_min;
    println!("multiplier sign tolerance {sign_tol:.2e} (σ_min {sigma_min:.3e})");
    assert!(
        most_negative >= -sign_tol,
        "a negative multiplier: {most_negative:e}"
    );

    // 6. Second order: feasible moves along the active set's null space do not lower f.
    // Null space of A: the right singular vectors of A padded with zero rows to n × n (so that
    // V is complete) whose singular values vanish (nalgebra does not sort them).
    let null_space = |m_: &DMatrix<f64>| -> Vec<DVector<f64>> {
        let mut padded = DMatrix::zeros(n.max(m_.nrows()), n);
        padded.rows_mut(0, m_.nrows()).copy_from(m_);
        let s = padded.svd(true, true);
        let tol = 1e-10 * s.singular_values.max();
        let v_t = s.v_t.as_ref().unwrap();
        (0..n)
            .filter(|&k| s.singular_values[k] <= tol)
            .map(|k| v_t.row(k).transpose().into_owned())
            .collect()
    };
    assert_eq!(null_space(&a).len(), n - rank, "null space dimension");
    // The moves also leave the rows just short of active (the grid samples next to an active
    // peak row, c in [−INACTIVE, −ACTIVE)) unchanged to first order, so that their small slack
    // is not used up: a subspace of the null space, still feasible directions.
    let mut stacked = DMatrix::zeros(na + gap.len(), n);
    stacked.rows_mut(0, na).copy_from(&a);
    stacked.rows_mut(na, gap.len()).copy_from(&a_gap);
    let basis = null_space(&stacked);
    let tol_rank = 1e-10 * a.clone().svd(false, false).singular_values.max();
    println!(
        "null space of the active set: dimension {}; without the {} rows near activity: {}",
        n - rank,
        gap.len(),
        basis.len()
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut worst = f64::INFINITY;
    let mut bad_point = None;
    // Six directions at t = T, then the first one again at 2e-3 (the control below).
    for trial in 0..7 {
        if trial == 6 {
            rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        }
        let mut d = DVector::zeros(n);
        for b in &basis {
            d += b * rng.random_range(-1.0..1.0);
        }
        d /= d.norm();
        let t = if trial < 6 { T } else { 2e-3 };
        let mut y: Vec<f64> = (0..n).map(|k| x[k] + t * d[k]).collect();
        // Back onto the active rows: y ← y − A⁺ c_A(y), twice (the first removes the t² term).
        // Back into the feasible set: Gauss–Newton steps (A at x*) on the active rows and
        // bounds the move pushed above zero, y ← y − A_V⁺ c_V(y), until none is (the degenerate
        // active set — rank 21 of 25 — has no exact common zero manifold; a feasible point is
        // all the check needs).
        let mut steps = 0;
        let pinv = a.clone().pseudo_inverse(tol_rank).unwrap();
        loop {
            eval(&mut prob, &y, &mut cp);
            let mut rows: Vec<(usize, f64)> = vec![];
            for (r, &i) in active.iter().enumerate() {
                if cp[i] > 0.0 {
                    rows.push((r, cp[i]));
                }
            }
            for (r, &(k, s)) in bound.iter().enumerate() {
                let v = s * (y[k] - if s > 0.0 { hi[k] } else { lo[k] });
                if v > 0.0 {
                    rows.push((active.len() + r, v));
                }
            }
            if rows.is_empty() {
                break;
            }
            steps += 1;
            assert!(
                steps <= 30,
                "direction {trial}: no feasible point after 30 steps"
            );
            // All active rows in the step: the violated ones back to zero (a little beyond,
            // 1e-3 relative, so that the steps end), the others unchanged to first order.
            let mut cv = DVector::zeros(na);
            for &(r, v) in &rows {
                cv[r] = v * 1.001;
            }
            let dy = &pinv * cv;
            for k in 0..n {
                y[k] -= dy[k];
            }
        }
        let fy = eval(&mut prob, &y, &mut cp);
        let (worst_row, viol) = (0..m)
            .map(|i| (i, cp[i]))
            .max_by(|p, q| p.1.total_cmp(&q.1))
            .unwrap();
        let in_bounds = (0..n).all(|k| y[k] >= lo[k] - 1e-9 && y[k] <= hi[k] + 1e-9);
        let rise = (fy - f0) / (t * t);
        println!(
            "direction {trial}: t = {t}, {steps} restoration steps, (f − f*)/t² = {rise:.4e}, max row {viol:.1e}, in bounds {in_bounds}"
        );
        assert!(
            viol <= 0.0 && in_bounds,
            "the projected move left the feasible set: {} = {viol:e}",
            prob.ineq_name(worst_row)
        );
        // First-order slack: the residual times the step, relative to t².
        assert!(
            fy - f0 >= -tol * t,
            "direction {trial}: f fell by {:e}",
            f0 - fy
        );
        if trial == 6 {
            bad_point = Some(y);
            continue;
        }
        worst = worst.min(rise);
    }
    println!("smallest (f − f*)/t² over the directions: {worst:.4e}");

    // The check catches a point that is not optimal: the helper agrees with the above at x*,
    // and at a feasible point 2e-3 away along the first direction (restored as above) the
    // residual is far above the tolerance.
    let (r_star, _) = ls_residual(&mut prob, &x, &lo, &hi);
    assert!(
        (r_star - res_ls * gnorm).abs() <= 1e-12,
        "{r_star} vs {}",
        res_ls * gnorm
    );
    let y = bad_point.expect("a non-optimal feasible point");
    let (r_bad, g_bad) = ls_residual(&mut prob, &y, &lo, &hi);
    println!(
        "control: 2e-3 from x* along a feasible direction, KKT residual {r_bad:.3e} (‖∇f‖∞ {g_bad:.3e}) against the tolerance {tol:.3e}"
    );
    assert!(
        r_bad > 10.0 * tol,
        "the check does not see a non-optimal point: {r_bad:e}"
    );
}
