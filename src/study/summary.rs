//! What a study found, from its points: counts; on a grid, the smallest feasible point (and the
//! smallest that walks, when replayed); one at a time, the change of d, v and J per variable,
//! ranked; sampled, the failure (and fall) rate against each input in bins. Also its text form
//! (`summary.md`, and what `gaitlab study` prints).

use super::apply::{Kind, Value};
use super::points::Design;
use super::run_point::PointResult;
use super::table::{StudyOutput, VariableInfo};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Bins of the rate curves of a sampled study.
pub const RATE_BINS: usize = 8;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub points: usize,
    /// Plans optimal and feasible (every point, when the study does not plan).
    pub feasible: usize,
    /// Infeasible, an error, or a replay that did not walk every half step (or failed a
    /// tolerance).
    pub failed: usize,
    pub errors: usize,
    pub replayed: usize,
    pub walked: usize,
    pub fell: usize,
    /// Grid: the feasible point with the smallest product of the varied values (for two sole
    /// scale factors: the smallest sole area).
    pub smallest_feasible: Option<Extreme>,
    /// The same among the points whose replay walked every half step.
    pub smallest_walking: Option<Extreme>,
    /// One at a time: each variable's effect, largest change of d first.
    pub ranking: Vec<Rank>,
    /// Sampled: the rates against each variable.
    pub rates: Vec<RateCurve>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    pub index: usize,
    pub values: Vec<Value>,
    pub absolute: BTreeMap<String, f64>,
    pub criterion: Option<f64>,
    pub step_length: Option<f64>,
}

/// One variable of a one-at-a-time study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rank {
    pub variable: String,
    pub rows: Vec<RankRow>,
    /// Largest |relative change| of d and of J over the variable's values.
    pub max_step_length_change: Option<f64>,
    pub max_criterion_change: Option<f64>,
}

/// Relative changes from the base point (0.1 = +10 %).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RankRow {
    pub index: usize,
    pub value: Value,
    pub feasible: bool,
    /// The solver's status (or the point's error).
    pub status: String,
    pub step_length_change: Option<f64>,
    pub speed_change: Option<f64>,
    pub criterion_change: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RateCurve {
    pub variable: String,
    pub bins: Vec<Bin>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    pub lo: f64,
    pub hi: f64,
    pub count: usize,
    pub failed: usize,
    pub fell: usize,
}

impl Summary {
    pub fn of(design: Design, vars: &[VariableInfo], points: &[PointResult]) -> Summary {
        let replayed: Vec<_> = points.iter().filter_map(|p| p.replay.as_ref()).collect();
        let walking = |p: &PointResult| p.feasible() && p.replay.as_ref().is_some_and(|r| r.walked);
        Summary {
            points: points.len(),
            feasible: points.iter().filter(|p| p.feasible()).count(),
            failed: points.iter().filter(|p| p.failed()).count(),
            errors: points.iter().filter(|p| p.error.is_some()).count(),
            replayed: replayed.len(),
            walked: replayed.iter().filter(|r| r.walked).count(),
            fell: replayed.iter().filter(|r| r.fell).count(),
            smallest_feasible: (design == Design::Grid)
                .then(|| smallest(points, |p| p.feasible() && p.plan.is_some()))
                .flatten(),
            smallest_walking: (design == Design::Grid && !replayed.is_empty())
                .then(|| smallest(points, walking))
                .flatten(),
            ranking: if design == Design::OneAtATime {
                ranking(vars, points)
            } else {
                Vec::new()
            },
            rates: if design == Design::Random {
                rates(vars, points)
            } else {
                Vec::new()
            },
        }
    }
}

/// The point of `keep` with the smallest product of its values (all numeric and positive).
fn smallest(points: &[PointResult], keep: impl Fn(&PointResult) -> bool) -> Option<Extreme> {
    let product = |p: &PointResult| -> Option<f64> {
        p.values
            .iter()
            .try_fold(1.0, |acc, v| v.num().filter(|x| *x > 0.0).map(|x| acc * x))
    };
    let mut best: Option<(f64, &PointResult)> = None;
    for p in points.iter().filter(|p| keep(p)) {
        if let Some(x) = product(p) {
            if best.is_none_or(|b| x < b.0) {
                best = Some((x, p));
            }
        }
    }
    best.map(|(_, p)| Extreme {
        index: p.index,
        values: p.values.clone(),
        absolute: p.absolute.clone(),
        criterion: p.plan.as_ref().and_then(|o| o.criterion),
        step_length: p.plan.as_ref().and_then(|o| o.step_length),
    })
}

