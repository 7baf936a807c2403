//! `gaitlab bench`: the dynamics timed on any robot — Newton–Euler (torques and stance
//! reaction, eq. 1 and 4), the composite-rigid-body algorithm (D_s), D_s by twelve unit
//! accelerations of Newton–Euler (the paper's method, eq. 2), and the impact map (eq. 11–13).
//! Each is warmed up, then timed in `repeats` batches; the table gives the median time per call
//! and the spread (fastest and slowest batch), and the Newton–Euler against CRBA ratios. This
//! measures wall-clock time by design (the criterion benches in `benches/` are the reference).

use crate::dynamics::lagrange::mass_matrix_newton_euler;
use crate::dynamics::{crba, impact_map, inverse_dynamics};
use crate::model::{Robot, NJ};
use std::fmt::Write;
use std::hint::black_box;
use std::time::Instant;

/// One timed computation.
#[derive(Debug, Clone)]
pub struct BenchRow {
    pub name: &'static str,
    pub what: &'static str,
    /// Median, fastest and slowest batch, per call (ns).
    pub median_ns: f64,
    pub min_ns: f64,
    pub max_ns: f64,
}

/// A fixed, generic state (not a singular posture).
fn state() -> ([f64; NJ], [f64; NJ], [f64; NJ]) {
    let q = std::array::from_fn(|k| 0.3 * ((k as f64) * 1.7).sin());
    let dq = std::array::from_fn(|k| ((k as f64) * 0.9).cos());
    let ddq = std::array::from_fn(|k| 2.0 * ((k as f64) * 2.3).sin());
    (q, dq, ddq)
}

/// Times `f`: calls per batch chosen so a batch lasts about `batch_s`, a warm-up batch, then
/// `repeats` batches.
fn time(repeats: usize, batch_s: f64, mut f: impl FnMut()) -> (f64, f64, f64) {
    let t = Instant::now();
    let mut n = 0u64;
    while t.elapsed().as_secs_f64() < batch_s || n < 10 {
        f();
        n += 1;
    }
    let mut per = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        per.push(t.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    per.sort_by(f64::total_cmp);
    (per[per.len() / 2], per[0], per[per.len() - 1])
}

/// Times the four computations on `robot`.
pub fn bench_dynamics(robot: &Robot, repeats: usize, batch_s: f64) -> Vec<BenchRow> {
    let (q, dq, ddq) = state();
    let row = |name, what, (median_ns, min_ns, max_ns)| BenchRow {
        name,
        what,
        median_ns,
        min_ns,
        max_ns,
    };
    vec![
        row(
            "newton_euler",
            "12 torques + stance reaction",
            time(repeats, batch_s, || {
                black_box(inverse_dynamics(robot, black_box(&q), &dq, &ddq));
            }),
        ),
        row(
            "crba",
            "D_s by the composite-rigid-body algorithm",
            time(repeats, batch_s, || {
                black_box(crba(robot, black_box(&q)));
            }),
        ),
        row(
            "mass_matrix_newton_euler",
            "D_s by 12 unit accelerations",
            time(repeats, batch_s, || {
                black_box(mass_matrix_newton_euler(robot, black_box(&q)));
            }),
        ),
        row(
            "impact",
            "impact map (18×18 D, D_f, Schur solve)",
            time(repeats, batch_s, || {
                let _ = black_box(impact_map(robot, black_box(&q), &dq));
            }),
        ),
    ]
}

fn us(ns: f64) -> String {
    format!("{:.3} µs", ns * 1e-3)
}

/// The table and the Newton–Euler against CRBA ratios.
pub fn bench_table(robot: &Robot, rows: &[BenchRow], repeats: usize) -> String {
    let mut s = format!(
        "{} ({:.3} kg): median per call over {repeats} batches (fastest – slowest batch)\n",
        robot.name,
        robot.total_mass()
    );
    let _ = writeln!(
        s,
        "{:<26} {:>12} {:>26}  what",
        "benchmark", "median", "spread"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<26} {:>12} {:>26}  {}",
            r.name,
            us(r.median_ns),
            format!("{} – {}", us(r.min_ns), us(r.max_ns)),
            r.what
        );
    }
    let get = |n: &str| rows.iter().find(|r| r.name == n).map(|r| r.median_ns);
    if let (Some(ne), Some(cr), Some(mm)) = (
        get("newton_euler"),
        get("crba"),
        get("mass_matrix_newton_euler"),
    ) {
        let _ = writeln!(
            s,
            "mass matrix: unit accelerations / CRBA = {:.1}×; one Newton–Euler call / CRBA = {:.2}×",
            mm / cr,
            ne / cr
        );
    }
    s
}
