//! The report site (issue 13): the player's motion data is the plan walked through the leg
//! exchange and the simulation as rapier measured it, in one world; the stick diagrams sit in
//! the half step's model frame; the pages link only to files that exist and load nothing from
//! the network; progress in a log is one plain line per stage.

use gaitlab::kinematics::forward_kinematics;
use gaitlab::model::{Robot, NL};
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::report::body::Body;
use gaitlab::report::player_data::{plan_placements, Placement, PlayerData, RATE};
use gaitlab::report::stick;
use gaitlab::sim::frame::{relabel, Side};
use gaitlab::sim::SimSettings;
use gaitlab::validate::{replay_and_compare, Validation};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

mod support;
use support::scratch;

/// The optimal SPEJBL gait and its ten-half-step replay, computed once.
fn run() -> &'static (PlannedGait, Validation) {
    static R: OnceLock<(PlannedGait, Validation)> = OnceLock::new();
    R.get_or_init(|| {
        let r = Robot::spejbl();
        let plan = optimize(&r, &PlanRequest::default(), &mut |_| {}).unwrap();
        let g = PlannedGait::from_plan(&r, &plan);
        let v = replay_and_compare(&r, &r, &g, &SimSettings::default(), &mut |_, _| {}).unwrap();
        (g, v)
    })
}

fn up() -> Vector3<f64> {
    Vector3::y()
}

#[test]
fn the_plan_chained_by_the_leg_exchange_is_continuous_and_stands_on_the_ground() {
    let (g, _) = run();
    let r = &g.robot;
    let body = Body::new(r);
    let places = plan_placements(g, Side::Right, 6);
    let hs = &g.half_step;
    let pose = |p: &Placement, q: &[f64; 12]| {
        let f13 = forward_kinematics(r, q)[NL];
        body.pose(r, &p.right_sole(&f13), &relabel(r, p.stance, q))
    };
    for k in 0..places.len() - 1 {
        // The end of half step k and the start of k + 1 are one configuration of the robot:
        // q_i = E q_f (eq. 14) seen from the next stance frame.
        let end = pose(&places[k], &hs.q_f);
        let start = pose(&places[k + 1], &hs.q_i);
        for (a, b) in end.points().zip(start.points()) {
            assert!((a - b).norm() < 1e-9, "half step {k}: {a:?} against {b:?}");
        }
        // The stance sole lies flat on the ground where the model frame says, mirrored or not.
        let mid = hs.spline.eval(0.5 * hs.spline.duration()).q;
        let p = pose(&places[k], &mid);
        let foot = match places[k].stance {
            Side::Right => 0,
            Side::Left => 1,
        };
        for (i, c) in r.foot.corners().iter().enumerate() {
            let model = places[k].point(&Vector3::new(0.0, c[0], c[1]));
            assert!((p.feet[foot][i] - model).norm() < 1e-9);
            assert!(
                model.dot(&up()).abs() < 1e-9,
                "stance sole off the ground: {model:?}"
            );
        }
    }
    // Two half steps (one stride) turn the stance frame back to itself: the chain walks
    // straight.
    assert!((places[2].m - places[0].m).norm() < 1e-9);
    assert!((places[4].m - places[0].m).norm() < 1e-9);
}

#[test]
fn the_simulation_walks_with_the_plan_in_one_world() {
    let (g, v) = run();
    let data = PlayerData::new(g, Some((&g.robot, &v.replay)));
    let (plan, sim) = (&data.motions[0], &data.motions[1]);
    assert_eq!((plan.key, sim.key), ("plan", "simulation"));
    assert_eq!(v.replay.half_steps_completed, 10);
    let n = plan.poses.len().min(sim.poses.len());
    assert!(n as f64 >= 10.0 * g.half_step.spline.duration() * RATE);
    let mut worst: f64 = 0.0;
    for i in 0..n {
        for (a, b) in plan.poses[i].points().zip(sim.poses[i].points()) {
            worst = worst.max((a - b).norm());
        }
    }
    // rapier tracks the plan to 0.4 mrad and the stance foot slips by 0.2 mm: the two robots
    // drawn in the world must stay together (a wrong axis or mirror would be decimetres off).
    assert!(worst < 0.01, "plan and simulation part by {worst} m");
    // Ten half steps carry the torso ten half-step lengths forward (world X).
    let advance = |m: &gaitlab::report::player_data::Motion| {
        m.poses[n - 1].torso_centre().x - m.poses[0].torso_centre().x
    };
    let ten_d = 10.0 * g.half_step.step_length;
    for m in [plan, sim] {
        assert!(
            (advance(m) - ten_d).abs() < 0.02,
            "{}: {} m against 10 d = {ten_d} m",
            m.key,
            advance(m)
        );
    }
}

