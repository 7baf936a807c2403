//! The dense check: every path constraint of the constraint set (eq. 16–18, 20, 21, 23, 25 and
//! the clearances) evaluated between the rows' times too, so a plan is known to be feasible in
//! continuous time, not only on its grid.
//!
//! Samples: every [`DENSE_STEP`] (at most 1 ms) over [0, T_s], every [`FINE_STEP`] in the first
//! and last [`FINE_WINDOW`] of the half step (just after and just before the impact, where the
//! swing sole's corners graze the ground), the spline knots and the constraint grid, T_s itself
//! (the impact instant). Each row's local maxima over the samples that come within
//! `CANDIDATE` of its limit are then located by golden-section search between the
//! neighbouring samples, so the reported worst value is the continuous maximum (to 1e-10 of
//! T_s in time), not the best sample. Values are in the rows' own scaled units (g ≤ 0
//! satisfied), in `f64`.

use super::constraints::{
    locate_max, path_mask, path_slot, path_values, EndRow, Family, Instant, PeakRow, RowScales,
    NPATH, PATH_FAMILIES,
};
use super::half_step::HalfStep;
use super::GaitSettings;
use crate::model::Robot;
use serde::Serialize;

/// Largest step of the dense samples (s).
pub const DENSE_STEP: f64 = 1e-3;
/// Step of the samples next to the impact (s).
pub const FINE_STEP: f64 = 1e-5;
/// Length of the finely sampled windows at both ends of the half step (s).
pub const FINE_WINDOW: f64 = 2e-3;
/// A path row counts as satisfied on the dense check when its scaled value is at most this
/// (the optimiser's feasibility tolerance, [`crate::gait::evaluation::FEASIBILITY_TOL`]).
pub const DENSE_TOL: f64 = 1e-6;
/// Local maxima of the samples above −CANDIDATE are located exactly (those below cannot hide a
/// violation between samples 1 ms apart: the rows' curvature is far too small).
const CANDIDATE: f64 = 1e-2;
/// Half width of a refinement row's bracket (s): the basin of the violated maximum, but no more
/// than this either side of it (a wide basin may grow a second maximum as the plan changes,
/// and a row whose maximum jumps between two has a discontinuous derivative).
pub const BRACKET_HALF_WIDTH: f64 = 0.012;

/// The sampling the dense check used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DenseGrid {
    /// Largest step between samples (s).
    pub step: f64,
    /// Step of the samples in the first and last `fine_window` seconds (s).
    pub fine_step: f64,
    pub fine_window: f64,
    /// Number of sampled times (T_s and 0 included).
    pub samples: usize,
    /// Local maxima located by golden-section search between neighbouring samples.
    pub located_maxima: usize,
}

/// The worst value of one family on the dense check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DenseWorst {
    pub family: Family,
    /// Largest scaled value over the half step (≤ 0 satisfied).
    pub value: f64,
    /// Where (s).
    pub time: f64,
    /// 1-based joint, corner or axis.
    pub index: usize,
}

/// A violated local maximum: where the planner needs a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// t / T_s.
    pub fraction: f64,
    /// Path slot ([`path_slot`]).
    pub slot: usize,
    pub value: f64,
    /// The maximum's basin on the samples (from the local minimum before it to the one after),
    /// as fractions of T_s: the bracket of the refinement row.
    pub lo: f64,
    pub hi: f64,
}

impl Violation {
    /// The refinement row for this violation: the slot's maximum over the basin; but for a
    /// swing sole corner below the ground in a basin that reaches an end of the half step, with
    /// its deepest point within [`FINE_WINDOW`] of that end, the corner's vertical velocity at
    /// that end ([`EndRow`]). The sole is on the ground at both ends by construction, so a
    /// maximum there would be a row that is 0 whatever the parameters; the corner is below the
    /// ground right next to the end exactly when its velocity at the end has the wrong sign.
    /// A deeper point farther in gets a maximum row whose bracket stops one fine step short of
    /// the end.
    pub fn refinement(&self, ts: f64) -> Refinement {
        let (family, index) = path_slot(self.slot);
        if family == Family::SwingClearance && (self.lo <= 0.0 || self.hi >= 1.0) {
            let at_impact = self.hi >= 1.0 && (self.lo > 0.0 || self.fraction > 0.5);
            let from_end = if at_impact {
                (1.0 - self.fraction) * ts
            } else {
                self.fraction * ts
            };
            if from_end <= FINE_WINDOW {
                return Refinement::End(EndRow {
                    corner: index,
                    at_impact,
                });
            }
            let d = FINE_STEP / ts;
            return Refinement::Peak(PeakRow {
                slot: self.slot,
                lo: self.lo.max(d),
                hi: self.hi.min(1.0 - d),
            });
        }
        Refinement::Peak(PeakRow {
            slot: self.slot,
            lo: self.lo,
            hi: self.hi,
        })
    }
}

