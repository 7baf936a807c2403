//! What is measured at each step, and its view in the model's convention of the step's half step.
//!
//! [`StepRecord`] holds the raw measurement: physical joint labelling, world axes. [`ModelView`]
//! maps it into the model frame R0 of its half step (mirrored for a left-foot stance) and into
//! the model's joint labelling (E for a left-foot stance), with the model's reduction points:
//! the stance wrench about R0's origin, the swing wrench about the swing sole origin (O13).

use super::contact::{foot_contact, FootContact};
use super::frame::{relabel, ModelFrame, Side};
use super::world::{foot_index, foot_link, SimWorld, LEFT, RIGHT};
use crate::dynamics::Wrench;
use crate::kinematics::Frame;
use crate::model::{Robot, NJ, NL};
use nalgebra::Vector3;

/// One simulated step (the state at its end, the mean contact wrenches over it).
#[derive(Debug, Clone, Copy)]
pub struct StepRecord {
    /// Time at the end of the step since the start of the run (s).
    pub t: f64,
    /// Length of the step (s): the replay's `dt`, or its fine step inside an impact window.
    pub dt: f64,
    /// Half-step index (0-based).
    pub half_step: usize,
    /// Time at the end of the step since the start of its half step (s).
    pub t_half: f64,
    /// Stance foot of the half step.
    pub stance: Side,
    /// Whether the reference had ended and the final posture was being held.
    pub holding: bool,
    /// Whether the controller was passive (PD off, feed-forward only) in this step.
    pub passive: bool,
    /// Physical joint angles and rates (rad, rad/s), from the multibody coordinates.
    pub q: [f64; NJ],
    pub dq: [f64; NJ],
    /// Torque the implicit PD applied over the step (physical labelling, N·m).
    pub tau: [f64; NJ],
    /// Feed-forward and targets used for the step (physical labelling).
    pub tau_ff: [f64; NJ],
    pub q_ref: [f64; NJ],
    pub dq_ref: [f64; NJ],
    /// Planned stance reaction of the reference at this instant (model frame of the half step,
    /// moment about R0's origin).
    pub plan_reaction: Wrench<f64>,
    /// Ground wrench on each foot ([`RIGHT`], [`LEFT`]), world axes, about its sole origin.
    pub feet: [FootContact; 2],
    /// World poses of the sole frames (R0 of link 0, R13 of link 12).
    pub soles: [Frame<f64>; 2],
    /// Each foot's centre-of-mass velocity and angular velocity (world), from the multibody.
    pub foot_twists: [(Vector3<f64>, Vector3<f64>); 2],
    /// Total linear momentum and centre of mass (world).
    pub momentum: Vector3<f64>,
    pub com: Vector3<f64>,
    /// Tangential displacement of the stance sole origin since its half step began (m).
    pub stance_slip: f64,
    /// Angle between the stance sole normal and the vertical (rad).
    pub stance_tilt: f64,
    /// The world's gravity (m/s², world axes): which way is down in this simulator's world (a
    /// comparison reads the records in whatever frame the simulator has; the model's gravity
    /// keeps the robot's |g|, only its direction comes from here).
    pub gravity: Vector3<f64>,
}

/// A step seen in the model's convention of its half step.
#[derive(Debug, Clone, Copy)]
pub struct ModelView {
    pub q: [f64; NJ],
    pub dq: [f64; NJ],
    pub tau: [f64; NJ],
    pub tau_ff: [f64; NJ],
    pub q_ref: [f64; NJ],
    pub dq_ref: [f64; NJ],
    /// Ground on stance foot: R0 axes, about R0's origin.
    pub stance: Wrench<f64>,
    /// Ground on swing foot: R0 axes, about O13 (the swing sole origin).
    pub swing: Wrench<f64>,
    /// Each foot's wrench in its own (model-convention, x up) sole frame, about its sole origin:
    /// [stance, swing].
    pub local: [Wrench<f64>; 2],
    /// Centre of pressure (y, z) of each foot in its own sole frame, when it carries load:
    /// [stance, swing]. Computed from the contact points' normal impulses, not from the wrench.
    pub cop: [Option<(f64, f64)>; 2],
}

impl StepRecord {
    /// The model frame of this step's half step (the stance sole at this step).
    pub fn model_frame(&self) -> ModelFrame {
        self.model_frame_for(self.stance)
    }

    /// The model frame of a half step with `side` in stance, at this step's foot poses.
    pub fn model_frame_for(&self, side: Side) -> ModelFrame {
        ModelFrame::from_sole(side, &self.soles[foot_index(side)])
    }

