//! Progress on standard error, fitted to where it is shown: on a terminal, progress bars with
//! the rate and the time left (indicatif); otherwise (a log file, CI) one plain line per stage,
//! with no carriage returns; nothing at all with `--quiet`. The library only reports through
//! callbacks; all rendering happens here.

use gaitlab::optim::IterationLog;
use gaitlab::plan::sweep::SweepPoint;
use gaitlab::study::StudyProgress;
use gaitlab::validate::run::ScenarioProgress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Quiet,
    Bars,
    Lines,
}

/// The progress of one command.
pub struct Progress {
    mode: Mode,
    bar: Option<ProgressBar>,
    /// The stage on the bar (or, in line mode, the one to report when it ends).
    stage: Option<Stage>,
}

/// What the current stage is doing, for its closing line.
struct Stage {
    label: String,
    started: Instant,
    /// The stage's own duration, when the work reported it (s): a stage shown after it ran.
    seconds: Option<f64>,
    /// Last iteration seen (plans) or half steps done (replays).
    last_iteration: Option<IterationLog>,
    /// SQP iterations of the solves before the current one (a plan's dense-check refinement
    /// rounds are re-solves whose iteration count starts again at 0), and those of the first.
    earlier_iterations: usize,
    first_solve_iterations: Option<usize>,
    /// Solves after the first (the refinement rounds).
    resolves: usize,
    half_steps: usize,
    steps_per_half: u64,
    /// A replay's time step (s): its steps are counted in it.
    dt: f64,
    /// Half steps of the replay, and the one on the bar's message.
    total_half: usize,
    shown: Option<usize>,
}

impl Stage {
    /// A stage starting now: `steps_per_half` and `total_half` are 0 unless it is a replay.
    fn new(label: &str, steps_per_half: u64, total_half: usize) -> Stage {
        Stage {
            label: label.to_string(),
            started: Instant::now(),
            seconds: None,
            last_iteration: None,
            earlier_iterations: 0,
            first_solve_iterations: None,
            resolves: 0,
            half_steps: 0,
            steps_per_half,
            dt: 0.0,
            total_half,
            shown: None,
        }
    }
}

/// A bar style; `{rate}` in the template is the rate in `unit` per second (times `scale`
/// shown after it as a real-time factor when `scale` is given: simulated seconds per second).
fn style(template: &str, unit: &'static str, scale: Option<f64>) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("progress templates are valid")
        .with_key(
            "rate",
            move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let r = s.per_sec();
                let _ = match scale {
                    Some(k) => write!(w, "{r:.0} {unit}/s, ×{:.1} real time", r * k),
                    None if r < 10.0 => write!(w, "{r:.2} {unit}/s"),
                    None => write!(w, "{r:.0} {unit}/s"),
                };
            },
        )
        .progress_chars("█▉▊▋▌▍▎▏ ")
}

