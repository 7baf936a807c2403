//! Stick diagrams of one half step, as in the classic figures of walking-robot papers: the
//! robot drawn every few tens of milliseconds in the sagittal plane (side view) and in the
//! frontal plane (seen from behind), stance leg and swing leg in different colours, with the
//! path of the hips. Coordinates are those of the half step's model frame R0 (the stance sole
//! at the start of the half step; x up, y to the right, z forward), so the plan's diagram and
//! the simulation's are drawn on the same axes.

use super::body::{Body, BodyPose, Part};
use crate::kinematics::Frame;
use crate::plan::reference::PlannedGait;
use crate::plot::{save_grid, Figure, LineStyle, PlotError, Series};
use crate::sim::frame::{ModelFrame, Side};
use crate::sim::world::foot_index;
use crate::sim::{Reference, ReplayResult};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Time between two snapshots (s), rounded so the half step divides evenly.
pub const SNAPSHOT_INTERVAL: f64 = 0.04;
/// Samples of the hip path per second.
const PATH_RATE: f64 = 200.0;

/// The poses of one half step in its model frame, and which physical foot is in stance.
#[derive(Debug, Clone)]
pub struct HalfStepPoses {
    /// Snapshot poses (every [`SNAPSHOT_INTERVAL`], both ends included).
    pub snapshots: Vec<BodyPose>,
    /// Denser poses for the hip path.
    pub path: Vec<BodyPose>,
    /// The stance foot (physical): its leg is the stance leg.
    pub stance: Side,
    /// The half step's duration (s).
    pub duration: f64,
}

/// Snapshot times over `[0, ts]`: `n = round(ts / SNAPSHOT_INTERVAL)` equal intervals.
fn times(ts: f64, rate_interval: f64) -> Vec<f64> {
    let n = (ts / rate_interval).round().max(1.0) as usize;
    (0..=n).map(|i| ts * i as f64 / n as f64).collect()
}

/// The planned half step in its own R0 (model labelling: frames 0–6 are the stance leg).
pub fn plan_poses(body: &Body, gait: &PlannedGait) -> HalfStepPoses {
    let ts = gait.ts();
    let at = |t: f64| {
        let s = gait.half_step.spline.eval(t);
        body.pose(&gait.robot, &Frame::identity(), &s.q)
    };
    HalfStepPoses {
        snapshots: times(ts, SNAPSHOT_INTERVAL).into_iter().map(at).collect(),
        path: times(ts, 1.0 / PATH_RATE).into_iter().map(at).collect(),
        stance: Side::Right,
        duration: ts,
    }
}

/// Half step `k` of the simulation, in the model frame of its first step (mirrored for a
/// left-foot stance, like the model's). `None` when the run has no such half step.
pub fn sim_poses(
    body: &Body,
    robot: &crate::model::Robot,
    replay: &ReplayResult,
    k: usize,
) -> Option<HalfStepPoses> {
    let recs: Vec<_> = replay
        .records
        .iter()
        .filter(|r| r.half_step == k && !r.holding)
        .collect();
    let first = recs.first()?;
    let side = first.stance;
    let mf = ModelFrame::from_sole(side, &first.soles[foot_index(side)]);
    let to_model = |p: &BodyPose| BodyPose {
        nodes: p.nodes.iter().map(|v| mf.point(v)).collect(),
        feet: p.feet.map(|f| f.map(|v| mf.point(&v))),
        torso: p.torso.map(|v| mf.point(&v)),
    };
    let duration = recs.last()?.t_half;
    let at = |t: f64| {
        let i = recs.partition_point(|r| r.t_half < t).min(recs.len() - 1);
        let r = recs[i];
        to_model(&body.pose(robot, &r.soles[0], &r.q))
    };
    Some(HalfStepPoses {
        snapshots: times(duration, SNAPSHOT_INTERVAL)
            .into_iter()
            .map(at)
            .collect(),
        path: times(duration, 1.0 / PATH_RATE)
            .into_iter()
            .map(at)
            .collect(),
        stance: side,
        duration,
    })
}

/// The half step the simulation's diagram shows: the middle of the run, with the same foot in
/// stance as the first half step (so that it is comparable with the plan's).
pub fn sim_half_step(replay: &ReplayResult) -> usize {
    let done = replay.half_steps_completed;
    (done / 2) & !1
}

/// Which of the two legs a segment is, given the stance foot.
fn is_stance(part: Part, stance: Side) -> Option<bool> {
    match (part, stance) {
        (Part::Pelvis, _) => None,
        (Part::RightLeg, Side::Right) | (Part::LeftLeg, Side::Left) => Some(true),
        _ => Some(false),
    }
}

