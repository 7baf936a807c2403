//! The gait directory: `gait.json` (parameters, settings, results, impact), `samples.csv` (the
//! half step sampled in time) and `robot.toml` (the robot it was planned for), so a gait
//! directory is self-contained for the validation harness.

use super::constraints::{Family, Instant};
use super::evaluation::Evaluation;
use super::params::{name, NP};
use super::GaitSettings;
use crate::io::{write_atomic, WriteError};
use crate::model::{Robot, NJ};
use crate::robot_file::ModelError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Number of sampling intervals in `samples.csv`.
pub const SAMPLES: usize = 116;

/// The impact summary in gait.json.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ImpactRecord {
    /// Joint rates just before touchdown (rad/s).
    pub dq_minus: Vec<f64>,
    /// Joint rates just after, before relabelling (rad/s).
    pub dq_plus: Vec<f64>,
    /// Ground impulse on the landing foot: ix, iy, iz (N·s), jx, jy, jz (N·m·s, about O13), R0.
    pub impulse: Vec<f64>,
    /// Kinetic energy lost (J).
    pub energy_lost: f64,
}

/// The joint trajectories exactly as the planner evaluates them: on each piece k
/// (`knots[k] ≤ t ≤ knots[k+1]`) joint j is the cubic Hermite polynomial with values `q[k][j]`,
/// `q[k+1][j]` and slopes `dq[k][j]`, `dq[k+1][j]` (rad/s) at the ends (eq. 26; the slopes make
/// it C² at the interior knots).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SplineRecord {
    /// Knot times 0, t1, t2, T_s (s).
    pub knots: Vec<f64>,
    /// Knot positions, `q[k][j]` (rad), joints 1..12.
    pub q: Vec<Vec<f64>>,
    /// Knot slopes q̇, `dq[k][j]` (rad/s).
    pub dq: Vec<Vec<f64>>,
}

/// The worst value of one family on the dense check.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct DenseWorstRecord {
    /// Largest scaled value (≤ tolerance satisfied).
    pub value: f64,
    /// Where (s).
    pub time: f64,
    /// 1-based joint, corner or axis.
    pub index: usize,
}

/// The dense check in gait.json.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct DenseRecord {
    /// Whether every path family is within `tolerance` between the grid points too.
    pub feasible: bool,
    pub tolerance: f64,
    pub max_violation: f64,
    /// Family → worst value, time and index.
    pub worst: BTreeMap<String, DenseWorstRecord>,
    /// Largest sample step (s), the fine step and window next to the impact (s), the number
    /// of sampled times and of maxima located between samples.
    pub step: f64,
    pub fine_step: f64,
    pub fine_window: f64,
    pub samples: usize,
    pub located_maxima: usize,
    /// The rows the planner added to the uniform grid where a dense check found a violation:
    /// each the maximum of one row over a time bracket.
    pub refinement_rows: Vec<RefinementRecord>,
}

/// The nearest approach of two links' shapes, or of a link and the ground, in gait.json.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct NearestRecord {
    /// Signed distance (m), negative when the shapes overlap.
    pub distance: f64,
    /// When (s).
    pub time: f64,
    /// The two links by name (model labelling of the half step: the swing link first), or the
    /// link and `"ground"`.
    pub links: [String; 2],
}

/// The true minimum distances between the links' shapes along the dense grid
/// ([`super::dense::shape_clearance`]): the simulator's foot boxes and a capsule of radius
/// `radius` around every other link's bone.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ShapeClearanceRecord {
    /// Swing leg (links 7–12) against stance leg (links 0–5).
    pub swing_to_stance: NearestRecord,
    /// Swing links 7–11 against the ground; the swing foot's box is left out (its sole corners
    /// are the swing-clearance rows' and it rests on the ground at lift-off and touchdown).
    pub swing_to_ground: NearestRecord,
    /// Capsule radius (m).
    pub radius: f64,
}

impl ShapeClearanceRecord {
    /// The record of a half step's shape clearance.
    pub fn of(robot: &Robot, c: &super::dense::ShapeClearance) -> Self {
        let name =
            |k: Option<usize>| k.map_or("ground".to_string(), |k| robot.links[k].name.clone());
        let rec = |n: &super::dense::NearestAt| NearestRecord {
            distance: n.distance,
            time: n.time,
            links: [name(Some(n.link1)), name(n.link2)],
        };
        ShapeClearanceRecord {
            swing_to_stance: rec(&c.legs),
            swing_to_ground: rec(&c.ground),
            radius: c.radius,
        }
    }

