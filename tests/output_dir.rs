//! Output directories are written whole (issue 11): `io::OutputDir` in the library, and
//! interrupted, concurrent and repeated runs of the binary.

use gaitlab::io::{check_csv_finite, is_within, write_atomic, OutputDir, INTERRUPTED};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::{gaitlab, scratch};

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// Runs `gaitlab ARGS` in `dir` and expects it to succeed.
fn succeeds(dir: &Path, args: &[&str]) {
    let out = gaitlab().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `gaitlab -q ARGS` in `dir`, expects exit status 2 (refused), returns its message.
fn refused(dir: &Path, args: &[&str]) -> String {
    let out = gaitlab()
        .current_dir(dir)
        .arg("-q")
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    err
}

/// Marks `dir` as gaitlab's, listing `names` (as an earlier run would have).
fn mark(dir: &Path, names: &[&str]) {
    let mut text = String::from("# Written by gaitlab (a test)\n");
    for n in names {
        text.push_str(n);
        text.push('\n');
    }
    std::fs::write(dir.join(".gaitlab"), text).unwrap();
}

/// Adds `name` to the mark gaitlab wrote in `dir`.
fn add_to_mark(dir: &Path, name: &str) {
    let path = dir.join(".gaitlab");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("# Written by gaitlab"), "{text}");
    std::fs::write(&path, format!("{text}{name}\n")).unwrap();
}

#[test]
fn a_committed_directory_replaces_the_old_one_whole() {
    let dir = scratch("commit");
    let target = dir.join("out");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("leftover.png"), "old").unwrap();
    std::fs::write(target.join("a.txt"), "old").unwrap();
    mark(&target, &["a.txt", "leftover.png"]);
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
    assert_eq!(entries(&target), [".gaitlab", "a.txt", "leftover.png"]);
    let tmp = out.path().to_path_buf();
    assert_eq!(out.commit().unwrap(), target);
    assert_eq!(entries(&target), [".gaitlab", "a.txt", "sub"]);
    assert_eq!(entries(&target.join("sub")), [".gaitlab", "b.txt"]);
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
    mark(&dir.join("keep"), &["f"]);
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
    let mut files = entries(&target);
    files.retain(|f| f != ".gaitlab");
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
    // SIGINT, into an existing directory of gaitlab's (kept as it was) under a parent the run
    // creates.
    std::fs::create_dir_all(dir.join("old/sw")).unwrap();
    std::fs::write(dir.join("old/sw/sweep.csv"), "old").unwrap();
    mark(&dir.join("old/sw"), &["sweep.csv"]);
    let code = interrupt(
        &dir.join("old"),
        &dir.join("old"),
        &["sweep", "-o", "sw"],
        "sw",
        "-INT",
    );
    assert_eq!(code, Some(INTERRUPTED as i32));
    assert_eq!(entries(&dir.join("old")), ["sw"]);
    assert_eq!(entries(&dir.join("old/sw")), [".gaitlab", "sweep.csv"]);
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
    expect.push(".gaitlab".into());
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
        // Both gaits are optimal (each run alone exits 0); a panic (101) or bad input (2) fails.
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(entries(&dir), ["g"]);
    one_run(&dir.join("g"));
    // A later run into the same directory with a stray file gaitlab wrote (listed in the mark,
    // as an older version's output would be): the stray file is gone.
    std::fs::write(dir.join("g/stray.png"), "old").unwrap();
    add_to_mark(&dir.join("g"), "stray.png");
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

/// A scratch directory with the inputs the directory-writing commands need: `p.toml` (the
/// initial guess), `g/` (its gait, by `evaluate`), `one.toml` (a two-half-step scenario) and
/// `s.toml` (a one-point study).
fn inputs(name: &str) -> PathBuf {
    let dir = scratch(name);
    let ok = |args: &[&str]| succeeds(&dir, args);
    ok(&["-q", "params", "--initial", "-o", "p.toml"]);
    ok(&["-q", "evaluate", "--params", "p.toml", "-o", "g"]);
    std::fs::write(
        dir.join("one.toml"),
        "name = \"one\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 2\n\
         [tolerances]\ntracking_rms_rad = 1.0\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "name = \"s\"\naction = \"plan\"\n[[vary]]\npath = \"link.torso.mass\"\nscale = [1.0]\n",
    )
    .unwrap();
    dir
}