/// The line a sole is drawn as in a view: corner pairs whose midpoints are its ends (heel to
/// toe in the sagittal view, inner to outer edge in the frontal view; a sole seen edge-on).
type SoleLine = [[usize; 2]; 2];
/// Heel edge (corners 0, 1) to toe edge (2, 3), see [`crate::model::Foot::corners`].
const HEEL_TOE: SoleLine = [[0, 1], [2, 3]];
/// One side edge (0, 3) to the other (1, 2).
const SIDE_SIDE: SoleLine = [[0, 3], [1, 2]];

/// A polyline collector in view coordinates; consecutive points that coincide are dropped (a
/// zero-length segment of a wide line draws a spike in the bitmap backend) and NaN separates
/// the pieces.
#[derive(Default)]
struct Lines {
    h: Vec<f64>,
    v: Vec<f64>,
}

impl Lines {
    fn push(&mut self, (h, v): (f64, f64)) {
        if let (Some(&ph), Some(&pv)) = (self.h.last(), self.v.last()) {
            if (ph - h).abs() < 1e-6 && (pv - v).abs() < 1e-6 {
                return;
            }
        }
        self.h.push(h);
        self.v.push(v);
    }
    fn cut(&mut self) {
        self.h.push(f64::NAN);
        self.v.push(f64::NAN);
    }
    fn top(&self) -> f64 {
        self.v
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    }
}

/// One view: `project` picks the horizontal and vertical coordinates of a model point.
fn view(
    title: &str,
    x_label: &str,
    body: &Body,
    poses: &HalfStepPoses,
    sole: SoleLine,
    project: impl Fn(&Vector3<f64>) -> (f64, f64),
) -> Figure {
    let (mut stance, mut swing, mut trunk, mut hips) = (
        Lines::default(),
        Lines::default(),
        Lines::default(),
        Lines::default(),
    );
    let stance_foot = foot_index(poses.stance);
    let pelvis = body.segments.iter().find(|s| s.2 == Part::Pelvis).copied();
    for pose in &poses.snapshots {
        for &(a, b, part) in &body.segments {
            let target: &mut Lines = match is_stance(part, poses.stance) {
                Some(true) => &mut stance,
                Some(false) => &mut swing,
                None => &mut trunk,
            };
            target.push(project(&pose.nodes[a]));
            target.push(project(&pose.nodes[b]));
            target.cut();
        }
        // Torso: from the middle of the pelvis through the torso's centre of mass, as far again.
        if let Some((a, b, _)) = pelvis {
            let mid = 0.5 * (pose.nodes[a] + pose.nodes[b]);
            let c = pose.torso_centre();
            trunk.push(project(&mid));
            trunk.push(project(&(mid + 2.0 * (c - mid))));
            trunk.cut();
        }
        for (i, foot) in pose.feet.iter().enumerate() {
            let target: &mut Lines = if i == stance_foot {
                &mut stance
            } else {
                &mut swing
            };
            for [c0, c1] in sole {
                target.push(project(&(0.5 * (foot[c0] + foot[c1]))));
            }
            target.cut();
        }
    }
    if let Some((a, b, _)) = pelvis {
        for pose in &poses.path {
            hips.push(project(&(0.5 * (pose.nodes[a] + pose.nodes[b]))));
        }
    }
    let top = stance.top().max(swing.top()).max(trunk.top());
    Figure::new(title, x_label, "x, up (m)")
        .series(Series::new("stance leg", stance.h, stance.v, LineStyle::Solid).with_color(0))
        .series(Series::new("swing leg", swing.h, swing.v, LineStyle::Solid).with_color(3))
        .series(Series::new("pelvis and torso", trunk.h, trunk.v, LineStyle::Solid).with_color(7))
        .series(Series::new("hip path", hips.h, hips.v, LineStyle::Dashed).with_color(2))
        .hline(0.0, "ground")
        // Room above the robot for the legend.
        .y_range(-0.03 * top, 1.45 * top)
        .equal_aspect()
}

/// Writes `<stem>.png` and `<stem>.svg`: the sagittal and the frontal view side by side.
pub fn stick_figure(
    stem: &Path,
    title: &str,
    body: &Body,
    poses: &HalfStepPoses,
) -> Result<Vec<PathBuf>, PlotError> {
    let n = poses.snapshots.len();
    let every = if n > 1 {
        poses.duration / (n - 1) as f64
    } else {
        0.0
    };
    let sagittal = view(
        "sagittal plane (side view, walking to the right)",
        "z, forward (m)",
        body,
        poses,
        HEEL_TOE,
        |p| (p.z, p.x),
    );
    let frontal = view(
        "frontal plane (seen from behind)",
        "y, to the right of the stance frame (m)",
        body,
        poses,
        SIDE_SIDE,
        |p| (p.y, p.x),
    );
    save_grid(
        &[sagittal, frontal],
        2,
        &format!("{title}: {n} snapshots, every {:.0} ms", every * 1e3),
        stem,
    )
}
