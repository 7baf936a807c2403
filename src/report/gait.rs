//! The text report of an evaluated gait: headline figures and the constraint table by family.

use crate::gait::evaluation::{Evaluation, FEASIBILITY_TOL};
use crate::gait::file::stance_statistics;
use crate::model::Robot;
use std::fmt::Write;

/// Headline figures and one line per constraint family: worst value, where, feasible or not.
pub fn constraint_report(robot: &Robot, ev: &Evaluation) -> String {
    let mut s = String::new();
    let (mean_fx, margin) = stance_statistics(robot, ev);
    let imp = &ev.half_step.impact;
    let _ = writeln!(
        s,
        "J = {:.6} N²·m·s   d = {:.4} m   v = {:.4} m/s   T_s = {:.3} s",
        ev.criterion,
        ev.step_length,
        ev.speed,
        ev.half_step.spline.duration()
    );
    let _ = writeln!(
        s,
        "mean vertical stance reaction {:.3} N (weight {:.3} N), smallest CoP margin {:.1} mm",
        mean_fx,
        robot.weight(),
        margin * 1e3
    );
    let _ = writeln!(
        s,
        "impact: impulse ({:.4}, {:.4}, {:.4}) N·s, energy lost {:.4} J",
        imp.impulse.force.x,
        imp.impulse.force.y,
        imp.impulse.force.z,
        imp.energy_lost()
    );
    let _ = writeln!(
        s,
        "\n{:<20} {:>10}  {:<28} {:<10} meaning",
        "family", "worst", "where", "status"
    );
    for w in &ev.worst {
        let status = if w.value <= FEASIBILITY_TOL {
            "ok"
        } else {
            "VIOLATED"
        };
        let _ = writeln!(
            s,
            "{:<20} {:>10.4}  {:<28} {:<10} {}",
            w.family.key(),
            w.value,
            w.row.describe(),
            status,
            w.family.description()
        );
    }
    let _ = writeln!(
        s,
        "\nmax violation {:.3e} on the {} rows (values scaled to order one; ≤ {:.0e} counts as satisfied, the optimiser's tolerance): {}",
        ev.max_violation,
        ev.g.len(),
        FEASIBILITY_TOL,
        if ev.max_violation <= FEASIBILITY_TOL { "feasible" } else { "INFEASIBLE" }
    );
    s.push_str(&dense_report(ev));
    s
}

/// The dense check: worst value of each path family between the rows' times, and the verdict.
pub fn dense_report(ev: &Evaluation) -> String {
    let d = &ev.dense;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\ndense check ({} times: every {:.2} ms, every {:.3} ms in the first and last {:.0} ms, {} maxima located between samples)",
        d.grid.samples,
        d.grid.step * 1e3,
        d.grid.fine_step * 1e3,
        d.grid.fine_window * 1e3,
        d.grid.located_maxima
    );
    for w in &d.worst {
        let _ = writeln!(
            s,
            "{:<20} {:>10.3e}  t={:.5}s [{}] {}",
            w.family.key(),
            w.value,
            w.time,
            w.index,
            if w.value <= d.tolerance {
                "ok"
            } else {
                "VIOLATED"
            }
        );
    }
    let _ = writeln!(
        s,
        "dense max violation {:.3e} (≤ {:.0e} counts as satisfied): {}",
        d.max_violation,
        d.tolerance,
        if d.is_feasible() {
            "feasible between the grid points"
        } else {
            "INFEASIBLE between the grid points"
        }
    );
    s
}
