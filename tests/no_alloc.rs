//! The dynamics hot path does not touch the heap: a counting global allocator (per thread, so
//! the test harness's other threads do not interfere) sees no allocation during Newton–Euler,
//! the CRBA, the mass matrix by unit accelerations, the impact map and forward kinematics, in
//! `f64` and in dual numbers.

use gaitlab::dynamics::lagrange::mass_matrix_newton_euler;
use gaitlab::dynamics::{
    crba, crba_full, impact_map, inverse_dynamics, newton_euler, BaseMotion, Wrench,
};
use gaitlab::kinematics::forward_kinematics;
use gaitlab::model::{Robot, NJ};
use nalgebra::{SVector, Vector3};
use num_dual::{Derivative, DualSVec64};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of heap allocations `f` makes on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

fn state() -> ([f64; NJ], [f64; NJ], [f64; NJ]) {
    (
        std::array::from_fn(|i| 0.1 * i as f64 - 0.5),
        std::array::from_fn(|i| 0.3 * i as f64 - 1.5),
        std::array::from_fn(|i| 2.0 - 0.4 * i as f64),
    )
}

#[test]
fn counting_allocator_sees_allocations() {
    assert!(allocations(|| drop(black_box(vec![1u8; 10]))) >= 1);
}

#[test]
fn dynamics_does_not_allocate_in_f64() {
    let robot = Robot::spejbl();
    let (q, dq, ddq) = state();
    let swing = Wrench {
        force: Vector3::new(3.0, 0.5, -0.2),
        moment: Vector3::new(0.01, 0.02, -0.03),
    };
    let base = BaseMotion {
        omega: Vector3::new(0.1, -0.2, 0.3),
        domega: Vector3::new(1.0, 0.5, -0.5),
        dv: Vector3::new(0.2, 0.1, 0.0),
    };
    let checks: [(&str, &dyn Fn()); 7] = [
        ("inverse_dynamics", &|| {
            black_box(inverse_dynamics(&robot, black_box(&q), &dq, &ddq));
        }),
        ("newton_euler with base motion and swing wrench", &|| {
            black_box(newton_euler(
                &robot,
                &q,
                &dq,
                &ddq,
                &base,
                true,
                Some(&swing),
            ));
        }),
        ("crba", &|| {
            black_box(crba(&robot, black_box(&q)));
        }),
        ("crba_full", &|| {
            black_box(crba_full(&robot, black_box(&q)));
        }),
        ("mass_matrix_newton_euler", &|| {
            black_box(mass_matrix_newton_euler(&robot, black_box(&q)));
        }),
        ("impact_map", &|| {
            black_box(impact_map(&robot, black_box(&q), &dq).unwrap());
        }),
        ("forward_kinematics", &|| {
            black_box(forward_kinematics(&robot, black_box(&q)));
        }),
    ];
    for (name, f) in checks {
        f(); // warm up anything lazily initialised
        assert_eq!(allocations(f), 0, "{name} allocates");
    }
}

#[test]
fn dynamics_does_not_allocate_in_dual_numbers() {
    type D = DualSVec64<NJ>;
    let robot = Robot::spejbl();
    let (q, dq, ddq) = state();
    let qd: [D; NJ] = std::array::from_fn(|i| {
        D::new(
            q[i],
            Derivative::some(SVector::<f64, NJ>::from_fn(|k, _| (k == i) as u8 as f64)),
        )
    });
    let dqd = dq.map(D::from_re);
    let ddqd = ddq.map(D::from_re);
    let n = allocations(|| {
        black_box(inverse_dynamics(&robot, black_box(&qd), &dqd, &ddqd));
        black_box(crba(&robot, black_box(&qd)));
    });
    assert_eq!(n, 0, "dual-number dynamics allocates");
}

