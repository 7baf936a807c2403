//! The drop test: the impact map (eq. 11–13) checked alone, without a gait around it.
//!
//! Seeded touchdown states near the planned gait's: its seven double-support parameters
//! (y_lf, z_lf, φ_lf, x_h, y_h, z_h, θ_h) moved by up to `posture_spread` (times the leg reach
//! for lengths, in rad for angles) and solved for q ([`solve_posture`]); joint rates = the
//! plan's pre-impact rates plus a uniform ±`joint_rate`; the landing sole (O13) moving down at a
//! speed in `approach_speed` and sideways at up to `tangential_speed`, the old stance sole
//! rising at a speed in `rise_speed`, neither rotating: the joint rates solve eq. 7 for that
//! relative twist, plus a seeded part (uniform ±`joint_rate` per joint, projected on the null
//! space of the Jacobian) that moves neither sole. The old stance foot rises through the
//! landing (`rise_speed` exceeds what `flight` seconds of free fall take away), so the map's
//! assumption — it leaves without impulse — is the simulator's too; a state where it touches
//! all the same is reported, not measured.
//!
//! Each state is dropped in rapier with no joint torque ([`crate::sim::drop`]), the whole robot
//! turned at release so that the landing sole meets the ground flat (`level_landing`, the
//! default: released flat, every humanoid landing began on a corner 0.4–1.9 ms before the rest
//! of the sole). Its impact is measured ([`measure_impact`]) and compared with the impact map on
//! the measured pre-impact state given the landing foot's measured exit
//! ([`compare_impact_given_exit`]): joint-velocity jump, base-twist jump, impulse force and
//! impulse moment about O13. rapier's compliant contact does not always stop the foot (after
//! its force pulse of a few steps it may slide, spin or lift off), and against the map with
//! the foot at rest such a landing is off by what the foot kept, not by the dynamics: on the
//! humanoid at 0.1 ms the worst landing's joint jump is 5.3 % off that map with 19 % of its
//! landing speed left, 0.15 % off the map given its exit. Each row also reports the foot's
//! speed after the impact and the error against the map with the foot at rest (eq. 13).
//!
//! **Any robot.** The `[drop]` speeds, flight time and joint rates are given at SPEJBL's size
//! and scaled to the robot's at equal Froude number ([`Size`]): speeds and the flight time by
//! √(leg-reach ratio), joint rates by its inverse; `posture_spread` is already relative to the
//! leg reach. The impact measurement's straight-line fits span the same fraction of the robot's
//! own time scale (`impact_fit_steps` × √(leg-reach ratio)); the impact window's longest span is
//! kept, since the force pulse is set by the contact's stiffness, not the robot's size
//! ([`drop_settings`]). Every ratio is exactly 1 for SPEJBL, whose drop test is unchanged bit
//! for bit.

use super::impact::{
    compare_impact_given_exit, compare_impact_with, measure_impact, ImpactComparison,
};
use super::metrics::Metrics;
use super::model_dynamics::ModelDynamics;
use super::scenario::DropSpec;
use crate::gait::params::posture;
use crate::kinematics::ik::{leg_reach, solve_posture, Posture};
use crate::kinematics::size::Size;
use crate::kinematics::{forward_kinematics, jacobian_at, Frame};
use crate::model::{exchange, Robot, NJ, NL};
use crate::plan::reference::PlannedGait;
use crate::seeded::SplitMix64;
use crate::sim::drop::{drop, landing_tilt, DropState};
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
        "only {found} of the {wanted} drop states have a double-support posture the legs reach \
         after {attempts} draws (lower drop.posture_spread)"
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
    /// Speed at which the old stance sole rises (m/s), largest |q̇_k| (rad/s).
    pub rise_speed: f64,
    pub joint_rate_max: f64,
    pub window_steps: Option<usize>,
    pub velocity_jump_rel_err: Option<f64>,
    pub base_velocity_jump_err_frac: Option<f64>,
    pub base_angular_jump_err_frac: Option<f64>,
    pub impulse_rel_err: Option<f64>,
    pub impulse_moment_err_mm: Option<f64>,
    /// The landing sole's speed just after the impact (its origin's speed plus its angular
    /// speed times the sole's length) as a fraction of the landing speed: the map has the foot
    /// stop (0); measured from the simulation alone.
    pub residual_speed_frac: Option<f64>,
    /// The joint-jump error against the map with the foot at rest after the impact (eq. 13),
    /// what the walk's comparison uses: large where the simulated foot did not stop.
    pub velocity_jump_rel_err_stopped: Option<f64>,
    /// The landing sole's tilt from the ground in the last step before the first contact (mrad).
    pub landing_tilt_mrad: Option<f64>,
    /// Why the state has no measurement (no landing, the old stance foot touched), if so.
    pub note: Option<String>,
}