fn ranking(vars: &[VariableInfo], points: &[PointResult]) -> Vec<Rank> {
    let Some(base) = points
        .iter()
        .find(|p| p.varied.is_none())
        .and_then(|p| p.plan.clone())
    else {
        return Vec::new();
    };
    let rel = |x: Option<f64>, x0: Option<f64>| match (x, x0) {
        (Some(x), Some(x0)) if x0 != 0.0 => Some(x / x0 - 1.0),
        _ => None,
    };
    let mut out: Vec<Rank> = vars
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let rows: Vec<RankRow> = points
                .iter()
                .filter(|p| p.varied == Some(i))
                .map(|p| {
                    let o = p.plan.as_ref().filter(|o| o.feasible);
                    RankRow {
                        index: p.index,
                        value: p.values[i].clone(),
                        feasible: o.is_some(),
                        status: match (&p.plan, &p.error) {
                            (Some(o), _) => o.status.clone(),
                            (None, Some(e)) => e.clone(),
                            (None, None) => String::new(),
                        },
                        step_length_change: rel(o.and_then(|o| o.step_length), base.step_length),
                        speed_change: rel(o.and_then(|o| o.speed), base.speed),
                        criterion_change: rel(o.and_then(|o| o.criterion), base.criterion),
                    }
                })
                .collect();
            let max = |f: fn(&RankRow) -> Option<f64>| {
                rows.iter()
                    .filter_map(f)
                    .map(f64::abs)
                    .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.max(b))))
            };
            Rank {
                variable: v.name.clone(),
                max_step_length_change: max(|r| r.step_length_change),
                max_criterion_change: max(|r| r.criterion_change),
                rows,
            }
        })
        .collect();
    out.sort_by(|a, b| {
        let key = |r: &Rank| r.max_step_length_change.unwrap_or(-1.0);
        key(b)
            .total_cmp(&key(a))
            .then_with(|| a.variable.cmp(&b.variable))
    });
    out
}

fn rates(vars: &[VariableInfo], points: &[PointResult]) -> Vec<RateCurve> {
    vars.iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let (lo, hi) = (v.min?, v.max?);
            if !(hi > lo) {
                return None;
            }
            let w = (hi - lo) / RATE_BINS as f64;
            let mut bins: Vec<Bin> = (0..RATE_BINS)
                .map(|k| Bin {
                    lo: lo + w * k as f64,
                    hi: if k + 1 == RATE_BINS {
                        hi
                    } else {
                        lo + w * (k + 1) as f64
                    },
                    count: 0,
                    failed: 0,
                    fell: 0,
                })
                .collect();
            for p in points {
                let Some(x) = p.values.get(i).and_then(Value::num) else {
                    continue;
                };
                let k = (((x - lo) / w).floor().max(0.0) as usize).min(RATE_BINS - 1);
                bins[k].count += 1;
                bins[k].failed += usize::from(p.failed());
                bins[k].fell += usize::from(p.replay.as_ref().is_some_and(|r| r.fell));
            }
            Some(RateCurve {
                variable: v.name.clone(),
                bins,
            })
        })
        .collect()
}

/// A number for the text summary (4 significant digits).
fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v != 0.0 && v.is_finite() => {
            let decimals = (3.0 - v.abs().log10().floor()).clamp(0.0, 10.0) as usize;
            let t = format!("{v:.decimals$}");
            // 4 significant digits, without trailing zeros.
            if t.contains('.') {
                t.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                t
            }
        }
        Some(v) => format!("{v}"),
        None => "–".into(),
    }
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{:+.1} %", 100.0 * v))
}