#[test]
fn the_gait_nlp_evaluation_does_not_allocate() {
    use gaitlab::gait::evaluation::GaitModel;
    use gaitlab::gait::initial::initial_guess;
    use gaitlab::gait::nlp::GaitProblem;
    use gaitlab::gait::GaitSettings;
    use gaitlab::optim::Problem;
    let robot = Robot::spejbl();
    let settings = GaitSettings::default();
    let p0 = initial_guess(&robot, &settings).unwrap();
    let mut problem = GaitProblem::new(GaitModel::new(robot, settings), Some(0.3), p0);
    let (n, m) = (problem.num_vars(), problem.num_ineq());
    let mut x = vec![0.0; n];
    problem.initial_point(&mut x);
    let (mut c, mut h) = (vec![0.0; m], vec![0.0; 1]);
    let (mut grad, mut jc, mut jh) = (vec![0.0; n], vec![0.0; m * n], vec![0.0; n]);
    let mut hess = vec![0.0; n * n];
    // Warm up once (nothing lazily allocated on the first call counts against the hot path).
    problem
        .eval_with_derivatives(&x, &mut c, &mut h, &mut grad, &mut jc, &mut jh)
        .unwrap();
    let values = allocations(|| {
        black_box(problem.eval(&x, &mut c, &mut h).unwrap());
    });
    let derivatives = allocations(|| {
        black_box(
            problem
                .eval_with_derivatives(&x, &mut c, &mut h, &mut grad, &mut jc, &mut jh)
                .unwrap(),
        );
        black_box(problem.objective_hessian(&mut hess));
    });
    assert_eq!(values, 0, "values allocate");
    assert_eq!(derivatives, 0, "derivatives allocate");
}

#[test]
fn the_refined_free_duration_nlp_does_not_allocate() {
    // Refinement rows (maxima located by golden section and Newton steps, corner velocities at
    // the ends) and T_s as the 44th variable keep the evaluation off the heap.
    use gaitlab::gait::constraints::{EndRow, PeakRow};
    use gaitlab::gait::evaluation::GaitModel;
    use gaitlab::gait::initial::initial_guess;
    use gaitlab::gait::nlp::GaitProblem;
    use gaitlab::gait::{GaitSettings, Layout};
    use gaitlab::optim::Problem;
    let robot = Robot::spejbl();
    let settings = GaitSettings::default();
    let p0 = initial_guess(&robot, &settings).unwrap();
    let peaks = [(26, 0.2, 0.6), (5, 0.0, 0.2), (47, 0.1, 0.4)].map(|(slot, lo, hi)| PeakRow {
        slot,
        lo,
        hi,
    });
    let ends = [EndRow {
        corner: 1,
        at_impact: true,
    }];
    let layout = Layout::refined(&settings, &peaks, &ends);
    let mut model = GaitModel::with_layout(robot, settings, layout);
    model.ts_bounds = Some((0.3, 1.0));
    let mut problem = GaitProblem::new(model, Some(0.3), p0);
    let (n, m) = (problem.num_vars(), problem.num_ineq());
    assert_eq!(n, 44);
    let mut x = vec![0.0; n];
    problem.initial_point(&mut x);
    let (mut c, mut h) = (vec![0.0; m], vec![0.0; 1]);
    let (mut grad, mut jc, mut jh) = (vec![0.0; n], vec![0.0; m * n], vec![0.0; n]);
    let mut hess = vec![0.0; n * n];
    problem
        .eval_with_derivatives(&x, &mut c, &mut h, &mut grad, &mut jc, &mut jh)
        .unwrap();
    let values = allocations(|| {
        black_box(problem.eval(&x, &mut c, &mut h).unwrap());
    });
    let derivatives = allocations(|| {
        black_box(
            problem
                .eval_with_derivatives(&x, &mut c, &mut h, &mut grad, &mut jc, &mut jh)
                .unwrap(),
        );
        black_box(problem.objective_hessian(&mut hess));
    });
    assert_eq!(values, 0, "values allocate");
    assert_eq!(derivatives, 0, "derivatives allocate");
}
