//! The harness's independence and sensitivity (issue: an independent harness):
//!
//! * the impact measurement does not depend on the reference's post-impact prediction: a
//!   reference with a deliberately wrong impact map (post-impact rates 1.3× too far from the
//!   pre-impact ones, and its next half step rebuilt to follow them, feed-forward included)
//!   leaves the measured jump unchanged, and the comparison against the wrong map fails;
//!   with a controller that tracks through the impact (the old harness), the measured jump
//!   follows the wrong map — the test would see it;
//! * `gaitlab validate` exits 0 when every verdict is the expected one and 1 otherwise; a
//!   scenario whose gait cannot be planned fails (it is not bad input) and the others still run.

use gaitlab::model::{exchange, Robot, NJ};
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::sim::{PlannedImpact, RefSample, Reference, SimSettings};
use gaitlab::validate::{replay_and_compare, Validation};
use std::sync::OnceLock;

fn gait() -> &'static PlannedGait {
    static G: OnceLock<PlannedGait> = OnceLock::new();
    G.get_or_init(|| {
        let r = Robot::spejbl();
        let plan = optimize(&r, &PlanRequest::default(), &mut |_| {}).unwrap();
        PlannedGait::from_plan(&r, &plan)
    })
}

/// The planned gait with a wrong impact map: q̇⁺ = q̇⁻ + s·(q̇⁺ − q̇⁻), and each half step's
/// start bent to follow the wrong post-impact rates (a velocity offset fading over `fade`
/// seconds, positions and accelerations consistent) — the targets a controller tracking the
/// next half step from its start would pull the post-impact motion towards. The feed-forward
/// stays the plan's (an open-loop torque, not a pull towards any velocity).
struct WrongImpact<'a> {
    inner: &'a PlannedGait,
    scale: f64,
    fade: f64,
    /// The replay samples each half step forwards in time; a sample time that goes back after
    /// the middle of a half step has been sampled marks the next half step. The first half
    /// step is left as planned, so that the first impact starts from the same state in all
    /// runs.
    last_t: std::cell::Cell<f64>,
    mid_seen: std::cell::Cell<bool>,
    half_step: std::cell::Cell<usize>,
}

impl WrongImpact<'_> {
    /// The post-impact rate offset in the next half step's labelling.
    fn offset(&self) -> [f64; NJ] {
        let i = self.inner.impact();
        let d: [f64; NJ] =
            std::array::from_fn(|j| (self.scale - 1.0) * (i.dq_plus[j] - i.dq_minus[j]));
        exchange(&self.inner.robot, &d)
    }
}

impl Reference for WrongImpact<'_> {
    fn ts(&self) -> f64 {
        self.inner.ts()
    }
    fn sample(&self, t: f64) -> RefSample {
        let s = self.inner.sample(t);
        let ts = self.ts();
        if t + 0.5 * ts < self.last_t.get() && self.mid_seen.get() {
            self.half_step.set(self.half_step.get() + 1);
            self.mid_seen.set(false);
        }
        self.mid_seen
            .set(self.mid_seen.get() || (0.25 * ts..0.75 * ts).contains(&t));
        self.last_t.set(t);
        if self.half_step.get() == 0 {
            return s;
        }
        let (d, f) = (self.offset(), self.fade);
        let g = (-t / f).exp();
        let q = std::array::from_fn(|j| s.q[j] + d[j] * f * (1.0 - g));
        let dq = std::array::from_fn(|j| s.dq[j] + d[j] * g);
        let ddq = std::array::from_fn(|j| s.ddq[j] - d[j] / f * g);
        RefSample { q, dq, ddq, ..s }
    }
    fn impact(&self) -> PlannedImpact {
        let i = self.inner.impact();
        PlannedImpact {
            dq_plus: std::array::from_fn(|j| {
                i.dq_minus[j] + self.scale * (i.dq_plus[j] - i.dq_minus[j])
            }),
            ..i
        }
    }
    fn initial_state(&self) -> ([f64; NJ], [f64; NJ]) {
        self.inner.initial_state()
    }
}

/// Three half steps at 0.25 ms (a low impact-error floor) with the passive controller or
/// tracking through the impacts.
fn run(reference: &dyn Reference, passive: bool) -> Validation {
    let r = &gait().robot;
    let s = SimSettings {
        half_steps: 3,
        passive_impacts: passive,
        ..SimSettings::default().with_dt(2.5e-4)
    };
    replay_and_compare(r, r, reference, &s, &mut |_, _| {}).unwrap()
}

/// Measured joint-velocity jump of each touchdown.
fn jumps(v: &Validation) -> Vec<[f64; NJ]> {
    v.comparison
        .impacts
        .iter()
        .map(|i| std::array::from_fn(|j| i.measured.dq_plus[j] - i.measured.dq_minus[j]))
        .collect()
}