impl Progress {
    /// Bars on a terminal, lines elsewhere, nothing when `quiet`.
    pub fn new(quiet: bool) -> Progress {
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            Mode::Bars
        } else {
            Mode::Lines
        };
        Progress {
            mode,
            bar: None,
            stage: None,
        }
    }

    /// A line of its own (above a bar, if one is drawn).
    pub fn line(&self, text: &str) {
        match (self.mode, &self.bar) {
            (Mode::Quiet, _) => {}
            (Mode::Bars, Some(bar)) => bar.println(text),
            _ => eprintln!("{text}"),
        }
    }

    fn start_bar(&mut self, len: u64, label: &str, style: ProgressStyle) {
        if self.mode == Mode::Bars {
            let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
            bar.set_style(style);
            bar.set_prefix(label.to_string());
            self.bar = Some(bar);
        }
    }

    fn end_stage(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        if let Some(st) = self.stage.take() {
            let secs = st
                .seconds
                .unwrap_or_else(|| st.started.elapsed().as_secs_f64());
            let text = match (&st.last_iteration, st.steps_per_half) {
                (Some(l), _) => {
                    // All solves counted, as gait.json's `solver.iterations`.
                    let total = st.earlier_iterations + l.iter;
                    let split = match st.first_solve_iterations {
                        Some(first) if st.resolves > 0 => format!(
                            " ({} in {} refinement round{})",
                            total - first,
                            st.resolves,
                            if st.resolves == 1 { "" } else { "s" }
                        ),
                        _ => String::new(),
                    };
                    format!(
                        "{}: {total} SQP iterations{split}, J/J0 {:.6}, violation {:.2e} ({secs:.1} s)",
                        st.label, l.f, l.violation
                    )
                }
                (None, 0) => format!("{}: done ({secs:.1} s)", st.label),
                (None, _) => format!(
                    "{}: {} half steps simulated ({secs:.1} s)",
                    st.label, st.half_steps
                ),
            };
            self.line(&text);
        }
    }

    /// The start of a planning stage: SQP iterations against the iteration `limit` (the bar's
    /// time left is an upper bound: the solver usually stops well before the limit).
    pub fn plan_start(&mut self, label: &str, limit: usize) {
        self.end_stage();
        if self.mode == Mode::Quiet {
            return;
        }
        let t = "{prefix} [{bar:28}] iteration {pos} (limit {len}) · {rate} · at most {eta} left · {msg}";
        self.start_bar(limit as u64, label, style(t, "it", None));
        self.stage = Some(Stage::new(label, 0, 0));
    }

    /// A stage of `n` items (`unit`, e.g. "states") done one after the other.
    pub fn count_start(&mut self, label: &str, n: usize, unit: &'static str) {
        self.end_stage();
        if self.mode == Mode::Quiet {
            return;
        }
        let t = "{prefix} [{bar:28}] {pos}/{len} · {rate} · {eta} left";
        self.start_bar(n as u64, label, style(t, unit, None));
        self.stage = Some(Stage::new(label, 0, 0));
    }

    /// `k` items of the counted stage done.
    pub fn count(&mut self, k: usize) {
        if let Some(bar) = &self.bar {
            bar.set_position(k as u64);
        }
    }

    /// One SQP iteration.
    pub fn iteration(&mut self, l: &IterationLog) {
        if let Some(bar) = &self.bar {
            bar.set_position(l.iter as u64);
            bar.set_message(format!("J/J0 {:.6}, violation {:.1e}", l.f, l.violation));
        }
        if let Some(st) = &mut self.stage {
            // Iteration 0 is the starting point of a solve: after a first solve, a re-solve.
            if let (0, Some(prev)) = (l.iter, &st.last_iteration) {
                if st.first_solve_iterations.is_none() {
                    st.first_solve_iterations = Some(prev.iter);
                }
                st.earlier_iterations += prev.iter;
                st.resolves += 1;
            }
            st.last_iteration = Some(l.clone());
        }
    }

    /// The end of the current stage (its closing line in line mode, and on a terminal too).
    pub fn finish(&mut self) {
        self.end_stage();
    }

    /// A replay of `half_steps` half steps of `ts` at time step `dt`.
    pub fn replay_start(&mut self, label: &str, half_steps: usize, ts: f64, dt: f64) {
        self.end_stage();
        if self.mode == Mode::Quiet {
            return;
        }
        let per = (ts / dt).round().max(1.0) as u64;
        let t = "{prefix} [{bar:28}] {msg} · {rate} · {eta} left";
        self.start_bar(half_steps as u64 * per, label, style(t, "steps", Some(dt)));
        self.stage = Some(Stage {
            dt,
            ..Stage::new(label, per, half_steps)
        });
        self.step(0, 0.0);
    }

    /// A simulated step: `k` is the half step, `t` the time within it.
    pub fn step(&mut self, k: usize, t: f64) {
        let (Some(st), Some(bar)) = (&mut self.stage, &self.bar) else {
            return;
        };
        let total = st.total_half as u64 * st.steps_per_half;
        bar.set_position((k as u64 * st.steps_per_half + (t / st.dt).round() as u64).min(total));
        if st.shown != Some(k) {
            st.shown = Some(k);
            bar.set_message(format!(
                "half step {}/{}",
                (k + 1).min(st.total_half),
                st.total_half
            ));
        }
    }

    /// The replay ended with `done` half steps completed.
    pub fn replay_end(&mut self, done: usize, fell: bool) {
        if let Some(st) = &mut self.stage {
            st.half_steps = done;
            if fell {
                st.label.push_str(" (the robot fell)");
            }
        }
        self.end_stage();
    }

    /// SQP iterations of a plan (for `plan::optimize`).
    pub fn iterations(&mut self) -> impl FnMut(&IterationLog) + '_ {
        move |l| self.iteration(l)
    }

    /// Half steps of a replay (for `sim::replay`); call [`Progress::replay_start`] first.
    pub fn half_steps(&mut self) -> impl FnMut(usize, f64) + '_ {
        move |k, t| self.step(k, t)
    }

    /// The events of a scenario run (for `validate::run::run_scenario`), under `name`.
    pub fn scenario<'a>(&'a mut self, name: &'a str) -> impl FnMut(ScenarioProgress) + 'a {
        move |e| self.scenario_event(name, e)
    }

    /// One event of scenario `name`'s run.
    pub fn scenario_event(&mut self, name: &str, e: ScenarioProgress) {
        match e {
            ScenarioProgress::Planning { robot, ts, speed } => self.plan_start(
                &format!(
                    "  planning the {robot} gait (T_s = {ts} s{})",
                    speed.map(|v| format!(", {v} m/s")).unwrap_or_default()
                ),
                300,
            ),
            ScenarioProgress::Iteration { log, limit } => {
                if let Some(bar) = &self.bar {
                    bar.set_length(limit as u64);
                }
                self.iteration(&log)
            }
            ScenarioProgress::Replay {
                what,
                half_steps,
                ts,
                dt,
            } => self.replay_start(
                &format!("  {name}: {what} at dt {dt} s"),
                half_steps,
                ts,
                dt,
            ),
            ScenarioProgress::Step { half_step, t_half } => self.step(half_step, t_half),
            ScenarioProgress::ReplayDone {
                half_steps_completed,
                fell,
                seconds,
            } => {
                if let Some(st) = &mut self.stage {
                    st.seconds = Some(seconds);
                }
                self.replay_end(half_steps_completed, fell)
            }
            ScenarioProgress::Drops { done, states, dt } => {
                if done == 0 {
                    let label = format!("  {name}: drop test, {states} states at dt {dt} s");
                    self.count_start(&label, states, "states");
                }
                self.count(done);
                if done == states {
                    self.finish();
                }
            }
        }
    }

    /// A sweep over `n` speeds: a bar of speeds on a terminal, one line per speed.
    pub fn sweep(&mut self, n: usize) -> SweepProgress {
        self.end_stage();
        if self.mode == Mode::Bars {
            let t = "{prefix} [{bar:28}] {pos}/{len} speeds · {rate} · {eta} left";
            self.start_bar(n as u64, "  sweep", style(t, "speeds", None));
        }
        SweepProgress {
            mode: self.mode,
            bar: self.bar.take(),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// The sweep's callback side: called from the sweep's threads.
pub struct SweepProgress {
    mode: Mode,
    bar: Option<ProgressBar>,
}

impl SweepProgress {
    /// One optimised speed.
    pub fn point(&self, p: &SweepPoint) {
        let text = format!(
            "  v = {:.3} m/s: {} J = {:.4} ({} iterations, {:.2} s)",
            p.speed, p.status, p.criterion, p.iterations, p.seconds
        );
        match (self.mode, &self.bar) {
            (Mode::Quiet, _) => {}
            (_, Some(bar)) => {
                bar.println(text);
                bar.inc(1);
            }
            _ => eprintln!("{text}"),
        }
    }
}

impl Drop for SweepProgress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl Progress {
    /// A study's points: a bar of points done (with those failed, the rate and the time left)
    /// on a terminal; one line per point otherwise (the logs of batch jobs).
    pub fn study(&mut self) -> StudyView {
        self.end_stage();
        StudyView {
            mode: self.mode,
            bar: std::sync::OnceLock::new(),
        }
    }
}

/// The study's callback side: called from the study's worker threads.
pub struct StudyView {
    mode: Mode,
    /// Made at the first point (the base plan comes before).
    bar: std::sync::OnceLock<ProgressBar>,
}

impl StudyView {
    /// One event of `gaitlab::study::run`.
    pub fn event(&self, p: StudyProgress) {
        match (self.mode, p) {
            (Mode::Quiet, _) => {}
            (_, StudyProgress::Base) => eprintln!("  planning the base gait"),
            (
                Mode::Bars,
                StudyProgress::Point {
                    done,
                    failed,
                    total,
                    ..
                },
            ) => {
                let bar = self.bar.get_or_init(|| {
                    let t = "  points [{bar:28}] {pos}/{len} done · {msg} · {rate} · {eta} left";
                    let bar = ProgressBar::with_draw_target(
                        Some(total as u64),
                        ProgressDrawTarget::stderr(),
                    );
                    bar.set_style(style(t, "points", None));
                    bar
                });
                bar.set_message(format!("{failed} failed"));
                bar.set_position(done as u64);
            }
            (
                _,
                StudyProgress::Point {
                    done,
                    failed,
                    total,
                    remaining,
                    result,
                    ..
                },
            ) => {
                let what = match (&result.plan, &result.replay, &result.error) {
                    (_, _, Some(e)) => format!("error: {e}"),
                    (_, Some(r), _) if r.fell => "fell".to_string(),
                    (_, Some(r), _) => {
                        format!("walked {}/{}", r.half_steps_completed, r.half_steps)
                    }
                    (Some(o), None, _) => format!(
                        "{} J = {}",
                        o.status,
                        o.criterion.map_or("–".into(), |j| format!("{j:.4}"))
                    ),
                    (None, None, None) => String::new(),
                };
                eprintln!(
                    "  point {} ({done}/{total} done, {failed} failed, {} left): {what}",
                    result.index,
                    clock(remaining)
                );
            }
        }
    }
}

impl Drop for StudyView {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// Seconds as m:ss (h:mm:ss beyond an hour).
fn clock(s: f64) -> String {
    let s = if s.is_finite() {
        s.round().max(0.0) as u64
    } else {
        0
    };
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}