    /// The smaller of the two minima (m).
    pub fn min_distance(&self) -> f64 {
        self.swing_to_stance
            .distance
            .min(self.swing_to_ground.distance)
    }
}

/// One refinement row: max over t ∈ [from, to] of one path row, reached at `at`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RefinementRecord {
    pub family: String,
    pub index: usize,
    pub from: f64,
    pub to: f64,
    pub at: f64,
}

/// Solver outcome, when the gait came from the optimiser.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SolverRecord {
    pub status: String,
    pub iterations: usize,
    pub evaluations: usize,
    pub seconds: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_target: Option<f64>,
    /// Bounds of T_s (s) when it was optimised with the parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ts_bounds: Option<[f64; 2]>,
    /// Dense-check refinement rounds (each a warm re-solve with rows added where the dense check
    /// found a violation) and the SQP iterations they took, included in `iterations`.
    #[serde(default)]
    pub refinement_rounds: usize,
    #[serde(default)]
    pub refinement_iterations: usize,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub log: Vec<serde_json::Value>,
}

/// gait.json.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GaitFile {
    /// Robot name; the robot itself is in `robot.toml` beside this file.
    pub robot: String,
    pub ts: f64,
    pub params: BTreeMap<String, f64>,
    /// Half-step length d (m).
    pub step_length: f64,
    /// Average speed v = d / T_s (m/s).
    pub speed: f64,
    /// J = (1/d) ∫ ΓᵀΓ dt (N²·m·s).
    pub criterion: f64,
    /// Feasible: every row within 1e-6 and the dense check within its tolerance.
    #[serde(default)]
    pub feasible: bool,
    /// Worst scaled constraint value on the rows (≤ 0 means feasible).
    pub max_violation: f64,
    /// Family → worst scaled value.
    pub violations: BTreeMap<String, f64>,
    /// Family → where the worst value sits (e.g. `torque[3] t=0.410s`).
    pub worst_rows: BTreeMap<String, String>,
    pub impact: ImpactRecord,
    /// The path constraints checked between the rows' times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dense_check: Option<DenseRecord>,
    /// The links' shapes' minimum distances along the dense grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_clearance: Option<ShapeClearanceRecord>,
    /// The joint splines (what samples.csv samples), to rebuild the trajectory exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spline: Option<SplineRecord>,
    /// Mean vertical stance reaction over the half step (N).
    pub mean_vertical_reaction: f64,
    /// Smallest distance from the CoP to the sole's edge over the grid (m).
    pub min_cop_margin: f64,
    pub settings: GaitSettings,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverRecord>,
}

#[derive(Debug, thiserror::Error)]
pub enum GaitFileError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: malformed gait file: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: params: {problem}")]
    Params { file: String, problem: String },
    #[error("{file}: {field}: {problem}")]
    Invalid {
        file: String,
        field: String,
        problem: String,
    },
    #[error(transparent)]
    Robot(#[from] ModelError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error("refusing to write a non-finite value ({what}): the evaluation is not finite")]
    NotFinite { what: String },
}

