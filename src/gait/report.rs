//! The text report of an evaluated gait: headline figures and the constraint table by family.

use super::evaluation::Evaluation;
use super::file::stance_statistics;
use crate::model::Robot;
use std::fmt::Write;

/// Scaled violation below which a row counts as satisfied (the SQP's feasibility tolerance).
pub const FEASIBILITY_TOL: f64 = 1e-6;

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
        "\n{:<20} {:>10}  {:<28} {:<10} {}",
        "family", "worst", "where", "status", "meaning"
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
    let verdict = if ev.max_violation <= 0.0 {
        "feasible"
    } else {
        "INFEASIBLE"
    };
    let _ = writeln!(
        s,
        "\nmax violation {:.3e}: {verdict} ({} rows, values scaled to order one; ≤ 1e-6 counts as satisfied, the optimiser's tolerance)",
        ev.max_violation,
        ev.g.len()
    );
    s
}