    /// The step in the model convention of a half step with `side` in stance (usually
    /// `self.stance`; the impact comparison also views the first steps of a half step in the
    /// convention of the one before).
    pub fn view(&self, robot: &Robot, side: Side, min_normal: f64) -> ModelView {
        let mf = self.model_frame_for(side);
        let (si, wi) = match side {
            Side::Right => (RIGHT, LEFT),
            Side::Left => (LEFT, RIGHT),
        };
        let wrench_in = |mf: &ModelFrame, c: &FootContact, about: &Vector3<f64>| {
            // Shift the moment from the foot's sole origin to `about` (world), then map.
            let m = c.moment + (c.point - about).cross(&c.force);
            Wrench {
                force: mf.vector(&c.force),
                moment: mf.pseudo(&m),
            }
        };
        let stance = wrench_in(&mf, &self.feet[si], &mf.origin);
        let swing = wrench_in(&mf, &self.feet[wi], &self.feet[wi].point);
        let own_frame = |s: Side, i: usize| ModelFrame::from_sole(s, &self.soles[i]);
        let frames = [own_frame(side, si), own_frame(side.other(), wi)];
        let local = [
            wrench_in(&frames[0], &self.feet[si], &frames[0].origin),
            wrench_in(&frames[1], &self.feet[wi], &frames[1].origin),
        ];
        // The centre of pressure from the contact points (not from the wrench), in each foot's
        // own sole frame.
        let cop_of = |k: usize, i: usize| {
            (local[k].force.x > min_normal)
                .then(|| self.feet[i].cop_point())
                .flatten()
                .map(|p| {
                    let v = frames[k].point(&p);
                    (v.y, v.z)
                })
        };
        let cop = [cop_of(0, si), cop_of(1, wi)];
        ModelView {
            q: relabel(robot, side, &self.q),
            dq: relabel(robot, side, &self.dq),
            tau: relabel(robot, side, &self.tau),
            tau_ff: relabel(robot, side, &self.tau_ff),
            q_ref: relabel(robot, side, &self.q_ref),
            dq_ref: relabel(robot, side, &self.dq_ref),
            stance,
            swing,
            local,
            cop,
        }
    }

    /// Whether every number in the record is finite.
    pub fn is_finite(&self) -> bool {
        let arr = |a: &[f64; NJ]| a.iter().all(|x| x.is_finite());
        arr(&self.q)
            && arr(&self.dq)
            && arr(&self.tau)
            && self.feet.iter().all(|f| {
                f.force.iter().all(|x| x.is_finite()) && f.moment.iter().all(|x| x.is_finite())
            })
            && self.momentum.iter().all(|x| x.is_finite())
            && self.com.iter().all(|x| x.is_finite())
    }
}

/// Tangential displacement (m) of `now` relative to `start`, and the tilt (rad) of a sole
/// whose outward normal (pointing up out of the foot) is `normal`, given the world's `up`.
pub fn slip_and_tilt(
    start: &Vector3<f64>,
    now: &Vector3<f64>,
    normal: &Vector3<f64>,
    up: &Vector3<f64>,
) -> (f64, f64) {
    let d = now - start;
    let tangential = d - up * d.dot(up);
    let c = normal.dot(up).clamp(-1.0, 1.0);
    (tangential.norm(), c.acos())
}

/// What the caller of [`record_step`] knows about a step: timing, labelling, targets.
#[derive(Debug, Clone, Copy)]
pub struct StepContext {
    pub t: f64,
    pub half_step: usize,
    pub t_half: f64,
    pub stance: Side,
    /// Stance sole origin when its half step began (world), for the slip.
    pub stance_start: Vector3<f64>,
    pub holding: bool,
    pub passive: bool,
    pub tau_ff: [f64; NJ],
    pub q_ref: [f64; NJ],
    pub dq_ref: [f64; NJ],
    pub plan_reaction: Wrench<f64>,
}

