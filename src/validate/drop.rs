//! The drop test: the impact map (eq. 11–13) checked alone, without a gait around it.
//!
//! Seeded touchdown states near the planned gait's: its seven double-support parameters
//! (y_lf, z_lf, φ_lf, x_h, y_h, z_h, θ_h) moved by up to `posture_spread` (times the leg reach
//! for lengths, in rad for angles) and solved for q ([`solve_posture`]); joint rates = the
//! plan's pre-impact rates plus a uniform ±`joint_rate`; the landing sole (O13) moving down at a
//! speed in `approach_speed` and sideways at up to `tangential_speed`, without rotating. The
//! base twist follows from the sole's: ω₀ = −J_ω q̇ and V₀ = V₁₃ − ω₀ × P₁₃ − J_v q̇ (eq. 7 with a
//! moving base). A state is kept only if every corner of the old stance sole rises at the
//! landing (after `flight` seconds of free fall), so that the map's assumption — the old stance
//! foot leaves without impulse — is the simulator's too.
//!
//! Each state is dropped in rapier with no joint torque ([`crate::sim::drop`]), and its impact
//! is measured ([`measure_impact`]) and compared with [`impact_map_moving`](crate::dynamics::impact_map_moving) on the measured
//! pre-impact state ([`compare_impact`]): joint-velocity jump, base-twist jump, impulse force
//! and impulse moment about O13.

use super::impact::{compare_impact, measure_impact, ImpactComparison};
use super::scenario::DropSpec;
use crate::gait::params::posture;
use crate::kinematics::ik::{leg_reach, solve_posture, Posture};
use crate::kinematics::{forward_kinematics, jacobian_at, Frame};
use crate::model::{Robot, NJ, NL};
use crate::plan::reference::PlannedGait;
use crate::seeded::SplitMix64;
use crate::sim::drop::{drop, DropState};
use crate::sim::frame::Side;
use crate::sim::world::foot_index;
use crate::sim::{SimError, SimSettings};
use nalgebra::Vector3;
use serde::Serialize;

const G: f64 = 9.81;

/// Why no drop test could be set up.
#[derive(Debug, thiserror::Error)]
pub enum DropError {
    #[error(
        "only {found} of the {wanted} drop states have the old stance foot rising at the landing \
         after {attempts} draws (lower drop.approach_speed or drop.joint_rate)"
    )]
    TooFewStates {
        wanted: usize,
        found: usize,
        attempts: usize,
    },
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// One drop: what was asked and how the impact map did.
#[derive(Debug, Clone, Serialize)]
pub struct DropRow {
    pub state: usize,
    /// Asked approach speed of the landing sole (m/s) and measured speed just before contact.
    pub approach_speed: f64,
    pub landing_speed: Option<f64>,
    pub tangential_speed: f64,
    /// Largest |q̇_k − q̇⁻_plan,k| of the state (rad/s).
    pub joint_rate_offset: f64,
    pub window_steps: Option<usize>,
    pub velocity_jump_rel_err: Option<f64>,
    pub base_velocity_jump_err_frac: Option<f64>,
    pub base_angular_jump_err_frac: Option<f64>,
    pub impulse_rel_err: Option<f64>,
    pub impulse_moment_err_mm: Option<f64>,
    /// Why the state has no measurement (no landing, the old stance foot touched), if so.
    pub note: Option<String>,
}

/// The drop test's rows and draws.
#[derive(Debug, Clone, Serialize)]
pub struct DropTest {
    pub rows: Vec<DropRow>,
    /// States drawn (kept + rejected because the old stance foot would not rise).
    pub draws: usize,
    pub dt: f64,
}

impl DropTest {
    /// The worst (largest) value of a row field over the measured states.
    pub fn worst(&self, f: impl Fn(&DropRow) -> Option<f64>) -> Option<f64> {
        self.rows.iter().filter_map(f).reduce(f64::max)
    }

    /// Every state landed and was measured.
    pub fn all_measured(&self) -> bool {
        self.rows.iter().all(|r| r.note.is_none())
    }
}

/// A drawn state with what was asked of it.
struct Drawn {
    state: DropState,
    approach_speed: f64,
    tangential_speed: f64,
    joint_rate_offset: f64,
}

/// Draws `spec.states` touchdown states (see the module doc).
fn draw_states(gait: &PlannedGait, spec: &DropSpec) -> Result<(Vec<Drawn>, usize), DropError> {
    let robot = &gait.robot;
    let mut rng = SplitMix64(spec.seed);
    let nominal = posture(&gait.params).to_array();
    let reach = leg_reach(robot);
    let max_draws = 50 * spec.states;
    let mut kept = Vec::with_capacity(spec.states);
    let mut draws = 0;
    while kept.len() < spec.states && draws < max_draws {
        draws += 1;
        let s = spec.posture_spread;
        let p: [f64; 7] = std::array::from_fn(|i| {
            let scale = if i == 2 || i == 6 { 1.0 } else { reach };
            nominal[i] + rng.uniform(-s, s) * scale
        });
        let offsets: [f64; NJ] =
            std::array::from_fn(|_| rng.uniform(-spec.joint_rate, spec.joint_rate));
        let down = rng.uniform(spec.approach_speed[0], spec.approach_speed[1]);
        let side = Vector3::new(
            0.0,
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ) * spec.tangential_speed
            / 2f64.sqrt();
        let Ok(q) = solve_posture(robot, &posture_of(&p)) else {
            continue;
        };
        let dq: [f64; NJ] = std::array::from_fn(|j| gait.half_step.dq_minus[j] + offsets[j]);
        let v13 = Vector3::new(-down, 0.0, 0.0) + side;
        let (v0, w0) = base_twist(robot, &q, &dq, &v13);
        if !old_foot_rises(robot, &v0, &w0, spec.flight) {
            continue;
        }
        let gap = down * spec.flight + 0.5 * G * spec.flight * spec.flight;
        kept.push(Drawn {
            state: DropState {
                q,
                dq,
                v0,
                w0,
                gap,
            },
            approach_speed: down,
            tangential_speed: side.norm(),
            joint_rate_offset: offsets.iter().fold(0.0, |m, x| m.max(x.abs())),
        });
    }
    if kept.len() < spec.states {
        return Err(DropError::TooFewStates {
            wanted: spec.states,
            found: kept.len(),
            attempts: draws,
        });
    }
    Ok((kept, draws))
}

