//! Fuzzing every input format (issue 11): valid robot files, scenario files, gait files,
//! parameter files and CSV states, mutated by deleting, duplicating and changing keys, values,
//! lines and bytes. Every result must be a success or an error whose message starts with the
//! file's name; nothing may panic. Fixed seeds (deterministic ChaCha RNG), so CI sees the same
//! cases every run: 11 000 library calls and 200 runs of the binary.

use gaitlab::gait::file::parse_gait;
use gaitlab::gait::ParamFile;
use gaitlab::model::Robot;
use gaitlab::validate::scenario::Scenario;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::Path;

/// Values that break things: zero, negatives, huge, tiny, non-finite, wrong types, empty.
const NASTY: &[&str] = &[
    "0",
    "-1",
    "1e300",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1e6",
    "-0.0",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1.0]",
    "[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0]",
    "[[1.0, 0.0], [0.0]]",
    "{}",
    "null",
    "18446744073709551616",
    "-9",
    "0.5",
    "2",
    "1000000000",
    "\"../../x\"",
    "\"a b\"",
];

#[derive(Debug, Clone)]
enum Edit {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// Replace the value of the line (after `=`, `:` or a CSV comma) by a nasty one.
    Value(usize, usize, usize),
    /// Change the key of the line (drop its last character, or add one).
    Key(usize, bool),
    /// Replace, insert or delete one byte.
    Byte(usize, u8),
    InsertByte(usize, u8),
    DeleteByte(usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let n = 0usize..10_000;
    prop_oneof![
        1 => n.clone().prop_map(Edit::DeleteLine),
        1 => n.clone().prop_map(Edit::DuplicateLine),
        1 => (n.clone(), n.clone()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        4 => (n.clone(), 0usize..64, 0..NASTY.len()).prop_map(|(l, f, v)| Edit::Value(l, f, v)),
        1 => (n.clone(), any::<bool>()).prop_map(|(l, b)| Edit::Key(l, b)),
        1 => (0usize..100_000, any::<u8>()).prop_map(|(i, b)| Edit::Byte(i, b)),
        1 => (0usize..100_000, any::<u8>()).prop_map(|(i, b)| Edit::InsertByte(i, b)),
        1 => (0usize..100_000).prop_map(Edit::DeleteByte),
        1 => (0usize..100_000).prop_map(Edit::Truncate),
    ]
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..4)
}

/// Applies the edits to `text` (indices wrap around the text's lines and bytes).
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        let mut lines: Vec<String> = s.lines().map(String::from).collect();
        if lines.is_empty() {
            lines.push(String::new());
        }
        let nl = lines.len();
        match *e {
            Edit::DeleteLine(i) => {
                lines.remove(i % nl);
            }
            Edit::DuplicateLine(i) => {
                let l = lines[i % nl].clone();
                lines.insert(i % nl, l);
            }
            Edit::SwapLines(a, b) => lines.swap(a % nl, b % nl),
            Edit::Value(i, field, v) => {
                let l = &mut lines[i % nl];
                if let Some(k) = l
                    .find(" = ")
                    .map(|k| k + 3)
                    .or_else(|| l.find(": ").map(|k| k + 2))
                {
                    let tail = if l.trim_end().ends_with(',') { "," } else { "" };
                    *l = format!("{}{}{tail}", &l[..k], NASTY[v]);
                } else if l.contains(',') {
                    let mut f: Vec<String> = l.split(',').map(String::from).collect();
                    let n = f.len();
                    f[field % n] = NASTY[v].to_string();
                    *l = f.join(",");
                } else {
                    *l = NASTY[v].to_string();
                }
            }
            Edit::Key(i, add) => {
                let l = &mut lines[i % nl];
                let k = l.find(" = ").or_else(|| l.find("\": ")).unwrap_or(0);
                if k > 0 && l.is_char_boundary(k) {
                    if add {
                        l.insert(k, 'x');
                    } else if let Some((j, _)) = l[..k].char_indices().next_back() {
                        l.remove(j);
                    }
                }
            }
            Edit::Byte(..) | Edit::InsertByte(..) | Edit::DeleteByte(_) | Edit::Truncate(_) => {}
        }
        s = lines.join("\n") + "\n";
        let mut bytes = s.into_bytes();
        let nb = bytes.len().max(1);
        match *e {
            Edit::Byte(i, b) if !bytes.is_empty() => bytes[i % nb] = b,
            Edit::InsertByte(i, b) => bytes.insert(i % nb, b),
            Edit::DeleteByte(i) if !bytes.is_empty() => {
                bytes.remove(i % nb);
            }
            Edit::Truncate(i) => bytes.truncate(i % nb),
            _ => {}
        }
        s = String::from_utf8_lossy(&bytes).into_owned();
    }
    s
}