/// Measures the step the world just took: joint state, the torque the implicit PD applied (from
/// its rest angles and the previous joint state), both feet's contact wrenches and poses and
/// twists, momentum, centre of mass, the stance foot's slip and tilt.
pub fn record_step(
    sim: &SimWorld,
    rest: &[f64; NJ],
    (q_prev, dq_prev): (&[f64; NJ], &[f64; NJ]),
    c: StepContext,
) -> StepRecord {
    let dt = sim.dt();
    let (q, dq) = sim.joint_state();
    let tau = sim.applied_torque(rest, q_prev, dq_prev, &q, &dq);
    let soles = [sim.sole_frame(Side::Right), sim.sole_frame(Side::Left)];
    let feet = [RIGHT, LEFT].map(|i| {
        foot_contact(
            &sim.world.narrow_phase,
            &sim.world.bodies,
            sim.ground,
            sim.feet[i],
            soles[i].pos,
            dt,
        )
    });
    let (momentum, com) = sim.momentum_and_com();
    let foot_twists = [
        sim.link_twist(foot_link(Side::Right)),
        sim.link_twist(foot_link(Side::Left)),
    ];
    let st = &soles[foot_index(c.stance)];
    let normal = match c.stance {
        Side::Right => st.rot.column(0).into_owned(),
        Side::Left => -st.rot.column(0).into_owned(),
    };
    let (stance_slip, stance_tilt) =
        slip_and_tilt(&c.stance_start, &st.pos, &normal, &sim.frame.up());
    StepRecord {
        t: c.t,
        dt,
        half_step: c.half_step,
        t_half: c.t_half,
        stance: c.stance,
        holding: c.holding,
        passive: c.passive,
        q,
        dq,
        tau,
        tau_ff: c.tau_ff,
        q_ref: c.q_ref,
        dq_ref: c.dq_ref,
        plan_reaction: c.plan_reaction,
        feet,
        soles,
        foot_twists,
        momentum,
        com,
        stance_slip,
        stance_tilt,
        gravity: sim.frame.gravity,
    }
}

/// Contacts of the links' shapes ([`crate::shapes`]) over a replay, other than the feet on the
/// ground: any link of one leg touching any link of the other (the simulator lets only the
/// feet and the ground collide, so legs pass through each other there: this is where it shows),
/// or any non-foot link (1–11, the torso's hip-to-hip bone included) touching the ground. The
/// feet's own ground contacts are the contact model's (touchdown, double support), and a
/// swing foot scuffing the ground shows there.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkContacts {
    /// Steps with at least one such contact.
    pub steps: usize,
    /// The first: time since the start of the run (s) and the two links' names (`"ground"`
    /// for the ground).
    pub first: Option<(f64, String, String)>,
    /// The smallest signed distance over the run (m) between the swing leg and the stance leg,
    /// and between the swing leg's non-foot links and the ground: the plan's shape clearance
    /// ([`crate::gait::dense`]'s rule), measured on the simulated motion.
    pub min_clearance: f64,
}

/// Links 1–11: every link but the feet.
const NON_FEET: [usize; NL - 2] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

/// The link contacts of a replay's records, from each step's joint angles and right sole pose
/// (the multibody's links are placed by its coordinates, so forward kinematics from the right
/// sole gives every link's pose).
pub fn link_contacts(robot: &Robot, records: &[StepRecord]) -> LinkContacts {
    use crate::shapes::{placed_frames, LegsAlongMotion, RobotShapes, LEFT_LEG, RIGHT_LEG};
    let shapes = RobotShapes::of(robot);
    let up = super::frame::WorldFrame::new(robot.gravity).up();
    let name = |k: Option<usize>| k.map_or("ground".to_string(), |k| robot.links[k].name.clone());
    let mut out = LinkContacts {
        steps: 0,
        first: None,
        min_clearance: f64::INFINITY,
    };
    let mut between_legs = LegsAlongMotion::new(&shapes, LEFT_LEG, RIGHT_LEG);
    for rec in records {
        let frames = placed_frames(robot, &rec.q, &rec.soles[RIGHT]);
        // Between the legs only a pair at or below both the clearance so far and zero can
        // change the result: farther steps are skipped.
        let legs = between_legs.nearest(&shapes, &frames, out.min_clearance.max(0.0));
        let swing: &[usize] = match rec.stance {
            Side::Right => &LEFT_LEG[..5],
            Side::Left => &RIGHT_LEG[1..],
        };
        let swing_ground = shapes.nearest_ground(&frames, swing, &up);
        let ground = shapes.nearest_ground(&frames, &NON_FEET, &up);
        out.min_clearance = out
            .min_clearance
            .min(legs.map_or(f64::INFINITY, |n| n.distance))
            .min(swing_ground.distance);
        let touch = legs.into_iter().chain([ground]).find(|n| n.distance <= 0.0);
        if let Some(n) = touch {
            out.steps += 1;
            if out.first.is_none() {
                out.first = Some((rec.t, name(Some(n.link1)), name(n.link2)));
            }
        }
    }
    out
}