fn posture_of(p: &[f64; 7]) -> Posture<f64> {
    Posture {
        y_lf: p[0],
        z_lf: p[1],
        phi_lf: p[2],
        x_h: p[3],
        y_h: p[4],
        z_h: p[5],
        theta_h: p[6],
    }
}

/// The base twist (V₀, ω₀) that gives the landing sole origin O13 the velocity `v13` and no
/// rotation at joint rates `dq` (R0 axes).
fn base_twist(
    robot: &Robot,
    q: &[f64; NJ],
    dq: &[f64; NJ],
    v13: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let frames: [Frame<f64>; NL + 1] = forward_kinematics(robot, q);
    let p13 = frames[NL].pos;
    let j = jacobian_at(&frames, NJ, &p13);
    let jdq = j * nalgebra::SVector::<f64, NJ>::from(*dq);
    let (jv, jw) = (jdq.fixed_rows::<3>(0), jdq.fixed_rows::<3>(3));
    let w0: Vector3<f64> = -jw;
    let v0 = v13 - w0.cross(&p13) - jv;
    (v0, w0)
}

/// Every corner of the old stance sole (R0) moves up at the landing, by at least a tenth of
/// the landing sole's speed, after `flight` s of free fall.
fn old_foot_rises(robot: &Robot, v0: &Vector3<f64>, w0: &Vector3<f64>, flight: f64) -> bool {
    robot.foot.corners().iter().all(|c| {
        let r = Vector3::new(0.0, c[0], c[1]);
        let up = (v0 + w0.cross(&r)).x - G * flight;
        up > 0.05
    })
}

/// Runs the drop test of `spec` on the simulated `sim_robot`, comparing with the impact map of
/// the model `gait.robot` (the same robot unless a scenario says otherwise).
pub fn drop_test(
    sim_robot: &Robot,
    gait: &PlannedGait,
    spec: &DropSpec,
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DropTest, DropError> {
    let (drawn, draws) = draw_states(gait, spec)?;
    let min_normal = settings.cop_min_normal_frac * sim_robot.weight();
    let mut rows = Vec::with_capacity(drawn.len());
    for (k, d) in drawn.iter().enumerate() {
        progress(k, drawn.len());
        let run = drop(sim_robot, &d.state, settings, spec.flight * 4.0 + 0.05)?;
        let cmp = run
            .first_contact
            .map(|c| measure_drop(sim_robot, &gait.robot, settings, &run.records, c, min_normal));
        rows.push(row(k, d, cmp));
    }
    progress(drawn.len(), drawn.len());
    Ok(DropTest {
        rows,
        draws,
        dt: settings.dt,
    })
}

/// The impact of a drop whose first contact is record `c`, or why it has none.
fn measure_drop(
    sim_robot: &Robot,
    model: &Robot,
    settings: &SimSettings,
    records: &[crate::sim::measure::StepRecord],
    c: usize,
    min_normal: f64,
) -> Result<ImpactComparison, &'static str> {
    let old = foot_index(Side::Right);
    if records[c..].iter().any(|r| r.feet[old].touching()) {
        return Err("the old stance foot touched the ground");
    }
    let m = measure_impact(sim_robot, settings, records, c, Side::Right, min_normal)
        .ok_or("the impact window or its fit runs past the records")?;
    Ok(compare_impact(model, 0, &m, None))
}

fn row(k: usize, d: &Drawn, cmp: Option<Result<ImpactComparison, &str>>) -> DropRow {
    let mut r = DropRow {
        state: k,
        approach_speed: d.approach_speed,
        landing_speed: None,
        tangential_speed: d.tangential_speed,
        joint_rate_offset: d.joint_rate_offset,
        window_steps: None,
        velocity_jump_rel_err: None,
        base_velocity_jump_err_frac: None,
        base_angular_jump_err_frac: None,
        impulse_rel_err: None,
        impulse_moment_err_mm: None,
        note: None,
    };
    match cmp {
        None => r.note = Some("no landing".into()),
        Some(Err(why)) => r.note = Some(why.into()),
        Some(Ok(c)) => {
            r.landing_speed = Some(c.measured.landing_speed);
            r.window_steps = Some(c.measured.window_steps);
            r.velocity_jump_rel_err = c.velocity_jump_rel_err;
            r.base_velocity_jump_err_frac = c.base_velocity_jump_err_frac;
            r.base_angular_jump_err_frac = c.base_angular_jump_err_frac;
            r.impulse_rel_err = c.impulse_rel_err;
            r.impulse_moment_err_mm = c.impulse_moment_err_mm;
        }
    }
    r
}