/// Runs `cases` deterministic cases: each mutates `base` and checks `check`'s result.
fn fuzz(cases: u32, seed: u8, base: &str, check: impl Fn(&str) -> Result<(), String>) {
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 200,
        ..Config::default()
    };
    let mut seed_bytes = [0u8; 32];
    seed_bytes[0] = seed;
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let result = runner.run(&edits(), |e| {
        let text = mutate(base, &e);
        check(&text).map_err(|msg| TestCaseError::fail(format!("{msg}\n--- input:\n{text}")))
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// An error message must start with the file's name and not be empty after it.
fn names_file(file: &str, msg: &str) -> Result<(), String> {
    if msg.starts_with(&format!("{file}: ")) && msg.len() > file.len() + 2 {
        Ok(())
    } else {
        Err(format!("the error does not name {file}: {msg}"))
    }
}

#[test]
fn fuzz_robot_files() {
    let file = "robots/fuzzed.toml";
    fuzz(3000, 1, gaitlab::robot_file::SPEJBL_TOML, |text| {
        match Robot::from_toml_str(text, file) {
            Ok(r) => {
                // A robot that loads exports and re-loads.
                let _ = gaitlab::robot_file::urdf::to_urdf(&r);
                Robot::from_toml_str(&r.to_toml(), file)
                    .map(|_| ())
                    .map_err(|e| format!("a loaded robot does not re-load: {e}"))
            }
            Err(e) => names_file(file, &e.to_string()),
        }
    });
}

#[test]
fn fuzz_scenario_files() {
    let scenarios = [
        include_str!("../scenarios/nominal.toml"),
        include_str!("../scenarios/push.toml"),
        include_str!("../scenarios/torso_mass_plus_10pct.toml"),
        include_str!("../scenarios/low_friction.toml"),
        include_str!("../scenarios/timestep_convergence.toml"),
        include_str!("../scenarios/longleg.toml"),
    ];
    let file = "scenarios/fuzzed.toml";
    for (k, base) in scenarios.iter().enumerate() {
        fuzz(500, 10 + k as u8, base, |text| {
            match Scenario::parse(text, Path::new(file)) {
                Ok(s) => {
                    gaitlab::validate::scenario::check_name(&s.spec.name)?;
                    s.mismatch_link(&Robot::spejbl())
                        .map(|_| ())
                        .or_else(|e| names_file(file, &e.to_string()))
                }
                Err(e) => names_file(file, &e.to_string()),
            }
        });
    }
}

fn initial_params() -> [f64; gaitlab::gait::NP] {
    gaitlab::gait::initial::initial_guess(&Robot::spejbl(), &Default::default()).unwrap()
}

#[test]
fn fuzz_parameter_files() {
    let base = ParamFile::from_vector(&initial_params()).to_toml();
    let file = "fuzzed-params.toml";
    fuzz(2000, 20, &base, |text| match ParamFile::parse(text, file) {
        Ok(p) => gaitlab::gait::params::check(&p, file).map_err(|e| e.to_string()),
        Err(e) => names_file(file, &e.to_string()),
    });
}

#[test]
fn fuzz_gait_files() {
    let robot = Robot::spejbl();
    let settings = gaitlab::gait::GaitSettings::default();
    let model = gaitlab::gait::evaluation::GaitModel::new(robot.clone(), settings.clone());
    let ev = gaitlab::gait::evaluation::evaluate(&model, &initial_params()).unwrap();
    let record = gaitlab::gait::file::GaitFile::new(&robot, &settings, &ev, None);
    let base = serde_json::to_string_pretty(&record).unwrap();
    let file = "gaits/fuzzed/gait.json";
    assert!(
        parse_gait(&base, file, &robot).is_ok(),
        "the base gait file is valid"
    );
    fuzz(1500, 30, &base, |text| {
        match parse_gait(text, file, &robot) {
            Ok(_) => Ok(()),
            Err(e) => names_file(file, &e.to_string()),
        }
    });
}

fn states_csv(columns: &[&str], rows: usize) -> String {
    let header: Vec<String> = columns
        .iter()
        .flat_map(|p| (1..=12).map(move |j| format!("{p}{j}")))
        .collect();
    let mut s = header.join(",") + "\n";
    for r in 0..rows {
        let row: Vec<String> = (0..header.len())
            .map(|i| format!("{}", 0.01 * ((i + 7 * r) % 23) as f64 - 0.1))
            .collect();
        s.push_str(&(row.join(",") + "\n"));
    }
    s
}

#[test]
fn fuzz_csv_states() {
    let robot = Robot::spejbl();
    let file = "fuzzed.csv";
    let ok_finite = |out: String| match gaitlab::io::check_csv_finite(&out) {
        Ok(()) => Ok(()),
        Err((l, c)) => Err(format!("non-finite output at line {l}, column {c}")),
    };
    fuzz(
        1000,
        40,
        &states_csv(&["q", "dq", "ddq"], 3),
        |text| match gaitlab::batch::dynamics_csv(&robot, text, file) {
            Ok(out) => ok_finite(out),
            Err(e) => names_file(file, &e.to_string()),
        },
    );
    fuzz(
        1000,
        41,
        &states_csv(&["q", "dq"], 3),
        |text| match gaitlab::batch::impact_csv(&robot, text, file) {
            Ok(out) => ok_finite(out),
            Err(e) => names_file(file, &e.to_string()),
        },
    );
}

/// A few hundred mutated files through the binary: exit 0, or exit 2 naming the file; and on
/// exit 2 nothing is written: the output is still absent (even cases) or still holds what was
/// there before the run (odd cases, run with `--force`), and the directory holds no other new entry (no temporary
/// file left behind). On exit 0 the output was written.
#[test]
fn fuzz_through_the_binary() {
    let dir = std::env::temp_dir().join(format!("gaitlab-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let counter = std::cell::Cell::new(0u32);
    let (refused, written) = (std::cell::Cell::new(0u32), std::cell::Cell::new(0u32));
    let listing = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let run = |args: &[&str], file: &str, output: &str| -> Result<(), String> {
        let n = counter.get();
        counter.set(n + 1);
        let out_path = dir.join(output);
        let sentinel = format!("not gaitlab's: case {n}\n");
        let _ = std::fs::remove_file(&out_path);
        if n % 2 == 1 {
            std::fs::write(&out_path, &sentinel).unwrap();
        }
        let before = listing(&dir);
        // An existing output is replaced only with --force (a lone file carries no mark of
        // who wrote it); a refused input must leave it as it was even then.
        let force: &[&str] = if n % 2 == 1 { &["--force"] } else { &[] };
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .current_dir(&dir)
            .args(force)
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let after = listing(&dir);
        let now = std::fs::read_to_string(&out_path).ok();
        match out.status.code() {
            Some(0) => {
                written.set(written.get() + 1);
                match now {
                    Some(t) if t != sentinel && !t.is_empty() => Ok(()),
                    _ => Err(format!("{args:?}: exit 0 but {output} was not written")),
                }
            }
            Some(2) if err.contains(file) && !err.contains("panicked") => {
                refused.set(refused.get() + 1);
                let expected = (n % 2 == 1).then(|| sentinel.clone());
                if now != expected {
                    Err(format!("{args:?}: exit 2 but {output} changed: {now:?}"))
                } else if after != before {
                    Err(format!(
                        "{args:?}: exit 2 but the directory changed: {before:?} -> {after:?}"
                    ))
                } else {
                    Ok(())
                }
            }
            c => Err(format!("{args:?}: exit {c:?}: {err}")),
        }
    };
    let cases: [(&str, String, &[&str], &str); 3] = [
        (
            "robot.toml",
            gaitlab::robot_file::SPEJBL_TOML.to_string(),
            &["urdf", "--robot", "robot.toml", "-o", "out.urdf"],
            "out.urdf",
        ),
        (
            "pre.csv",
            states_csv(&["q", "dq"], 2),
            &["impact", "--input", "pre.csv", "-o", "out.csv"],
            "out.csv",
        ),
        (
            "states.csv",
            states_csv(&["q", "dq", "ddq"], 2),
            &["dynamics", "--input", "states.csv", "-o", "out.csv"],
            "out.csv",
        ),
    ];
    for (k, (file, base, args, output)) in cases.iter().enumerate() {
        let n = if k == 0 { 100 } else { 50 };
        fuzz(n, 50 + k as u8, base, |text| {
            std::fs::write(dir.join(file), text).unwrap();
            run(args, file, output)
        });
    }
    println!(
        "binary fuzz: {} runs, {} refused (exit 2, nothing written), {} written (exit 0)",
        counter.get(),
        refused.get(),
        written.get()
    );
    // Both outcomes occur, so both checks were exercised.
    assert!(refused.get() > 0 && written.get() > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
