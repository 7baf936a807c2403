//! `gaitlab import`: a URDF biped as a gaitlab robot file.

use super::emit;
use anyhow::{anyhow, Context, Result};
use gaitlab::robot_file::urdf_import::{
    import_file, parse_limit_arg, parse_limits_file, ImportOptions, SoleSpec,
};
use std::path::{Path, PathBuf};

/// The command's arguments.
pub struct Args<'a> {
    pub urdf: &'a Path,
    pub right_foot: &'a str,
    pub left_foot: &'a str,
    pub output: &'a Option<PathBuf>,
    pub locks: &'a [String],
    pub sole: Option<&'a str>,
    pub limits_file: Option<&'a Path>,
    pub limits: &'a [String],
    pub symmetrize: bool,
    pub quiet: bool,
}

fn parse_lock(s: &str) -> Result<(String, f64)> {
    let (n, v) = s
        .split_once('=')
        .ok_or_else(|| anyhow!("--lock {s}: expected NAME=VALUE"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| anyhow!("--lock {s}: `{v}` is not a number"))?;
    Ok((n.trim().to_string(), v))
}

fn parse_sole(s: &str) -> Result<SoleSpec> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            anyhow!("--sole {s}: expected WIDTH,LENGTH[,OFFSET_Y,OFFSET_Z[,DEPTH]] (numbers, m)")
        })?;
    let (offset_y, offset_z, depth) = match v.as_slice() {
        [_, _] => (0.0, 0.0, 0.0),
        [_, _, y, z] => (*y, *z, 0.0),
        [_, _, y, z, d] => (*y, *z, *d),
        _ => {
            return Err(anyhow!(
                "--sole {s}: expected 2, 4 or 5 numbers, WIDTH,LENGTH[,OFFSET_Y,OFFSET_Z[,DEPTH]]"
            ))
        }
    };
    Ok(SoleSpec {
        width: v[0],
        length: v[1],
        offset_y,
        offset_z,
        depth,
    })
}

/// `gaitlab import`: writes the robot file and prints the symmetry figures.
pub fn import(a: &Args) -> Result<()> {
    super::check_file_output(a.output, &[Some(a.urdf), a.limits_file])?;
    let mut opts = ImportOptions::new(a.right_foot, a.left_foot);
    for l in a.locks {
        let (n, v) = parse_lock(l)?;
        if let Some(first) = opts.locks.insert(n.clone(), v) {
            return Err(anyhow!(
                "--lock {n}: given twice ({n}={first} and {n}={v}); lock each joint once"
            ));
        }
    }
    opts.sole = a.sole.map(parse_sole).transpose()?;
    opts.symmetrize = a.symmetrize;
    if let Some(f) = a.limits_file {
        let text =
            std::fs::read_to_string(f).with_context(|| format!("{}: cannot read", f.display()))?;
        let name = f.display().to_string();
        opts.limits = parse_limits_file(&text, &name)?;
        for joint in opts.limits.keys() {
            opts.limit_sources.insert(joint.clone(), name.clone());
        }
    }
    let mut given = std::collections::BTreeSet::new();
    for l in a.limits {
        let (joint, field, v) = parse_limit_arg(l).map_err(|e| anyhow!("--limit {e}"))?;
        if !given.insert((joint.clone(), field.clone())) {
            return Err(anyhow!(
                "--limit {joint}.{field}: given twice; give each limit once"
            ));
        }
        opts.limits
            .entry(joint.clone())
            .or_default()
            .set(&field, v)
            .map_err(|e| anyhow!("--limit {l}: {e}"))?;
        opts.limit_sources.insert(joint, format!("--limit {l}"));
    }
    let imp = import_file(a.urdf, &opts)?;
    let command = std::env::args().skip(1).collect::<Vec<_>>().join(" ");
    let text = imp.checked_toml(&a.urdf.display().to_string(), &format!("gaitlab {command}"))?;
    emit(a.output, &text)?;
    if !a.quiet {
        let r = &imp.robot;
        eprintln!(
            "{}: {} links, {:.3} kg, {} joints reversed, {} joints locked",
            r.name,
            r.links.len(),
            r.total_mass(),
            imp.reversed.len(),
            imp.locked.len()
        );
        eprintln!("left–right differences of the URDF robot:");
        for l in imp.asymmetry.lines() {
            eprintln!("  {l}");
        }
        if let Some(m) = &imp.moved {
            eprintln!("symmetrised; largest changes:");
            for l in m.lines() {
                eprintln!("  {l}");
            }
        }
        if let Some(o) = a.output {
            eprintln!("wrote {}", o.display());
        }
    }
    Ok(())
}
