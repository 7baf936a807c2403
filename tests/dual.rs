//! The dynamics stay differentiable: Newton–Euler and the CRBA evaluated in num-dual dual
//! numbers give the same values as in `f64` and derivatives that match central finite
//! differences (the gait NLP takes its exact Jacobians through these functions).

use gaitlab::dynamics::{crba, inverse_dynamics};
use gaitlab::model::{Robot, NJ};
use nalgebra::SVector;
use num_dual::{Derivative, DualSVec64};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type D = DualSVec64<NJ>;

fn seeded(x: &[f64; NJ]) -> [D; NJ] {
    std::array::from_fn(|i| {
        D::new(
            x[i],
            Derivative::some(SVector::<f64, NJ>::from_fn(|k, _| (k == i) as u8 as f64)),
        )
    })
}

fn grad(d: &D) -> SVector<f64, NJ> {
    d.eps.0.unwrap_or_else(SVector::zeros)
}

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

#[test]
fn newton_euler_derivatives_match_finite_differences() {
    let robot = Robot::spejbl();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let h = 1e-6;
    let mut worst = 0.0f64;
    for _ in 0..10 {
        let q = random_vec(&mut rng, 1.0);
        let dq = random_vec(&mut rng, 3.0);
        let ddq = random_vec(&mut rng, 20.0);
        // Derivatives with respect to q, then with respect to q̇ (through ω and the Coriolis terms).
        for wrt in 0..2 {
            let (qd, dqd) = if wrt == 0 {
                (seeded(&q), dq.map(D::from_re))
            } else {
                (q.map(D::from_re), seeded(&dq))
            };
            let id = inverse_dynamics(&robot, &qd, &dqd, &ddq.map(D::from_re));
            let plain = inverse_dynamics(&robot, &q, &dq, &ddq);
            let scale = plain.tau.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
            for j in 0..NJ {
                assert!((id.tau[j].re - plain.tau[j]).abs() <= 1e-14 * scale);
            }
            for i in 0..NJ {
                let shifted = |s: f64| {
                    let (mut a, mut b) = (q, dq);
                    if wrt == 0 {
                        a[i] += s;
                    } else {
                        b[i] += s;
                    }
                    inverse_dynamics(&robot, &a, &b, &ddq)
                };
                let (p, m) = (shifted(h), shifted(-h));
                for j in 0..NJ {
                    let fd = (p.tau[j] - m.tau[j]) / (2.0 * h);
                    worst = worst.max((grad(&id.tau[j])[i] - fd).abs() / scale);
                }
                let fd = (p.reaction.force.x - m.reaction.force.x) / (2.0 * h);
                let sc = plain.reaction.force.norm();
                worst = worst.max((grad(&id.reaction.force.x)[i] - fd).abs() / sc);
            }
        }
    }
    println!("Newton–Euler dual vs central differences: worst {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn crba_derivatives_match_finite_differences() {
    let robot = Robot::spejbl();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let h = 1e-6;
    let mut worst = 0.0f64;
    for _ in 0..5 {
        let q = random_vec(&mut rng, 1.0);
        let d = crba(&robot, &seeded(&q));
        let plain = crba(&robot, &q);
        let scale = plain.abs().max();
        assert!((d.map(|x| x.re) - plain).abs().max() <= 1e-14 * scale);
        for i in 0..NJ {
            let (mut a, mut b) = (q, q);
            a[i] += h;
            b[i] -= h;
            let fd = (crba(&robot, &a) - crba(&robot, &b)) / (2.0 * h);
            for r in 0..NJ {
                for c in 0..NJ {
                    worst = worst.max((grad(&d[(r, c)])[i] - fd[(r, c)]).abs() / scale);
                }
            }
        }
    }
    println!("CRBA dual vs central differences: worst {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
}
