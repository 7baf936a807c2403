//! The command line's contract: names, columns, exit statuses and error messages.

use std::path::Path;

mod support;
use support::{gaitlab, scratch};

fn header(text: &str) -> Vec<String> {
    text.lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect()
}

fn joint_cols(p: &str) -> Vec<String> {
    (1..=12).map(|j| format!("{p}{j}")).collect()
}

#[test]
fn model_summary_and_write_round_trip() {
    let out = gaitlab().arg("model").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("total mass 2.1385 kg"), "{text}");
    let dir = scratch("model");
    let file = dir.join("spejbl.toml");
    assert!(gaitlab()
        .args(["model", "--write"])
        .arg(&file)
        .status()
        .unwrap()
        .success());
    let again = gaitlab()
        .args(["model", "--robot"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(again.status.success());
    assert_eq!(String::from_utf8(again.stdout).unwrap(), text);
}

#[test]
fn bad_robot_file_names_file_field_and_problem() {
    let dir = scratch("badrobot");
    let file = dir.join("robot.toml");
    let text = gaitlab::robot_file::SPEJBL_TOML.replacen("mass = 0.3967", "mass = -0.3967", 1);
    std::fs::write(&file, text).unwrap();
    let out = gaitlab()
        .args(["model", "--robot"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("robot.toml")
            && err.contains("link[6] (torso).mass")
            && err.contains("positive"),
        "{err}"
    );
}

#[test]
fn dynamics_command_columns_and_values() {
    let dir = scratch("dyn");
    let input = dir.join("states.csv");
    let mut cols = joint_cols("q");
    cols.extend(joint_cols("dq"));
    cols.extend(joint_cols("ddq"));
    let row: Vec<String> = (0..36)
        .map(|i| format!("{}", 0.01 * (i as f64) - 0.1))
        .collect();
    std::fs::write(
        &input,
        format!("{}\n{}\n{}\n", cols.join(","), row.join(","), row.join(",")),
    )
    .unwrap();
    let output = dir.join("out.csv");
    let st = gaitlab()
        .args(["dynamics", "--input"])
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .status()
        .unwrap();
    assert!(st.success());
    let text = std::fs::read_to_string(&output).unwrap();
    let mut expect = joint_cols("tau");
    expect.extend(["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"].map(String::from));
    assert_eq!(header(&text), expect);
    assert_eq!(text.lines().count(), 3);
    // The values are the library's Newton–Euler.
    let v: Vec<f64> = row.iter().map(|s| s.parse().unwrap()).collect();
    let blk = |k: usize| -> [f64; 12] { std::array::from_fn(|i| v[12 * k + i]) };
    let robot = gaitlab::model::Robot::spejbl();
    let res = gaitlab::dynamics::inverse_dynamics(&robot, &blk(0), &blk(1), &blk(2));
    let got: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    assert!((got[0] - res.tau[0]).abs() < 1e-15 && (got[12] - res.reaction.force.x).abs() < 1e-12);
}

#[test]
fn malformed_csv_gives_the_line_number() {
    let dir = scratch("badcsv");
    let input = dir.join("states.csv");
    let mut cols = joint_cols("q");
    cols.extend(joint_cols("dq"));
    cols.extend(joint_cols("ddq"));
    let good: Vec<String> = (0..36).map(|_| "0.1".to_string()).collect();
    let mut bad = good.clone();
    bad[5] = "abc".into();
    std::fs::write(
        &input,
        format!(
            "{}\n{}\n{}\n",
            cols.join(","),
            good.join(","),
            bad.join(",")
        ),
    )
    .unwrap();
    let out = gaitlab()
        .args(["dynamics", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("line 3") && err.contains("q6") && err.contains("abc"),
        "{err}"
    );
    // Wrong field count.
    std::fs::write(
        &input,
        format!("{}\n{}\n", cols.join(","), good[..30].join(",")),
    )
    .unwrap();
    let out = gaitlab()
        .args(["dynamics", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("line 2"));
    // Missing column.
    std::fs::write(&input, "q1,q2\n0,0\n").unwrap();
    let out = gaitlab()
        .args(["impact", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("missing column q3"));
}

#[test]
fn impact_command_columns() {
    let dir = scratch("impact");
    let input = dir.join("pre.csv");
    let mut cols = joint_cols("q");
    cols.extend(joint_cols("dq"));
    let row: Vec<String> = (0..24)
        .map(|i| format!("{}", 0.02 * (i as f64) - 0.2))
        .collect();
    std::fs::write(&input, format!("{}\n{}\n", cols.join(","), row.join(","))).unwrap();
    let out = gaitlab()
        .args(["impact", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut expect = joint_cols("dq");
    expect.extend(
        [
            "v0x",
            "v0y",
            "v0z",
            "w0x",
            "w0y",
            "w0z",
            "ix",
            "iy",
            "iz",
            "jx",
            "jy",
            "jz",
            "energy_lost",
        ]
        .map(String::from),
    );
    assert_eq!(header(&text), expect);
    let vals: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    assert!(
        *vals.last().unwrap() >= 0.0,
        "energy lost must be non-negative"
    );
}

#[test]
fn params_then_evaluate_writes_the_gait_directory() {
    let dir = scratch("eval");
    let params = dir.join("p.toml");
    assert!(gaitlab()
        .args(["params", "--initial", "-o"])
        .arg(&params)
        .status()
        .unwrap()
        .success());
    let gait = dir.join("gait");
    let out = gaitlab()
        .args(["evaluate", "--params"])
        .arg(&params)
        .arg("-o")
        .arg(&gait)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = String::from_utf8(out.stdout).unwrap();
    assert!(
        report.contains("torque")
            && report.contains("center_of_pressure")
            && report.contains("max violation")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(gait.join("gait.json")).unwrap()).unwrap();
    for key in [
        "robot",
        "ts",
        "params",
        "step_length",
        "speed",
        "criterion",
        "max_violation",
        "violations",
        "impact",
    ] {
        assert!(json.get(key).is_some(), "gait.json lacks {key}");
    }
    for key in ["dq_minus", "dq_plus", "impulse", "energy_lost"] {
        assert!(json["impact"].get(key).is_some(), "impact lacks {key}");
    }
    assert_eq!(json["params"].as_object().unwrap().len(), 43);
    let samples = std::fs::read_to_string(gait.join("samples.csv")).unwrap();
    let mut expect = vec!["t".to_string()];
    for p in ["q", "dq", "ddq", "tau"] {
        expect.extend(joint_cols(p));
    }
    expect.extend(["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"].map(String::from));
    assert_eq!(header(&samples), expect);
    // An unknown key in the parameter file is rejected by name.
    let text = std::fs::read_to_string(&params).unwrap() + "\nbogus = 1.0\n";
    std::fs::write(&params, text).unwrap();
    let out = gaitlab()
        .args(["evaluate", "--params"])
        .arg(&params)
        .arg("-o")
        .arg(&gait)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("bogus"));
}

#[test]
fn import_writes_a_robot_file_and_rejects_bad_input_with_status_2() {
    let dir = scratch("import");
    let urdf = dir.join("spejbl.urdf");
    let out = gaitlab().arg("urdf").arg("-o").arg(&urdf).status().unwrap();
    assert!(out.success());
    let toml = dir.join("imported.toml");
    let out = gaitlab()
        .arg("import")
        .arg(&urdf)
        .args([
            "--right-foot",
            "right_foot",
            "--left-foot",
            "left_foot",
            "-o",
        ])
        .arg(&toml)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("left–right differences"), "{err}");
    // The written file loads and its joints carry the URDF names.
    let summary = gaitlab()
        .args(["model", "--robot"])
        .arg(&toml)
        .output()
        .unwrap();
    assert!(summary.status.success());
    assert!(String::from_utf8(summary.stdout)
        .unwrap()
        .contains("right_ankle_roll"));
    // Bad input: an unknown link, a malformed --lock, a malformed --sole: status 2, named.
    for (args, needle) in [
        (
            vec!["--right-foot", "nope", "--left-foot", "left_foot"],
            "no link named `nope`",
        ),
        (
            vec![
                "--right-foot",
                "right_foot",
                "--left-foot",
                "left_foot",
                "--lock",
                "x",
            ],
            "--lock x",
        ),
        (
            vec![
                "--right-foot",
                "right_foot",
                "--left-foot",
                "left_foot",
                "--sole",
                "0.1",
            ],
            "--sole 0.1",
        ),
        (
            vec![
                "--right-foot",
                "right_foot",
                "--left-foot",
                "left_foot",
                "--limit",
                "right_knee.q_lo=1",
            ],
            "unknown limit `q_lo`",
        ),
    ] {
        let out = gaitlab()
            .arg("import")
            .arg(&urdf)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(needle), "{needle}: {err}");
    }
}

#[test]
fn bench_prints_a_row_per_computation() {
    // Runs, prints the four rows and the ratios (timings themselves are not checked).
    let out = gaitlab()
        .args(["bench", "--repeats", "1", "--batch", "0.001"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for row in [
        "newton_euler",
        "crba",
        "mass_matrix_newton_euler",
        "impact",
        "unit accelerations / CRBA",
    ] {
        assert!(text.contains(row), "{row}: {text}");
    }
    let out = gaitlab()
        .args(["bench", "--repeats", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Cubic Hermite value, rate and acceleration of one joint between two knots, written out
/// independently of the planner's spline code.
fn hermite(t0: f64, t1: f64, y0: f64, y1: f64, m0: f64, m1: f64, t: f64) -> [f64; 3] {
    let h = t1 - t0;
    let s = (t - t0) / h;
    // q = a + b s + c s² + d s³ with q(0)=y0, q(1)=y1, q'(0)=h m0, q'(1)=h m1.
    let (a, b) = (y0, h * m0);
    let c = 3.0 * (y1 - y0) - h * (2.0 * m0 + m1);
    let d = 2.0 * (y0 - y1) + h * (m0 + m1);
    [
        a + b * s + c * s * s + d * s * s * s,
        (b + 2.0 * c * s + 3.0 * d * s * s) / h,
        (2.0 * c + 6.0 * d * s) / (h * h),
    ]
}

#[test]
fn optimize_with_the_paper_set_writes_a_dense_feasible_gait_that_rebuilds_exactly() {
    let dir = scratch("paper");
    let out = gaitlab()
        .args(["optimize", "-q", "--constraints", "paper", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("feasible between the grid points"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gait.json")).unwrap()).unwrap();
    assert_eq!(json["settings"]["constraints"], "paper");
    assert_eq!(json["feasible"], true);
    let dense = &json["dense_check"];
    assert_eq!(dense["feasible"], true);
    assert!(dense["step"].as_f64().unwrap() <= 1e-3);
    assert!(
        dense["worst"].get("liftoff").is_none(),
        "not a paper family"
    );
    for fam in ["torque", "swing_clearance", "center_of_pressure"] {
        let v = dense["worst"][fam]["value"].as_f64().unwrap();
        assert!(v <= dense["tolerance"].as_f64().unwrap(), "{fam}: {v}");
    }
    // samples.csv is the spline of gait.json, sampled: rebuild q, q̇, q̈ from the knots.
    let sp = &json["spline"];
    let knots: Vec<f64> = serde_json::from_value(sp["knots"].clone()).unwrap();
    let q: Vec<Vec<f64>> = serde_json::from_value(sp["q"].clone()).unwrap();
    let dq: Vec<Vec<f64>> = serde_json::from_value(sp["dq"].clone()).unwrap();
    assert_eq!((knots.len(), q.len(), dq.len()), (4, 4, 4));
    let samples = std::fs::read_to_string(dir.join("samples.csv")).unwrap();
    let mut worst = 0.0f64;
    for line in samples.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let t = v[0];
        let k = (0..3).find(|&k| t <= knots[k + 1] || k == 2).unwrap();
        for j in 0..12 {
            let h = hermite(
                knots[k],
                knots[k + 1],
                q[k][j],
                q[k + 1][j],
                dq[k][j],
                dq[k + 1][j],
                t,
            );
            worst = worst
                .max((h[0] - v[1 + j]).abs())
                .max((h[1] - v[13 + j]).abs() * 1e-1)
                .max((h[2] - v[25 + j]).abs() * 1e-2);
        }
    }
    println!("spline from gait.json vs samples.csv: {worst:.2e}");
    assert!(worst < 1e-11, "{worst}");
    independent_dense_check(&dir);
}

/// The written gait checked densely without the planner's constraint code: the spline rebuilt
/// from gait.json (`hermite`), sampled every 0.5 ms and every 10 µs in the last 2 ms before
/// the impact, the impact instant included; torques and the stance reaction from `gaitlab
/// dynamics` on those states; limits, sole and μ read from the gait directory's robot.toml and
/// gait.json. Checks the joint-position, joint-velocity, torque, unilateral, friction and CoP
/// families to the planner's stated tolerance (1e-6 of each row's scale).
fn independent_dense_check(dir: &Path) {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gait.json")).unwrap()).unwrap();
    let robot: toml::Table =
        toml::from_str(&std::fs::read_to_string(dir.join("robot.toml")).unwrap()).unwrap();
    let joints = robot["joint"].as_array().unwrap();
    let lim = |j: usize, k: &str| joints[j][k].as_float().unwrap();
    let foot = &robot["foot"];
    let (w, l) = (
        foot["width"].as_float().unwrap(),
        foot["length"].as_float().unwrap(),
    );
    let c: Vec<f64> = foot["center"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    let mu = json["settings"]["friction"].as_f64().unwrap();
    let sp = &json["spline"];
    let knots: Vec<f64> = serde_json::from_value(sp["knots"].clone()).unwrap();
    let q: Vec<Vec<f64>> = serde_json::from_value(sp["q"].clone()).unwrap();
    let dq: Vec<Vec<f64>> = serde_json::from_value(sp["dq"].clone()).unwrap();
    let ts = knots[3];
    let mut times: Vec<f64> = (0..=(ts / 5e-4).ceil() as usize)
        .map(|k| (k as f64 * 5e-4).min(ts))
        .collect();
    times.extend((1..200).map(|k| ts - k as f64 * 1e-5));
    let tol = 1e-6;
    let mut csv = String::new();
    let head: Vec<String> = ["q", "dq", "ddq"]
        .iter()
        .flat_map(|p| (1..=12).map(move |j| format!("{p}{j}")))
        .collect();
    csv.push_str(&head.join(","));
    csv.push('\n');
    for &t in &times {
        let k = (0..3).find(|&k| t <= knots[k + 1] || k == 2).unwrap();
        let mut row = [0.0f64; 36];
        for j in 0..12 {
            let h = hermite(
                knots[k],
                knots[k + 1],
                q[k][j],
                q[k + 1][j],
                dq[k][j],
                dq[k + 1][j],
                t,
            );
            (row[j], row[12 + j], row[24 + j]) = (h[0], h[1], h[2]);
            let half = 0.5 * (lim(j, "q_max") - lim(j, "q_min"));
            let mid = 0.5 * (lim(j, "q_max") + lim(j, "q_min"));
            assert!(
                (h[0] - mid).abs() <= half * (1.0 + tol),
                "q{} = {} at t = {t}",
                j + 1,
                h[0]
            );
            let dqm = lim(j, "dq_max");
            assert!(
                h[1].abs() <= dqm * (1.0 + tol),
                "dq{} = {} at t = {t}",
                j + 1,
                h[1]
            );
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    let states = dir.join("dense_states.csv");
    std::fs::write(&states, csv).unwrap();
    let out = gaitlab()
        .args(["dynamics", "-q", "--robot"])
        .arg(dir.join("robot.toml"))
        .arg("--input")
        .arg(&states)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let cols = header(&text);
    let col = |name: &str| cols.iter().position(|c| c == name).unwrap();
    let weight = 2.1385 * 9.81;
    let mut n = 0;
    for (line, &t) in text.lines().skip(1).zip(&times) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        for j in 0..12 {
            let tau = v[col(&format!("tau{}", j + 1))];
            assert!(
                tau.abs() <= lim(j, "tau_max") * (1.0 + tol),
                "tau{} = {tau} at t = {t}",
                j + 1
            );
        }
        let (fx, fy, fz) = (v[col("fx")], v[col("fy")], v[col("fz")]);
        assert!(fx > 0.0, "unilateral: fx = {fx} at t = {t}");
        assert!(
            (fy * fy + fz * fz).sqrt() - mu * fx <= tol * weight,
            "friction at t = {t}"
        );
        let (cy, cz) = (v[col("cop_y")], v[col("cop_z")]);
        assert!(
            (cy - c[0]).abs() <= 0.5 * w * (1.0 + tol),
            "CoP y = {cy} at t = {t}"
        );
        assert!(
            (cz - c[1]).abs() <= 0.5 * l * (1.0 + tol),
            "CoP z = {cz} at t = {t}"
        );
        n += 1;
    }
    assert_eq!(n, times.len());
}

#[test]
fn the_default_and_a_faster_optimum_pass_an_independent_dense_check() {
    for (name, args) in [
        ("dense-default", vec![]),
        ("dense-fast", vec!["--speed", "0.5"]),
    ] {
        let dir = scratch(name);
        let out = gaitlab()
            .args(["optimize", "-q", "-o"])
            .arg(&dir)
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        independent_dense_check(&dir);
    }
}

#[test]
fn bad_planner_flags_exit_2_with_the_flag_named() {
    for (args, needle) in [
        (
            vec!["optimize", "--constraints", "everything"],
            "--constraints",
        ),
        (vec!["optimize", "--ts-bounds", "0.3:1.0"], "--ts-bounds"),
        (
            vec!["optimize", "--ts", "free", "--ts-bounds", "1.0:0.3"],
            "--ts-bounds",
        ),
        (vec!["optimize", "--ts", "soon"], "--ts"),
        (
            vec!["sweep", "--ts", "free", "--ts-bounds", "x"],
            "--ts-bounds",
        ),
    ] {
        let out = gaitlab()
            .args(&args)
            .arg("-o")
            .arg(scratch("badflag"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
