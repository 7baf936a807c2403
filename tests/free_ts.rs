//! T_s as a variable (issue 10): the derivatives in T_s are exact (dual numbers against central
//! differences), the peak rows' derivatives too, and optimising T_s with the parameters can
//! only lower J below the fixed-T_s optimum it starts from.

use gaitlab::gait::constraints::{EndRow, PeakRow};
use gaitlab::gait::evaluation::GaitModel;
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::nlp::{GaitProblem, Objective};
use gaitlab::gait::{ConstraintSet, GaitSettings, Layout, NP};
use gaitlab::model::Robot;
use gaitlab::optim::{check_derivatives, Problem};
use gaitlab::plan::{optimize, PlanRequest};

fn problem(objective: Objective, speed: Option<f64>, refined: bool) -> GaitProblem {
    let robot = Robot::spejbl();
    let settings = GaitSettings {
        constraints: ConstraintSet::Paper,
        ..GaitSettings::default()
    };
    let p = initial_guess(&robot, &settings).unwrap();
    // Refinement rows of both kinds: maxima over brackets, and corner velocities at the ends.
    let peaks: Vec<PeakRow> = if refined {
        [
            (2, 0.05, 0.3),
            (30, 0.2, 0.5),
            (46, 0.3, 0.7),
            (40, 0.1, 0.4),
        ]
        .iter()
        .map(|&(slot, lo, hi)| PeakRow { slot, lo, hi })
        .collect()
    } else {
        Vec::new()
    };
    let ends = if refined {
        vec![
            EndRow {
                corner: 2,
                at_impact: true,
            },
            EndRow {
                corner: 3,
                at_impact: false,
            },
        ]
    } else {
        Vec::new()
    };
    let layout = Layout::refined(&settings, &peaks, &ends);
    let mut model = GaitModel::with_layout(robot, settings, layout);
    model.ts_bounds = Some((0.3, 1.0));
    GaitProblem::with_objective(model, speed, p, objective)
}

#[test]
fn derivatives_in_ts_are_exact() {
    for (objective, speed, refined) in [
        (Objective::Criterion, None, false),
        (Objective::Criterion, Some(0.4), true),
        (Objective::MaxSpeed, None, true),
    ] {
        let mut pb = problem(objective, speed, refined);
        assert_eq!(pb.num_vars(), NP + 1);
        let mut x = vec![0.0; pb.num_vars()];
        pb.initial_point(&mut x);
        let check = check_derivatives(&mut pb, &x, 1e-6).unwrap();
        println!(
            "{objective:?} speed {speed:?} refined {refined}: worst {:.2e} at {} ({} vs {})",
            check.max_rel_error, check.location, check.analytic, check.numeric
        );
        assert!(check.max_rel_error < 1e-5, "{check:?}");
    }
}

#[test]
fn freeing_ts_lowers_the_criterion() {
    let robot = Robot::spejbl();
    let fixed = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
    let free = optimize(
        &robot,
        &PlanRequest {
            ts_bounds: Some((0.3, 1.0)),
            start: Some(fixed.evaluation.params),
            ..PlanRequest::default()
        },
        &mut |_| {},
    )
    .unwrap();
    println!(
        "fixed T_s 0.58 s: J {:.5}; free: T_s {:.4} s, J {:.5}, v {:.4} m/s",
        fixed.evaluation.criterion,
        free.evaluation.ts,
        free.evaluation.criterion,
        free.evaluation.speed
    );
    assert!(free.status.is_feasible(), "{}", free.status);
    // A superset of the fixed problem, started from its optimum.
    assert!(free.evaluation.criterion <= fixed.evaluation.criterion + 1e-9);
    assert!((0.3..=1.0).contains(&free.evaluation.ts));
    // The gait file records the optimal T_s, and its settings replay it.
    assert_eq!(free.record.ts, free.evaluation.ts);
    assert_eq!(free.record.settings.ts, free.evaluation.ts);
    assert_eq!(
        free.record.solver.as_ref().unwrap().ts_bounds,
        Some([0.3, 1.0])
    );
}