impl GaitFile {
    /// The record of an evaluation.
    pub fn new(
        robot: &Robot,
        settings: &GaitSettings,
        ev: &Evaluation,
        solver: Option<SolverRecord>,
    ) -> Self {
        let hs = &ev.half_step;
        let imp = &hs.impact;
        let stats = stance_statistics(robot, ev);
        let spline = &hs.spline;
        let dense = &ev.dense;
        let refinement: Vec<RefinementRecord> = ev
            .layout
            .peaks
            .iter()
            .zip(&ev.peak_times)
            .map(|(p, &at)| {
                let (family, index) = super::constraints::path_slot(p.slot);
                RefinementRecord {
                    family: family.key().to_string(),
                    index,
                    from: p.lo * ev.ts,
                    to: p.hi * ev.ts,
                    at,
                }
            })
            .collect();
        GaitFile {
            robot: robot.name.clone(),
            ts: ev.ts,
            params: (0..NP).map(|k| (name(k), ev.params[k])).collect(),
            step_length: ev.step_length,
            speed: ev.speed,
            criterion: ev.criterion,
            feasible: ev.is_feasible(),
            max_violation: ev.max_violation,
            violations: ev
                .worst
                .iter()
                .map(|w| (w.family.key().to_string(), w.value))
                .collect(),
            worst_rows: ev
                .worst
                .iter()
                .map(|w| (w.family.key().to_string(), w.row.describe()))
                .collect(),
            impact: ImpactRecord {
                dq_minus: hs.dq_minus.to_vec(),
                dq_plus: imp.dq_plus.to_vec(),
                impulse: imp.impulse.to_array().to_vec(),
                energy_lost: imp.energy_lost(),
            },
            dense_check: Some(DenseRecord {
                feasible: dense.is_feasible(),
                tolerance: dense.tolerance,
                max_violation: dense.max_violation,
                worst: dense
                    .worst
                    .iter()
                    .map(|w| {
                        (
                            w.family.key().to_string(),
                            DenseWorstRecord {
                                value: w.value,
                                time: w.time,
                                index: w.index,
                            },
                        )
                    })
                    .collect(),
                step: dense.grid.step,
                fine_step: dense.grid.fine_step,
                fine_window: dense.grid.fine_window,
                samples: dense.grid.samples,
                located_maxima: dense.grid.located_maxima,
                refinement_rows: refinement,
            }),
            shape_clearance: Some(ShapeClearanceRecord::of(
                robot,
                &super::dense::shape_clearance(robot, settings, hs),
            )),
            spline: Some(SplineRecord {
                knots: spline.knots.to_vec(),
                q: spline.y.iter().map(|r| r.to_vec()).collect(),
                dq: spline.m.iter().map(|r| r.to_vec()).collect(),
            }),
            mean_vertical_reaction: stats.0,
            min_cop_margin: stats.1,
            settings: GaitSettings {
                ts: ev.ts,
                ..settings.clone()
            },
            solver,
        }
    }

    /// The parameter vector.
    pub fn param_vector(&self, file: &str) -> Result<[f64; NP], GaitFileError> {
        let mut p = [0.0; NP];
        for (k, v) in p.iter_mut().enumerate() {
            let n = name(k);
            *v = *self.params.get(&n).ok_or_else(|| GaitFileError::Params {
                file: file.to_string(),
                problem: format!("missing parameter {n}"),
            })?;
        }
        super::params::check(&p, file).map_err(|e| GaitFileError::Params {
            file: file.to_string(),
            problem: match e {
                super::params::ParamError::OutOfRange {
                    field,
                    value,
                    bound,
                    unit,
                    ..
                } => format!(
                    "{field}: {} is out of range (|value| ≤ {bound:.4} {unit})",
                    crate::scalar::show(value)
                ),
                super::params::ParamError::NotFinite { field, value, .. } => {
                    format!("{field}: must be a finite number, got {value}")
                }
                other => other.to_string(),
            },
        })?;
        if let Some(extra) = self
            .params
            .keys()
            .find(|k| !(0..NP).any(|i| name(i) == **k))
        {
            return Err(GaitFileError::Params {
                file: file.to_string(),
                problem: format!("unknown parameter {extra}"),
            });
        }
        Ok(p)
    }
}

/// Mean vertical stance reaction (quadrature over the half step) and the smallest CoP margin to
/// the sole edge on the constraint grid.
pub fn stance_statistics(robot: &Robot, ev: &Evaluation) -> (f64, f64) {
    let hs = &ev.half_step;
    let ts = hs.spline.duration();
    let nodes = super::criterion::nodes(&hs.spline.knots, 8);
    let mean = nodes
        .iter()
        .map(|&(t, w)| w * Instant::at(robot, hs, t).dynamics.reaction.force.x)
        .sum::<f64>()
        / ts;
    let foot = &robot.foot;
    let (hy, hz) = (0.5 * foot.width, 0.5 * foot.length);
    let mut margin = f64::INFINITY;
    for k in 0..=SAMPLES {
        let t = ts * k as f64 / SAMPLES as f64;
        let (y, z) = Instant::at(robot, hs, t).dynamics.reaction.cop();
        let m = (hy - (y - foot.center[0]).abs()).min(hz - (z - foot.center[1]).abs());
        margin = margin.min(m);
    }
    (mean, margin)
}