#[test]
fn the_simulated_cop_is_the_one_the_harness_measures() {
    // The player computes each foot's CoP from the world contact wrench (n × M / n·F); the
    // harness reads it in the stance sole frame (−M_z/F_x, M_y/F_x). In mid-stance the two
    // agree to within the CoP's motion over the display interval.
    let (g, v) = run();
    let data = PlayerData::new(g, Some((&g.robot, &v.replay)));
    let sim = &data.motions[1];
    let recs = &v.replay.records;
    let min_normal = v.replay.settings.cop_min_normal_frac * v.replay.weight;
    let mut compared = 0;
    for (i, loads) in sim.loads.iter().enumerate() {
        let t = i as f64 / RATE;
        let j = recs.partition_point(|r| r.t < t - 1e-9);
        let Some(rec) = recs.get(j) else { break };
        if rec.t_half < 0.1 || rec.t_half > 0.45 || rec.holding {
            continue;
        }
        let view = rec.view(&g.robot, rec.stance, min_normal);
        let (Some((y, z)), Some(load)) = (
            view.cop[0],
            loads[match rec.stance {
                Side::Right => 0,
                Side::Left => 1,
            }],
        ) else {
            continue;
        };
        let mf = rec.model_frame();
        let world = mf.a.transpose() * Vector3::new(0.0, y, z) + mf.origin;
        assert!(
            (world - load.cop).norm() < 0.002,
            "t = {t}: {:?} against {:?}",
            load.cop,
            world
        );
        compared += 1;
    }
    assert!(compared > 200, "only {compared} samples compared");
}

#[test]
fn the_player_data_is_compact_json_of_every_frame() {
    let (g, v) = run();
    let data = PlayerData::new(g, Some((&g.robot, &v.replay)));
    let text = data.to_json();
    assert!(text.len() < 3_000_000, "{} bytes", text.len());
    assert!(!text.contains('<'), "must not close the script element");
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    let points = j["points"].as_u64().unwrap() as usize;
    assert_eq!(points, j["nodes"].as_u64().unwrap() as usize + 24);
    for m in j["motions"].as_array().unwrap() {
        let frames = m["frames"].as_u64().unwrap() as usize;
        let p = m["p"].as_array().unwrap();
        assert_eq!(p.len(), frames * points * 3);
        assert!(p.iter().all(|x| x.is_i64()));
        assert_eq!(m["l"].as_array().unwrap().len(), frames * 12);
        assert_eq!(m["touchdowns"].as_array().unwrap().len(), 10);
    }
}

#[test]
fn stick_diagrams_sit_in_the_half_steps_model_frame() {
    let (g, v) = run();
    let r = &g.robot;
    let body = Body::new(r);
    let plan = stick::plan_poses(&body, g);
    let k = stick::sim_half_step(&v.replay);
    assert_eq!(k % 2, 0, "the same foot in stance as the plan's half step");
    let sim = stick::sim_poses(&body, r, &v.replay, k).unwrap();
    for poses in [&plan, &sim] {
        assert_eq!(poses.stance, Side::Right);
        assert!(poses.snapshots.len() >= 10);
        // The stance sole is R0 itself at the start of the half step (within the simulated
        // foot's slip and sinking, a fraction of a millimetre).
        for (i, c) in r.foot.corners().iter().enumerate() {
            let p = poses.snapshots[0].feet[0][i];
            assert!((p - Vector3::new(0.0, c[0], c[1])).norm() < 1e-3, "{p:?}");
        }
        // The swing sole lands a half-step length ahead.
        let last = poses.snapshots.last().unwrap();
        let centre: Vector3<f64> = (0..4).map(|i| last.feet[1][i]).sum::<Vector3<f64>>() / 4.0;
        assert!(
            (centre.z - g.half_step.step_length).abs() < 3e-3,
            "{centre:?}"
        );
    }
    let dir = scratch("stick");
    let files = stick::stick_figure(&dir.join("stick_plan"), "plan", &body, &plan).unwrap();
    assert_eq!(files.len(), 2);
    assert!(files
        .iter()
        .all(|f| std::fs::metadata(f).unwrap().len() > 1000));
}

