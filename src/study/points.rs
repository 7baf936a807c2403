//! The point set of a study: its variables' values on a grid (the product of every variable's
//! list), one variable at a time around the base, or by seeded random sampling; the fixed order
//! of the points, their blocks (the unit of warm starts, of parallel work and of sharding), the
//! shards, and the normalised distance between points that chooses a warm start.

use super::apply::{Kind, Target, Value};
use super::rng::{Rng, Stream};
use serde::{Deserialize, Serialize};

/// How the points are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Every combination of the variables' values (the first variable varies slowest).
    #[default]
    Grid,
    /// The base point, then each variable through its values with the others at their base.
    OneAtATime,
    /// `samples` points, each variable drawn from its distribution (seeded).
    Random,
}

/// The values a variable takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Spec {
    /// A list (a grid, one-at-a-time, or a uniform choice in a random design).
    List(Vec<Value>),
    Uniform(f64, f64),
    /// log-uniform on [a, b], 0 < a < b.
    LogUniform(f64, f64),
    /// Normal with this mean and standard deviation.
    Normal(f64, f64),
}

/// One varied input: its name (a table column), its paths (all set to the same number), whether
/// the number is a value or a scale factor, its values, and its base value.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub paths: Vec<String>,
    pub targets: Vec<Target>,
    pub kind: Kind,
    pub spec: Spec,
    /// The number at the base (1 for a scale factor; the base's value otherwise).
    pub base: Value,
}

impl Variable {
    /// Smallest and largest numeric value the variable can take (a normal: mean ± 2σ).
    pub fn range(&self) -> Option<(f64, f64)> {
        match &self.spec {
            Spec::List(v) => {
                let nums: Vec<f64> = v.iter().filter_map(Value::num).collect();
                let lo = nums.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = nums.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (lo <= hi).then_some((lo, hi))
            }
            Spec::Uniform(a, b) | Spec::LogUniform(a, b) => Some((*a, *b)),
            Spec::Normal(m, s) => Some((m - 2.0 * s, m + 2.0 * s)),
        }
    }

    /// The span that normalises distances along this variable (1 if it has none).
    fn span(&self) -> f64 {
        match self.range() {
            Some((lo, hi)) if hi > lo => hi - lo,
            _ => 1.0,
        }
    }

    fn draw(&self, rng: &mut Rng) -> Value {
        match &self.spec {
            Spec::List(v) => v[rng.index(v.len())].clone(),
            Spec::Uniform(a, b) => Value::Num(a + (b - a) * rng.uniform()),
            Spec::LogUniform(a, b) => {
                Value::Num((a.ln() + (b.ln() - a.ln()) * rng.uniform()).exp())
            }
            Spec::Normal(m, s) => Value::Num(m + s * rng.normal()),
        }
    }
}

/// One point of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Position in the study's order (0-based).
    pub index: usize,
    /// Block: warm starts come only from earlier points of the same block (and the base).
    pub block: usize,
    /// One value per variable, in the study file's order.
    pub values: Vec<Value>,
    /// One-at-a-time designs: the variable this point moves (`None`: the base point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub varied: Option<usize>,
}

/// Most points a study may have.
pub const MAX_POINTS: usize = 1_000_000;

/// The points of a design, in their fixed order, grouped in blocks of `block` consecutive points.
/// Errors (for the study file's `design`, `samples` field) name the problem.
pub fn point_set(
    design: Design,
    vars: &[Variable],
    samples: usize,
    seed: u64,
    block: usize,
) -> Result<Vec<Point>, String> {
    let values: Vec<(Vec<Value>, Option<usize>)> = match design {
        Design::Grid => {
            let mut total: usize = 1;
            for v in vars {
                let Spec::List(l) = &v.spec else {
                    return Err(format!(
                        "`{}`: a grid needs a list or a range of values",
                        v.name
                    ));
                };
                total = total.saturating_mul(l.len());
            }
            if total > MAX_POINTS {
                return Err(format!(
                    "the grid has {total} points, more than {MAX_POINTS}"
                ));
            }
            (0..total)
                .map(|mut n| {
                    // Row-major: the last variable varies fastest.
                    let mut vals = vec![Value::Num(0.0); vars.len()];
                    for (i, v) in vars.iter().enumerate().rev() {
                        let Spec::List(l) = &v.spec else {
                            unreachable!()
                        };
                        vals[i] = l[n % l.len()].clone();
                        n /= l.len();
                    }
                    (vals, None)
                })
                .collect()
        }
        Design::OneAtATime => {
            let base: Vec<Value> = vars.iter().map(|v| v.base.clone()).collect();
            let mut out = vec![(base.clone(), None)];
            for (i, v) in vars.iter().enumerate() {
                let Spec::List(l) = &v.spec else {
                    return Err(format!(
                        "`{}`: one at a time needs a list or a range of values",
                        v.name
                    ));
                };
                for x in l.iter().filter(|x| **x != v.base) {
                    let mut vals = base.clone();
                    vals[i] = x.clone();
                    out.push((vals, Some(i)));
                }
            }
            out
        }
        Design::Random => {
            if samples == 0 || samples > MAX_POINTS {
                return Err(format!(
                    "`samples` must be in 1..={MAX_POINTS}, got {samples}"
                ));
            }
            (0..samples)
                .map(|k| {
                    let mut rng = Rng::for_point(seed, Stream::Sample, k);
                    (vars.iter().map(|v| v.draw(&mut rng)).collect(), None)
                })
                .collect()
        }
    };
    let block = block.max(1);
    Ok(values
        .into_iter()
        .enumerate()
        .map(|(index, (values, varied))| Point {
            index,
            block: index / block,
            values,
            varied,
        })
        .collect())
}

/// Normalised distance between two points' values: each numeric variable divided by its span,
/// a categorical one counting 1 when the names differ.
pub fn distance(vars: &[Variable], a: &[Value], b: &[Value]) -> f64 {
    vars.iter()
        .zip(a.iter().zip(b))
        .map(|(v, (x, y))| match (x, y) {
            (Value::Num(x), Value::Num(y)) => ((x - y) / v.span()).powi(2),
            (x, y) => f64::from(u8::from(x != y)),
        })
        .sum::<f64>()
        .sqrt()
}

/// Shard K of N (1-based K): the blocks b with b mod N = K − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}`: expected K/N (e.g. 2/8)"))?;
        let num = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{text}`: `{s}` is not a whole number"))
        };
        let (index, count) = (num(k)?, num(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(format!(
                "`{text}`: shard K of N needs 1 ≤ K ≤ N (N ≥ 1), got K = {index}, N = {count}"
            ));
        }
        Ok(Shard { index, count })
    }

    pub fn owns(&self, block: usize) -> bool {
        block % self.count == self.index - 1
    }
}

/// Number of blocks of a point set.
pub fn block_count(points: &[Point]) -> usize {
    points.last().map_or(0, |p| p.block + 1)
}
