//! One evaluation of the half step: criterion, every constraint row, and the summary a report
//! needs. [`GaitModel`] is the optimiser's inner loop (values, or values and exact first
//! derivatives by forward-mode dual numbers, in the 43 parameters and optionally T_s);
//! [`evaluate`] builds the full [`Evaluation`], including the dense check in time.

use super::constraints::{evaluate_rows, locate_peaks, Family, Layout, Row, MAX_PEAKS};
use super::criterion::{criterion, nodes};
use super::dense::{dense_check_relaxed, DenseCheck};
use super::half_step::{GaitError, HalfStep};
use super::params::NP;
use super::GaitSettings;
use crate::model::{Robot, NJ};
use num_dual::DualSVec64;
use serde::Serialize;

/// Scaled violation below which a row counts as satisfied (the SQP's feasibility tolerance).
pub const FEASIBILITY_TOL: f64 = 1e-6;

/// Directions per pass of the Jacobian.
pub const CHUNK: usize = 4;
/// The dual number of one chunk of the derivative pass.
pub type ChunkDual = DualSVec64<CHUNK>;

/// The gait model as a function of the parameters (and of T_s when it is a variable): fixed
/// robot, settings, row layout and quadrature nodes.
#[derive(Debug, Clone)]
pub struct GaitModel {
    pub robot: Robot,
    pub settings: GaitSettings,
    pub layout: Layout,
    /// Quadrature nodes (s, weight) over the fractions [0, 1] of the half step.
    pub nodes: Vec<(f64, f64)>,
    /// When set, T_s is free within these bounds (s): variable number [`NP`] (the 44th) of the
    /// derivative pass.
    pub ts_bounds: Option<(f64, f64)>,
    /// Per-family relaxation ε (indexed by [`Family::ordinal`]): the rows are g − ε ≤ 0.
    pub relax: [f64; Family::COUNT],
}

impl GaitModel {
    /// The model on the uniform grid of `settings`.
    pub fn new(robot: Robot, settings: GaitSettings) -> Self {
        let layout = Layout::new(&settings);
        Self::with_layout(robot, settings, layout)
    }

    /// The model with a given row layout (e.g. a refined one).
    pub fn with_layout(robot: Robot, settings: GaitSettings, layout: Layout) -> Self {
        let k = settings.knots;
        let nodes = nodes(&[0.0, k[0], k[1], 1.0], settings.quadrature);
        GaitModel {
            layout,
            robot,
            settings,
            nodes,
            ts_bounds: None,
            relax: [0.0; Family::COUNT],
        }
    }

    /// Number of constraint rows.
    pub fn rows(&self) -> usize {
        self.layout.len()
    }

    /// Number of variables of the derivative pass: 43, or 44 with T_s.
    pub fn nv(&self) -> usize {
        NP + usize::from(self.ts_bounds.is_some())
    }

    /// J(p) and g(p) (into `g`, layout order) at the settings' T_s. Returns the half step too.
    pub fn values(&self, p: &[f64; NP], g: &mut [f64]) -> Result<(f64, HalfStep<f64>), GaitError> {
        self.values_at(p, self.settings.ts, g)
    }

    /// J and g for parameters `p` and half-step duration `ts`.
    pub fn values_at(
        &self,
        p: &[f64; NP],
        ts: f64,
        g: &mut [f64],
    ) -> Result<(f64, HalfStep<f64>), GaitError> {
        let hs = HalfStep::build_with_duration(&self.robot, &self.settings, p, ts)?;
        let mut peaks = [0.0; MAX_PEAKS];
        locate_peaks(&self.robot, &self.settings, &self.layout, &hs, &mut peaks);
        let mut i = 0;
        evaluate_rows(
            &self.robot,
            &self.settings,
            &self.layout,
            &hs,
            &peaks,
            |f, v| {
                g[i] = v - self.relax[f.ordinal()];
                i += 1;
            },
        );
        debug_assert_eq!(i, g.len());
        Ok((criterion(&self.robot, &hs, &self.nodes), hs))
    }

    /// J, g, ∇J and the Jacobian of g (row-major rows × [`GaitModel::nv`]) at the settings'
    /// T_s, exact by forward-mode dual numbers. The directions are propagated in chunks of
    /// [`CHUNK`], which keeps each dual number small enough to stay in cache (measured faster
    /// than one 43-wide pass).
    pub fn values_and_derivatives(
        &self,
        p: &[f64; NP],
        g: &mut [f64],
        grad: &mut [f64],
        jac: &mut [f64],
    ) -> Result<f64, GaitError> {
        let ts = self.settings.ts;
        let nv = self.nv();
        let peaks = self.peak_fractions(p, ts)?;
        let mut j = 0.0;
        for start in (0..nv).step_by(CHUNK) {
            let hs = self.rows_chunk(p, ts, &peaks, start, g, jac)?;
            let jd = criterion(&self.robot, &hs, &self.nodes);
            copy_derivatives(&jd, 1.0, &mut grad[start..(start + CHUNK).min(nv)]);
            j = jd.re;
        }
        Ok(j)
    }

