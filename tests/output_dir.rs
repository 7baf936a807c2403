//! Output directories are written whole (issue 11): `io::OutputDir` in the library, and
//! interrupted, concurrent and repeated runs of the binary.

use gaitlab::io::{check_csv_finite, is_within, write_atomic, OutputDir, INTERRUPTED};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

fn gaitlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
}

#[test]
fn a_committed_directory_replaces_the_old_one_whole() {
    let dir = scratch("commit");
    let target = dir.join("out");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("leftover.png"), "old").unwrap();
    std::fs::write(target.join("a.txt"), "old").unwrap();
    let out = OutputDir::begin(&target).unwrap();
    // The temporary directory is hidden, beside the target, empty; the target is untouched.
    assert_eq!(out.path().parent(), Some(dir.as_path()));
    let tmp_name = out
        .path()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string();
    assert!(
        tmp_name.starts_with(".out.tmp-") && tmp_name.contains(&std::process::id().to_string()),
        "{tmp_name}"
    );
    assert!(entries(out.path()).is_empty());
    write_atomic(&out.path().join("a.txt"), b"new").unwrap();
    write_atomic(&out.path().join("sub/b.txt"), b"new").unwrap();
    assert_eq!(entries(&target), ["a.txt", "leftover.png"]);
    let tmp = out.path().to_path_buf();
    assert_eq!(out.commit().unwrap(), target);
    assert_eq!(entries(&target), ["a.txt", "sub"]);
    assert_eq!(
        std::fs::read_to_string(target.join("a.txt")).unwrap(),
        "new"
    );
    assert!(!tmp.exists());
    assert_eq!(entries(&dir), ["out"], "no temporary left beside it");
}

#[test]
fn an_uncommitted_directory_leaves_nothing() {
    let dir = scratch("drop");
    // The target's parents do not exist: begin creates them, the drop removes them again.
    let target = dir.join("a/b/out");
    {
        let out = OutputDir::begin(&target).unwrap();
        write_atomic(&out.path().join("x.csv"), b"1\n").unwrap();
        assert!(dir.join("a/b").is_dir());
    }
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    // An existing target stays as it was.
    std::fs::create_dir(dir.join("keep")).unwrap();
    std::fs::write(dir.join("keep/f"), "old").unwrap();
    {
        let out = OutputDir::begin(&dir.join("keep")).unwrap();
        write_atomic(&out.path().join("f"), b"new").unwrap();
    }
    assert_eq!(entries(&dir), ["keep"]);
    assert_eq!(std::fs::read_to_string(dir.join("keep/f")).unwrap(), "old");
}

#[test]
fn temporary_names_are_unique_and_locations_are_checked() {
    let dir = scratch("unique");
    let a = OutputDir::begin(&dir.join("o")).unwrap();
    let b = OutputDir::begin(&dir.join("o")).unwrap();
    assert_ne!(a.path(), b.path());
    drop((a, b));
    std::fs::write(dir.join("file"), "x").unwrap();
    let e = OutputDir::begin(&dir.join("file")).unwrap_err();
    assert!(
        format!("{e}: {}", e.source).contains("existing file"),
        "{e:?}"
    );
    let e = OutputDir::begin(&dir.join("file/sub")).unwrap_err();
    assert!(e.source.to_string().contains("not a directory"), "{e:?}");
    for p in [".", "..", "/"] {
        assert!(OutputDir::begin(Path::new(p)).is_err(), "{p}");
    }
    let e = write_atomic(&dir.join("file/x"), b"").unwrap_err();
    assert!(e.source.to_string().contains("not a directory"), "{e:?}");
    std::fs::create_dir(dir.join("d")).unwrap();
    assert!(write_atomic(&dir.join("d"), b"").is_err());
    assert_eq!(entries(&dir), ["d", "file"]);
}