/// A row the planner adds for a violation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refinement {
    Peak(PeakRow),
    End(EndRow),
}

/// The result of the dense check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DenseCheck {
    /// Values up to this count as satisfied.
    pub tolerance: f64,
    pub grid: DenseGrid,
    /// Worst value per path family of the constraint set, `Family::ALL` order.
    pub worst: Vec<DenseWorst>,
    /// Largest value over all path rows.
    pub max_violation: f64,
    /// Every local maximum above the tolerance, for refinement.
    #[serde(skip)]
    pub violations: Vec<Violation>,
}

impl DenseCheck {
    pub fn is_feasible(&self) -> bool {
        self.max_violation <= self.tolerance
    }

    /// The worst value of `family`, if it is checked.
    pub fn family(&self, family: Family) -> Option<&DenseWorst> {
        self.worst.iter().find(|w| w.family == family)
    }
}

/// The sample fractions of the dense check for duration `ts`.
pub fn sample_fractions(settings: &GaitSettings, ts: f64) -> Vec<f64> {
    let n = (ts / DENSE_STEP).ceil().max(1.0) as usize;
    let mut s: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    let nf = (FINE_WINDOW / FINE_STEP).round() as usize;
    let w = (FINE_WINDOW / ts).min(0.5);
    for k in 1..nf {
        let f = w * k as f64 / nf as f64;
        s.push(f);
        s.push(1.0 - f);
    }
    s.extend([settings.knots[0], settings.knots[1]]);
    s.extend((0..=settings.grid).map(|k| k as f64 / settings.grid as f64));
    s.sort_by(f64::total_cmp);
    s.dedup_by(|a, b| (*a - *b).abs() <= 1e-13);
    s
}

/// Checks every path row of the settings' constraint set densely along the half step.
pub fn dense_check(robot: &Robot, settings: &GaitSettings, hs: &HalfStep<f64>) -> DenseCheck {
    dense_check_relaxed(robot, settings, hs, &[0.0; Family::COUNT])
}

/// The same against rows relaxed by `relax` (per family, [`Family::ordinal`]): g − ε.
pub fn dense_check_relaxed(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<f64>,
    relax: &[f64; Family::COUNT],
) -> DenseCheck {
    // The swing rows carry the settings' clearance margin, which the grid enforces on its
    // interior points only (the sole is on the ground at both ends): densely, a swing corner
    // is checked against the ground itself.
    let margin = settings.swing_clearance / RowScales::of(robot).height;
    let off: [f64; NPATH] = std::array::from_fn(|k| {
        let family = path_slot(k).0;
        relax[family.ordinal()]
            + if family == Family::SwingClearance {
                margin
            } else {
                0.0
            }
    });
    let ts = hs.spline.duration();
    let s = sample_fractions(settings, ts);
    let values: Vec<[f64; NPATH]> = s
        .iter()
        .map(|&f| {
            let v = path_values(robot, settings, &Instant::at_fraction(robot, hs, f));
            std::array::from_fn(|k| v[k] - off[k])
        })
        .collect();
    let mask = path_mask(settings.constraints);
    let n = s.len();
    let mut best = [(f64::NEG_INFINITY, 0.0f64); NPATH];
    let mut violations = Vec::new();
    let mut located = 0;
    for k in (0..NPATH).filter(|k| mask >> k & 1 == 1) {
        for i in 0..n {
            let v = values[i][k];
            let left = i == 0 || v >= values[i - 1][k];
            let right = i + 1 == n || v >= values[i + 1][k];
            let (mut vmax, mut fmax) = (v, s[i]);
            if left && right && v > -CANDIDATE {
                let (a, b) = (s[i.saturating_sub(1)], s[(i + 1).min(n - 1)]);
                let (f, fv) = locate_max(robot, settings, hs, k, a, b);
                let fv = fv - off[k];
                located += 1;
                if fv > vmax {
                    (vmax, fmax) = (fv, f);
                }
                if vmax > DENSE_TOL {
                    let (mut lo, mut hi) = (i, i);
                    while lo > 0 && values[lo - 1][k] <= values[lo][k] {
                        lo -= 1;
                    }
                    while hi + 1 < n && values[hi + 1][k] <= values[hi][k] {
                        hi += 1;
                    }
                    let w = BRACKET_HALF_WIDTH / ts;
                    violations.push(Violation {
                        fraction: fmax,
                        slot: k,
                        value: vmax,
                        lo: s[lo].max(fmax - w),
                        hi: s[hi].min(fmax + w),
                    });
                }
            }
            if vmax > best[k].0 {
                best[k] = (vmax, fmax);
            }
        }
    }
    let mut worst = Vec::new();
    let mut k0 = 0;
    for (family, count) in PATH_FAMILIES {
        let slots = k0..k0 + count;
        k0 += count;
        if !settings.constraints.contains(family) {
            continue;
        }
        let k = slots.clone().fold(
            slots.start,
            |w, k| if best[k].0 > best[w].0 { k } else { w },
        );
        worst.push(DenseWorst {
            family,
            value: best[k].0,
            time: best[k].1 * ts,
            index: path_slot(k).1,
        });
    }
    worst.sort_by_key(|w| w.family);
    let max_violation = worst
        .iter()
        .map(|w| w.value)
        .fold(f64::NEG_INFINITY, f64::max);
    DenseCheck {
        tolerance: DENSE_TOL,
        grid: DenseGrid {
            step: ts / (ts / DENSE_STEP).ceil().max(1.0),
            fine_step: FINE_WINDOW.min(0.5 * ts) / (FINE_WINDOW / FINE_STEP).round(),
            fine_window: FINE_WINDOW.min(0.5 * ts),
            samples: n,
            located_maxima: located,
        },
        worst,
        max_violation,
        violations,
    }
}