    /// Where the peak rows' maxima sit for parameters `p` and duration `ts` (the first
    /// `layout.peaks.len()` entries).
    pub fn peak_fractions(&self, p: &[f64; NP], ts: f64) -> Result<[f64; MAX_PEAKS], GaitError> {
        let mut peaks = [0.0; MAX_PEAKS];
        if !self.layout.peaks.is_empty() {
            let hs = HalfStep::build_with_duration(&self.robot, &self.settings, p, ts)?;
            locate_peaks(&self.robot, &self.settings, &self.layout, &hs, &mut peaks);
        }
        Ok(peaks)
    }

    /// The dual inputs of one chunk: the parameters and T_s, with unit derivatives in the
    /// directions `start..start + CHUNK` (direction [`NP`] is T_s when it is free).
    pub fn chunk_inputs(
        &self,
        p: &[f64; NP],
        ts: f64,
        start: usize,
    ) -> ([ChunkDual; NP], ChunkDual) {
        let width = CHUNK.min(self.nv() - start);
        let seed = |k: usize, v: f64| {
            let d = ChunkDual::from(v);
            if (start..start + width).contains(&k) {
                d.derivative(k - start)
            } else {
                d
            }
        };
        let pd: [ChunkDual; NP] = std::array::from_fn(|k| seed(k, p[k]));
        let tsd = if self.ts_bounds.is_some() {
            seed(NP, ts)
        } else {
            ChunkDual::from(ts)
        };
        (pd, tsd)
    }

    /// One chunk of the derivative pass: builds the half step with derivatives in the
    /// directions `start..start + CHUNK`, writes every row into `g` and those columns of the
    /// row-major Jacobian `jac` (row stride [`GaitModel::nv`]), and returns the half step for
    /// further quantities. `peaks` are the peak rows' maxima ([`GaitModel::peak_fractions`]).
    pub fn rows_chunk(
        &self,
        p: &[f64; NP],
        ts: f64,
        peaks: &[f64],
        start: usize,
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<HalfStep<ChunkDual>, GaitError> {
        let nv = self.nv();
        let width = CHUNK.min(nv - start);
        let (pd, tsd) = self.chunk_inputs(p, ts, start);
        let hs = HalfStep::build_with_duration(&self.robot, &self.settings, &pd, tsd)?;
        let mut i = 0;
        evaluate_rows(
            &self.robot,
            &self.settings,
            &self.layout,
            &hs,
            peaks,
            |f, v: ChunkDual| {
                g[i] = v.re - self.relax[f.ordinal()];
                copy_derivatives(&v, 1.0, &mut jac[i * nv + start..i * nv + start + width]);
                i += 1;
            },
        );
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
    /// Half-step duration T_s (s).
    pub ts: f64,
    pub criterion: f64,
    pub step_length: f64,
    pub speed: f64,
    /// Every row value, layout order.
    pub g: Vec<f64>,
    pub layout: Layout,
    /// Worst scaled violation over all rows (≤ 0 means feasible).
    pub max_violation: f64,
    /// Worst row of each family of the constraint set, in `Family::ALL` order.
    pub worst: Vec<FamilyWorst>,
    pub half_step: HalfStep<f64>,
    /// The path constraints checked densely in time (between the rows' times too).
    pub dense: DenseCheck,
    /// Where each refinement (peak) row's maximum sits (s), `layout.peaks` order.
    pub peak_times: Vec<f64>,
}

/// Evaluates `p` fully at the model's T_s.
pub fn evaluate(model: &GaitModel, p: &[f64; NP]) -> Result<Evaluation, GaitError> {
    evaluate_at(model, p, model.settings.ts)
}

/// Evaluates `p` fully at half-step duration `ts`.
pub fn evaluate_at(model: &GaitModel, p: &[f64; NP], ts: f64) -> Result<Evaluation, GaitError> {
    let mut g = vec![0.0; model.rows()];
    let (criterion, hs) = model.values_at(p, ts, &mut g)?;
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
        if let Some((mut row, value)) = best {
            // Row times were laid out at the settings' T_s.
            row.time = row.time.map(|t| t / model.settings.ts * ts);
            worst.push(FamilyWorst {
                family: fam,
                value,
                row,
            });
        }
    }
    let max_violation = g.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let dense = dense_check_relaxed(&model.robot, &model.settings, &hs, &model.relax);
    let mut peaks = [0.0; MAX_PEAKS];
    locate_peaks(
        &model.robot,
        &model.settings,
        &model.layout,
        &hs,
        &mut peaks,
    );
    let peak_times = peaks[..model.layout.peaks.len()]
        .iter()
        .map(|s| s * ts)
        .collect();
    Ok(Evaluation {
        params: *p,
        ts,
        criterion,
        step_length: hs.step_length,
        speed: hs.speed(),
        g,
        layout: model.layout.clone(),
        max_violation,
        worst,
        half_step: hs,
        dense,
        peak_times,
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

    /// Feasible on the rows (within [`FEASIBILITY_TOL`]) and on the dense check (within its
    /// tolerance).
    pub fn is_feasible(&self) -> bool {
        self.max_violation <= FEASIBILITY_TOL && self.dense.is_feasible()
    }
}