/// The columns of samples.csv.
pub fn sample_header() -> Vec<String> {
    let mut h = vec!["t".to_string()];
    for p in ["q", "dq", "ddq", "tau"] {
        h.extend((1..=NJ).map(|j| format!("{p}{j}")));
    }
    h.extend(["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"].map(String::from));
    h
}

/// samples.csv as text: the half step at `SAMPLES + 1` equally spaced times.
pub fn samples_csv(robot: &Robot, ev: &Evaluation) -> String {
    let hs = &ev.half_step;
    let ts = hs.spline.duration();
    let rows = (0..=SAMPLES).map(|k| {
        let t = ts * k as f64 / SAMPLES as f64;
        let ins = Instant::at(robot, hs, t);
        let r = &ins.dynamics.reaction;
        let (cy, cz) = r.cop();
        let mut row = vec![t];
        row.extend_from_slice(&ins.state.q);
        row.extend_from_slice(&ins.state.dq);
        row.extend_from_slice(&ins.state.ddq);
        row.extend_from_slice(&ins.dynamics.tau);
        row.extend_from_slice(&r.to_array());
        row.extend([cy, cz]);
        row
    });
    crate::io::float_csv(&sample_header(), rows)
}

/// Writes gait.json, samples.csv and robot.toml into `dir`; returns the paths. A record or a
/// sample that is not finite is refused (JSON would write it as `null`, CSV as `NaN`), before
/// anything is written.
pub fn write_gait_dir(
    dir: &Path,
    robot: &Robot,
    record: &GaitFile,
    ev: &Evaluation,
) -> Result<Vec<PathBuf>, GaitFileError> {
    let samples = samples_csv(robot, ev);
    if let Some(field) = record.non_finite_field() {
        return Err(GaitFileError::NotFinite {
            what: format!("gait.json field {field}"),
        });
    }
    if let Err((line, column)) = crate::io::check_csv_finite(&samples) {
        return Err(GaitFileError::NotFinite {
            what: format!("samples.csv line {line}, column {column}"),
        });
    }
    let json = serde_json::to_string_pretty(record).expect("gait record serialises");
    let paths = [
        dir.join("gait.json"),
        dir.join("samples.csv"),
        dir.join("robot.toml"),
    ];
    write_atomic(&paths[0], json.as_bytes())?;
    write_atomic(&paths[1], samples.as_bytes())?;
    write_atomic(&paths[2], robot.to_toml().as_bytes())?;
    Ok(paths.to_vec())
}

/// Relative tolerance of the consistency check of a gait file's derived fields against their
/// recomputation (the writer stores exact round-trip values; 1e-9 leaves room for another
/// platform's last-bit differences).
pub const CONSISTENCY_TOL: f64 = 1e-9;

