//! The replay harness's speed: `sim/half_step` replays one half step (0.58 s) of the optimal
//! SPEJBL gait at the default settings (dt = 1 ms, 1 substep) — world construction, stepping,
//! contact measurement and the model comparison included; target ≤ 29 ms (20× real time).
//! `sim/half_step_double_support` replays 0.58 s of a swaying double-support posture (both feet
//! in contact, the most contact points); `sim/half_step_4_substeps` is that with 4 substeps
//! (rapier's default); `sim/step` is one bare rapier step of the standing robot.
//! `sim/walk_fine_impacts` and `sim/walk_fixed_step` replay four half steps of the optimal gait
//! with the impact windows at the fine step (the default) and at the fixed 1 ms step: their
//! ratio is the cost of resolving the impacts; `sim/link_contacts` is the link-shape distances
//! measured on those four half steps' records.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::model::{Robot, NJ};
use gaitlab::sim::{Side, SimSettings, SimWorld, Sway};
use gaitlab::validate::replay_and_compare;
use std::hint::black_box;

/// Both feet flat, knees bent, symmetric under the leg exchange.
fn two_leg_posture(robot: &Robot) -> [f64; NJ] {
    let mut q = [0.0; NJ];
    q[1] = 0.2;
    q[2] = -0.4;
    q[3] = 0.2;
    for k in 0..6 {
        q[NJ - 1 - k] = robot.exchange_signs()[NJ - 1 - k] * q[k];
    }
    q
}

fn bench(c: &mut Criterion) {
    let robot = Robot::spejbl();
    let q = two_leg_posture(&robot);
    let mut amp = [0.0; NJ];
    amp[2] = -0.1;
    amp[NJ - 3] = robot.exchange_signs()[NJ - 3] * -0.1;
    let reference = Sway::new(&robot, q, amp, 0.58);
    let settings = SimSettings {
        half_steps: 1,
        max_time: Some(0.58),
        ..SimSettings::default()
    };
    let plan = gaitlab::plan::optimize(&robot, &gaitlab::plan::PlanRequest::default(), &mut |_| {})
        .expect("plan");
    let gait = gaitlab::plan::reference::PlannedGait::from_plan(&robot, &plan);
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    // Four half steps of the optimal gait (four impacts), with the impact windows at the fine
    // step (the default, `impact_dt` = 0.05 ms) and at the fixed 1 ms step (`impact_dt = dt`):
    // the cost of resolving the impacts.
    let walk = SimSettings {
        half_steps: 4,
        ..SimSettings::default()
    };
    let fixed = walk.clone().fixed_step();
    for (name, st) in [("walk_fine_impacts", &walk), ("walk_fixed_step", &fixed)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let r =
                    replay_and_compare(&robot, &robot, &gait, st, &mut |_, _| {}).expect("replay");
                black_box(r.replay.records.len())
            })
        });
    }
    // The link-shape distances over the records of four half steps (the replay measures them
    // on every record).
    let records = replay_and_compare(&robot, &robot, &gait, &walk, &mut |_, _| {})
        .expect("replay")
        .replay
        .records;
    g.bench_function("link_contacts", |b| {
        b.iter(|| black_box(gaitlab::sim::measure::link_contacts(&robot, &records).min_clearance))
    });
    g.bench_function("half_step", |b| {
        b.iter(|| {
            let r = replay_and_compare(&robot, &robot, &gait, &settings, &mut |_, _| {})
                .expect("replay");
            black_box(r.replay.records.len())
        })
    });
    g.bench_function("half_step_double_support", |b| {
        b.iter(|| {
            let r = replay_and_compare(&robot, &robot, &reference, &settings, &mut |_, _| {})
                .expect("replay");
            black_box(r.replay.records.len())
        })
    });
    let four = SimSettings {
        solver_iterations: 4,
        ..settings.clone()
    };
    g.bench_function("half_step_4_substeps", |b| {
        b.iter(|| {
            let r = replay_and_compare(&robot, &robot, &reference, &four, &mut |_, _| {})
                .expect("replay");
            black_box(r.replay.records.len())
        })
    });
    let mut sim = SimWorld::new(&robot, &settings).expect("world");
    let sole = gaitlab::kinematics::Frame {
        rot: sim.frame.sole_rotation(Side::Right),
        pos: nalgebra::Vector3::zeros(),
    };
    sim.set_state(Side::Right, &q, &[0.0; NJ], &sole)
        .expect("state");
    let tau = gaitlab::dynamics::inverse_dynamics(&robot, &q, &[0.0; NJ], &[0.0; NJ]).tau;
    sim.set_targets(&q, &[0.0; NJ], &tau);
    g.sample_size(30);
    g.bench_function("step", |b| b.iter(|| sim.step()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