/// The drop test's rows and draws.
#[derive(Debug, Clone, Serialize)]
pub struct DropTest {
    pub rows: Vec<DropRow>,
    /// States drawn (kept + rejected because the legs could not reach the posture).
    pub draws: usize,
    pub dt: f64,
    /// The flight time before each landing (s), scaled to the robot ([`scaled_spec`]).
    pub flight: f64,
    /// The post-impact and pre-impact fits' length (steps), scaled to the robot
    /// ([`drop_settings`]).
    pub fit_steps: usize,
}

impl DropTest {
    /// The worst (largest) value of a row field over the measured states.
    pub fn worst(&self, f: impl Fn(&DropRow) -> Option<f64>) -> Option<f64> {
        self.rows.iter().filter_map(f).reduce(f64::max)
    }

    /// The median of a row field over the measured states (the mean of the two middle values
    /// when their number is even).
    pub fn median(&self, f: impl Fn(&DropRow) -> Option<f64>) -> Option<f64> {
        let mut v: Vec<f64> = self.rows.iter().filter_map(f).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        match n {
            0 => None,
            _ if n % 2 == 1 => Some(v[n / 2]),
            _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
        }
    }

    /// The drop metrics (the rest of [`Metrics`] stays `None`).
    pub fn metrics(&self) -> Metrics {
        Metrics {
            drop_velocity_jump_rel_err: self.worst(|r| r.velocity_jump_rel_err),
            drop_base_velocity_jump_err_frac: self.worst(|r| r.base_velocity_jump_err_frac),
            drop_base_angular_jump_err_frac: self.worst(|r| r.base_angular_jump_err_frac),
            drop_impulse_rel_err: self.worst(|r| r.impulse_rel_err),
            drop_impulse_moment_err_mm: self.worst(|r| r.impulse_moment_err_mm),
            drop_velocity_jump_rel_err_median: self.median(|r| r.velocity_jump_rel_err),
            drop_impulse_rel_err_median: self.median(|r| r.impulse_rel_err),
            drop_states_measured: Some(self.measured() as f64),
            ..Metrics::default()
        }
    }