/// Largest relative change between corresponding jumps.
fn rel_change(a: &[[f64; NJ]], b: &[[f64; NJ]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let d: f64 = (0..NJ).map(|j| (x[j] - y[j]).powi(2)).sum::<f64>().sqrt();
            d / (0..NJ).map(|j| x[j] * x[j]).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_wrong_impact_map_in_the_reference_does_not_move_the_measured_jump() {
    let g = gait();
    let wrong = WrongImpact {
        inner: g,
        scale: 1.3,
        fade: 0.02,
        last_t: std::cell::Cell::new(0.0),
        mid_seen: std::cell::Cell::new(false),
        half_step: std::cell::Cell::new(0),
    };
    let (right_p, wrong_p) = (run(g, true), run(&wrong, true));
    let (right_a, wrong_a) = (run(g, false), run(&wrong, false));
    for (name, v) in [
        ("right passive", &right_p),
        ("wrong passive", &wrong_p),
        ("right tracking", &right_a),
        ("wrong tracking", &wrong_a),
    ] {
        assert_eq!(
            v.replay.half_steps_completed, 3,
            "{name}: {:?}",
            v.replay.fall_reason
        );
    }
    // The first touchdown starts from the same state in all runs.
    let first = |v: &Validation| jumps(v)[..1].to_vec();
    let passive = rel_change(&first(&right_p), &first(&wrong_p));
    let active = rel_change(&first(&right_a), &first(&wrong_a));
    let first_imp = |v: &Validation| v.comparison.impacts[0];
    let err = |v: &Validation| first_imp(v).velocity_jump_rel_err.unwrap();
    let plan_err = |v: &Validation| first_imp(v).plan_velocity_jump_rel_err.unwrap();
    println!(
        "first touchdown: the measured jump moved by {passive:.2e} (passive) and {active:.3} \
         (tracking through the impact) when the reference's post-impact rates are 1.3× wrong; \
         error against the true map: passive {:.4} → {:.4}, tracking {:.4} → {:.4}; against \
         the reference's own map: passive {:.4} → {:.4}",
        err(&right_p),
        err(&wrong_p),
        err(&right_a),
        err(&wrong_a),
        plan_err(&right_p),
        plan_err(&wrong_p)
    );
    // Passive: the measured jump is the simulator's own, whatever the reference predicts.
    assert!(
        passive < 1e-12,
        "the measured jump followed the reference: {passive}"
    );
    assert_eq!(err(&wrong_p), err(&right_p));
    // A controller tracking the next half step through the impact drags it along.
    assert!(active > 0.05, "tracking through the impact: {active}");
    // The comparison with the reference's wrong map fails.
    assert!(plan_err(&wrong_p) > 0.2 && plan_err(&wrong_p) > 3.0 * err(&wrong_p));
}

#[test]
fn validate_exits_zero_when_every_verdict_is_the_expected_one() {
    let dir = std::env::temp_dir().join(format!("gaitlab-harness-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = |name: &str, expect: &str, tol: f64| {
        let p = dir.join(format!("{name}.toml"));
        std::fs::write(
            &p,
            format!(
                "name = \"{name}\"\nexpect = \"{expect}\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 1\n\
                 [tolerances]\ntracking_rms_rad = {tol}\n"
            ),
        )
        .unwrap();
        p
    };
    let loose = scenario("loose", "pass", 1.0);
    let tight_fail = scenario("tight", "fail", 1e-9);
    let run = |files: &[&std::path::Path]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .arg("-q")
            .arg("validate")
            .args(files)
            .arg("-o")
            .arg(dir.join("out"))
            .output()
            .unwrap()
    };
    // A scenario meant to fail that fails, beside one that passes: everything as expected.
    let ok = run(&[&loose, &tight_fail]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    // The same tight tolerance expected to pass: not as expected.
    let tight_pass = scenario("tight", "pass", 1e-9);
    let bad = run(&[&loose, &tight_pass]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stdout).contains("NOT as expected: tight"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_whose_gait_cannot_be_planned_fails_and_the_others_still_run() {
    let dir = std::env::temp_dir().join(format!("gaitlab-harness-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, speed: &str| {
        let p = dir.join(format!("{name}.toml"));
        std::fs::write(
            &p,
            format!(
                "name = \"{name}\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n{speed}[sim]\nhalf_steps = 1\n\
                 [tolerances]\ntracking_rms_rad = 1.0\n"
            ),
        )
        .unwrap();
        p
    };
    // 0.9 m/s is far beyond the speed edge at T_s = 0.58 s: no feasible gait.
    let fast = write("fast", "speed = 0.9\n");
    let ok = write("ok", "");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["-q", "validate"])
        .arg(&fast)
        .arg(&ok)
        .arg("-o")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("scenario fast: FAIL") && text.contains("feasible gait"),
        "{text}"
    );
    assert!(text.contains("scenario ok: PASS"), "{text}");
    assert!(text.contains("NOT as expected: fast"), "{text}");
    assert!(dir.join("out/fast/summary.md").exists() && dir.join("out/ok/index.html").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