/// Every command that writes a directory, with the directory it writes (relative to the
/// scratch directory of [`inputs`]).
const DIRECTORY_COMMANDS: [(&[&str], &str); 8] = [
    (&["optimize", "-o", "t"], "t"),
    (&["evaluate", "--params", "p.toml", "-o", "t"], "t"),
    (&["sweep", "--speeds", "0.4", "-o", "t"], "t"),
    (&["replay", "--gait", "g", "-o", "t"], "t"),
    (&["study", "s.toml", "-o", "t"], "t"),
    (&["study", "merge", "g", "-o", "t"], "t"),
    (&["validate", "one.toml", "-o", "t"], "t/one"),
    (&[], "report"),
];

#[test]
fn every_command_refuses_a_directory_holding_a_file_it_did_not_write() {
    let dir = inputs("foreign");
    for (args, target) in DIRECTORY_COMMANDS {
        let t = dir.join(target);
        std::fs::create_dir_all(&t).unwrap();
        // Two files of the user's: the message names the first in sorted order.
        std::fs::write(t.join("zz-notes.txt"), "notes").unwrap();
        std::fs::write(t.join("thesis.tex"), "\\chapter{mine}").unwrap();
        let started = Instant::now();
        let err = refused(&dir, args);
        assert!(
            err.contains(&format!("{target}: ")) && err.contains(&format!("{target}/thesis.tex")),
            "{args:?}: {err}"
        );
        assert!(err.contains("--force"), "{args:?}: {err}");
        // Refused before the work: no plan, no simulation (each takes a second or more).
        assert!(started.elapsed() < Duration::from_secs(1), "{args:?}");
        assert_eq!(entries(&t), ["thesis.tex", "zz-notes.txt"], "{args:?}");
        assert_eq!(
            std::fs::read_to_string(t.join("thesis.tex")).unwrap(),
            "\\chapter{mine}"
        );
        std::fs::remove_dir_all(dir.join(target.split('/').next().unwrap())).unwrap();
    }
    // A file of the user's deeper down, in a subdirectory of a gaitlab directory, counts too.
    std::fs::create_dir_all(dir.join("g/figures")).unwrap();
    std::fs::write(dir.join("g/figures/mine.svg"), "<svg/>").unwrap();
    let out = gaitlab()
        .current_dir(&dir)
        .args(["-q", "evaluate", "--params", "p.toml", "-o", "g"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("g/figures"));
    assert!(dir.join("g/figures/mine.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gaitlab_directories_are_replaced_whole_and_force_replaces_a_foreign_one() {
    let dir = inputs("replace");
    let cases: [(&[&str], &str); 4] = [
        (&["evaluate", "--params", "p.toml", "-o", "t"], "t"),
        (&["replay", "--gait", "g", "--steps", "1", "-o", "t"], "t"),
        (&["validate", "one.toml", "-o", "t"], "t/one"),
        (&[], "report"),
    ];
    let run = |args: &[&str], force: bool| {
        let mut c = gaitlab();
        c.current_dir(&dir).arg("-q").args(args);
        if force {
            c.arg("--force");
        }
        let out = c.output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    for (args, target) in cases {
        let t = dir.join(target);
        run(args, false);
        let first = entries(&t);
        assert!(
            first.contains(&".gaitlab".to_string()),
            "{args:?}: {first:?}"
        );
        // A file an earlier gaitlab wrote (the mark lists it) goes with the directory.
        std::fs::write(t.join("old.png"), "old").unwrap();
        add_to_mark(&t, "old.png");
        run(args, false);
        assert_eq!(entries(&t), first, "{args:?}: replaced whole");
        // --force replaces a directory holding a file of the user's, and the file with it.
        std::fs::write(t.join("thesis.tex"), "mine").unwrap();
        run(args, true);
        assert_eq!(entries(&t), first, "{args:?}: --force");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_validate_root_overwrites_only_its_own_index_and_summary() {
    let dir = inputs("root");
    let validate = |extra: &[&str]| {
        gaitlab()
            .current_dir(&dir)
            .args(["-q", "validate", "one.toml", "-o", "t"])
            .args(extra)
            .output()
            .unwrap()
    };
    std::fs::create_dir(dir.join("t")).unwrap();
    for name in ["summary.md", "index.html"] {
        std::fs::write(dir.join("t").join(name), "mine").unwrap();
        let out = validate(&[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("t/{name}")), "{err}");
        assert!(!dir.join("t/one").exists(), "refused before the work");
        assert_eq!(
            std::fs::read_to_string(dir.join("t").join(name)).unwrap(),
            "mine"
        );
        std::fs::remove_file(dir.join("t").join(name)).unwrap();
    }
    // A user's other files in the root stay; gaitlab's index is rewritten on the next run.
    std::fs::write(dir.join("t/thesis.tex"), "mine").unwrap();
    assert_eq!(validate(&[]).status.code(), Some(0));
    assert_eq!(validate(&[]).status.code(), Some(0));
    assert_eq!(
        entries(&dir.join("t")),
        [".gaitlab", "index.html", "one", "summary.md", "thesis.tex"]
    );
    // The root is not wholly gaitlab's: the main job will not replace it.
    let out = gaitlab()
        .current_dir(dir.join("t"))
        .args(["-q", "evaluate", "--params", "../p.toml", "-o", "../t"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // --force overwrites a user's index.
    std::fs::write(dir.join("t/index.html"), "mine").unwrap();
    std::fs::write(dir.join("t/.gaitlab"), "not a mark\n").unwrap();
    assert_eq!(validate(&[]).status.code(), Some(2));
    assert_eq!(validate(&["--force"]).status.code(), Some(0));
    assert_ne!(
        std::fs::read_to_string(dir.join("t/index.html")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn home_repository_root_and_current_directory_are_never_replaced() {
    let dir = inputs("protected");
    let home = dir.join("home");
    std::fs::create_dir_all(home.join("work/sub")).unwrap();
    std::fs::write(home.join(".bashrc"), "mine").unwrap();
    std::fs::create_dir_all(home.join("repo/.git")).unwrap();
    let p = dir.join("p.toml");
    let cases = [
        (home.clone(), dir.clone(), "the home directory"),
        (home.join("repo"), dir.clone(), "a repository root"),
        (
            home.join("work"),
            home.join("work/sub"),
            "holds the current directory",
        ),
    ];
    for (target, cwd, why) in cases {
        let out = gaitlab()
            .current_dir(&cwd)
            .env("HOME", &home)
            .args(["-q", "--force", "evaluate", "--params"])
            .arg(&p)
            .arg("-o")
            .arg(&target)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{why}: {err}");
        assert!(
            err.contains(why) && err.contains("not even with --force"),
            "{err}"
        );
    }
    assert!(home.join(".bashrc").exists() && home.join("repo/.git").is_dir());
    assert!(home.join("work/sub").is_dir());
    for p in [".", "..", "/"] {
        let out = gaitlab()
            .current_dir(&dir)
            .args(["-q", "--force", "evaluate", "--params", "p.toml", "-o", p])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "-o {p}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every command that writes one file (`-o FILE`, `model --write FILE`) refuses a file that
/// exists before any work (a lone file carries no mark of who wrote it), keeps it as it was,
/// and replaces it with `--force`.
#[test]
fn every_single_file_command_refuses_an_existing_file_unless_forced() {
    let dir = scratch("single");
    let ok = |args: &[&str]| succeeds(&dir, args);
    ok(&["urdf", "-o", "robot.urdf"]);
    let cols: Vec<String> = ["q", "dq", "ddq"]
        .iter()
        .flat_map(|p| (1..=12).map(move |j| format!("{p}{j}")))
        .collect();
    let row = vec!["0.1".to_string(); 36];
    std::fs::write(
        dir.join("s.csv"),
        format!("{}\n{}\n", cols.join(","), row.join(",")),
    )
    .unwrap();
    std::fs::write(
        dir.join("pre.csv"),
        format!("{}\n{}\n", cols[..24].join(","), row[..24].join(",")),
    )
    .unwrap();
    let commands: [&[&str]; 7] = [
        &["params", "--initial", "-o", "mine.txt"],
        &["urdf", "-o", "mine.txt"],
        &["mjcf", "-o", "mine.txt"],
        &["model", "--write", "mine.txt"],
        &["dynamics", "--input", "s.csv", "-o", "mine.txt"],
        &["impact", "--input", "pre.csv", "-o", "mine.txt"],
        &[
            "import",
            "robot.urdf",
            "--right-foot",
            "right_foot",
            "--left-foot",
            "left_foot",
            "-o",
            "mine.txt",
        ],
    ];
    for args in commands {
        std::fs::write(dir.join("mine.txt"), "my notes").unwrap();
        let err = refused(&dir, args);
        assert!(
            err.contains("mine.txt") && err.contains("exists") && err.contains("--force"),
            "{args:?}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("mine.txt")).unwrap(),
            "my notes",
            "{args:?}"
        );
        let mut forced = vec!["-q", "--force"];
        forced.extend_from_slice(args);
        ok(&forced);
        assert_ne!(
            std::fs::read_to_string(dir.join("mine.txt")).unwrap(),
            "my notes",
            "{args:?} --force"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
