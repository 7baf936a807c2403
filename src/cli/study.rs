//! `gaitlab study` and `gaitlab study merge`: design and robustness studies, sharded or not.

use super::{file_list, inputs_outside, progress};
use anyhow::Result;
use gaitlab::study::{merge::merge, write_outputs, Shard, Study, StudyOutput};
use std::path::{Path, PathBuf};

/// The default output directory of a study (or of one of its shards).
fn default_output(name: &str, shard: Option<Shard>) -> PathBuf {
    let dir = Path::new("study");
    match shard {
        Some(s) => dir.join(format!("{name}.shard-{}-of-{}", s.index, s.count)),
        None => dir.join(name),
    }
}

/// A point check of this many points shows its progress from the start (seconds on a slow
/// machine); a smaller one only once it has taken half a second.
const MANY_POINTS: usize = 10_000;

/// Loads a study file, showing the progress of the point check on standard error (unless
/// `quiet`) when it is long: [`MANY_POINTS`] or more, or more than a moment.
fn load(file: &Path, quiet: bool) -> Result<Study> {
    let started = std::time::Instant::now();
    let shown = std::cell::Cell::new(false);
    let study = Study::load_with_progress(file, &|done, total| {
        if quiet || (total < MANY_POINTS && started.elapsed().as_secs_f64() < 0.5) {
            return;
        }
        shown.set(true);
        eprint!(
            "\rchecking the points of {}: {done}/{total}",
            file.display()
        );
    });
    if shown.get() {
        eprintln!();
    }
    Ok(study?)
}

/// "seed N" of a random design, saying when it is the default.
fn seed_line(study: &Study) -> String {
    if study.seed_given {
        format!("random design, seed {}", study.seed)
    } else {
        format!(
            "random design, seed {} (the default: the study file gives no `seed`)",
            study.seed
        )
    }
}

/// `gaitlab study STUDY.toml`: runs the study (or one shard of it) and writes its directory.
pub fn study(
    file: &Path,
    output: Option<&Path>,
    shard: Option<Shard>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<()> {
    let study = load(file, quiet)?;
    let points = study.points()?;
    let output = output.map_or_else(|| default_output(&study.name, shard), Path::to_path_buf);
    let robot_file = study.robot_label.ne("SPEJBL").then(|| {
        file.parent()
            .unwrap_or(Path::new("."))
            .join(&study.robot_label)
    });
    let mut inputs = vec![file];
    inputs.extend(robot_file.as_deref());
    inputs_outside(&output, &inputs)?;
    let out = super::output_dir(&output, "study")?;
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let blocks = gaitlab::study::points::block_count(&points);
    let mine = points
        .iter()
        .filter(|p| shard.is_none_or(|s| s.owns(p.block)))
        .count();
    if !quiet {
        eprintln!(
            "study {} ({}): {} points in {blocks} blocks{}, {threads} thread(s)",
            study.name,
            file.display(),
            points.len(),
            shard.map_or(String::new(), |s| format!(
                ", shard {}/{}: {mine} points",
                s.index, s.count
            )),
        );
        if study.design == gaitlab::study::Design::Random {
            eprintln!("  {}", seed_line(&study));
        }
        if shard.is_some_and(|s| s.count > blocks) {
            eprintln!("  note: more shards than blocks; some shards hold no point");
        }
    }
    let mut progress = progress::Progress::new(quiet);
    let view = progress.study();
    let run = gaitlab::study::run(&study, &points, shard, threads, &|e| view.event(e))?;
    drop(view);
    let o = StudyOutput::new(&study, &points, shard, run);
    let files = write_outputs(&o, out.path())?;
    let files = super::committed(out, files)?;
    finish(&o, &files, quiet);
    Ok(())
}

/// `gaitlab study merge DIR...`: shard outputs into the whole study's directory.
pub fn merge_shards(dirs: &[PathBuf], output: Option<&Path>, quiet: bool) -> Result<()> {
    let inputs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    // The merged directory is the unsharded study's, file for file (its mark too: `study`).
    // A given output is checked before the shards are read; the default one needs their name.
    let early = match output {
        Some(o) => {
            inputs_outside(o, &inputs)?;
            Some(super::output_dir(o, "study")?)
        }
        None => None,
    };
    let o = merge(dirs)?;
    let out = match early {
        Some(out) => out,
        None => {
            let output = default_output(&o.name, None);
            inputs_outside(&output, &inputs)?;
            super::output_dir(&output, "study")?
        }
    };
    let files = write_outputs(&o, out.path())?;
    let files = super::committed(out, files)?;
    finish(&o, &files, quiet);
    Ok(())
}

fn finish(o: &StudyOutput, files: &[PathBuf], quiet: bool) {
    print!("{}", gaitlab::study::summary::text(o));
    if !quiet {
        let n = o.points.len() as f64;
        eprintln!(
            "wrote {} ({:.1} s, {:.2} points/s)",
            file_list(files),
            o.seconds,
            if o.seconds > 0.0 { n / o.seconds } else { 0.0 }
        );
    }
}
