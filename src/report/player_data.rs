//! The motion data the page's player draws: the drawn points of the robot ([`Body`]) in
//! rapier's world (X forward, Y up, Z to the right of the first stance frame, see
//! [`crate::sim::frame`]), resampled at a display rate, for the plan and for the simulation,
//! with each foot's ground reaction (force and centre of pressure), the half steps (which foot
//! is in stance) and the touchdowns. Written as compact JSON: positions in integer units of
//! 0.1 mm, forces in units of 0.01 N.
//!
//! * The plan walks several half steps by chaining its one planned half step through the leg
//!   exchange (eq. 14–15): half step k + 1 starts where the swing sole frame R13 of half step
//!   k is at T_s, with x flipped (the relabelled stance frame R0′ of
//!   [`crate::kinematics::mirror`]); joint angles are E·q in a half step with the left foot
//!   in stance.
//! * The simulation is read from the replay's records: the world pose of the right sole and
//!   the physical joint angles; each foot's wrench is averaged over the display interval.

use super::body::{Body, BodyPose};
use crate::dynamics::inverse_dynamics;
use crate::kinematics::{forward_kinematics, Frame};
use crate::model::{Robot, NL};
use crate::plan::reference::PlannedGait;
use crate::sim::frame::{flip_x, relabel, ModelFrame, Side, WorldFrame};
use crate::sim::measure::StepRecord;
use crate::sim::world::foot_index;
use crate::sim::{Reference, ReplayResult};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

/// Display samples per second.
pub const RATE: f64 = 100.0;
/// Unit of the embedded positions (m).
pub const POS_UNIT: f64 = 1e-4;
/// Unit of the embedded forces (N).
pub const FORCE_UNIT: f64 = 1e-2;

/// Where the model frame R0 of a half step is in the world: `p_world = m · p_model + o`. `m`
/// is a rotation for a right-foot stance and a reflection (determinant −1) for a left-foot
/// stance, whose model describes the mirrored robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub m: Matrix3<f64>,
    pub o: Vector3<f64>,
    pub stance: Side,
}

impl Placement {
    /// The first half step's model frame: the stance sole flat at the world origin, as the
    /// replay starts ([`crate::sim::replay()`]).
    pub fn start(gravity: f64, stance: Side) -> Placement {
        let wf = WorldFrame::new(gravity);
        let sole = Frame {
            rot: wf.sole_rotation(stance),
            pos: Vector3::zeros(),
        };
        let mf = ModelFrame::from_sole(stance, &sole);
        Placement {
            m: mf.a.transpose(),
            o: mf.origin,
            stance,
        }
    }

    /// A model point in the world.
    pub fn point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.m * p + self.o
    }

    /// The next half step's placement, given the swing sole frame R13 (in this half step's
    /// R0) at the impact: R0′ = R13 with x flipped.
    pub fn next(&self, f13: &Frame<f64>) -> Placement {
        Placement {
            m: self.m * f13.rot * flip_x(),
            o: self.point(&f13.pos),
            stance: self.stance.other(),
        }
    }

    /// The world pose of the physical right sole R0 (link 0) when the model configuration has
    /// its swing sole at `f13`: the stance frame itself for a right-foot stance; for a
    /// left-foot stance the right foot swings and its R0 is the model's R13 with x flipped.
    pub fn right_sole(&self, f13: &Frame<f64>) -> Frame<f64> {
        match self.stance {
            Side::Right => Frame {
                rot: self.m,
                pos: self.o,
            },
            Side::Left => Frame {
                rot: self.m * f13.rot * flip_x(),
                pos: self.point(&f13.pos),
            },
        }
    }
}

/// The placements of `n` consecutive half steps of a cyclic gait, the first with `first` in
/// stance.
pub fn plan_placements(gait: &PlannedGait, first: Side, n: usize) -> Vec<Placement> {
    let robot = &gait.robot;
    let f13 = forward_kinematics(robot, &gait.half_step.q_f)[NL];
    let mut p = Placement::start(robot.gravity, first);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        out.push(p);
        p = p.next(&f13);
    }
    out
}

/// A ground reaction on one foot: its centre of pressure and the force (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    pub cop: Vector3<f64>,
    pub force: Vector3<f64>,
}

/// One half step of a motion: from `t0` to `t1` (s) with `stance` on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    pub t0: f64,
    pub t1: f64,
    pub stance: Side,
}

/// A motion resampled for display at [`RATE`]: frame i is at t = i / RATE.
#[derive(Debug, Clone)]
pub struct Motion {
    /// `plan` or `simulation`.
    pub key: &'static str,
    pub label: String,
    pub poses: Vec<BodyPose>,
    /// Per frame, the load on the right and on the left foot when it carries one.
    pub loads: Vec<[Option<Load>; 2]>,
    pub phases: Vec<Phase>,
    /// Touchdown instants (s).
    pub touchdowns: Vec<f64>,
}

