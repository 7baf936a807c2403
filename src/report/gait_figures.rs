//! Figures of a planned gait (the paper's Fig. 3–6 and the torques against their limits).

use crate::gait::constraints::Instant;
use crate::gait::evaluation::Evaluation;
use crate::model::{Robot, NJ};
use crate::plot::{save, save_grid, Figure, PlotError};
use crate::validate::figures::sole_outline_mm;
use std::path::{Path, PathBuf};

/// Samples per half step in the figures.
const N: usize = 232;

struct Curves {
    t: Vec<f64>,
    q: Vec<[f64; NJ]>,
    tau: Vec<[f64; NJ]>,
    fx: Vec<f64>,
    cop: Vec<(f64, f64)>,
}

fn curves(robot: &Robot, ev: &Evaluation) -> Curves {
    let hs = &ev.half_step;
    let ts = hs.spline.duration();
    let mut c = Curves {
        t: vec![],
        q: vec![],
        tau: vec![],
        fx: vec![],
        cop: vec![],
    };
    for k in 0..=N {
        let t = ts * k as f64 / N as f64;
        let ins = Instant::at(robot, hs, t);
        c.t.push(t);
        c.q.push(ins.state.q);
        c.tau.push(ins.dynamics.tau);
        c.fx.push(ins.dynamics.reaction.force.x);
        c.cop.push(ins.dynamics.reaction.cop());
    }
    c
}

/// Writes the gait figures into `dir`; returns the files.
pub fn gait_figures(dir: &Path, robot: &Robot, ev: &Evaluation) -> Result<Vec<PathBuf>, PlotError> {
    let c = curves(robot, ev);
    let mut files = Vec::new();
    let title = format!(
        "{}: d = {:.3} m, v = {:.3} m/s, J = {:.3}",
        robot.name, ev.step_length, ev.speed, ev.criterion
    );

    let fig = Figure::new(
        format!("Stance normal reaction (Fig. 3), {title}"),
        "t (s)",
        "F_x (N)",
    )
    .line("normal reaction F_x", c.t.clone(), c.fx.clone())
    .hline(
        robot.weight(),
        format!("weight m·g = {:.2} N", robot.weight()),
    );
    files.extend(save(&fig, &dir.join("stance_normal_reaction"))?);

    let joints: Vec<Figure> = (0..NJ)
        .map(|j| {
            let l = &robot.joints[j].limits;
            Figure::new(
                format!("q{} {}", j + 1, robot.joints[j].name),
                "t (s)",
                "q (rad)",
            )
            .line(
                "q",
                c.t.clone(),
                c.q.iter().map(|q| q[j]).collect::<Vec<_>>(),
            )
            .hline(l.q_min, "limit")
            .hline(l.q_max, "limit")
        })
        .collect();
    files.extend(save_grid(
        &joints,
        3,
        &format!("Joint trajectories over the half step (Fig. 4), {title}"),
        &dir.join("joint_trajectories"),
    )?);

    let torques: Vec<Figure> = (0..NJ)
        .map(|j| {
            let l = &robot.joints[j].limits;
            Figure::new(
                format!("Γ{} {}", j + 1, robot.joints[j].name),
                "t (s)",
                "Γ (N·m)",
            )
            .line(
                "Γ",
                c.t.clone(),
                c.tau.iter().map(|t| t[j]).collect::<Vec<_>>(),
            )
            .hline(l.tau_max, "+Γmax")
            .hline(-l.tau_max, "−Γmax")
        })
        .collect();
    files.extend(save_grid(
        &torques,
        3,
        &format!("Joint torques and their limits, {title}"),
        &dir.join("torques"),
    )?);

    let fig = Figure::new(
        format!("CoP in the stance sole (Fig. 5), {title}"),
        "z, forward (mm)",
        "y, right (mm)",
    )
    .line_points(
        "CoP path over the half step",
        c.cop.iter().map(|p| p.1 * 1e3).collect::<Vec<_>>(),
        c.cop.iter().map(|p| p.0 * 1e3).collect::<Vec<_>>(),
    )
    .polygon(sole_outline_mm(robot), "sole")
    .equal_aspect();
    files.extend(save(&fig, &dir.join("cop_in_foot"))?);
    Ok(files)
}

/// J against the imposed speed (Fig. 6): the optimal feasible gaits as a curve, and a vertical
/// mark at every requested speed the planner could not reach (no J is drawn for those: the
/// solver's last point there is not a gait at that speed).
pub fn criterion_vs_speed(
    dir: &Path,
    robot: &str,
    feasible: &[(f64, f64)],
    unreachable: &[f64],
) -> Result<Vec<PathBuf>, PlotError> {
    let mut fig = Figure::new(
        format!("{robot}: criterion against speed (Fig. 6)"),
        "v (m/s)",
        "J (N²·m·s)",
    );
    if !feasible.is_empty() {
        fig = fig.line_points(
            "optimal, feasible",
            feasible.iter().map(|p| p.0).collect::<Vec<_>>(),
            feasible.iter().map(|p| p.1).collect::<Vec<_>>(),
        );
    }
    for v in unreachable {
        fig = fig.vline(*v, "not reached");
    }
    save(&fig, &dir.join("criterion_vs_speed"))
}

/// The optimal half-step duration against the imposed speed (T_s free), with its bounds.
pub fn ts_vs_speed(
    dir: &Path,
    robot: &str,
    points: &[(f64, f64)],
    bounds: (f64, f64),
) -> Result<Vec<PathBuf>, PlotError> {
    let mut fig = Figure::new(
        format!("{robot}: optimal half-step duration against speed (T_s free)"),
        "v (m/s)",
        "T_s (s)",
    );
    if !points.is_empty() {
        fig = fig.line_points(
            "optimal T_s",
            points.iter().map(|p| p.0).collect::<Vec<_>>(),
            points.iter().map(|p| p.1).collect::<Vec<_>>(),
        );
    }
    fig = fig
        .hline(bounds.0, format!("lower bound {} s", bounds.0))
        .hline(bounds.1, format!("upper bound {} s", bounds.1));
    save(&fig, &dir.join("ts_vs_speed"))
}
