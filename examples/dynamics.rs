//! Newton–Euler and the composite-rigid-body algorithm on a robot file: torques and stance
//! reaction for one state, and the joint-space mass matrix both ways.
//!
//! `cargo run --release --example dynamics [ROBOT.toml]`

use gaitlab::dynamics::{crba, inverse_dynamics, lagrange::mass_matrix_newton_euler};
use gaitlab::model::{Robot, NJ};
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(std::env::args().nth(1).map(PathBuf::from).as_deref())
}

/// Evaluates both algorithms; an error if the mass matrices disagree.
pub fn run(path: Option<&Path>) -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::load_or_default(path)?;

    // A state: joint angles, rates and accelerations (rad, rad/s, rad/s²), stance foot at rest.
    let q: [f64; NJ] = std::array::from_fn(|j| 0.1 * ((j as f64) - 5.5).sin());
    let dq: [f64; NJ] = std::array::from_fn(|j| 0.5 * ((j as f64) * 0.7).cos());
    let ddq: [f64; NJ] = std::array::from_fn(|j| ((j as f64) * 1.3).sin());

    // Newton–Euler (eq. 1, 4): joint torques and the ground's wrench on the stance foot.
    let id = inverse_dynamics(&robot, &q, &dq, &ddq);
    println!("torques (N·m): {:.4?}", id.tau);
    let (cy, cz) = id.reaction.cop();
    println!(
        "stance reaction: F = {:.4?} N, M = {:.4?} N·m about R0, CoP (y, z) = ({cy:.4}, {cz:.4}) m",
        id.reaction.force.as_slice(),
        id.reaction.moment.as_slice()
    );

    // The mass matrix D_s by twelve unit-acceleration Newton–Euler calls (the paper's way) and by
    // the CRBA; they must agree to round-off.
    let d_ne = mass_matrix_newton_euler(&robot, &q);
    let d_crba = crba(&robot, &q);
    let diff = (d_ne - d_crba).abs().max();
    println!(
        "D_s: largest |NE − CRBA| = {diff:.2e} (of max |D| {:.3e})",
        d_crba.abs().max()
    );
    if diff > 1e-9 * d_crba.abs().max() {
        return Err("Newton–Euler and CRBA mass matrices disagree".into());
    }
    Ok(())
}
