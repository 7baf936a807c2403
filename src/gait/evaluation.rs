//! One evaluation of the half step: criterion, every constraint row, and the summary a report
//! needs. [`GaitModel`] is the optimiser's inner loop (values, or values and exact first
//! derivatives by forward-mode dual numbers); [`evaluate`] builds the full [`Evaluation`].

use super::constraints::{evaluate_rows, Family, Layout, Row};
use super::criterion::{criterion, nodes};
use super::half_step::{GaitError, HalfStep};
use super::params::NP;
use super::GaitSettings;
use crate::model::{Robot, NJ};
use num_dual::DualSVec64;
use serde::Serialize;

/// Directions per pass of the Jacobian.
pub const CHUNK: usize = 4;
/// The dual number of one chunk of the derivative pass.
pub type ChunkDual = DualSVec64<CHUNK>;

/// The gait model as a function of the parameters: fixed robot, settings, row layout and
/// quadrature nodes.
#[derive(Debug, Clone)]
pub struct GaitModel {
    pub robot: Robot,
    pub settings: GaitSettings,
    pub layout: Layout,
    pub nodes: Vec<(f64, f64)>,
}

impl GaitModel {
    pub fn new(robot: Robot, settings: GaitSettings) -> Self {
        let ts = settings.ts;
        let k = settings.knots;
        let nodes = nodes(&[0.0, k[0] * ts, k[1] * ts, ts], settings.quadrature);
        GaitModel {
            layout: Layout::new(&settings),
            robot,
            settings,
            nodes,
        }
    }

    /// Number of constraint rows.
    pub fn rows(&self) -> usize {
        self.layout.len()
    }

    /// J(p) and g(p) (into `g`, layout order). Returns the half step too.
    pub fn values(&self, p: &[f64; NP], g: &mut [f64]) -> Result<(f64, HalfStep<f64>), GaitError> {
        let hs = HalfStep::build(&self.robot, &self.settings, p)?;
        let mut i = 0;
        evaluate_rows(&self.robot, &self.settings, &hs, |_, _, _, v| {
            g[i] = v;
            i += 1;
        });
        debug_assert_eq!(i, g.len());
        Ok((criterion(&self.robot, &hs, &self.nodes), hs))
    }

    /// J, g, ∇J and the Jacobian of g (row-major rows × 43), exact by forward-mode dual numbers.
    /// The 43 directions are propagated in chunks of [`CHUNK`], which keeps each dual number small
    /// enough to stay in cache (measured faster than one 43-wide pass).
    pub fn values_and_derivatives(
        &self,
        p: &[f64; NP],
        g: &mut [f64],
        grad: &mut [f64],
        jac: &mut [f64],
    ) -> Result<f64, GaitError> {
        let mut j = 0.0;
        for start in (0..NP).step_by(CHUNK) {
            let hs = self.rows_chunk(p, start, g, jac)?;
            let jd = criterion(&self.robot, &hs, &self.nodes);
            copy_derivatives(&jd, 1.0, &mut grad[start..(start + CHUNK).min(NP)]);
            j = jd.re;
        }
        Ok(j)
    }

    /// One chunk of the derivative pass: builds the half step with derivatives in the
    /// parameter directions `start..start + CHUNK`, writes every row into `g` and those columns
    /// of the row-major Jacobian `jac`, and returns the half step for further quantities.
    pub fn rows_chunk(
        &self,
        p: &[f64; NP],
        start: usize,
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<HalfStep<ChunkDual>, GaitError> {
        let width = CHUNK.min(NP - start);
        let pd: [ChunkDual; NP] = std::array::from_fn(|k| {
            let d = ChunkDual::from(p[k]);
            if (start..start + width).contains(&k) {
                d.derivative(k - start)
            } else {
                d
            }
        });
        let hs = HalfStep::build(&self.robot, &self.settings, &pd)?;
        let mut i = 0;
        evaluate_rows(&self.robot, &self.settings, &hs, |_, _, _, v: ChunkDual| {
            g[i] = v.re;
            copy_derivatives(&v, 1.0, &mut jac[i * NP + start..i * NP + start + width]);
            i += 1;
        });
        Ok(hs)
    }
}

/// Writes `scale` × the derivative part of `v` into `out` (its first `out.len()` directions).
pub fn copy_derivatives(v: &ChunkDual, scale: f64, out: &mut [f64]) {
    match &v.eps.0 {
        Some(e) => {
            for (o, x) in out.iter_mut().zip(e.as_slice()) {
                *o = scale * x;
            }
        }
        None => out.fill(0.0),
    }
}

/// The worst row of one family.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyWorst {
    pub family: Family,
    pub value: f64,
    pub row: Row,
}

/// A full evaluation of a parameter vector.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub params: [f64; NP],
    pub criterion: f64,
    pub step_length: f64,
    pub speed: f64,
    /// Every row value, layout order.
    pub g: Vec<f64>,
    pub layout: Layout,
    /// Worst scaled violation over all rows (≤ 0 means feasible).
    pub max_violation: f64,
    /// Worst row of each family, in `Family::ALL` order.
    pub worst: Vec<FamilyWorst>,
    pub half_step: HalfStep<f64>,
}

/// Evaluates `p` fully.
pub fn evaluate(model: &GaitModel, p: &[f64; NP]) -> Result<Evaluation, GaitError> {
    let mut g = vec![0.0; model.rows()];
    let (criterion, hs) = model.values(p, &mut g)?;
    let mut worst: Vec<FamilyWorst> = Vec::new();
    for fam in Family::ALL {
        let best = model
            .layout
            .rows
            .iter()
            .zip(&g)
            .filter(|(r, _)| r.family == fam)
            .fold(None::<(Row, f64)>, |acc, (r, v)| match acc {
                Some((_, w)) if w >= *v => acc,
                _ => Some((*r, *v)),
            });
        if let Some((row, value)) = best {
            worst.push(FamilyWorst {
                family: fam,
                value,
                row,
            });
        }
    }
    let max_violation = g.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    Ok(Evaluation {
        params: *p,
        criterion,
        step_length: hs.step_length,
        speed: hs.speed(),
        g,
        layout: model.layout.clone(),
        max_violation,
        worst,
        half_step: hs,
    })
}

impl Evaluation {
    /// Rows with value above `-tol` (active or violated), with their values.
    pub fn active(&self, tol: f64) -> Vec<(Row, f64)> {
        self.layout
            .rows
            .iter()
            .zip(&self.g)
            .filter(|(_, v)| **v > -tol)
            .map(|(r, v)| (*r, *v))
            .collect()
    }

    /// Joint velocities before the impact.
    pub fn dq_minus(&self) -> [f64; NJ] {
        self.half_step.dq_minus
    }
}
