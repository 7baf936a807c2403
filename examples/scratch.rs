use gaitlab::gait::{evaluate, evaluation::GaitModel, initial::initial_guess, GaitSettings};
use gaitlab::model::Robot;
fn main() {
    let robot = Robot::spejbl();
    let s = GaitSettings::default();
    let p = initial_guess(&robot, &s).unwrap();
    println!("{:?}", &p[36..]);
    let m = GaitModel::new(robot.clone(), s);
    let ev = evaluate(&m, &p).unwrap();
    println!(
        "J={} d={} v={} maxviol={} rows={}",
        ev.criterion,
        ev.step_length,
        ev.speed,
        ev.max_violation,
        ev.g.len()
    );
    for w in &ev.worst {
        println!(
            "{:20} {:10.4} {}",
            w.family.key(),
            w.value,
            w.row.describe()
        );
    }
    println!("qi {:?}", ev.half_step.q_i);
    println!("dqi {:?}", ev.half_step.dq_i);
    println!(
        "impulse {:?} v0 {:?} w0 {:?}",
        ev.half_step.impact.impulse, ev.half_step.impact.v0, ev.half_step.impact.w0
    );
    let t = std::time::Instant::now();
    let mut g = vec![0.0; m.rows()];
    for _ in 0..1000 {
        m.values(&p, &mut g).unwrap();
    }
    println!("eval {:?}", t.elapsed() / 1000);
    let mut grad = vec![0.0; 43];
    let mut jac = vec![0.0; m.rows() * 43];
    let t = std::time::Instant::now();
    for _ in 0..20 {
        m.values_and_derivatives(&p, &mut g, &mut grad, &mut jac)
            .unwrap();
    }
    println!("jac {:?}", t.elapsed() / 20);
    // FD check of gradient
    let (j0, _) = m.values(&p, &mut g).unwrap();
    let g0 = g.clone();
    let mut worst: f64 = 0.0;
    for k in 0..43 {
        let mut pp = p;
        let h = 1e-6;
        pp[k] += h;
        let mut g1 = vec![0.0; m.rows()];
        let (j1, _) = m.values(&pp, &mut g1).unwrap();
        let mut pm = p;
        pm[k] -= h;
        let mut g2 = vec![0.0; m.rows()];
        let (j2, _) = m.values(&pm, &mut g2).unwrap();
        let fd = (j1 - j2) / (2.0 * h);
        worst = worst.max((fd - grad[k]).abs() / (1.0 + grad[k].abs()));
        for i in 0..g1.len() {
            let fd = (g1[i] - g2[i]) / (2.0 * h);
            let e = (fd - jac[i * 43 + k]).abs() / (1.0 + fd.abs());
            if e > 1e-4 {
                println!(
                    "row {} param {} fd {} ad {}",
                    m.layout.rows[i].describe(),
                    k,
                    fd,
                    jac[i * 43 + k]
                );
            }
            worst = worst.max(e);
        }
    }
    println!("worst deriv mismatch {worst:e} j0 {j0}");
    let _ = g0;
}
