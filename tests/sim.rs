//! The rapier replay harness: the world matches the model's kinematics, standing still gives the
//! weight and a CoP under the centre of mass, the contact wrench closes the momentum balance,
//! the left-foot labelling mirrors the right, runs are bit-identical, and a short replay of a
//! synthetic reference completes. Measured numbers are printed
//! (`cargo test --release --test sim -- --nocapture`).

use gaitlab::dynamics::inverse_dynamics;
use gaitlab::kinematics::{center_of_mass, forward_kinematics, Frame};
use gaitlab::model::{Robot, NJ, NL};
use gaitlab::sim::frame::relabel;
use gaitlab::sim::world::{foot_link, LEFT, RIGHT};
use gaitlab::sim::{HoldPosture, Reference, Side, SimError, SimSettings, SimWorld, Sway};
use gaitlab::validate::{replay_and_compare, Validation};

/// A replay of `robot` compared with the same robot's model.
fn replay(
    robot: &Robot,
    reference: &dyn Reference,
    s: &SimSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Validation, SimError> {
    replay_and_compare(robot, robot, reference, s, progress)
}
use nalgebra::{Matrix3, Vector3};

/// A single-support posture on the right foot: slightly bent right leg, left foot lifted ~3 cm
/// with its sole flat, pelvis level, centre of mass above the sole centre (found by Newton on
/// the right ankle roll/hip roll pair and the ankle/hip pitch pair).
fn one_leg_posture(robot: &Robot) -> [f64; NJ] {
    one_leg_posture_at(robot, 0.0, 0.0)
}

/// The same with the centre of mass above (y, z) of R0.
fn one_leg_posture_at(robot: &Robot, y: f64, z: f64) -> [f64; NJ] {
    let build = |a: f64, b: f64| {
        let mut q = [0.0; NJ];
        q[0] = a; // ankle roll
        q[4] = -a; // hip roll keeps the pelvis level
        q[1] = 0.1 + b; // ankle pitch
        q[2] = -0.2; // knee (the right knee flexes negative)
        q[3] = 0.1 - b; // hip pitch: pitches sum to 0, torso upright
        q[8] = -0.6; // left hip pitch
        q[9] = 1.2; // left knee
        q[10] = -0.6; // left ankle pitch: sole flat
        q
    };
    let (mut a, mut b) = (0.0, 0.0);
    for _ in 0..20 {
        let c = center_of_mass(robot, &build(a, b));
        let h = 1e-7;
        let ca = center_of_mass(robot, &build(a + h, b));
        let cb = center_of_mass(robot, &build(a, b + h));
        let j = nalgebra::Matrix2::new(
            (ca.y - c.y) / h,
            (cb.y - c.y) / h,
            (ca.z - c.z) / h,
            (cb.z - c.z) / h,
        );
        let d = j.try_inverse().expect("invertible") * nalgebra::Vector2::new(c.y - y, c.z - z);
        a -= d.x;
        b -= d.y;
    }
    build(a, b)
}

/// A double-support posture symmetric under E (both feet flat on the ground), knees bent.
fn two_leg_posture(robot: &Robot, bend: f64) -> [f64; NJ] {
    let mut q = [0.0; NJ];
    q[1] = bend;
    q[2] = -2.0 * bend;
    q[3] = bend;
    for k in 0..6 {
        q[NJ - 1 - k] = robot.exchange_signs()[NJ - 1 - k] * q[k];
    }
    q
}

fn standing_settings(duration: f64) -> SimSettings {
    SimSettings {
        half_steps: 1,
        max_time: Some(duration),
        ..SimSettings::default()
    }
}

fn run(robot: &Robot, reference: &dyn gaitlab::sim::Reference, s: &SimSettings) -> Validation {
    replay(robot, reference, s, &mut |_, _| {}).expect("replay runs")
}

fn world_frame_of(side: Side, wf: &gaitlab::sim::WorldFrame) -> Frame<f64> {
    Frame {
        rot: wf.sole_rotation(side),
        pos: Vector3::zeros(),
    }
}

#[test]
fn world_matches_model_kinematics_and_inertia() {
    let robot = Robot::spejbl();
    let s = SimSettings::default();
    let q: [f64; NJ] = std::array::from_fn(|j| 0.3 * ((j as f64) * 1.7).sin());
    let dq: [f64; NJ] = std::array::from_fn(|j| 1.5 * ((j as f64) * 0.9 + 0.4).cos());
    let mut worst_pose = 0.0f64;
    let mut worst_vel = 0.0f64;
    for side in [Side::Right, Side::Left] {
        let mut sim = SimWorld::new(&robot, &s).unwrap();
        let sole = world_frame_of(side, &sim.frame);
        sim.set_state(side, &q, &dq, &sole).unwrap();
        let (qs, dqs) = sim.joint_state();
        for j in 0..NJ {
            assert!((qs[j] - q[j]).abs() < 1e-12 && (dqs[j] - dq[j]).abs() < 1e-12);
        }
        // Link frames against forward kinematics placed through the stance sole.
        let f = forward_kinematics(&robot, &q);
        let stance_in_r0 = if side == Side::Right {
            Frame::identity()
        } else {
            f[NL]
        };
        let inv = Frame {
            rot: stance_in_r0.rot.transpose(),
            pos: -(stance_in_r0.rot.transpose() * stance_in_r0.pos),
        };
        let t0 = sole.compose(&inv);
        for k in 0..NL {
            let want = t0.compose(&f[k]);
            let got = sim.link_frame(k);
            worst_pose = worst_pose
                .max((want.pos - got.pos).norm())
                .max((want.rot - got.rot).abs().max());
        }
        let got_sole = sim.sole_frame(side);
        assert!((got_sole.pos - sole.pos).norm() < 1e-12);
        assert!((got_sole.rot - sole.rot).abs().max() < 1e-12);
        // The stance foot is at rest.
        let (v, w) = sim.link_twist(foot_link(side));
        worst_vel = worst_vel.max(v.norm()).max(w.norm());
        // The full inertia tensor survives rapier's principal-axes form.
        for k in 0..NL {
            let mp = sim.world.bodies[sim.bodies[k]]
                .mass_properties()
                .local_mprops;
            let d = mp.principal_inertia();
            let r = glam_rot(mp.principal_inertia_local_frame);
            let i = r * Matrix3::from_diagonal(&Vector3::new(d.x, d.y, d.z)) * r.transpose();
            let err = (i - robot.links[k].inertia).abs().max();
            if err > 1e-9 {
                println!(
                    "link {k}: principal {d:?} frame {:?}\n{i}",
                    mp.principal_inertia_local_frame
                );
            }
            assert!(err < 1e-12 * 1e3, "link {k}: inertia off by {err}");
            assert!((mp.mass() - robot.links[k].mass).abs() < 1e-12);
            assert!(mp.local_com.length() < 1e-15);
        }
    }
    println!("world vs FK: pose {worst_pose:.2e}, stance foot speed {worst_vel:.2e}");
    assert!(worst_pose < 1e-9, "{worst_pose}");
    assert!(worst_vel < 1e-9, "{worst_vel}");
}

fn glam_rot(q: rapier3d_f64::math::Rotation) -> Matrix3<f64> {
    let m = rapier3d_f64::math::Matrix::from_quat(q);
    Matrix3::new(
        m.x_axis.x, m.y_axis.x, m.z_axis.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, m.x_axis.z,
        m.y_axis.z, m.z_axis.z,
    )
}

/// Standing checks shared by the right- and left-foot runs. Returns (worst normal error/W,
/// worst CoP–COM distance in m, worst momentum-balance residual/W).
fn standing_checks(robot: &Robot, res: &Validation, skip: usize) -> (f64, f64, f64) {
    let w = robot.weight();
    let up = gaitlab::sim::WorldFrame::new(robot.gravity).up();
    let g = gaitlab::sim::WorldFrame::new(robot.gravity).gravity;
    let m = robot.total_mass();
    let dt = res.replay.settings.dt;
    let (mut fn_err, mut cop_err, mut mom_err) = (0.0f64, 0.0f64, 0.0f64);
    for (n, (r, c)) in res
        .replay
        .records
        .iter()
        .zip(&res.comparison.steps)
        .enumerate()
    {
        if n < skip {
            continue;
        }
        let f = r.feet[RIGHT].force + r.feet[LEFT].force;
        fn_err = fn_err.max((f.dot(&up) - w).abs() / w);
        let mf = r.model_frame();
        let com = mf.point(&r.com);
        let cop = c.view.cop[0].expect("stance foot loaded");
        cop_err = cop_err.max(((cop.0 - com.y).powi(2) + (cop.1 - com.z).powi(2)).sqrt());
        let dp = (r.momentum - res.replay.records[n - 1].momentum) / dt;
        mom_err = mom_err.max((dp - (f + g * m)).norm() / w);
    }
    (fn_err, cop_err, mom_err)
}

#[test]
fn standing_on_the_right_foot_carries_the_weight_under_the_com() {
    let robot = Robot::spejbl();
    let q = one_leg_posture(&robot);
    let reference = HoldPosture::new(&robot, q, 0.5);
    let res = run(&robot, &reference, &standing_settings(0.5));
    assert!(!res.replay.fell, "{:?}", res.replay.fall_reason);
    let (fn_err, cop_err, mom_err) = standing_checks(&robot, &res, 50);
    let m = &res.comparison.metrics;
    println!(
        "standing right: |ΣFn − W|/W ≤ {fn_err:.2e}, |CoP − COM| ≤ {:.3} mm, momentum residual \
         ≤ {mom_err:.2e} W; model vs sim: normal rms {:.2e} W, CoP rms {:.3} mm, torque rms {:.2e} \
         N·m, tracking {:.2e} rad, slip {:.4} mm, tilt {:.4}°",
        cop_err * 1e3,
        m.normal_force_rms_frac_weight.unwrap(),
        m.cop_rms_mm.unwrap(),
        m.torque_rms_nm.unwrap(),
        m.tracking_rms_rad.unwrap(),
        m.stance_slip_max_mm.unwrap(),
        m.stance_tilt_max_deg.unwrap(),
    );
    assert!(fn_err < 1e-3, "normal force error {fn_err}");
    assert!(cop_err < 1e-3, "CoP–COM {cop_err}");
    assert!(mom_err < 1e-3, "momentum balance {mom_err}");
    // The swing foot never touched.
    assert!(res.replay.records.iter().all(|r| !r.feet[LEFT].touching()));
}

#[test]
fn standing_on_the_left_foot_mirrors_the_right() {
    let robot = Robot::spejbl();
    // Centre of mass 10 mm to the outside and 15 mm forward of the sole centre, so that a
    // wrongly mirrored lateral axis would show.
    let q = one_leg_posture_at(&robot, 0.010, 0.015);
    let reference = HoldPosture::new(&robot, q, 0.3);
    let right = run(&robot, &reference, &standing_settings(0.3));
    let left = run(
        &robot,
        &reference,
        &SimSettings {
            first_stance: Side::Left,
            ..standing_settings(0.3)
        },
    );
    assert!(!left.replay.fell, "{:?}", left.replay.fall_reason);
    assert_eq!(right.replay.records.len(), left.replay.records.len());
    let (fn_err, cop_err, mom_err) = standing_checks(&robot, &left, 50);
    println!("standing left: |ΣFn − W|/W ≤ {fn_err:.2e}, |CoP − COM| ≤ {:.3} mm, momentum ≤ {mom_err:.2e} W", cop_err * 1e3);
    assert!(fn_err < 1e-3 && cop_err < 1e-3 && mom_err < 1e-3);
    // Physical left-stance joints are E · model joints.
    let r0 = &left.replay.records[0];
    let back = relabel(&robot, Side::Left, &r0.q_ref);
    for j in 0..NJ {
        assert!((back[j] - q[j]).abs() < 1e-12);
    }
    // In the model convention the two runs agree.
    let w = robot.weight();
    let (mut df, mut dm, mut dc, mut dq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (a, b) in right
        .comparison
        .steps
        .iter()
        .zip(&left.comparison.steps)
        .skip(50)
    {
        df = df.max((a.view.stance.force - b.view.stance.force).norm() / w);
        dm = dm.max((a.view.stance.moment - b.view.stance.moment).norm());
        let (ca, cb) = (a.view.cop[0].unwrap(), b.view.cop[0].unwrap());
        dc = dc.max(((ca.0 - cb.0).powi(2) + (ca.1 - cb.1).powi(2)).sqrt());
        for j in 0..NJ {
            dq = dq.max((a.view.q[j] - b.view.q[j]).abs());
        }
    }
    // And the mirrored numbers have the right sign: the stance force is up (+x) in both, and
    // the CoP's lateral coordinate is the same (not flipped).
    let (a, b) = (
        &right.comparison.steps[100].view,
        &left.comparison.steps[100].view,
    );
    println!(
        "right vs left (model frame): ΔF ≤ {df:.2e} W, ΔM ≤ {dm:.2e} N·m, ΔCoP ≤ {:.2e} mm, Δq ≤ \
         {dq:.2e} rad; CoP right {:?}, left {:?}",
        dc * 1e3,
        a.cop[0],
        b.cop[0]
    );
    assert!(a.stance.force.x > 0.9 * w && b.stance.force.x > 0.9 * w);
    for cop in [a.cop[0].unwrap(), b.cop[0].unwrap()] {
        assert!(
            (cop.0 - 0.010).abs() < 5e-4 && (cop.1 - 0.015).abs() < 5e-4,
            "{cop:?}"
        );
    }
    // The residual differences are a slow whole-body sway that rapier's (not mirror-symmetric)
    // contact solver excites slightly differently on the two feet.
    assert!(df < 2e-3 && dm < 2e-2 && dc < 1e-3 && dq < 1e-4);
}

#[test]
fn model_matches_simulation_when_standing() {
    let robot = Robot::spejbl();
    let q = one_leg_posture(&robot);
    let reference = HoldPosture::new(&robot, q, 0.3);
    let res = run(&robot, &reference, &standing_settings(0.3));
    let m = &res.comparison.metrics;
    assert!(m.normal_force_rms_frac_weight.unwrap() < 1e-3);
    assert!(m.plan_normal_force_rms_frac_weight.unwrap() < 1e-3);
    assert!(m.cop_rms_mm.unwrap() < 1.0);
    assert!(m.plan_cop_rms_mm.unwrap() < 1.0);
    // Applied torques equal gravity compensation.
    let id = inverse_dynamics(&robot, &q, &[0.0; NJ], &[0.0; NJ]);
    let last = res.comparison.steps.last().unwrap();
    for j in 0..NJ {
        assert!(
            (last.view.tau[j] - id.tau[j]).abs() < 1e-2,
            "joint {}",
            j + 1
        );
    }
}

#[test]
fn the_same_run_twice_is_bit_identical() {
    let robot = Robot::spejbl();
    let q = two_leg_posture(&robot, 0.2);
    let mut amp = [0.0; NJ];
    amp[2] = -0.2;
    amp[NJ - 3] = robot.exchange_signs()[NJ - 3] * -0.2;
    let reference = Sway::new(&robot, q, amp, 0.2);
    let s = SimSettings {
        half_steps: 2,
        ..SimSettings::default()
    };
    let a = run(&robot, &reference, &s);
    let b = run(&robot, &reference, &s);
    assert_eq!(a.timeseries_csv(), b.timeseries_csv());
    assert_eq!(a.summary_json(), b.summary_json());
}

#[test]
fn a_synthetic_double_support_sway_replays_without_falling() {
    let robot = Robot::spejbl();
    let q = two_leg_posture(&robot, 0.2);
    let mut amp = [0.0; NJ];
    // Bend the knees a little more and come back, symmetric in both legs.
    amp[1] = 0.1;
    amp[2] = -0.2;
    amp[3] = 0.1;
    for k in 0..6 {
        amp[NJ - 1 - k] = robot.exchange_signs()[NJ - 1 - k] * amp[k];
    }
    let reference = Sway::new(&robot, q, amp, 0.4);
    let s = SimSettings {
        half_steps: 3,
        ..SimSettings::default()
    };
    let mut calls = 0usize;
    let res = replay(&robot, &reference, &s, &mut |_, _| calls += 1).unwrap();
    let m = &res.comparison.metrics;
    println!(
        "sway: {} half steps, fell {:?}, tracking {:.2e} rad, pd share {:.3}, slip {:.3} mm, \
         model-vs-sim normal rms {:.2e} W",
        res.replay.half_steps_completed,
        res.replay.fall_reason,
        m.tracking_rms_rad.unwrap(),
        m.pd_torque_share.unwrap(),
        m.stance_slip_max_mm.unwrap(),
        m.normal_force_rms_frac_weight.unwrap()
    );
    assert!(!res.replay.fell, "{:?}", res.replay.fall_reason);
    assert_eq!(res.replay.half_steps_completed, 3);
    assert_eq!(calls, res.replay.records.len());
    assert!(res.replay.touchdowns.iter().all(|t| t.double_support));
    // The stance alternates: R, L, R (the final hold keeps the last half step's labelling).
    for (h, side) in [(0, Side::Right), (1, Side::Left), (2, Side::Right)] {
        assert!(res
            .replay
            .records
            .iter()
            .filter(|r| r.half_step == h)
            .all(|r| r.stance == side));
    }
    // Outputs.
    let dir = std::env::temp_dir().join(format!("gaitlab-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    res.write_timeseries_csv(&dir.join("ts.csv")).unwrap();
    res.write_summary_json(&dir.join("summary.json")).unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["half_steps_completed"], 3);
    assert_eq!(v["fell"], false);
    assert!(v["metrics"]["tracking_rms_rad"].is_number());
    let csv = std::fs::read_to_string(dir.join("ts.csv")).unwrap();
    assert_eq!(csv.lines().count(), res.replay.records.len() + 1);
    let columns = csv.lines().next().unwrap().split(',').count();
    assert!(csv.lines().all(|l| l.split(',').count() == columns));
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    assert!(!dir.join("ts.csv.tmp").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_settings_and_references_are_errors() {
    let robot = Robot::spejbl();
    let reference = HoldPosture::new(&robot, [0.0; NJ], 0.1);
    for s in [
        SimSettings {
            dt: 0.0,
            ..SimSettings::default()
        },
        SimSettings {
            dt: f64::NAN,
            ..SimSettings::default()
        },
        SimSettings::default().with_gains(0.0, 1.0),
        SimSettings {
            solver_iterations: 0,
            ..SimSettings::default()
        },
    ] {
        assert!(matches!(
            replay(&robot, &reference, &s, &mut |_, _| {}),
            Err(SimError::Settings { .. })
        ));
    }
    let bad = HoldPosture::new(&robot, [f64::NAN; NJ], 0.1);
    assert!(matches!(
        replay(&robot, &bad, &SimSettings::default(), &mut |_, _| {}),
        Err(SimError::Reference(_))
    ));
}

#[test]
fn a_fall_is_reported_not_an_error() {
    let robot = Robot::spejbl();
    // Standing on the right foot leaning right, the centre of mass far outside the sole on the
    // side where no foot can catch it: tips over.
    let mut q = one_leg_posture(&robot);
    q[0] += 0.6;
    let reference = HoldPosture::new(&robot, q, 2.0);
    let s = SimSettings {
        half_steps: 1,
        max_time: Some(3.0),
        ..SimSettings::default().with_gains(30.0, 1.0)
    };
    let res = run(&robot, &reference, &s);
    println!(
        "fall: {:?} after {} steps",
        res.replay.fall_reason,
        res.replay.records.len()
    );
    assert!(res.replay.fell);
    assert!(res.replay.records.iter().all(|r| r.is_finite()));
}

/// The swing foot of the one-leg posture comes down flat and lands at T_s with a downward
/// speed (a cubic in time with a non-zero end rate), then the landing posture is held.
struct Landing {
    robot: Robot,
    q_a: [f64; NJ],
    q_b: [f64; NJ],
    ts: f64,
    end_rate: f64,
}

impl Landing {
    fn new(robot: &Robot, ts: f64) -> Self {
        let q_a = one_leg_posture(robot);
        // Fold factor λ of the left leg (hip −0.6λ, knee 1.2λ, ankle −0.6λ) that puts the left
        // sole on the ground (bisection on the sole height).
        let with = |l: f64| {
            let mut q = q_a;
            q[8] = -0.6 * l;
            q[9] = 1.2 * l;
            q[10] = -0.6 * l;
            q
        };
        let h = |l: f64| forward_kinematics(robot, &with(l))[NL].pos.x;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if h(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Landing {
            robot: robot.clone(),
            q_a,
            q_b: with(0.5 * (lo + hi)),
            ts,
            end_rate: 1.5,
        }
    }
}

impl gaitlab::sim::Reference for Landing {
    fn ts(&self) -> f64 {
        self.ts
    }
    fn sample(&self, t: f64) -> gaitlab::sim::RefSample {
        let tau = (t / self.ts).clamp(0.0, 1.0);
        let (a, b) = (3.0 - self.end_rate, self.end_rate - 2.0);
        let s = a * tau * tau + b * tau * tau * tau;
        let ds = (2.0 * a * tau + 3.0 * b * tau * tau) / self.ts;
        let dds = (2.0 * a + 6.0 * b * tau) / (self.ts * self.ts);
        let d: [f64; NJ] = std::array::from_fn(|j| self.q_b[j] - self.q_a[j]);
        gaitlab::sim::reference::sample_from_motion(
            &self.robot,
            std::array::from_fn(|j| self.q_a[j] + d[j] * s),
            std::array::from_fn(|j| d[j] * ds),
            std::array::from_fn(|j| d[j] * dds),
        )
    }
    fn impact(&self) -> gaitlab::sim::PlannedImpact {
        let s = self.sample(self.ts);
        let i = gaitlab::dynamics::impact_map(&self.robot, &s.q, &s.dq).unwrap();
        gaitlab::sim::PlannedImpact {
            dq_minus: s.dq,
            dq_plus: i.dq_plus,
            impulse: i.impulse,
        }
    }
}

#[test]
fn a_landing_swing_foot_is_detected_and_its_impact_compared() {
    let robot = Robot::spejbl();
    let reference = Landing::new(&robot, 0.3);
    let s = SimSettings {
        half_steps: 1,
        ..SimSettings::default()
    };
    let res = run(&robot, &reference, &s);
    assert!(!res.replay.fell, "{:?}", res.replay.fall_reason);
    assert_eq!(res.replay.half_steps_completed, 1);
    let td = res.replay.touchdowns[0];
    assert!(!td.double_support);
    assert_eq!(res.comparison.impacts.len(), 1);
    let imp = &res.comparison.impacts[0];
    let pred = imp.predicted.unwrap().impulse;
    let m = &res.comparison.metrics;
    println!(
        "landing at t = {:.3} s (T_s = 0.3): impulse sim {:?} N·s, predicted {:?} N·s; velocity \
         jump rel err {:.3}, impulse rel err {:.3} (plan: {:.3}, {:.3}); continuous phase: normal \
         rms {:?} W, CoP rms {:?} mm, moving-base normal rms {:?} W",
        td.t_half,
        imp.measured.impulse.force.as_slice(),
        pred.force.as_slice(),
        m.impact_velocity_jump_rel_err.unwrap(),
        m.impact_impulse_rel_err.unwrap(),
        m.plan_impact_velocity_jump_rel_err.unwrap(),
        m.plan_impact_impulse_rel_err.unwrap(),
        m.normal_force_rms_frac_weight,
        m.cop_rms_mm,
        m.mb_normal_force_rms_frac_weight,
    );
    println!(
        "  raw window: velocity jump rel err {:.3}, impulse rel err {:.3}; old stance normal \
         impulse {:.4} N·s; t_c {:.2} ms",
        imp.velocity_jump_rel_err_raw.unwrap(),
        imp.impulse_rel_err_raw.unwrap(),
        imp.measured.old_stance_impulse.force.x,
        imp.measured.t_impact * 1e3
    );
    // The normal impulse is upward in the model frame, and both errors are within the floor
    // measured at this step on the planned walk: README's dt table, dt = 1 ms (the default
    // here), impact_impulse_rel_err 0.187 and impact_velocity_jump_rel_err 0.218 (worst of ten
    // impacts). Measured here: 0.091 and 0.092.
    assert!(imp.measured.impulse.force.x > 0.0 && pred.force.x > 0.0);
    let (ie, vj) = (
        m.impact_impulse_rel_err.unwrap(),
        m.impact_velocity_jump_rel_err.unwrap(),
    );
    assert!(
        ie <= 0.19,
        "impulse rel err {ie} above the 1 ms floor 0.187"
    );
    assert!(
        vj <= 0.22,
        "velocity jump rel err {vj} above the 1 ms floor 0.218"
    );
}

/// Regression test of the impact measurement: the single-support posture lands its swing foot
/// flat on the ground at T_s (this is also the run's LAST touchdown, measured in the tail after
/// it, with the passive controller), at two landing speeds; the measured velocity jump and
/// impulse (extrapolated to the impact instant, see `gaitlab::validate::impact`) agree with
/// `impact_map` on the measured pre-impact state. Measured at dt = 0.1 ms (end rate 1.5 / 3):
/// jump 0.135 / 0.098, impulse 0.022 / 0.016 relative error, old stance foot's impulsive normal
/// 0.020 / 0.002 of the predicted; tolerances ~1.5–3× margin. (The jump is the looser one here:
/// after the last touchdown the passive controller applies the next half step's feed-forward,
/// which for this non-cyclic reference is its own start mirrored — a posture the robot is not
/// in — and the post-impact fit sees its accelerations. On the planned gait, where the next half
/// step is the real one, the last touchdown measures like the others.)
#[test]
fn a_controlled_landing_matches_the_impact_map() {
    let robot = Robot::spejbl();
    for end_rate in [1.5, 3.0] {
        let reference = Landing {
            end_rate,
            ..Landing::new(&robot, 0.3)
        };
        let s = SimSettings {
            half_steps: 1,
            ..SimSettings::default().with_dt(1e-4)
        };
        let res = run(&robot, &reference, &s);
        assert!(!res.replay.fell, "{:?}", res.replay.fall_reason);
        let imp = &res.comparison.impacts[0];
        let m = &res.comparison.metrics;
        let (vj, ie) = (
            imp.velocity_jump_rel_err.unwrap(),
            imp.impulse_rel_err.unwrap(),
        );
        let old = m.impact_old_stance_normal_frac.unwrap();
        println!(
            "end rate {end_rate}: jump rel err {vj:.3} (raw {:.3}), impulse rel err {ie:.3} (raw \
             {:.3}), old stance impulsive normal {old:.3} of the predicted, t_c {:.2} ms, \
             predicted normal impulse {:.4} N·s",
            imp.velocity_jump_rel_err_raw.unwrap(),
            imp.impulse_rel_err_raw.unwrap(),
            imp.measured.t_impact * 1e3,
            imp.predicted.unwrap().impulse.force.x
        );
        assert!(vj < 0.2, "velocity jump rel err {vj}");
        assert!(ie < 0.05, "impulse rel err {ie}");
        assert!(old.abs() < 0.1, "old stance impulse {old}");
    }
}

/// rapier's own books while walking: the mean vertical residual of its momentum balance,
/// (p_n − p_{n−1})/dt − (ΣF_contact + M g), over the tracked steps of three half steps of the
/// default gait (the passive impact windows and the first 50 ms left out), as a fraction of the
/// weight. It is the simulator's, not the model's: no model enters it. It shrinks with the step
/// and is the floor of the moving-base normal-force error (the README's detection table: a 1 %
/// shin mass on SPEJBL moves that force by less than twice this bias). Printed with
/// `cargo test --release --test sim -- --nocapture walking_momentum`.
#[test]
fn walking_momentum_balance_residual_shrinks_with_the_step() {
    use gaitlab::plan::reference::PlannedGait;
    use gaitlab::plan::{optimize, PlanRequest};
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
    let gait = PlannedGait::from_plan(&robot, &plan);
    let mut residuals = Vec::new();
    for dt in [2e-4, 1e-4, 5e-5] {
        let settings = SimSettings {
            half_steps: 3,
            ..SimSettings::default()
        }
        .with_dt(dt);
        let r = gaitlab::sim::replay(&gait.robot, &gait, &settings, &mut |_, _| {}).unwrap();
        assert!(!r.fell, "dt {dt}: {:?}", r.fall_reason);
        let w = r.weight;
        let mass = w / robot.gravity;
        let (mut sum, mut n) = (0.0, 0usize);
        for pair in r.records.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if a.dt != dt || b.dt != dt || b.t < 0.05 || b.passive {
                continue;
            }
            let up = -b.gravity.normalize();
            let f = b.feet[0].force + b.feet[1].force + b.gravity * mass;
            sum += ((b.momentum - a.momentum) / b.dt - f).dot(&up) / w;
            n += 1;
        }
        let mean = sum / n as f64;
        println!("walking, dt {dt} s: mean vertical momentum residual {mean:.3e} W over {n} steps");
        residuals.push(mean.abs());
    }
    // Below the standing test's 1e-3 W bound at every step, and smaller at each halving.
    assert!(residuals.iter().all(|&x| x < 1e-3), "{residuals:?}");
    assert!(residuals.windows(2).all(|p| p[1] < p[0]), "{residuals:?}");
}