    /// The per-state table: column heads and formatted rows (for the reports).
    pub fn table(&self) -> ([&'static str; 13], Vec<[String; 13]>) {
        let num = |x: Option<f64>, d: usize| x.map_or("—".into(), |v| format!("{v:.d$}"));
        let rows = self
            .rows
            .iter()
            .map(|r| {
                [
                    r.state.to_string(),
                    format!("{:.3}", r.approach_speed),
                    num(r.landing_speed, 3),
                    format!("{:.3}", r.tangential_speed),
                    format!("{:.2}", r.joint_rate_max),
                    num(r.velocity_jump_rel_err, 4),
                    num(r.base_velocity_jump_err_frac, 5),
                    num(r.impulse_rel_err, 4),
                    num(r.impulse_moment_err_mm, 3),
                    num(r.residual_speed_frac, 4),
                    num(r.velocity_jump_rel_err_stopped, 4),
                    num(r.landing_tilt_mrad, 3),
                    r.note.clone().unwrap_or_default(),
                ]
            })
            .collect();
        let head = [
            "state",
            "asked v_n (m/s)",
            "landing speed (m/s)",
            "sideways (m/s)",
            "max |q̇| (rad/s)",
            "joint jump err",
            "base velocity jump err / speed",
            "impulse err",
            "impulse moment err (mm)",
            "foot speed after / landing speed",
            "joint jump err, foot at rest (eq. 13)",
            "landing tilt (mrad)",
            "note",
        ];
        (head, rows)
    }

    /// One line: how many states were measured, and the worst errors.
    pub fn summary_line(&self) -> String {
        let m = self.metrics();
        let pct = |x: Option<f64>| x.map_or("—".into(), |v| format!("{:.2} %", 100.0 * v));
        format!(
            "{} of {} states measured (dt {} s); worst joint-velocity jump error {}, base velocity \
             jump {} of the landing speed, impulse force {}, impulse moment {} mm; median \
             joint-velocity jump error {}, impulse force {} (the map given the landing foot's \
             exit: it kept up to {} of its landing speed; with the foot at rest the worst joint \
             jump error is {})",
            self.measured(),
            self.rows.len(),
            self.dt,
            pct(m.drop_velocity_jump_rel_err),
            pct(m.drop_base_velocity_jump_err_frac),
            pct(m.drop_impulse_rel_err),
            m.drop_impulse_moment_err_mm
                .map_or("—".into(), |v| format!("{v:.3}")),
            pct(m.drop_velocity_jump_rel_err_median),
            pct(m.drop_impulse_rel_err_median),
            pct(self.worst(|r| r.residual_speed_frac)),
            pct(self.worst(|r| r.velocity_jump_rel_err_stopped)),
        )
    }

    /// The states that landed and were measured (no note).
    pub fn measured(&self) -> usize {
        self.rows.iter().filter(|r| r.note.is_none()).count()
    }

    /// Every state landed and was measured.
    pub fn all_measured(&self) -> bool {
        self.measured() == self.rows.len()
    }
}

/// A drawn state with what was asked of it.
struct Drawn {
    state: DropState,
    approach_speed: f64,
    tangential_speed: f64,
    rise_speed: f64,
    joint_rate_max: f64,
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
        let side = Vector3::new(0.0, rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))
            * spec.tangential_speed
            / 2f64.sqrt();
        // The posture is the start of the half step; the touchdown is its relabelling (eq. 14).
        let Ok(q) = solve_posture(robot, &posture_of(&p)).map(|q| exchange(robot, &q)) else {
            continue;
        };
        let rise = rng.uniform(spec.rise_speed[0], spec.rise_speed[1]);
        let v0 = Vector3::new(rise, 0.0, 0.0);
        let v13 = Vector3::new(-down, 0.0, 0.0) + side;
        let dq = joint_rates(robot, &q, &(v13 - v0), &offsets);
        let w0 = Vector3::zeros();
        let gap = down * spec.flight + 0.5 * G * spec.flight * spec.flight;
        kept.push(Drawn {
            state: DropState {
                q,
                dq,
                v0,
                w0,
                gap,
                level: spec.level_landing,
            },
            approach_speed: down,
            tangential_speed: side.norm(),
            rise_speed: rise,
            joint_rate_max: dq.iter().fold(0.0, |m: f64, x| m.max(x.abs())),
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

/// Joint rates that move the landing sole origin O13 at `v_rel` relative to the old stance
/// sole, without rotating it (eq. 7: J q̇ = [v_rel; 0]): the least-norm solution plus the part of
/// `free` that moves neither sole (its projection on the null space of J).
fn joint_rates(robot: &Robot, q: &[f64; NJ], v_rel: &Vector3<f64>, free: &[f64; NJ]) -> [f64; NJ] {
    let frames: [Frame<f64>; NL + 1] = forward_kinematics(robot, q);
    let j = jacobian_at(&frames, NJ, &frames[NL].pos);
    let b = nalgebra::Vector6::new(v_rel.x, v_rel.y, v_rel.z, 0.0, 0.0, 0.0);
    let z = nalgebra::SVector::<f64, NJ>::from(*free);
    // (J Jᵀ) y = b − J z; q̇ = z + Jᵀ y. The posture is away from singularities (it solved).
    let jjt = j * j.transpose();
    let y = jjt
        .cholesky()
        .map(|c| c.solve(&(b - j * z)))
        .unwrap_or_else(nalgebra::Vector6::zeros);
    (z + j.transpose() * y).into()
}

/// The `[drop]` section at the robot's size (see the module doc): speeds and flight ×
/// [`Size::speed`] / [`Size::time`], joint rates ÷ [`Size::time`] (rad/s at equal Froude
/// number), the rest as given.
pub fn scaled_spec(spec: &DropSpec, size: &Size) -> DropSpec {
    let (v, t) = (size.speed(), size.time());
    DropSpec {
        approach_speed: spec.approach_speed.map(|x| x * v),
        tangential_speed: spec.tangential_speed * v,
        rise_speed: spec.rise_speed.map(|x| x * v),
        joint_rate: spec.joint_rate / t,
        flight: spec.flight * t,
        ..spec.clone()
    }
}

/// The simulator settings of a drop at the robot's size: the impact measurement's fits
/// (`impact_fit_steps`, when on) × [`Size::time`], rounded, at least 2.
pub fn drop_settings(settings: &SimSettings, size: &Size) -> SimSettings {
    let mut s = settings.clone();
    if s.impact_fit_steps >= 2 {
        s.impact_fit_steps = ((s.impact_fit_steps as f64 * size.time()).round() as usize).max(2);
    }
    s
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
    drop_test_with(
        &ModelDynamics::EXACT,
        sim_robot,
        gait,
        spec,
        settings,
        progress,
    )
}

/// [`drop_test`] with the model's impact map given (see [`super::model_dynamics`]). The sizes
/// come from the model's leg reach (kinematics only), so a mass or inertia mismatch draws the
/// same states as the clean run.
pub fn drop_test_with(
    dynamics: &ModelDynamics,
    sim_robot: &Robot,
    gait: &PlannedGait,
    spec: &DropSpec,
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DropTest, DropError> {
    let size = Size::of(&gait.robot);
    let spec = &scaled_spec(spec, &size);
    let settings = &drop_settings(settings, &size);
    let (drawn, draws) = draw_states(gait, spec)?;
    let min_normal = settings.cop_min_normal_frac * sim_robot.weight();
    // Each state on the worker threads (results and progress in the states' order).
    let rows = crate::parallel::ordered_map(
        &drawn,
        |k, d, emit: &mut dyn FnMut(Started)| {
            emit(Started(k));
            let run = drop(sim_robot, &d.state, settings, spec.flight * 4.0 + 0.05)?;
            let cmp = run.first_contact.map(|c| {
                measure_drop(
                    dynamics,
                    sim_robot,
                    &gait.robot,
                    settings,
                    &run.records,
                    c,
                    min_normal,
                )
            });
            let tilt = run
                .first_contact
                .filter(|&c| c > 0)
                .map(|c| landing_tilt(sim_robot, &run.records[c - 1]));
            Ok::<_, DropError>(row(k, d, cmp, tilt, sim_robot.foot.length))
        },
        &mut |Started(k)| progress(k, drawn.len()),
    )
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    progress(drawn.len(), drawn.len());
    Ok(DropTest {
        rows,
        draws,
        dt: settings.dt,
        flight: spec.flight,
        fit_steps: settings.impact_fit_steps,
    })
}

/// Progress of the drop test: state `k` starts.
struct Started(usize);

impl crate::parallel::Coalesce for Started {
    fn replaced_by(&self, _: &Started) -> bool {
        false
    }
}

/// The impact of a drop whose first contact is record `c`, or why it has none.
fn measure_drop(
    dynamics: &ModelDynamics,
    sim_robot: &Robot,
    model: &Robot,
    settings: &SimSettings,
    records: &[crate::sim::measure::StepRecord],
    c: usize,
    min_normal: f64,
) -> Result<(ImpactComparison, Option<f64>), &'static str> {
    let old = foot_index(Side::Right);
    if records[c..].iter().any(|r| r.feet[old].touching()) {
        return Err("the old stance foot touched the ground");
    }
    let m = measure_impact(sim_robot, settings, records, c, Side::Right, min_normal)
        .ok_or("the impact window or its fit runs past the records")?;
    let stopped = compare_impact_with(dynamics, model, 0, &m, None).velocity_jump_rel_err;
    Ok((compare_impact_given_exit(dynamics, model, 0, &m), stopped))
}

fn row(
    k: usize,
    d: &Drawn,
    cmp: Option<Result<(ImpactComparison, Option<f64>), &str>>,
    landing_tilt: Option<f64>,
    foot_length: f64,
) -> DropRow {
    let mut r = DropRow {
        state: k,
        approach_speed: d.approach_speed,
        landing_speed: None,
        tangential_speed: d.tangential_speed,
        rise_speed: d.rise_speed,
        joint_rate_max: d.joint_rate_max,
        window_steps: None,
        velocity_jump_rel_err: None,
        base_velocity_jump_err_frac: None,
        base_angular_jump_err_frac: None,
        impulse_rel_err: None,
        impulse_moment_err_mm: None,
        residual_speed_frac: None,
        velocity_jump_rel_err_stopped: None,
        landing_tilt_mrad: landing_tilt.map(|a| a * 1e3),
        note: None,
    };
    match cmp {
        None => r.note = Some("no landing".into()),
        Some(Err(why)) => r.note = Some(why.into()),
        Some(Ok((c, stopped))) => {
            r.velocity_jump_rel_err_stopped = stopped;
            r.landing_speed = Some(c.measured.landing_speed);
            r.window_steps = Some(c.measured.window_steps);
            r.velocity_jump_rel_err = c.velocity_jump_rel_err;
            r.base_velocity_jump_err_frac = c.base_velocity_jump_err_frac;
            r.base_angular_jump_err_frac = c.base_angular_jump_err_frac;
            r.impulse_rel_err = c.impulse_rel_err;
            r.impulse_moment_err_mm = c.impulse_moment_err_mm;
            let [v, w] = c.measured.landing_plus;
            r.residual_speed_frac = (c.measured.landing_speed > 1e-9)
                .then(|| (v.norm() + w.norm() * foot_length) / c.measured.landing_speed);
        }
    }
    r
}
