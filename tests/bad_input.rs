//! Issue 11 through the binary: malformed and edge inputs of every command give exit status 2
//! with a message naming the file (or option), the field and the problem, and write nothing;
//! outputs are never written outside their folder.

use std::path::{Path, PathBuf};
use std::process::Output;

mod support;
use support::{gaitlab, scratch};

fn run(dir: &Path, args: &[&str]) -> Output {
    gaitlab()
        .current_dir(dir)
        .arg("-q")
        .args(args)
        .output()
        .unwrap()
}

/// Expects exit status 2 and a message containing every needle; returns the message.
fn bad(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let out = run(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: message lacks {n:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// The names in `dir` (hidden ones too), sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// No message repeats a phrase: the `: `-separated parts of the first line are all different.
fn no_repetition(err: &str) {
    let line = err.lines().next().unwrap_or_default();
    let parts: Vec<&str> = line.split(": ").collect();
    for (i, p) in parts.iter().enumerate() {
        assert!(
            !parts[..i].contains(p),
            "the message repeats {p:?}:\n{line}"
        );
    }
}

fn params_file(dir: &Path) -> PathBuf {
    let p = dir.join("p.toml");
    if p.exists() {
        return p;
    }
    assert!(run(dir, &["params", "--initial", "-o", "p.toml"])
        .status
        .success());
    p
}

/// A gait directory from the initial guess (fast: no optimisation).
fn gait_dir(dir: &Path, name: &str) -> PathBuf {
    params_file(dir);
    let out = run(dir, &["evaluate", "--params", "p.toml", "-o", name]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir.join(name)
}

#[test]
fn duplicate_joint_or_link_names_are_rejected_naming_both() {
    let dir = scratch("dupnames");
    let text = gaitlab::robot_file::SPEJBL_TOML;
    let joints = text.replacen("name = \"right_knee\"", "name = \"right_ankle_roll\"", 1);
    std::fs::write(dir.join("j.toml"), joints).unwrap();
    for cmd in ["model", "urdf"] {
        bad(
            &dir,
            &[cmd, "--robot", "j.toml"],
            &[
                "j.toml",
                "joint[2]",
                "joint[0]",
                "right_ankle_roll",
                "unique",
            ],
        );
    }
    let links = text.replacen("name = \"right_shin\"", "name = \"torso\"", 1);
    std::fs::write(dir.join("l.toml"), links).unwrap();
    bad(
        &dir,
        &["urdf", "--robot", "l.toml", "-o", "x.urdf"],
        &["l.toml", "link[6]", "link[2]", "torso"],
    );
    assert!(!dir.join("x.urdf").exists());
}

#[test]
fn absurd_csv_values_never_give_nan_outputs() {
    let dir = scratch("csv1e308");
    let cols: Vec<String> = ["q", "dq"]
        .iter()
        .flat_map(|p| (1..=12).map(move |j| format!("{p}{j}")))
        .collect();
    let mut row = vec!["0.0".to_string(); 24];
    row[14] = "1e308".into(); // dq3
    std::fs::write(
        dir.join("pre.csv"),
        format!("{}\n{}\n", cols.join(","), row.join(",")),
    )
    .unwrap();
    bad(
        &dir,
        &["impact", "--input", "pre.csv", "-o", "post.csv"],
        &["pre.csv", "line 2", "dq3", "1e308", "out of range"],
    );
    assert!(!dir.join("post.csv").exists());
    // Dynamics: an acceleration of 1e308 in ddq12 on line 3.
    let mut cols3 = cols.clone();
    cols3.extend((1..=12).map(|j| format!("ddq{j}")));
    let good = vec!["0.1".to_string(); 36];
    let mut worse = good.clone();
    worse[35] = "-1e308".into();
    std::fs::write(
        dir.join("s.csv"),
        format!(
            "{}\n{}\n{}\n",
            cols3.join(","),
            good.join(","),
            worse.join(",")
        ),
    )
    .unwrap();
    bad(
        &dir,
        &["dynamics", "--input", "s.csv", "-o", "out.csv"],
        &["s.csv", "line 3", "ddq12"],
    );
    assert!(!dir.join("out.csv").exists());
}

#[test]
fn a_csv_with_the_same_column_twice_is_rejected() {
    let dir = scratch("csvdup");
    let mut cols: Vec<String> = ["q", "dq"]
        .iter()
        .flat_map(|p| (1..=12).map(move |j| format!("{p}{j}")))
        .collect();
    cols.push("q5".into());
    let row = vec!["0.1".to_string(); 25];
    std::fs::write(
        dir.join("pre.csv"),
        format!("{}\n{}\n", cols.join(","), row.join(",")),
    )
    .unwrap();
    bad(
        &dir,
        &["impact", "--input", "pre.csv"],
        &["pre.csv", "line 1", "`q5`", "twice"],
    );
}

#[test]
fn parameter_arrays_of_the_wrong_length_name_the_field_and_length() {
    let dir = scratch("paramlen");
    let text = std::fs::read_to_string(params_file(&dir)).unwrap();
    for (field, edit) in [
        ("q_int1", "q_int1 = [0.1, "),
        ("dq_minus", "dq_minus = [0.0, 0.0, "),
    ] {
        let t = text.replacen(&format!("{field} = ["), edit, 1);
        std::fs::write(dir.join("long.toml"), t).unwrap();
        bad(
            &dir,
            &["evaluate", "--params", "long.toml", "-o", "g"],
            &["long.toml", field, "expected 12", "found 1"],
        );
    }
    // Too short: drop the first value of q_int2.
    let start = text.find("q_int2 = [").unwrap() + "q_int2 = [".len();
    let comma = text[start..].find(',').unwrap() + start;
    let t = format!("{}{}", &text[..start], &text[comma + 1..]);
    std::fs::write(dir.join("short.toml"), t).unwrap();
    bad(
        &dir,
        &["optimize", "--from", "short.toml", "-o", "g"],
        &["short.toml", "q_int2", "expected 12", "found 11"],
    );
    assert!(!dir.join("g").exists());
}

#[test]
fn huge_parameter_values_name_file_and_field_and_write_nothing() {
    let dir = scratch("param1e300");
    let text = std::fs::read_to_string(params_file(&dir)).unwrap();
    let line = text.lines().find(|l| l.starts_with("x_h")).unwrap();
    std::fs::write(dir.join("big.toml"), text.replacen(line, "x_h = 1e300", 1)).unwrap();
    // An existing gait directory is left as it was.
    gait_dir(&dir, "g");
    let before = entries(&dir.join("g"));
    let json = std::fs::read(dir.join("g/gait.json")).unwrap();
    let err = bad(
        &dir,
        &["evaluate", "--params", "big.toml", "-o", "g"],
        &["big.toml", "x_h", "1e300", "out of range"],
    );
    no_repetition(&err);
    assert_eq!(entries(&dir.join("g")), before);
    assert_eq!(std::fs::read(dir.join("g/gait.json")).unwrap(), json);
    let line = text.lines().find(|l| l.starts_with("q_int2")).unwrap();
    let arr = line.replacen("q_int2 = [", "q_int2 = [1e300, ", 1);
    let arr = arr.replacen(
        &format!(
            ", {}]",
            line.rsplit(", ").next().unwrap().trim_end_matches(']')
        ),
        "]",
        1,
    );
    std::fs::write(dir.join("big2.toml"), text.replacen(line, &arr, 1)).unwrap();
    bad(
        &dir,
        &["optimize", "--from", "big2.toml", "-o", "h"],
        &["big2.toml", "q_int2[1]", "out of range"],
    );
    assert!(!dir.join("h").exists());
}

fn scenario(dir: &Path, file: &str, name: &str, extra: &str) {
    std::fs::write(
        dir.join(file),
        format!("name = \"{name}\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 1\n{extra}"),
    )
    .unwrap();
}

#[test]
fn duplicate_scenario_names_are_rejected_before_running() {
    let dir = scratch("dupscn");
    scenario(&dir, "a.toml", "same", "");
    scenario(&dir, "b.toml", "same", "");
    bad(
        &dir,
        &["validate", "a.toml", "b.toml", "-o", "rep"],
        &["b.toml", "a.toml", "`same`", "name"],
    );
    assert!(!dir.join("rep").exists());
}

#[test]
fn scenario_names_are_plain_identifiers() {
    let dir = scratch("scnname");
    std::fs::create_dir_all(dir.join("root")).unwrap();
    for name in ["../../x", "", "a/b", ".", "..", "a b", "/abs", "ü"] {
        scenario(&dir, "s.toml", name, "");
        bad(
            &dir,
            &["validate", "s.toml", "-o", "root/rep"],
            &["s.toml", "name"],
        );
    }
    assert!(entries(&dir.join("root")).is_empty());
    assert_eq!(
        entries(&dir),
        ["root", "s.toml"].map(String::from).to_vec(),
        "nothing was written outside the report root"
    );
}

#[test]
fn an_unknown_tolerance_metric_lists_the_known_ones() {
    let dir = scratch("metric");
    scenario(
        &dir,
        "s.toml",
        "typo",
        "[tolerances]\nnormal_force_rms_frac_weigth = 0.02\n",
    );
    let err = bad(
        &dir,
        &["validate", "s.toml", "-o", "rep"],
        &[
            "s.toml",
            "tolerances.normal_force_rms_frac_weigth",
            "unknown metric",
        ],
    );
    for m in gaitlab::validate::metrics::metric_names() {
        assert!(err.contains(&m), "the list lacks {m}: {err}");
    }
    assert!(!dir.join("rep").exists());
}

#[test]
fn replay_steps_and_dt_must_be_sensible() {
    let dir = scratch("steps");
    gait_dir(&dir, "g");
    for steps in ["0", "-1", "1001", "x"] {
        bad(
            &dir,
            &["replay", "--gait", "g", "--steps", steps, "-o", "r"],
            &["--steps"],
        );
    }
    for dt in ["0", "-0.001", "nan", "inf", "1"] {
        bad(
            &dir,
            &["replay", "--gait", "g", "--dt", dt, "-o", "r"],
            &["--dt"],
        );
    }
    // The output must not replace the gait it replays.
    bad(&dir, &["replay", "--gait", "g", "-o", "g"], &["g", "input"]);
    assert!(dir.join("g/gait.json").exists());
    assert!(!dir.join("r").exists());
}

#[test]
fn bad_cli_numbers_name_the_option_and_write_nothing() {
    let dir = scratch("cli");
    for v in ["0", "-1", "nan", "inf", "-inf", "1e300", "abc"] {
        bad(&dir, &["optimize", "--speed", v, "-o", "g"], &["--speed"]);
        bad(&dir, &["optimize", "--ts", v, "-o", "g"], &["--ts"]);
        bad(
            &dir,
            &["evaluate", "--params", "p.toml", "--ts", v],
            &["--ts"],
        );
    }
    let err = bad(&dir, &["optimize", "--ts", "-1"], &["--ts", "-1"]);
    assert!(!err.contains("unexpected argument"), "{err}");
    for s in [
        "0:1:0", "-1:1:0.1", "0.3,nan", "0.3,0", "", "1:0:0.1", "0.3,100",
    ] {
        bad(&dir, &["sweep", "--speeds", s, "-o", "sw"], &["--speeds"]);
    }
    assert_eq!(entries(&dir), Vec::<String>::new(), "nothing written");
}

#[test]
fn gait_files_that_disagree_with_themselves_are_rejected() {
    let dir = scratch("gaitjson");
    let g = gait_dir(&dir, "g");
    let text = std::fs::read_to_string(g.join("gait.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let edits: Vec<(&str, Box<dyn Fn(&mut serde_json::Value)>)> = vec![
        ("ts", Box::new(|j| j["ts"] = (-1.0).into())),
        ("ts", Box::new(|j| j["ts"] = 0.6.into())),
        (
            "step_length",
            Box::new(|j| {
                let d = j["step_length"].as_f64().unwrap();
                j["step_length"] = (d * 1.01).into()
            }),
        ),
        ("speed", Box::new(|j| j["speed"] = 0.9.into())),
        ("criterion", Box::new(|j| j["criterion"] = 1.0.into())),
        (
            // A parameter edited without the derived fields: the half step changes.
            "step_length",
            Box::new(|j| {
                let v = j["params"]["z_lf"].as_f64().unwrap();
                j["params"]["z_lf"] = (v + 0.01).into()
            }),
        ),
        ("x_h", Box::new(|j| j["params"]["x_h"] = 1e300.into())),
        (
            "settings.grid",
            Box::new(|j| j["settings"]["grid"] = 1_000_000_000u64.into()),
        ),
        (
            "settings.ts",
            Box::new(|j| {
                j["settings"]["ts"] = (-1.0).into();
                j["ts"] = (-1.0).into()
            }),
        ),
        (
            "impact.dq_plus[0]",
            Box::new(|j| j["impact"]["dq_plus"][0] = 5.0.into()),
        ),
        ("robot", Box::new(|j| j["robot"] = "other".into())),
    ];
    for (field, edit) in edits {
        let mut j = json.clone();
        edit(&mut j);
        std::fs::write(g.join("gait.json"), serde_json::to_string(&j).unwrap()).unwrap();
        let err = bad(
            &dir,
            &["replay", "--gait", "g", "--steps", "1", "-o", "r"],
            &["g/gait.json", field],
        );
        no_repetition(&err);
        bad(
            &dir,
            &["optimize", "--from", "g", "-o", "o"],
            &["g/gait.json", field],
        );
    }
    assert!(!dir.join("r").exists() && !dir.join("o").exists());
}

#[test]
fn missing_gait_errors_say_it_once() {
    let dir = scratch("nogait");
    let err = bad(
        &dir,
        &["replay", "--gait", "gaits/nope", "-o", "r"],
        &["gaits/nope", "cannot read"],
    );
    assert_eq!(err.matches("cannot read").count(), 1, "{err}");
    no_repetition(&err);
    scenario(&dir, "s.toml", "s", "");
    let text = std::fs::read_to_string(dir.join("s.toml"))
        .unwrap()
        .replace("ts = 0.58", "file = \"gaits/nope\"");
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let err = bad(
        &dir,
        &["validate", "s.toml"],
        &["s.toml", "gaits/nope", "cannot read"],
    );
    assert_eq!(err.matches("cannot read").count(), 1, "{err}");
    no_repetition(&err);
}

#[test]
fn a_robot_with_absurd_lengths_is_rejected_naming_file_and_field() {
    let dir = scratch("bigrobot");
    // The shins and thighs 1e6 m long (both legs, so the robot stays symmetric).
    let text = gaitlab::robot_file::SPEJBL_TOML.replace("d = 0.120", "d = 1e6");
    assert_ne!(text, gaitlab::robot_file::SPEJBL_TOML, "test setup");
    std::fs::write(dir.join("big.toml"), text).unwrap();
    for args in [
        &["params", "--initial", "--robot", "big.toml"][..],
        &["optimize", "--robot", "big.toml", "-o", "g"],
    ] {
        bad(&dir, args, &["big.toml", ".d", "out of range"]);
    }
    assert!(!dir.join("g").exists());
}

#[test]
fn output_locations_are_checked_before_the_work() {
    let dir = scratch("outloc");
    std::fs::write(dir.join("afile"), "keep").unwrap();
    params_file(&dir);
    for args in [
        &["optimize", "-o", "afile"][..],
        &["evaluate", "--params", "p.toml", "-o", "afile"],
        &["sweep", "-o", "afile"],
    ] {
        bad(&dir, args, &["afile", "existing file"]);
    }
    for args in [
        &["optimize", "-o", "afile/sub"][..],
        &["params", "--initial", "-o", "afile/p.toml"],
        &["model", "--write", "afile/x.toml"],
    ] {
        bad(&dir, args, &["afile", "not a directory"]);
    }
    std::fs::create_dir(dir.join("adir")).unwrap();
    bad(&dir, &["urdf", "-o", "adir"], &["adir", "directory"]);
    bad(&dir, &["optimize", "-o", "."], &["not a name"]);
    assert_eq!(std::fs::read_to_string(dir.join("afile")).unwrap(), "keep");
    assert_eq!(
        entries(&dir),
        ["adir", "afile", "p.toml"].map(String::from).to_vec()
    );
}

#[test]
fn a_single_file_output_never_replaces_its_input() {
    let dir = scratch("same-file");
    let csv = "q1,q2,q3,q4,q5,q6,q7,q8,q9,q10,q11,q12,dq1,dq2,dq3,dq4,dq5,dq6,dq7,dq8,dq9,dq10,dq11,dq12\n";
    std::fs::write(dir.join("pre.csv"), csv).unwrap();
    bad(
        &dir,
        &["impact", "--input", "pre.csv", "-o", "./pre.csv"],
        &["pre.csv", "would replace the input"],
    );
    assert_eq!(std::fs::read_to_string(dir.join("pre.csv")).unwrap(), csv);
    let robot = run(&dir, &["model", "--write", "r.toml"]);
    assert_eq!(robot.status.code(), Some(0));
    let before = std::fs::read(dir.join("r.toml")).unwrap();
    bad(
        &dir,
        &["urdf", "--robot", "r.toml", "-o", "r.toml"],
        &["r.toml", "would replace the input"],
    );
    assert_eq!(std::fs::read(dir.join("r.toml")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn option_values_out_of_range_name_the_option() {
    let dir = scratch("options");
    bad(
        &dir,
        &["bench", "--repeats", "100000000000"],
        &["--repeats", "1..=1000"],
    );
    bad(&dir, &["bench", "--batch", "-1"], &["--batch"]);
    bad(
        &dir,
        &["validate", "x.toml", "--worse-by", "-1"],
        &["--worse-by"],
    );
    bad(
        &dir,
        &["replay", "--gait", "g", "--dt", "1e-6"],
        &["--dt", "[1e-5, 0.01]"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ts_bounds_outside_the_planners_range_are_refused() {
    let dir = scratch("ts-bounds");
    for b in ["0.01:100", "0.01:1", "0.3:6"] {
        bad(
            &dir,
            &["optimize", "--ts", "free", "--ts-bounds", b, "-o", "g"],
            &["--ts-bounds", b, "[0.05, 5]"],
        );
    }
    assert!(entries(&dir).is_empty(), "nothing written");
}

#[test]
fn a_robot_lighter_than_a_gram_per_link_is_refused() {
    let dir = scratch("light");
    assert!(run(&dir, &["model", "--write", "r.toml"]).status.success());
    let text = std::fs::read_to_string(dir.join("r.toml")).unwrap();
    let light: String = text
        .lines()
        .map(|l| {
            if l.starts_with("mass = ") {
                "mass = 1e-9".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(light.matches("mass = 1e-9").count(), 13, "{light}");
    std::fs::write(dir.join("light.toml"), light).unwrap();
    let started = std::time::Instant::now();
    bad(
        &dir,
        &["optimize", "--robot", "light.toml", "-o", "g"],
        &[
            "light.toml",
            "link[0] (right_foot).mass",
            "1e-9 kg",
            "lighter than",
            "0.001 kg",
        ],
    );
    // Refused while loading, not after the solver's 300 iterations (33 s).
    assert!(started.elapsed() < std::time::Duration::from_secs(2));
    assert_eq!(entries(&dir), ["light.toml", "r.toml"]);
}

#[test]
fn a_start_from_another_robots_gait_is_said() {
    let dir = scratch("from-other");
    gait_dir(&dir, "g");
    assert!(run(&dir, &["model", "--write", "r.toml"]).status.success());
    let text = std::fs::read_to_string(dir.join("r.toml")).unwrap();
    // The same robot with a torso 3 % heavier.
    let torso = text.find("name = \"torso\"").expect("a torso link");
    let at = torso + text[torso..].find("mass = ").unwrap() + "mass = ".len();
    let end = at + text[at..].find([' ', '\n']).unwrap();
    let mass: f64 = text[at..end].trim().parse().unwrap();
    let heavier = format!("{}{}{}", &text[..at], mass * 1.03, &text[end..]);
    std::fs::write(dir.join("heavy.toml"), heavier).unwrap();
    let from = |robot: Option<&str>| {
        let mut args = vec![
            "optimize",
            "--refinement-rounds",
            "0",
            "--from",
            "g",
            "-o",
            "o",
        ];
        if let Some(r) = robot {
            args.extend(["--robot", r]);
        }
        let out = run(&dir, &args);
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let same = from(None);
    assert!(!same.contains("another robot"), "{same}");
    let other = from(Some("heavy.toml"));
    assert!(
        other.contains("warning: --from g: the start comes from another robot"),
        "{other}"
    );
}

#[test]
fn a_random_study_without_a_seed_says_which_it_used() {
    let dir = scratch("seed");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"s\"\naction = \"plan\"\ndesign = \"random\"\nsamples = 1\n[[vary]]\n\
         path = \"link.torso.mass\"\nscale = { uniform = [0.99, 1.01] }\n",
    )
    .unwrap();
    let out = gaitlab()
        .current_dir(&dir)
        .args(["study", "s.toml", "-o", "out"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("seed 0 (the default: the study file gives no `seed`)"),
        "{err}"
    );
    let summary = std::fs::read_to_string(dir.join("out/summary.md")).unwrap();
    assert!(summary.contains("(random, seed 0, plan)"), "{summary}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/study.json")).unwrap())
            .unwrap();
    assert_eq!(json["seed"], 0);
}

#[test]
fn checking_many_study_points_shows_progress_and_names_the_first_bad_point() {
    let dir = scratch("many-points");
    // 2·10⁴ points (at least `MANY_POINTS` of src/cli/study.rs, so not a matter of time): the
    // check reports its progress; the bad point (a torso of a microgram at index 12345) stops
    // it, named by its index.
    let mut values: Vec<String> = (0..20_000).map(|_| "1.0".to_string()).collect();
    values[12_345] = "1e-9".into();
    std::fs::write(
        dir.join("s.toml"),
        format!(
            "name = \"s\"\naction = \"plan\"\n[[vary]]\npath = \"link.torso.mass\"\n\
             scale = [{}]\n",
            values.join(", ")
        ),
    )
    .unwrap();
    let out = gaitlab()
        .current_dir(&dir)
        .args(["study", "s.toml", "-o", "out"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("at point 12345"), "{err}");
    assert!(err.contains("checking the points of s.toml: "), "{err}");
    assert_eq!(entries(&dir), ["s.toml"]);
}
