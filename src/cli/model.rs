//! `gaitlab model`, `urdf`, `bench`, `dynamics` and `impact`: the robot and its dynamics.

use super::{check_file_output, emit, read, robot};
use anyhow::Result;
use gaitlab::batch::CsvError;
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use std::path::{Path, PathBuf};

/// `gaitlab model`: the robot summary, or the robot file written for editing.
pub fn model(path: &Option<PathBuf>, write: Option<&Path>, quiet: bool) -> Result<()> {
    if let Some(out) = write {
        check_file_output(&Some(out.to_path_buf()), &[path.as_deref()])?;
    }
    let r = robot(path)?;
    if let Some(out) = write {
        write_atomic(out, r.to_toml().as_bytes())?;
        if !quiet {
            eprintln!("wrote {}", out.display());
        }
    } else {
        print!("{}", r.summary());
    }
    Ok(())
}

/// `gaitlab urdf`: the robot as URDF.
pub fn urdf(path: &Option<PathBuf>, output: &Option<PathBuf>) -> Result<()> {
    check_file_output(output, &[path.as_deref()])?;
    let r = robot(path)?;
    emit(output, &gaitlab::robot_file::urdf::to_urdf(&r))
}

/// `gaitlab mjcf`: the robot as MJCF (MuJoCo).
pub fn mjcf(
    path: &Option<PathBuf>,
    output: &Option<PathBuf>,
    fixed_base: bool,
    friction: f64,
    timestep: f64,
) -> Result<()> {
    let opts = gaitlab::robot_file::mjcf::MjcfOptions {
        fixed_base,
        friction,
        timestep,
        ..Default::default()
    };
    opts.validate().map_err(|e| anyhow::anyhow!("--{e}"))?;
    check_file_output(output, &[path.as_deref()])?;
    let r = robot(path)?;
    emit(output, &gaitlab::robot_file::mjcf::to_mjcf(&r, &opts))
}

/// `gaitlab bench`: the dynamics timed on the robot.
pub fn bench(path: &Option<PathBuf>, repeats: usize, batch: f64) -> Result<()> {
    let r = robot(path)?;
    if !(batch.is_finite() && batch > 0.0 && batch <= 10.0) {
        anyhow::bail!("--batch: must be in (0, 10] s, got {batch}");
    }
    if !(1..=1000).contains(&repeats) {
        anyhow::bail!("--repeats: must be in 1..=1000, got {repeats}");
    }
    let rows = gaitlab::bench::bench_dynamics(&r, repeats, batch);
    print!("{}", gaitlab::bench::bench_table(&r, &rows, repeats));
    Ok(())
}

/// `gaitlab dynamics` and `gaitlab impact`: robot, CSV in, CSV out (or stdout).
pub fn batch(
    path: &Option<PathBuf>,
    input: &Path,
    output: &Option<PathBuf>,
    run: fn(&Robot, &str, &str) -> Result<String, CsvError>,
) -> Result<()> {
    check_file_output(output, &[path.as_deref(), Some(input)])?;
    let r = robot(path)?;
    let text = read(input)?;
    emit(output, &run(&r, &text, &input.display().to_string())?)
}