/// Every `href="…"` and `src="…"` of an HTML page.
fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["href=\"", "src=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find('"').unwrap();
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

fn html_pages(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(html_pages(&p));
        } else if p.extension().is_some_and(|x| x == "html") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// A short copy of a shipped scenario (two half steps), so the site is quick to build.
fn short_scenario(dir: &Path, name: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    let text = std::fs::read_to_string(src).unwrap();
    let text = text.replace("half_steps = 10", "half_steps = 2");
    // The scenario's tolerances: its calibration file, beside it as in scenarios/.
    let cal = dir.join("calibration");
    std::fs::create_dir_all(&cal).unwrap();
    for c in ["nominal.toml"] {
        let from = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/calibration")
            .join(c);
        std::fs::copy(from, cal.join(c)).unwrap();
    }
    assert!(
        text.contains("half_steps = 2"),
        "{name}: no half_steps key to shorten"
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn validate_writes_a_linked_site_with_plain_progress() {
    let dir = scratch("site");
    let a = short_scenario(&dir, "nominal");
    let b = short_scenario(&dir, "low_friction");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("validate")
        .args([&a, &b])
        .arg("-o")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    // low_friction fails by design, as it expects: exit status 0.
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8(out.stderr).unwrap();
    // Standard error is not a terminal here: plain lines, one per stage, no carriage return.
    assert!(!err.contains('\r'), "{err:?}");
    assert!(
        err.lines()
            .any(|l| l.contains("planning the SPEJBL gait") && l.contains("SQP iterations")),
        "{err}"
    );
    // One line per replay: each scenario's run, then its floor replays (dt/2, …).
    assert_eq!(
        err.lines()
            .filter(|l| l.contains("scenario run at") && l.contains("half steps simulated"))
            .count(),
        2,
        "{err}"
    );
    assert!(
        err.lines()
            .any(|l| l.contains("floor, dt/2") && l.contains("half steps simulated")),
        "{err}"
    );
    let root = dir.join("report");
    let pages = html_pages(&root);
    let names: Vec<String> = pages
        .iter()
        .map(|p| p.strip_prefix(&root).unwrap().display().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "index.html",
            "low_friction/index.html",
            "nominal/index.html"
        ]
    );
    for page in &pages {
        let html = std::fs::read_to_string(page).unwrap();
        assert!(html.len() < 3_000_000);
        assert!(
            !html.contains("http://") && !html.contains("https://"),
            "{}",
            page.display()
        );
        for l in links(&html) {
            let target = page.parent().unwrap().join(&l);
            assert!(target.exists(), "{}: broken link {l}", page.display());
        }
    }
    let index = std::fs::read_to_string(root.join("index.html")).unwrap();
    for want in [
        "nominal/index.html",
        "low_friction/index.html",
        "stick_plan.png",
        "stick_simulation.png",
        "cop_paths.png",
        "id=\"player-data\"",
    ] {
        assert!(index.contains(want), "index.html lacks {want}");
    }
    let md = std::fs::read_to_string(root.join("summary.md")).unwrap();
    assert!(
        md.contains("| `nominal` | PASS |") && md.contains("| `low_friction` | **FAIL** |"),
        "{md}"
    );
    // Every file summary.md names exists.
    let mut rest = md.as_str();
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let end = rest.find(')').unwrap();
        assert!(
            root.join(&rest[..end]).exists(),
            "summary.md: {}",
            &rest[..end]
        );
        rest = &rest[end..];
    }
    // Quiet means quiet.
    let quiet = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["-q", "validate"])
        .arg(&a)
        .arg("-o")
        .arg(dir.join("quiet"))
        .output()
        .unwrap();
    assert!(quiet.status.success());
    assert_eq!(String::from_utf8_lossy(&quiet.stderr), "");
}

// ---- every number quoted is the one in the run's files (issue 20, item 4) ----
//
// The pages and the terminal are read as text and their numbers parsed out here (not through
// the report's formatting code); each must be its file's value rounded to the digits shown.