fn point_text(e: &Extreme, vars: &[VariableInfo]) -> String {
    let vals: Vec<String> = vars
        .iter()
        .zip(&e.values)
        .map(|(v, x)| format!("{} = {x}", v.name))
        .collect();
    // The absolute values a relative variable (a scale factor) stands for; a variable that is
    // its own absolute value is listed once, above.
    let abs: Vec<String> = e
        .absolute
        .iter()
        .filter(|(k, v)| {
            !vars.iter().zip(&e.values).any(|(var, x)| {
                var.kind == Kind::Value && var.paths == [k.as_str()] && x.num() == Some(**v)
            })
        })
        .map(|(k, v)| format!("{k} = {}", num(Some(*v))))
        .collect();
    format!(
        "point {} ({}{}){}",
        e.index,
        vals.join(", "),
        if abs.is_empty() {
            String::new()
        } else {
            format!("; {}", abs.join(", "))
        },
        // A point that was not planned (a validate study) has no J or d of its own.
        if e.criterion.is_none() && e.step_length.is_none() {
            String::new()
        } else {
            format!(": J = {}, d = {} m", num(e.criterion), num(e.step_length))
        }
    )
}

/// The summary as Markdown (also what the command prints).
pub fn text(o: &StudyOutput) -> String {
    let s = &o.summary;
    let mut t = format!("# Study `{}`\n\n", o.name);
    if !o.description.trim().is_empty() {
        t.push_str(&format!("{}\n\n", o.description.trim()));
    }
    let snake = |v: serde_json::Result<serde_json::Value>| match v {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    };
    // A study that does not plan has no feasibility to count: its points are replays.
    let plans = o.action.plans();
    t.push_str(&format!(
        "{} points ({}, {}): {}{} failed{}",
        s.points,
        snake(serde_json::to_value(o.design))
            + &(if o.design == crate::study::Design::Random {
                format!(", seed {}", o.seed)
            } else {
                String::new()
            }),
        snake(serde_json::to_value(o.action)),
        if plans {
            format!("{} feasible, ", s.feasible)
        } else {
            String::new()
        },
        s.failed,
        if s.errors > 0 {
            format!(" ({} errors)", s.errors)
        } else {
            String::new()
        }
    ));
    if s.replayed > 0 {
        t.push_str(&format!(
            "; {} replayed: {} walked every half step, {} fell",
            s.replayed, s.walked, s.fell
        ));
    }
    t.push_str(".\n");
    if let Some(b) = &o.base {
        t.push_str(&format!(
            "\nBase plan: {}, J = {}, d = {} m, v = {} m/s.\n",
            b.status,
            num(b.criterion),
            num(b.step_length),
            num(b.speed)
        ));
    }
    if o.design == Design::Grid {
        match &s.smallest_feasible {
            _ if !plans => {}
            Some(e) => t.push_str(&format!(
                "\nSmallest feasible {}\n",
                point_text(e, &o.variables)
            )),
            None => {
                t.push_str("\nNo point is feasible (or the values are not all positive numbers).\n")
            }
        }
        if s.replayed > 0 {
            match &s.smallest_walking {
                Some(e) => t.push_str(&format!(
                    "Smallest that walks every half step in rapier: {}\n",
                    point_text(e, &o.variables)
                )),
                None => t.push_str("No replayed point walked every half step.\n"),
            }
        }
    }
    if !s.ranking.is_empty() {
        t.push_str("\n| variable | value | Δd | Δv | ΔJ |\n|---|---|---|---|---|\n");
        for r in &s.ranking {
            for row in &r.rows {
                t.push_str(&format!(
                    "| `{}` | {} | {} | {} | {} |\n",
                    r.variable,
                    row.value,
                    if row.feasible {
                        pct(row.step_length_change)
                    } else {
                        row.status.clone()
                    },
                    pct(row.speed_change),
                    pct(row.criterion_change)
                ));
            }
        }
    }
    for c in &s.rates {
        t.push_str(&format!(
            "\n| `{}` | samples | failed{} |\n|---|---|---|{}\n",
            c.variable,
            if s.replayed > 0 { " | fell" } else { "" },
            if s.replayed > 0 { "---|" } else { "" }
        ));
        for b in &c.bins {
            let rate = |k: usize| {
                if b.count > 0 {
                    format!("{k} ({:.0} %)", 100.0 * k as f64 / b.count as f64)
                } else {
                    "–".into()
                }
            };
            t.push_str(&format!(
                "| {}–{} | {} | {}{} |\n",
                num(Some(b.lo)),
                num(Some(b.hi)),
                b.count,
                rate(b.failed),
                if s.replayed > 0 {
                    format!(" | {}", rate(b.fell))
                } else {
                    String::new()
                }
            ));
        }
    }
    t
}
