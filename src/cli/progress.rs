//! Progress lines on standard error (silenced by `--quiet`).

use gaitlab::optim::IterationLog;
use gaitlab::validate::run::ScenarioProgress;

/// One line per SQP iteration.
pub fn iterations(quiet: bool) -> impl FnMut(&IterationLog) {
    move |l| {
        if !quiet {
            eprintln!(
                "  iter {:>3}  J/J0 {:>10.6}  violation {:>9.2e}  step {:>9.2e}  KKT {:>9.2e}  QP rows {:>4}",
                l.iter, l.f, l.violation, l.step_norm, l.kkt, l.qp_rows
            );
        }
    }
}

/// The half step being simulated, rewritten in place.
pub fn half_steps(quiet: bool, steps: usize) -> impl FnMut(usize, f64) {
    let mut last = usize::MAX;
    move |k, _t| {
        if !quiet && k != last {
            last = k;
            eprint!("\r  simulating half step {}/{steps}", (k + 1).min(steps));
        }
    }
}

/// A scenario's planning and half steps, the half step rewritten in place.
pub fn scenario(quiet: bool, name: &str) -> impl FnMut(ScenarioProgress) + '_ {
    move |p| {
        if quiet {
            return;
        }
        match p {
            ScenarioProgress::Planning { robot, ts, speed } => eprintln!(
                "  planning the {robot} gait (T_s = {ts} s{})",
                speed.map(|v| format!(", {v} m/s")).unwrap_or_default()
            ),
            ScenarioProgress::HalfStep { dt, k, n } => {
                eprint!("\r  {name}: dt {dt} s, half step {}/{n}   ", k + 1)
            }
            ScenarioProgress::ReplayDone => eprint!("\r{:60}\r", ""),
        }
    }
}
