//! Progress lines on standard error (silenced by `--quiet`).

use gaitlab::optim::IterationLog;
use gaitlab::study::StudyProgress;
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

/// A study's points done, failed and the time left: rewritten in place on a terminal, one line
/// per point otherwise (logs of batch jobs).
pub fn study(quiet: bool) -> impl Fn(StudyProgress) + Sync {
    use std::io::IsTerminal;
    let terminal = std::io::stderr().is_terminal();
    move |p| {
        if quiet {
            return;
        }
        match p {
            StudyProgress::Base => eprintln!("  planning the base gait"),
            StudyProgress::Point {
                done,
                failed,
                total,
                remaining,
                result,
                ..
            } => {
                let left = clock(remaining);
                if terminal {
                    eprint!("\r  {done}/{total} points done, {failed} failed, {left} left   ");
                    if done == total {
                        eprintln!();
                    }
                } else {
                    let what = match (&result.plan, &result.replay, &result.error) {
                        (_, _, Some(e)) => format!("error: {e}"),
                        (_, Some(r), _) if r.fell => "fell".to_string(),
                        (_, Some(r), _) => format!("walked {}/{}", r.half_steps_completed, r.half_steps),
                        (Some(o), None, _) => format!("{} J = {}", o.status, o.criterion.map_or("–".into(), |j| format!("{j:.4}"))),
                        (None, None, None) => String::new(),
                    };
                    eprintln!("  point {} ({done}/{total} done, {failed} failed, {left} left): {what}", result.index);
                }
            }
        }
    }
}

/// Seconds as m:ss (h:mm:ss beyond an hour).
fn clock(s: f64) -> String {
    let s = if s.is_finite() { s.round().max(0.0) as u64 } else { 0 };
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}
