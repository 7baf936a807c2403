//! A reader of standard error that goes away (issue 20, item 3): `gaitlab … 2>&1 | head`, or
//! standard error alone into a closed pipe. The progress that cannot be written is dropped and
//! the run goes on: exit 0, its outputs written whole, no temporary left. A closed standard
//! output still ends the run quietly, as any Unix filter (`gaitlab … | head`).

#![cfg(unix)]

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};

mod support;
use support::scratch;

/// Entries of `dir` whose name says they are gaitlab temporaries (`.NAME.tmp-…`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

/// A pipe whose read end is already closed: every write into it fails (EPIPE, SIGPIPE).
fn closed_pipe() -> std::io::PipeWriter {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    writer
}

/// The main job (plan, validate, write report/) with standard error into a pipe nobody reads.
#[test]
fn progress_into_a_closed_pipe_does_not_end_the_run() {
    let dir = scratch("stderr");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(closed_pipe())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{:?} (signal {:?}): {stdout}",
        out.status,
        out.status.signal()
    );
    // Standard output is whole: the last line of the main job is there.
    assert!(stdout.contains("verdict: PASS"), "{stdout}");
    for f in [
        "index.html",
        "summary.md",
        "gait/gait.json",
        "nominal/summary.json",
    ] {
        assert!(
            dir.join("report").join(f).is_file(),
            "report/{f} not written"
        );
    }
    assert_eq!(temporaries(&dir), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `gaitlab optimize -o DIR 2>&1 | head` with the reader gone: both streams are one closed
/// pipe.
#[test]
fn both_streams_into_one_closed_pipe_do_not_end_the_run() {
    let dir = scratch("both");
    let w = closed_pipe();
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["optimize", "-o", "gait"])
        .current_dir(&dir)
        .stdout(w.try_clone().unwrap())
        .stderr(w)
        .status()
        .unwrap();
    assert_eq!(out.code(), Some(0), "{out:?} (signal {:?})", out.signal());
    assert!(dir.join("gait/gait.json").is_file());
    assert_eq!(temporaries(&dir), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `gaitlab model 2>&1 | head` with the reader gone: the first (and only) write that fails is
/// standard output's. Exit 0, not std's panic on a failed print (101).
#[test]
fn standard_output_first_into_a_shared_closed_pipe_does_not_end_the_run() {
    let w = closed_pipe();
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("model")
        .stdout(w.try_clone().unwrap())
        .stderr(w)
        .status()
        .unwrap();
    assert_eq!(out.code(), Some(0), "{out:?} (signal {:?})", out.signal());
}

/// `gaitlab model | head` with the reader gone: ended by SIGPIPE, quietly (no panic message).
#[test]
fn a_closed_standard_output_ends_the_run_quietly() {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("model")
        .stdout(closed_pipe())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.signal(),
        Some(libc_sigpipe()),
        "{:?}: {stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// SIGPIPE's number on Linux and the BSDs.
fn libc_sigpipe() -> i32 {
    13
}