/// The plan walked `half_steps` half steps (chained through the leg exchange), starting with
/// `first` in stance. A stance CoP is shown where the normal force exceeds `min_normal`.
pub fn plan_motion(
    body: &Body,
    gait: &PlannedGait,
    first: Side,
    half_steps: usize,
    min_normal: f64,
) -> Motion {
    let robot = &gait.robot;
    let ts = gait.ts();
    let places = plan_placements(gait, first, half_steps.max(1));
    let n = (half_steps as f64 * ts * RATE).floor() as usize + 1;
    let mut poses = Vec::with_capacity(n);
    let mut loads = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / RATE;
        let k = ((t / ts).floor() as usize).min(places.len() - 1);
        let th = (t - k as f64 * ts).clamp(0.0, ts);
        let p = &places[k];
        let s = gait.half_step.spline.eval(th);
        let f13 = forward_kinematics(robot, &s.q)[NL];
        let q_phys = relabel(robot, p.stance, &s.q);
        poses.push(body.pose(robot, &p.right_sole(&f13), &q_phys));
        let reaction = inverse_dynamics(robot, &s.q, &s.dq, &s.ddq).reaction;
        let mut l = [None, None];
        if reaction.force.x > min_normal {
            let (y, z) = reaction.cop();
            l[foot_index(p.stance)] = Some(Load {
                cop: p.point(&Vector3::new(0.0, y, z)),
                force: p.m * reaction.force,
            });
        }
        loads.push(l);
    }
    let phases = places
        .iter()
        .enumerate()
        .map(|(k, p)| Phase {
            t0: k as f64 * ts,
            t1: (k + 1) as f64 * ts,
            stance: p.stance,
        })
        .collect();
    Motion {
        key: "plan",
        label: "plan (Newton–Euler model, half step chained by the leg exchange)".into(),
        poses,
        loads,
        phases,
        touchdowns: (1..=half_steps).map(|k| k as f64 * ts).collect(),
    }
}

/// The outward sole normal (pointing from the ground into the foot) of foot `i` (0 right, 1
/// left) given its sole frame: +x of R0, −x of R13.
fn sole_normal(i: usize, sole: &Frame<f64>) -> Vector3<f64> {
    let x = sole.rot.column(0).into_owned();
    if i == 0 {
        x
    } else {
        -x
    }
}

/// The mean wrench on each foot over `recs`, and its centre of pressure in the plane of the
/// foot's sole at `at`: with the moment M about the sole origin and the normal n, the point of
/// the sole where the tangential moment vanishes is `n × M / (n · F)` from the origin.
fn mean_loads(recs: &[StepRecord], at: &StepRecord, min_normal: f64) -> [Option<Load>; 2] {
    std::array::from_fn(|i| {
        if recs.is_empty() {
            return None;
        }
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for r in recs {
            let c = &r.feet[i];
            f += c.force;
            m += c.moment + c.point.cross(&c.force); // about the world origin
        }
        let k = recs.len() as f64;
        let (f, m) = (f / k, m / k);
        let sole = &at.soles[i];
        let n = sole_normal(i, sole);
        let fn_ = n.dot(&f);
        if fn_ <= min_normal {
            return None;
        }
        let m0 = m - sole.pos.cross(&f);
        Some(Load {
            cop: sole.pos + n.cross(&m0) / fn_,
            force: f,
        })
    })
}

/// The simulated run, read from the replay's records.
pub fn sim_motion(body: &Body, robot: &Robot, replay: &ReplayResult) -> Motion {
    let recs = &replay.records;
    let min_normal = replay.settings.cop_min_normal_frac * replay.weight;
    let dt = replay.settings.dt;
    let end = recs.last().map_or(0.0, |r| r.t);
    let n = if recs.is_empty() {
        0
    } else {
        (end * RATE).floor() as usize + 1
    };
    let h = 0.5 / RATE;
    let mut poses = Vec::with_capacity(n);
    let mut loads = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / RATE;
        let at = recs
            .partition_point(|r| r.t < t - 0.5 * dt)
            .min(recs.len() - 1);
        let r = &recs[at];
        poses.push(body.pose(robot, &r.soles[0], &r.q));
        let lo = recs.partition_point(|r| r.t <= t - h);
        let hi = recs
            .partition_point(|r| r.t <= t + h)
            .max(lo + 1)
            .min(recs.len());
        loads.push(mean_loads(&recs[lo.min(hi - 1)..hi], r, min_normal));
    }
    let mut phases: Vec<Phase> = Vec::new();
    for r in recs {
        let current = phases.len() == r.half_step + 1;
        match phases.last_mut() {
            Some(p) if current => p.t1 = r.t,
            _ => phases.push(Phase {
                t0: r.t - dt,
                t1: r.t,
                stance: r.stance,
            }),
        }
    }
    Motion {
        key: "simulation",
        label: "simulation (rapier, feed-forward + PD)".into(),
        poses,
        loads,
        phases,
        touchdowns: replay
            .touchdowns
            .iter()
            .filter_map(|td| recs.get(td.record).map(|r| r.t))
            .collect(),
    }
}