#[test]
fn concurrent_commits_leave_one_run_whole() {
    let dir = scratch("threads");
    let target = dir.join("out");
    std::thread::scope(|s| {
        for id in 0..8 {
            let target = &target;
            s.spawn(move || {
                let out = OutputDir::begin(target).unwrap();
                for k in 0..(10 + id) {
                    write_atomic(&out.path().join(format!("f{k}")), id.to_string().as_bytes())
                        .unwrap();
                }
                out.commit().unwrap();
            });
        }
    });
    let files = entries(&target);
    let ids: Vec<String> = files
        .iter()
        .map(|f| std::fs::read_to_string(target.join(f)).unwrap())
        .collect();
    let id: usize = ids[0].parse().unwrap();
    assert!(ids.iter().all(|i| *i == ids[0]), "a mix of runs: {ids:?}");
    assert_eq!(files.len(), 10 + id, "the run's files, no other run's");
    assert_eq!(entries(&dir), ["out"]);
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed() {
    let dir = scratch("stale");
    // A process that has ended: its pid names a dead owner.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = dir.join(format!(".out.tmp-{dead}-3"));
    let stale_file = dir.join(format!(".x.csv.tmp-{dead}-0"));
    let mine = dir.join(format!(".out.tmp-{}-999999", std::process::id()));
    let other = dir.join(".out.tmp-notapid-1");
    for d in [&stale, &mine, &other] {
        std::fs::create_dir(d).unwrap();
    }
    std::fs::write(&stale_file, "half").unwrap();
    OutputDir::begin(&dir.join("out"))
        .unwrap()
        .commit()
        .unwrap();
    write_atomic(&dir.join("x.csv"), b"a\n").unwrap();
    assert!(!stale.exists() && !stale_file.exists());
    assert!(mine.exists(), "a live process's temporary is kept");
    assert!(other.exists(), "names that are not ours are kept");
}

#[test]
fn csv_outputs_are_checked_for_non_finite_numbers() {
    assert!(check_csv_finite("a,b\n1,2\n,3\nR,L\n").is_ok());
    assert_eq!(check_csv_finite("a,b\n1,2\n1,NaN\n"), Err((3, "b".into())));
    assert_eq!(check_csv_finite("a,b\n-inf,2\n"), Err((2, "a".into())));
    assert_eq!(check_csv_finite("a\n1\ninf\n"), Err((3, "a".into())));
}

#[test]
fn is_within_resolves_paths() {
    let dir = scratch("within");
    std::fs::create_dir(dir.join("g")).unwrap();
    assert!(is_within(&dir.join("g/gait.json"), &dir.join("g")));
    assert!(is_within(&dir.join("g/../g"), &dir.join("g")));
    assert!(is_within(&dir.join("g"), &dir.join("g")));
    assert!(!is_within(&dir.join("gg"), &dir.join("g")));
    assert!(!is_within(&dir.join("p.toml"), &dir.join("g")));
}

/// Starts `gaitlab ARGS` in `dir`, waits until its temporary output directory `.NAME.tmp-*`
/// exists in `watch` (the work has begun), sends `signal`, and returns the exit code.
fn interrupt(dir: &Path, watch: &Path, args: &[&str], name: &str, signal: &str) -> Option<i32> {
    let mut child = gaitlab()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let prefix = format!(".{name}.tmp-{}-", child.id());
    let started = Instant::now();
    let appeared = || {
        std::fs::read_dir(watch).is_ok_and(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        })
    };
    while !appeared() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no temporary directory appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(100));
    let st = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    child.wait().unwrap().code()
}

#[test]
fn an_interrupted_run_leaves_nothing() {
    let dir = scratch("signal");
    // The sweep runs for seconds: the signal lands in the middle of the work.
    let code = interrupt(&dir, &dir, &["sweep", "-o", "sw"], "sw", "-TERM");
    assert_eq!(code, Some(INTERRUPTED as i32));
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    // SIGINT, into an existing directory (kept as it was) under a parent the run creates.
    std::fs::create_dir_all(dir.join("old/sw")).unwrap();
    std::fs::write(dir.join("old/sw/sweep.csv"), "old").unwrap();
    let code = interrupt(
        &dir.join("old"),
        &dir.join("old"),
        &["sweep", "-o", "sw"],
        "sw",
        "-INT",
    );
    assert_eq!(code, Some(INTERRUPTED as i32));
    assert_eq!(entries(&dir.join("old")), ["sw"]);
    assert_eq!(entries(&dir.join("old/sw")), ["sweep.csv"]);
    let code = interrupt(
        &dir,
        &dir.join("a/b"),
        &["sweep", "-o", "a/b/sw"],
        "sw",
        "-INT",
    );
    assert_eq!(code, Some(INTERRUPTED as i32));
    assert_eq!(
        entries(&dir),
        ["old"],
        "the parents it created are removed too"
    );
}

/// The gait directory's files all come from one run: gait.json is consistent with itself and
/// its robot, and samples.csv is the half step its parameters define.
fn one_run(dir: &Path) {
    let mut expect: Vec<String> = ["gait.json", "samples.csv", "robot.toml"]
        .map(String::from)
        .to_vec();
    for f in [
        "stance_normal_reaction",
        "joint_trajectories",
        "cop_in_foot",
        "torques",
    ] {
        expect.push(format!("{f}.png"));
        expect.push(format!("{f}.svg"));
    }
    expect.sort();
    assert_eq!(entries(dir), expect);
    let (record, p, robot) = gaitlab::gait::file::read_gait(dir).unwrap();
    let model = gaitlab::gait::evaluation::GaitModel::new(robot.clone(), record.settings.clone());
    let ev = gaitlab::gait::evaluation::evaluate(&model, &p).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("samples.csv")).unwrap(),
        gaitlab::gait::file::samples_csv(&robot, &ev)
    );
}

#[test]
fn concurrent_and_repeated_runs_into_one_directory() {
    let dir = scratch("race");
    let runs: Vec<_> = [
        &["optimize", "-q", "-o", "g"][..],
        &["optimize", "-q", "--speed", "0.40", "-o", "g"],
    ]
    .iter()
    .map(|args| {
        gaitlab()
            .current_dir(&dir)
            .args(*args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    })
    .collect();
    for r in runs {
        let out = r.wait_with_output().unwrap();
        // Not bad input: the solver's outcome (0 or 3..6).
        assert_ne!(
            out.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(entries(&dir), ["g"]);
    one_run(&dir.join("g"));
    // A later run into the same directory with a stray file: the stray file is gone.
    std::fs::write(dir.join("g/stray.png"), "old").unwrap();
    assert!(gaitlab()
        .current_dir(&dir)
        .args(["params", "-q", "--initial", "-o", "p.toml"])
        .status()
        .unwrap()
        .success());
    let out = gaitlab()
        .current_dir(&dir)
        .args(["evaluate", "-q", "--params", "p.toml", "-o", "g"])
        .output()
        .unwrap();
    assert!(out.status.success());
    one_run(&dir.join("g"));
}