impl GaitFile {
    /// The first number of the record that is not finite (`None`: all are).
    pub fn non_finite_field(&self) -> Option<String> {
        let scalars = [
            ("ts", self.ts),
            ("step_length", self.step_length),
            ("speed", self.speed),
            ("criterion", self.criterion),
            ("max_violation", self.max_violation),
            ("mean_vertical_reaction", self.mean_vertical_reaction),
            ("min_cop_margin", self.min_cop_margin),
            ("impact.energy_lost", self.impact.energy_lost),
        ];
        let arrays = [
            ("impact.dq_minus", &self.impact.dq_minus),
            ("impact.dq_plus", &self.impact.dq_plus),
            ("impact.impulse", &self.impact.impulse),
        ];
        scalars
            .iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(k, _)| k.to_string())
            .or_else(|| {
                arrays.iter().find_map(|(k, a)| {
                    a.iter()
                        .position(|v| !v.is_finite())
                        .map(|i| format!("{k}[{i}]"))
                })
            })
            .or_else(|| {
                self.params
                    .iter()
                    .chain(self.violations.iter())
                    .find(|(_, v)| !v.is_finite())
                    .map(|(k, _)| k.clone())
            })
    }

    /// Checks the record against itself and against the half step its parameters and settings
    /// define on `robot`: `ts` equals `settings.ts`, the robot's name, and `step_length`,
    /// `speed`, `criterion` and the impact (`dq_minus`, `dq_plus`, `impulse`, `energy_lost`)
    /// equal their recomputation within [`CONSISTENCY_TOL`] (relative). Errors name the field.
    pub fn check_consistency(
        &self,
        p: &[f64; NP],
        robot: &Robot,
        file: &str,
    ) -> Result<(), GaitFileError> {
        let bad = |field: &str, problem: String| GaitFileError::Invalid {
            file: file.to_string(),
            field: field.to_string(),
            problem,
        };
        if let Some(field) = self.non_finite_field() {
            return Err(bad(&field, "must be a finite number".into()));
        }
        self.settings
            .validate()
            .map_err(|e| bad(&format!("settings.{}", e.field), e.problem))?;
        if self.ts != self.settings.ts {
            return Err(bad(
                "ts",
                format!(
                    "{} disagrees with settings.ts = {} (the half step's duration)",
                    self.ts, self.settings.ts
                ),
            ));
        }
        if self.robot != robot.name {
            return Err(bad(
                "robot",
                format!(
                    "`{}` but the robot beside it (robot.toml, or SPEJBL when there is none) is `{}`",
                    self.robot, robot.name
                ),
            ));
        }
        let model = super::evaluation::GaitModel::new(robot.clone(), self.settings.clone());
        let ev = super::evaluation::evaluate(&model, p).map_err(|e| {
            bad(
                "params",
                format!("the parameters do not define a half step: {e}"),
            )
        })?;
        let hs = &ev.half_step;
        let close =
            |a: f64, b: f64| (a - b).abs() <= CONSISTENCY_TOL * a.abs().max(b.abs()).max(1.0);
        let scalars = [
            ("step_length", self.step_length, ev.step_length),
            ("speed", self.speed, ev.speed),
            ("criterion", self.criterion, ev.criterion),
            (
                "impact.energy_lost",
                self.impact.energy_lost,
                hs.impact.energy_lost(),
            ),
        ];
        for (field, stored, computed) in scalars {
            if !close(stored, computed) {
                return Err(bad(
                    field,
                    format!(
                        "{stored} disagrees with {computed} recomputed from params and settings"
                    ),
                ));
            }
        }
        let arrays: [(&str, &Vec<f64>, Vec<f64>); 3] = [
            (
                "impact.dq_minus",
                &self.impact.dq_minus,
                hs.dq_minus.to_vec(),
            ),
            (
                "impact.dq_plus",
                &self.impact.dq_plus,
                hs.impact.dq_plus.to_vec(),
            ),
            (
                "impact.impulse",
                &self.impact.impulse,
                hs.impact.impulse.to_array().to_vec(),
            ),
        ];
        for (field, stored, computed) in arrays {
            if stored.len() != computed.len() {
                return Err(bad(
                    field,
                    format!("expected {} values, found {}", computed.len(), stored.len()),
                ));
            }
            if let Some(i) = (0..stored.len()).find(|&i| !close(stored[i], computed[i])) {
                return Err(bad(
                    &format!("{field}[{i}]"),
                    format!(
                        "{} disagrees with {} recomputed from params and settings",
                        stored[i], computed[i]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Reads a gait directory (or a gait.json path): the record, its parameters and its robot.
pub fn read_gait(path: &Path) -> Result<(GaitFile, [f64; NP], Robot), GaitFileError> {
    let json_path = if path.is_dir() {
        path.join("gait.json")
    } else {
        path.to_path_buf()
    };
    let file = json_path.display().to_string();
    let text = std::fs::read_to_string(&json_path).map_err(|source| GaitFileError::Io {
        file: file.clone(),
        source,
    })?;
    let robot_path = json_path.with_file_name("robot.toml");
    let robot = if robot_path.exists() {
        Robot::load(&robot_path)?
    } else {
        Robot::spejbl()
    };
    let (record, p) = parse_gait(&text, &file, &robot)?;
    Ok((record, p, robot))
}

/// Parses gait.json text (`file` names it in errors) and checks it: its parameters (finite,
/// within their bounds), its settings, and its consistency with `robot` and with itself
/// ([`GaitFile::check_consistency`]).
pub fn parse_gait(
    text: &str,
    file: &str,
    robot: &Robot,
) -> Result<(GaitFile, [f64; NP]), GaitFileError> {
    let record: GaitFile = serde_json::from_str(text).map_err(|e| GaitFileError::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let p = record.param_vector(file)?;
    record.check_consistency(&p, robot, file)?;
    Ok((record, p))
}

/// Families in report order with their descriptions (for tables).
pub fn family_table() -> Vec<(&'static str, &'static str)> {
    Family::ALL
        .iter()
        .map(|f| (f.key(), f.description()))
        .collect()
}