/// Everything the player needs.
#[derive(Debug, Clone)]
pub struct PlayerData {
    pub robot: String,
    /// m·g (N): the force arrows are drawn relative to it.
    pub weight: f64,
    pub body: Body,
    /// Sole width and length (m), for the legend.
    pub foot: [f64; 2],
    pub motions: Vec<Motion>,
}

impl PlayerData {
    /// The plan and, when there is one, the simulation of the same run.
    pub fn new(gait: &PlannedGait, replay: Option<(&Robot, &ReplayResult)>) -> PlayerData {
        let robot = &gait.robot;
        let body = Body::new(robot);
        let (first, half_steps, min_normal) = match replay {
            Some((_, r)) => (
                r.settings.first_stance,
                r.settings.half_steps,
                r.settings.cop_min_normal_frac * r.weight,
            ),
            None => (Side::Right, 10, 0.05 * robot.weight()),
        };
        let mut motions = vec![plan_motion(&body, gait, first, half_steps, min_normal)];
        if let Some((sim_robot, r)) = replay {
            motions.push(sim_motion(&Body::new(sim_robot), sim_robot, r));
        }
        PlayerData {
            robot: robot.name.clone(),
            weight: robot.weight(),
            foot: [robot.foot.width, robot.foot.length],
            body,
            motions,
        }
    }

    /// The compact JSON the page embeds (see the module doc). `<` is escaped so the text can
    /// sit inside a `<script>` element.
    pub fn to_json(&self) -> String {
        let mut s = String::with_capacity(1 << 20);
        let _ = write!(
            s,
            "{{\"robot\":{},\"weight\":{},\"rate\":{RATE},\"pos_unit\":{POS_UNIT},\"force_unit\":{FORCE_UNIT},\"foot\":[{},{}],\"nodes\":{},\"points\":{},\"segments\":[",
            json_string(&self.robot),
            round6(self.weight),
            self.foot[0],
            self.foot[1],
            self.body.nodes.len(),
            self.body.point_count()
        );
        for (i, (a, b, part)) in self.body.segments.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            let _ = write!(s, "{sep}[{a},{b},{}]", part.code());
        }
        s.push_str("],\"motions\":[");
        for (i, m) in self.motions.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            motion_json(&mut s, m);
        }
        s.push_str("]}");
        s
    }
}

fn motion_json(s: &mut String, m: &Motion) {
    let _ = write!(
        s,
        "{{\"key\":{},\"label\":{},\"frames\":{},\"phases\":[",
        json_string(m.key),
        json_string(&m.label),
        m.poses.len()
    );
    for (i, p) in m.phases.iter().enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let side = match p.stance {
            Side::Right => 0,
            Side::Left => 1,
        };
        let _ = write!(s, "{sep}[{},{},{side}]", round6(p.t0), round6(p.t1));
    }
    s.push_str("],\"touchdowns\":[");
    join(s, m.touchdowns.iter().map(|t| round6(*t).to_string()));
    s.push_str("],\"p\":[");
    join(
        s,
        m.poses
            .iter()
            .flat_map(|p| p.points().flat_map(|v| [v.x, v.y, v.z]))
            .map(|x| ((x / POS_UNIT).round() as i64).to_string()),
    );
    s.push_str("],\"l\":[");
    join(
        s,
        m.loads.iter().flat_map(|l| l.iter()).flat_map(|l| {
            let v = match l {
                Some(l) => [
                    l.cop.x / POS_UNIT,
                    l.cop.y / POS_UNIT,
                    l.cop.z / POS_UNIT,
                    l.force.x / FORCE_UNIT,
                    l.force.y / FORCE_UNIT,
                    l.force.z / FORCE_UNIT,
                ],
                None => [0.0; 6],
            };
            v.map(|x| (x.round() as i64).to_string())
        }),
    );
    s.push_str("]}");
}

fn join(s: &mut String, items: impl Iterator<Item = String>) {
    for (i, x) in items.enumerate() {
        if i > 0 {
            s.push(',');
        }
        s.push_str(&x);
    }
}

/// A value rounded to 1e-6 (times and the weight in the JSON).
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// A JSON string literal, with `<` escaped for embedding in HTML.
pub fn json_string(text: &str) -> String {
    serde_json::to_string(text)
        .expect("strings serialise")
        .replace('<', "\\u003c")
}