/// The swing links checked against the ground by [`shape_clearance`]: the swing leg without
/// its foot (links 7–11). The swing foot's box is left out: its bottom face is the sole, whose
/// corners the swing-clearance rows already hold above the ground over the whole half step
/// (the box's lowest point is a sole corner), and it rests on the ground at lift-off and
/// touchdown by construction.
pub const GROUND_CHECKED: [usize; 5] = [7, 8, 9, 10, 11];

/// The nearest approach of two shapes over a half step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NearestAt {
    /// Signed distance (m), negative when the shapes overlap.
    pub distance: f64,
    /// When (s).
    pub time: f64,
    /// The links (model labelling: 0–5 stance leg, 7–12 swing leg); `link2` `None` is the
    /// ground.
    pub link1: usize,
    pub link2: Option<usize>,
}

/// The true minimum distances between the links' shapes ([`crate::shapes`], the simulator's
/// own foot boxes and a capsule per bone) along a plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShapeClearance {
    /// Swing leg (links 7–12) against stance leg (links 0–5).
    pub legs: NearestAt,
    /// [`GROUND_CHECKED`] against the ground plane x₀ = 0.
    pub ground: NearestAt,
    /// The capsules' radius (m).
    pub radius: f64,
}

/// The shape clearance of a half step: both minima over the dense check's samples
/// ([`sample_fractions`]), each then located by golden-section search between the samples
/// either side of the smallest (the distance is continuous in time).
pub fn shape_clearance(
    robot: &Robot,
    settings: &GaitSettings,
    hs: &HalfStep<f64>,
) -> ShapeClearance {
    use crate::kinematics::Frame;
    use crate::shapes::{placed_frames, RobotShapes, LEFT_LEG, RIGHT_LEG};
    let shapes = RobotShapes::of(robot);
    let up = nalgebra::Vector3::x();
    let r0 = Frame::identity();
    let at = |f: f64| {
        let frames = placed_frames(robot, &hs.spline.eval_at(f).q, &r0);
        (
            shapes.nearest_between(&frames, &LEFT_LEG, &RIGHT_LEG),
            shapes.nearest_ground(&frames, &GROUND_CHECKED, &up),
        )
    };
    let ts = hs.spline.duration();
    let s = sample_fractions(settings, ts);
    let values: Vec<_> = s.iter().map(|&f| at(f)).collect();
    let locate = |pick: &dyn Fn(
        &(crate::shapes::Nearest, crate::shapes::Nearest),
    ) -> crate::shapes::Nearest| {
        let i = (0..s.len())
            .min_by(|&a, &b| {
                pick(&values[a])
                    .distance
                    .total_cmp(&pick(&values[b]).distance)
            })
            .unwrap_or(0);
        let (lo, hi) = (s[i.saturating_sub(1)], s[(i + 1).min(s.len() - 1)]);
        let (f, _) = super::constraints::golden_max(|f| -pick(&at(f)).distance, lo, hi);
        let (nf, ni) = (pick(&at(f)), pick(&values[i]));
        let (n, f) = if nf.distance < ni.distance {
            (nf, f)
        } else {
            (ni, s[i])
        };
        NearestAt {
            distance: n.distance,
            time: f * ts,
            link1: n.link1,
            link2: n.link2,
        }
    };
    ShapeClearance {
        legs: locate(&|v| v.0),
        ground: locate(&|v| v.1),
        radius: shapes.radius,
    }
}