/// `q`, a number as shown (`−` for minus, `1.5e-11` allowed), agrees with `truth` to the
/// digits it shows: |q − truth| ≤ half a unit of its last digit.
fn agrees(q: &str, truth: f64, what: &str) {
    let q = q.replace('−', "-");
    let (mantissa, exp) = match q.split_once(['e', 'E']) {
        Some((m, e)) => (m.to_string(), e.parse::<i32>().unwrap()),
        None => (q.clone(), 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let v: f64 = q
        .parse()
        .unwrap_or_else(|_| panic!("{what}: `{q}` is not a number"));
    let half_unit = 0.5 * 10f64.powi(exp - decimals);
    assert!(
        (v - truth).abs() <= half_unit * (1.0 + 1e-9) + 1e-15,
        "{what}: shows {q}, the file says {truth}"
    );
}

/// The number right after `marker` in `text` (the `n`-th occurrence, from 0).
fn number_after(text: &str, marker: &str, n: usize) -> String {
    let mut rest = text;
    for _ in 0..=n {
        let i = rest
            .find(marker)
            .unwrap_or_else(|| panic!("`{marker}` (occurrence {n}) not found"));
        rest = &rest[i + marker.len()..];
    }
    let rest = rest.trim_start();
    let end = rest
        .char_indices()
        .find(|&(k, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '−'
                || (k == 0 && c == '-')
                || ((c == 'e' || c == '-' || c == '+') && k > 0))
        })
        .map_or(rest.len(), |(k, _)| k);
    let t = rest[..end].trim_end_matches(['.', 'e']);
    assert!(
        !t.is_empty(),
        "no number after `{marker}`: {}",
        &rest[..rest.len().min(40)]
    );
    t.to_string()
}

/// Every occurrence of `marker` in `text`.
fn count(text: &str, marker: &str) -> usize {
    text.matches(marker).count()
}

/// The value of the headline card `what` (`<b>value</b><span>what</span>`), every occurrence.
fn cards(html: &str, what: &str) -> Vec<String> {
    // The label, alone or followed by the floor's verdict ("…: within the floor (…)").
    let key = format!("<span>{what}");
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = html[from..].find(&key) {
        let at = from + i;
        let next = html[at + key.len()..].chars().next();
        if !matches!(next, Some('<') | Some(':')) {
            from = at + key.len();
            continue;
        }
        let b = html[..at].rfind("<b>").unwrap() + 3;
        let e = html[..at].rfind("</b>").unwrap();
        out.push(html[b..e].to_string());
        from = at + key.len();
    }
    out
}

/// The cells of the table row that starts with `first` (HTML, tags stripped).
fn html_row(html: &str, first: &str) -> Vec<String> {
    let i = html
        .find(first)
        .unwrap_or_else(|| panic!("no row starting `{first}`"));
    let row = &html[html[..i + first.len()].rfind("<tr>").unwrap()..];
    let row = &row[..row.find("</tr>").unwrap()];
    row.split("<td")
        .skip(1)
        .map(|c| {
            let c = &c[c.find('>').unwrap() + 1..];
            let c = &c[..c.find("</td>").unwrap()];
            // Strip tags.
            let mut s = String::new();
            let mut inside = false;
            for ch in c.chars() {
                match ch {
                    '<' => inside = true,
                    '>' => inside = false,
                    _ if !inside => s.push(ch),
                    _ => {}
                }
            }
            s
        })
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// T_s, d, v and J quoted after `prefix` as "T_s = … s, d = … m, v = … m/s, J = …".
fn gait_line_agrees(text: &str, prefix: &str, g: &serde_json::Value, what: &str) {
    let at = text
        .find(prefix)
        .unwrap_or_else(|| panic!("{what}: `{prefix}` not found"));
    let t = &text[at..];
    for (marker, key) in [
        ("T_s = ", "ts"),
        ("d = ", "step_length"),
        ("v = ", "speed"),
        ("J = ", "criterion"),
    ] {
        agrees(
            &number_after(t, marker, 0),
            g[key].as_f64().unwrap(),
            &format!("{what}: {key}"),
        );
    }
}

/// The verdicts of a scenario's summary.json, as the lines of a verdict table show them (name,
/// value, tolerance, pass|FAIL), in `text`, a table whose cells are separated by `sep`.
fn verdicts_agree(text: &str, s: &serde_json::Value, html: bool, what: &str) {
    for v in s["verdicts"].as_array().unwrap() {
        let metric = v["metric"].as_str().unwrap();
        let (value, tol, verdict) = if html {
            let r = html_row(
                text,
                &format!("<tr><td><code>{metric}</code></td><td class=\"num\">"),
            );
            assert_eq!(r.len(), 4, "{what}: {metric}: {r:?}");
            (r[1].clone(), r[2].clone(), r[3].clone())
        } else {
            let line = text
                .lines()
                .find(|l| {
                    l.split_whitespace().next() == Some(metric) && l.split_whitespace().count() == 4
                })
                .unwrap_or_else(|| panic!("{what}: no verdict line for {metric}"));
            let w: Vec<&str> = line.split_whitespace().collect();
            (w[1].to_string(), w[2].to_string(), w[3].to_string())
        };
        match v["value"].as_f64() {
            Some(x) => agrees(&value, x, &format!("{what}: {metric}")),
            None => assert!(value == "—" || value == "–", "{what}: {metric}: {value}"),
        }
        agrees(
            &tol,
            v["tolerance"].as_f64().unwrap(),
            &format!("{what}: {metric} tolerance"),
        );
        let pass = v["pass"].as_bool().unwrap();
        assert_eq!(
            verdict.to_lowercase() == "pass",
            pass,
            "{what}: {metric}: shows {verdict}"
        );
    }
}

#[test]
fn every_number_the_main_job_quotes_is_the_one_in_its_files() {
    let dir = scratch("truth");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(&dir)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let report = dir.join("report");
    let g = json(&report.join("gait/gait.json"));
    let s = json(&report.join("nominal/summary.json"));
    let solver = &g["solver"];
    let (iters, refine, rounds) = (
        solver["iterations"].as_u64().unwrap(),
        solver["refinement_iterations"].as_u64().unwrap(),
        solver["refinement_rounds"].as_u64().unwrap(),
    );
    // The refinement split is shown only when there was a refinement round: the default plan
    // has one (else this test would not see the split it checks).
    assert!(rounds >= 1 && refine < iters, "{solver}");
    let status = solver["status"].as_str().unwrap();
    let split = format!(
        "{iters} iterations ({refine} in {rounds} refinement round{})",
        if rounds == 1 { "" } else { "s" }
    );

    // summary.md
    let md = std::fs::read_to_string(report.join("summary.md")).unwrap();
    gait_line_agrees(&md, "## The planned gait", &g, "summary.md, planned gait");
    assert!(
        md.contains(&format!("SQP {status} after {split};")),
        "summary.md: no `SQP {status} after {split}`:\n{md}"
    );
    agrees(
        &number_after(&md, "max scaled violation ", 0),
        g["max_violation"].as_f64().unwrap(),
        "summary.md: max violation",
    );
    // The nominal scenario replays the same gait.
    gait_line_agrees(
        &md,
        "## Scenario `nominal`",
        &g,
        "summary.md, scenario nominal",
    );
    let passed = s["passed"].as_bool().unwrap();
    let halves = format!(
        "{}/{}",
        s["half_steps_completed"].as_u64().unwrap(),
        s["half_steps"].as_u64().unwrap()
    );
    let row = md
        .lines()
        .find(|l| l.starts_with("| `nominal` |"))
        .expect("summary.md: no nominal row");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[2] == "PASS", passed, "summary.md: {row}");
    assert_eq!(cells[4], halves, "summary.md: {row}");

    // index.html: the gait's headline cards and the verdict table's row.
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    let nominal_page = std::fs::read_to_string(report.join("nominal/index.html")).unwrap();
    for (page, text) in [("index.html", &html), ("nominal/index.html", &nominal_page)] {
        for (what, key) in [
            ("half-step duration T_s", "ts"),
            ("half-step length d", "step_length"),
            ("speed v = d/T_s", "speed"),
            ("J (N²·m·s), eq. 27", "criterion"),
        ] {
            let shown = cards(text, what);
            assert!(!shown.is_empty(), "{page}: no card `{what}`");
            for c in shown {
                let c = c.split_whitespace().next().unwrap();
                agrees(c, g[key].as_f64().unwrap(), &format!("{page}: card {what}"));
            }
        }
        assert_eq!(
            cards(text, "half steps completed"),
            vec![halves.clone()],
            "{page}"
        );
    }
    assert_eq!(
        cards(&html, &format!("SQP, {split}")),
        vec![status.to_string()],
        "index.html: the solver card"
    );
    agrees(
        &cards(&html, "max scaled violation (≤ 0 feasible)")[0],
        g["max_violation"].as_f64().unwrap(),
        "index.html: max violation",
    );
    let r = html_row(&html, ">nominal</a></td>");
    assert_eq!(r.len(), 8, "{r:?}");
    assert_eq!(
        r[1].starts_with("PASS"),
        passed,
        "index.html: verdict {r:?}"
    );
    assert_eq!(r[2], halves);
    for (k, key) in [
        (3, "ts"),
        (4, "step_length"),
        (5, "speed"),
        (6, "criterion"),
    ] {
        agrees(
            &r[k],
            g[key].as_f64().unwrap(),
            &format!("index.html row: {key}"),
        );
    }
    // The scenario page's verdict table and headline metrics.
    verdicts_agree(&nominal_page, &s, true, "nominal/index.html");
    let m = &s["metrics"];
    for (what, key, scale) in [
        ("CoP RMS, model vs simulation (mm)", "cop_rms_mm", 1.0),
        ("tracking RMS (mrad)", "tracking_rms_rad", 1e3),
        (
            "normal force RMS, plan vs simulation (% m·g)",
            "plan_normal_force_rms_frac_weight",
            100.0,
        ),
    ] {
        let c = cards(&nominal_page, what);
        assert_eq!(c.len(), 1, "nominal/index.html: {what}");
        agrees(
            &c[0],
            scale * m[key].as_f64().unwrap(),
            &format!("nominal/index.html: {what}"),
        );
    }

    // The terminal: the gait (standard output), the verdicts, the plan's progress line.
    for (marker, key) in [
        ("J = ", "criterion"),
        ("d = ", "step_length"),
        ("v = ", "speed"),
        ("T_s = ", "ts"),
    ] {
        agrees(
            &number_after(&stdout, marker, 0),
            g[key].as_f64().unwrap(),
            &format!("stdout: {key}"),
        );
    }
    assert!(
        stdout.contains(&format!("after {iters} iterations ({refine} in {rounds} ")),
        "stdout: the solver line does not say {iters} iterations ({refine} in refinement):\n{stdout}"
    );
    verdicts_agree(&stdout, &s, false, "stdout");
    assert!(
        stdout.contains(&format!(
            "scenario nominal: {}",
            if passed { "PASS" } else { "FAIL" }
        )),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("half steps completed {halves}")),
        "{stdout}"
    );
    agrees(
        &number_after(&stdout, "μ ", 0),
        s["friction"].as_f64().unwrap(),
        "stdout: friction",
    );
    agrees(
        &number_after(&stdout, "plan needs ", 0),
        s["plan_friction_ratio"].as_f64().unwrap(),
        "stdout: friction the plan needs",
    );
    assert_eq!(
        count(
            &stderr,
            &format!(": {iters} SQP iterations ({refine} in {rounds} refinement round")
        ),
        1,
        "stderr: the planning line does not count every solve:\n{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_page_quotes_the_gait_optimize_writes_for_it() {
    // The humanoid scenario plans its own gait (T_s = 0.8 s, the robot's defaults); `optimize`
    // with the same robot and T_s writes that gait's gait.json.
    let dir = scratch("humanoid-truth");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let run = |args: &[&std::ffi::OsStr]| {
        let o = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .arg("-q")
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let robot = root.join("robots/humanoid.toml");
    run(&[
        "optimize".as_ref(),
        "--robot".as_ref(),
        robot.as_os_str(),
        "--ts".as_ref(),
        "0.8".as_ref(),
        "-o".as_ref(),
        "gait".as_ref(),
    ]);
    let scn = root.join("humanoid.toml");
    run(&[
        "validate".as_ref(),
        scn.as_os_str(),
        "-o".as_ref(),
        "r".as_ref(),
    ]);
    let g = json(&dir.join("gait/gait.json"));
    let page = std::fs::read_to_string(dir.join("r/humanoid/index.html")).unwrap();
    for (what, key) in [
        ("half-step duration T_s", "ts"),
        ("half-step length d", "step_length"),
        ("speed v = d/T_s", "speed"),
        ("J (N²·m·s), eq. 27", "criterion"),
    ] {
        let c = cards(&page, what);
        assert_eq!(c.len(), 1, "humanoid/index.html: {what}");
        let c = c[0].split_whitespace().next().unwrap();
        agrees(
            c,
            g[key].as_f64().unwrap(),
            &format!("humanoid/index.html: {what}"),
        );
    }
    let html = std::fs::read_to_string(dir.join("r/index.html")).unwrap();
    let r = html_row(&html, ">humanoid</a></td>");
    for (k, key) in [
        (3, "ts"),
        (4, "step_length"),
        (5, "speed"),
        (6, "criterion"),
    ] {
        agrees(
            &r[k],
            g[key].as_f64().unwrap(),
            &format!("index.html row: {key}"),
        );
    }
    let md = std::fs::read_to_string(dir.join("r/summary.md")).unwrap();
    gait_line_agrees(&md, "## Scenario `humanoid`", &g, "summary.md");
    verdicts_agree(
        &page,
        &json(&dir.join("r/humanoid/summary.json")),
        true,
        "humanoid/index.html",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
