//! Studies (issue 15): point sets, value application, warm starts, threads, shards and their
//! merge, and bad input. The studies here are tiny (2–6 points, short replays).

use gaitlab::model::Robot;
use gaitlab::study::apply::Value;
use gaitlab::study::points::{point_set, Design, Spec};
use gaitlab::study::run_point::{plan_point, WarmStart};
use gaitlab::study::{merge::merge, run, write_outputs, Shard, Study, StudyOutput};
use std::path::Path;
use std::process::Command;

mod support;
use support::scratch;

fn study(text: &str) -> Study {
    Study::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn num(v: &Value) -> f64 {
    v.num().unwrap()
}

#[test]
fn ranges_lists_and_the_grid_order() {
    let s = study(
        r#"
name = "g"
action = "plan"
[[vary]]
path = "foot.length"
scale = "1.0:0.4:-0.2"
[[vary]]
path = "gait.friction"
values = [0.5, 0.7]
"#,
    );
    let Spec::List(l) = &s.variables[0].spec else {
        panic!()
    };
    // Rounded to the decimals written: exactly the literals, not 0.6000000000000001.
    assert_eq!(
        l.iter().map(num).collect::<Vec<_>>(),
        vec![1.0, 0.8, 0.6, 0.4]
    );
    let pts = s.points().unwrap();
    assert_eq!(pts.len(), 8);
    // Row-major: the last variable varies fastest.
    let pairs: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| (num(&p.values[0]), num(&p.values[1])))
        .collect();
    assert_eq!(pairs[0], (1.0, 0.5));
    assert_eq!(pairs[1], (1.0, 0.7));
    assert_eq!(pairs[2], (0.8, 0.5));
    assert_eq!(pairs[7], (0.4, 0.7));
    // Blocks of 8 (planning default): one block.
    assert!(pts.iter().all(|p| p.block == 0));
}

#[test]
fn one_at_a_time_moves_one_variable_from_the_base() {
    let s = study(
        r#"
name = "o"
action = "plan"
design = "one_at_a_time"
[[vary]]
path = "link.torso.mass"
scale = [0.8, 1.0, 1.2]
[[vary]]
path = "gait.hip_reach"
values = [0.9, 0.98, 1.0]
"#,
    );
    let pts = s.points().unwrap();
    // The base, then each variable's values other than its base value (1.0 and 0.98 skipped).
    assert_eq!(pts.len(), 1 + 2 + 2);
    assert_eq!(pts[0].varied, None);
    assert_eq!(
        (num(&pts[0].values[0]), num(&pts[0].values[1])),
        (1.0, 0.98)
    );
    for p in &pts[1..] {
        let i = p.varied.unwrap();
        let other = 1 - i;
        assert_eq!(p.values[other], pts[0].values[other]);
        assert_ne!(p.values[i], pts[0].values[i]);
    }
}

#[test]
fn sampling_is_determined_by_the_seed() {
    let text = |seed: u64, n: usize| {
        format!(
            r#"
name = "r"
action = "plan"
design = "random"
samples = {n}
seed = {seed}
[[vary]]
path = "gait.friction"
values = {{ uniform = [0.3, 0.9] }}
[[vary]]
path = "foot.width"
scale = {{ normal = [1.0, 0.05] }}
[[vary]]
path = "gait.hip_reach"
values = [0.9, 0.95]
"#
        )
    };
    let a = study(&text(7, 20)).points().unwrap();
    let b = study(&text(7, 20)).points().unwrap();
    let c = study(&text(8, 20)).points().unwrap();
    let d = study(&text(7, 5)).points().unwrap();
    assert_eq!(a, b, "same seed, same points");
    assert_ne!(a, c, "another seed, other points");
    // A point's values do not depend on how many points are drawn.
    assert_eq!(&a[..5], &d[..]);
    for p in &a {
        let f = num(&p.values[0]);
        assert!((0.3..0.9).contains(&f), "{f}");
        assert!([0.9, 0.95].contains(&num(&p.values[2])));
    }
    // The list is a uniform choice: both values appear in 20 draws (probability 1 − 2⁻¹⁹).
    assert!(
        a.iter().any(|p| num(&p.values[2]) == 0.9) && a.iter().any(|p| num(&p.values[2]) == 0.95)
    );
    // 20 planning points in blocks of 8: 3 blocks; shards take them round-robin, every point
    // in exactly one of 3 shards.
    assert_eq!(a.last().unwrap().block, 2);
    let shards: Vec<Shard> = (1..=3).map(|k| Shard { index: k, count: 3 }).collect();
    for p in &a {
        assert_eq!(shards.iter().filter(|s| s.owns(p.block)).count(), 1);
    }
    assert_eq!(
        point_set(Design::Random, &s_vars(&text(7, 20)), 20, 7, 8).unwrap(),
        a
    );
}

fn s_vars(text: &str) -> Vec<gaitlab::study::points::Variable> {
    study(text).variables
}

/// The base study text with one `[[vary]]` of `path` = `value`.
fn one_value(path: &str, key: &str, value: &str) -> Study {
    study(&format!(
        "name = \"v\"\naction = \"plan\"\n[[vary]]\npath = \"{path}\"\n{key} = [{value}]\n"
    ))
}

fn built(s: &Study) -> gaitlab::study::run_point::Built {
    let p = &s.points().unwrap()[0];
    s.build(p).unwrap()
}

#[test]
fn a_robot_path_changes_that_value_and_its_mirror() {
    let base = Robot::spejbl();
    // Table 2's masses: 2.1385 kg in all, of which the torso 0.3967 kg.
    let r = built(&one_value("link.torso.mass", "values", "0.5")).robot;
    assert!((r.total_mass() - (2.1385 - 0.3967 + 0.5)).abs() < 1e-12);
    assert_eq!(r.links[6].mass, 0.5);
    for k in (0..13).filter(|k| *k != 6) {
        assert_eq!(r.links[k], base.links[k], "link {k} changed");
    }
    assert_eq!(r.joints, base.joints);
    assert_eq!(r.foot, base.foot);
    // One leg's link: its mirror link changes with it (the thighs: 0.1224 kg each).
    let r = built(&one_value("link.right_thigh.mass", "scale", "1.1")).robot;
    assert!((r.total_mass() - (2.1385 + 2.0 * 0.01224)).abs() < 1e-12);
    assert!((r.links[9].mass - 0.13464).abs() < 1e-12);
    // The right foot's centre of mass 15 mm above its sole instead of 12: the left foot's
    // (x12 points down from the ankle, 42 mm above the sole) is 42 − 15 = 27 mm below the ankle.
    let r = built(&one_value("link[0].com[0]", "values", "0.015")).robot;
    assert!((r.links[0].com.x - 0.015).abs() < 1e-15);
    assert!(
        (r.links[12].com.x - 0.027).abs() < 1e-12,
        "{}",
        r.links[12].com
    );
    assert!(r.links[12].com.y.abs() < 1e-15 && r.links[12].com.z.abs() < 1e-15);
    // Joint limits mirror through the exchange sign of a pitch joint (−): the right knee's
    // q_min = −2.0 is the left knee's q_max = 2.0.
    let r = built(&one_value("joint.right_knee.q_min", "values", "-2.0")).robot;
    assert_eq!(
        (r.joints[2].limits.q_min, r.joints[9].limits.q_max),
        (-2.0, 2.0)
    );
    assert_eq!(r.joints[9].limits.q_min, base.joints[9].limits.q_min);
    // A shin length: d3 and its mirror d11.
    let r = built(&one_value("joint[2].d", "values", "0.13")).robot;
    assert_eq!((r.joints[2].dh.d, r.joints[10].dh.d), (0.13, 0.13));
    // Every joint at once, and the shared sole.
    let r = built(&one_value("joint[*].dq_max", "scale", "0.5")).robot;
    assert!(r.joints.iter().all(|j| j.limits.dq_max == 3.0));
    let b = built(&one_value("foot.width", "scale", "0.5"));
    assert_eq!(b.robot.foot.width, 0.055);
    assert_eq!(b.absolute["foot.width"], 0.055);
    // The planner's defaults follow the point's robot: twice SPEJBL's hip width (d7), twice
    // the lateral gaps (GaitSettings::for_robot) — unless the study sets them.
    let wide = built(&one_value("joint[6].d", "values", "0.28"));
    // The torso (its own mirror partner) stays midway between the hips, now 0.14 m from hip 6
    // along x6, still 4 cm above them, with the same box inertia (diagonal in R6).
    let t = &wide.robot.links[6];
    assert!(
        (t.com.x - 0.14).abs() < 1e-12 && t.com.y.abs() < 1e-15 && (t.com.z - 0.04).abs() < 1e-15,
        "{}",
        t.com
    );
    assert_eq!(t.inertia, base.links[6].inertia);
    assert!(
        (wide.settings.foot_gap - 0.02).abs() < 1e-15,
        "{}",
        wide.settings.foot_gap
    );
    let pinned = study("name = \"p\"\naction = \"plan\"\n[gait]\nfoot_gap = 0.01\n[[vary]]\npath = \"joint[6].d\"\nvalues = [0.28]\n");
    assert_eq!(built(&pinned).settings.foot_gap, 0.01);
    // Planner and replay settings.
    assert_eq!(
        built(&one_value("gait.hip_reach", "values", "0.9"))
            .settings
            .hip_reach,
        0.9
    );
    assert_eq!(
        built(&one_value("sim.kp", "values", "50")).sim.kp,
        Some(50.0)
    );
    assert_eq!(
        built(&one_value("gait.speed", "values", "0.4")).speed,
        Some(0.4)
    );
}

/// A tiny plan-and-replay study: four points in two blocks of two, one half step replayed.
const TINY: &str = r#"
name = "tiny"
action = "plan_and_validate"
block = 2
[sim]
half_steps = 1
[[vary]]
path = "link.torso.mass"
scale = [1.03, 1.06, 1.1, 1.13]
"#;

fn run_into(s: &Study, shard: Option<Shard>, threads: usize, dir: &Path) -> StudyOutput {
    let pts = s.points().unwrap();
    let r = run(s, &pts, shard, threads, &|_| {}).unwrap();
    let o = StudyOutput::new(s, &pts, shard, r);
    std::fs::create_dir_all(dir).unwrap();
    write_outputs(&o, dir).unwrap();
    o
}

/// study.json without its wall-clock `seconds` fields.
fn without_seconds(dir: &Path) -> serde_json::Value {
    support::without_seconds(
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap(),
    )
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn threads_and_shards_give_the_same_files() {
    let dir = scratch("shards");
    let s = study(TINY);
    let one = run_into(&s, None, 1, &dir.join("one"));
    let two = run_into(&s, None, 2, &dir.join("two"));
    let a = run_into(&s, Some(Shard { index: 1, count: 2 }), 2, &dir.join("a"));
    let b = run_into(&s, Some(Shard { index: 2, count: 2 }), 1, &dir.join("b"));
    assert_eq!((a.points.len(), b.points.len()), (2, 2));
    // Warm starts were in play, each from the base or an earlier point of its own block.
    let mut from_points = 0;
    for p in &one.points {
        let o = p.plan.as_ref().unwrap();
        assert!(o.feasible, "point {}: {}", p.index, o.status);
        if let WarmStart::Point(j) = o.warm_start {
            assert!(
                j < p.index && one.points[j].block == p.block,
                "point {} from {j}",
                p.index
            );
            from_points += 1;
        }
    }
    assert!(from_points >= 1);
    let merged = merge(&[dir.join("b"), dir.join("a")]).unwrap();
    std::fs::create_dir_all(dir.join("merged")).unwrap();
    write_outputs(&merged, &dir.join("merged")).unwrap();
    let names = files(&dir.join("one"));
    assert!(names.contains(&"study.png".to_string()), "{names:?}");
    assert_eq!(names, files(&dir.join("merged")));
    for other in ["two", "merged"] {
        for f in &names {
            if f == "study.json" {
                continue;
            }
            let x = std::fs::read(dir.join("one").join(f)).unwrap();
            let y = std::fs::read(dir.join(other).join(f)).unwrap();
            assert!(x == y, "{other}/{f} differs from the single-thread run's");
        }
        assert_eq!(
            without_seconds(&dir.join("one")),
            without_seconds(&dir.join(other)),
            "{other}/study.json"
        );
    }
    assert_eq!(two.points.len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_warm_start_from_a_near_problem_converges_at_once() {
    // Two soles 0.1 % apart in one block: the second starts from the first's optimum.
    let s = study(
        r#"
name = "w"
action = "plan"
[gait]
grid = 12
[[vary]]
path = "foot.width"
scale = [0.9, 0.901]
"#,
    );
    let pts = s.points().unwrap();
    let r = run(&s, &pts, None, 1, &|_| {}).unwrap();
    let (p0, p1) = (
        r.results[0].plan.as_ref().unwrap(),
        r.results[1].plan.as_ref().unwrap(),
    );
    assert_eq!(p0.warm_start, WarmStart::Base);
    assert_eq!(p1.warm_start, WarmStart::Point(0));
    assert!(p0.feasible && p1.feasible && !p0.reused && !p1.reused);
    // From the built-in initial guess the same problem takes many iterations.
    let (cold, _) = plan_point(&s, &s.build(&pts[1]).unwrap(), None).unwrap();
    assert_eq!(cold.warm_start, WarmStart::InitialGuess);
    // The first solve (before the dense check's refinement rounds, which each point runs anew).
    let first = |o: &gaitlab::study::run_point::PlanOutcome| o.iterations - o.refinement_iterations;
    // The start is the optimum of the refined layout of a sole 0.1 % narrower, so the plain
    // grid's first solve moves a little; still well under a third of the cold solve's.
    assert!(
        3 * first(p1) <= first(&cold) && first(&cold) >= 10,
        "warm {} cold {}",
        first(p1),
        first(&cold)
    );
    // The two optima differ by what 0.1 % of the sole moves J, not by a fresh local optimum.
    assert!((p1.criterion.unwrap() - p0.criterion.unwrap()).abs() <= 1e-2 * p0.criterion.unwrap());
    assert!(
        (p1.criterion.unwrap() - cold.criterion.unwrap()).abs() <= 1e-6 * cold.criterion.unwrap()
    );
}

#[test]
fn a_point_with_the_same_plan_inputs_reuses_its_plan_and_replays_its_own() {
    // The friction is a replay setting: of the four points (two soles × two frictions, one
    // block) only the narrower sole's first point plans; the full sole's two take the base plan
    // (the same robot and settings), the narrower's second takes its first's.
    let s = study(
        r#"
name = "r"
action = "plan_and_validate"
block = 4
[gait]
grid = 12
[sim]
half_steps = 1
[[vary]]
path = "foot.width"
scale = [1.0, 0.9]
[[vary]]
path = "sim.friction"
values = [0.6, 0.9]
"#,
    );
    let pts = s.points().unwrap();
    let r = run(&s, &pts, None, 1, &|_| {}).unwrap();
    let base = r.base.as_ref().unwrap();
    let plan = |i: usize| r.results[i].plan.as_ref().unwrap();
    let width = |i: usize| num(&r.results[i].values[0]);
    let mut solved = 0;
    for (i, p) in r.results.iter().enumerate() {
        let o = plan(i);
        assert!(o.feasible, "point {i}: {}", o.status);
        let source = match (o.reused, o.warm_start) {
            (false, _) => {
                solved += 1;
                assert!(o.iterations > 0);
                continue;
            }
            (true, WarmStart::Base) => {
                assert_eq!(width(i), 1.0, "point {i} took the base plan");
                base
            }
            (true, WarmStart::Point(j)) => {
                assert!(
                    j < i && width(j) == width(i),
                    "point {i} took point {j}'s plan"
                );
                plan(j)
            }
            (true, w) => panic!("point {i} reused {w}"),
        };
        // The very plan, bit for bit, with nothing solved for it.
        assert_eq!(o.params, source.params, "point {i}");
        assert_eq!((o.iterations, o.criterion), (0, source.criterion));
        assert!(
            o.start_label().starts_with("same_as_"),
            "{}",
            o.start_label()
        );
        // The replay is the point's own: its friction.
        let f = num(&p.values[1]);
        assert_eq!(p.replay.as_ref().unwrap().friction, f, "point {i}");
    }
    assert_eq!(solved, 1, "one plan made for the four points");
    // Run alone (a scheduler outside gaitlab), the last point reuses the same plan.
    let (_, alone) = gaitlab::study::single::run_single(&s, &pts, 3).unwrap();
    let json = |r: &gaitlab::study::run_point::PointResult| {
        support::without_seconds(serde_json::to_value(r).unwrap())
    };
    assert_eq!(json(&alone), json(&r.results[3]));
    // An infeasible plan (cut off after three iterations) is not taken over: the next point of
    // the same inputs solves its own.
    let cut = study(
        r#"
name = "c"
action = "plan"
[gait]
grid = 12
max_iter = 3
[[vary]]
path = "foot.width"
scale = [0.9, 0.9]
"#,
    );
    let cut_pts = cut.points().unwrap();
    let c = run(&cut, &cut_pts, None, 1, &|_| {}).unwrap();
    for p in &c.results {
        let o = p.plan.as_ref().unwrap();
        assert!(!o.feasible && !o.reused && o.iterations > 0, "{o:?}");
    }
    // A narrower sole is another plan.
    let narrow: Vec<_> = (0..4).filter(|&i| width(i) == 0.9).collect();
    assert_ne!(plan(narrow[0]).params, base.params);
}

// ---------------------------------------------------------------------------------------------
// Bad input through the binary: exit 2, the file and the field named, nothing written.

fn gaitlab(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(dir)
        .arg("-q")
        .args(args)
        .output()
        .unwrap()
}

fn bad(dir: &Path, args: &[&str], needles: &[&str]) {
    let out = gaitlab(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: the message lacks {n:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.join("study").exists(), "{args:?} wrote an output");
}

const HEAD: &str = "name = \"b\"\naction = \"plan\"\n";

#[test]
fn bad_study_files_name_the_file_and_the_field() {
    let dir = scratch("bad");
    let cases: &[(&str, &[&str])] = &[
        ("colour = 1\n[[vary]]\npath = \"foot.width\"\nscale = [1]\n", &["unknown field `colour`"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = [1]\nstep = 2\n", &["unknown field `step`"]),
        ("[[vary]]\npath = \"link.torso.masss\"\nvalues = [1]\n", &["vary[0].path", "masss"]),
        ("[[vary]]\npath = \"link.tail.mass\"\nvalues = [1]\n", &["vary[0].path", "no link named `tail`", "torso"]),
        ("[[vary]]\npath = \"joint[12].dq_max\"\nvalues = [1]\n", &["vary[0].path", "no joint 12"]),
        ("[[vary]]\npath = \"gait.colour\"\nvalues = [1]\n", &["vary[0].path", "unknown gait setting", "hip_reach"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = \"1:2:-0.1\"\n", &["vary[0].scale", "empty"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = []\n", &["vary[0].scale", "empty"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = \"1:0.5:0\"\n", &["vary[0].scale", "step"]),
        ("[[vary]]\npath = \"link.torso.com\"\nvalues = [0.1]\n", &["vary[0].values", "scale"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = [1, -1]\n", &["foot.width", "point 1", "positive"]),
        ("[[vary]]\npath = \"gait.hip_reach\"\nvalues = [1.5]\n", &["gait.hip_reach", "point 0"]),
        ("[[vary]]\npath = \"foot.width\"\nscale = { uniform = [0.5, 1] }\n", &["vary[0].scale", "random"]),
        ("design = \"random\"\nsamples = 3\n[[vary]]\npath = \"foot.width\"\nscale = { uniform = [1, 0.5] }\n", &["vary[0].scale", "empty"]),
        ("design = \"random\"\n[[vary]]\npath = \"foot.width\"\nscale = [1]\n", &["samples"]),
        ("[[vary]]\npath = \"mismatch.mass\"\nvalues = [1.1]\n", &["vary[0].path", "[mismatch]"]),
        ("[mismatch]\nside = \"model\"\nlink = \"tail\"\n[[vary]]\npath = \"mismatch.mass\"\nvalues = [1.1]\n", &["mismatch.link", "no link named `tail`", "torso"]),
        ("[mismatch]\nside = \"model\"\nlink = 3\ndetect = [1.1]\n[[vary]]\npath = \"mismatch.mass\"\nvalues = [1.1]\n", &["mismatch.detect", "varies `mismatch.mass`"]),
        ("", &["vary", "at least one"]),
    ];
    for (k, (body, needles)) in cases.iter().enumerate() {
        let f = format!("s{k}.toml");
        std::fs::write(dir.join(&f), format!("{HEAD}{body}")).unwrap();
        let mut n: Vec<&str> = vec![&f];
        n.extend_from_slice(needles);
        bad(&dir, &["study", &f], &n);
    }
    std::fs::write(
        dir.join("ok.toml"),
        format!("{HEAD}[[vary]]\npath = \"foot.width\"\nscale = [1]\n"),
    )
    .unwrap();
    bad(
        &dir,
        &["study", "ok.toml", "--shard", "3/2"],
        &["--shard", "3/2"],
    );
    bad(&dir, &["study", "ok.toml", "--shard", "0/2"], &["--shard"]);
    bad(
        &dir,
        &["study", "ok.toml", "--shard", "1"],
        &["--shard", "K/N"],
    );
    bad(
        &dir,
        &["study", "ok.toml", "--threads", "0"],
        &["--threads"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merging_refuses_shards_of_different_studies() {
    let dir = scratch("merge");
    // Plans of one iteration: the shards are written in a blink.
    let text = |desc: &str| {
        format!("{HEAD}description = \"{desc}\"\nblock = 1\n[gait]\nmax_iter = 1\n[[vary]]\npath = \"foot.width\"\nscale = [1.0, 0.9]\n")
    };
    std::fs::write(dir.join("a.toml"), text("a")).unwrap();
    std::fs::write(dir.join("b.toml"), text("b")).unwrap();
    for (f, k, out) in [
        ("a.toml", "1/2", "a1"),
        ("a.toml", "2/2", "a2"),
        ("b.toml", "2/2", "b2"),
    ] {
        let o = gaitlab(&dir, &["study", f, "--shard", k, "-o", out]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    bad(
        &dir,
        &["study", "merge", "a1", "b2"],
        &["b2/study.json", "study_hash", "different studies"],
    );
    bad(
        &dir,
        &["study", "merge", "a1"],
        &["a1/study.json", "shard", "2/2 is missing"],
    );
    bad(
        &dir,
        &["study", "merge", "a1", "a1", "a2"],
        &["a1/study.json", "shard", "1/2 is also"],
    );
    bad(
        &dir,
        &["study", "merge", "nowhere"],
        &["nowhere/study.json", "cannot read"],
    );
    let o = gaitlab(&dir, &["study", "merge", "a1", "a2", "-o", "whole"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The command's merge writes the files of the command's unsharded run.
    let o = gaitlab(&dir, &["study", "a.toml", "-o", "full"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names = files(&dir.join("full"));
    assert!(
        names.contains(&"study.csv".to_string()) && names.contains(&"study.png".to_string()),
        "{names:?}"
    );
    assert_eq!(names, files(&dir.join("whole")));
    for f in names.iter().filter(|f| *f != "study.json") {
        let (x, y) = (
            std::fs::read(dir.join("full").join(f)).unwrap(),
            std::fs::read(dir.join("whole").join(f)).unwrap(),
        );
        assert!(x == y, "whole/{f} differs from the unsharded run's");
    }
    assert_eq!(
        without_seconds(&dir.join("full")),
        without_seconds(&dir.join("whole"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_validate_study_replays_the_given_gait_with_each_points_settings() {
    let dir = scratch("given");
    let o = gaitlab(&dir, &["optimize", "-o", "gait"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let body = "[sim]\nhalf_steps = 1\n[[vary]]\npath = \"sim.friction\"\nvalues = [0.7, 0.02]\n";
    std::fs::write(
        dir.join("given.toml"),
        format!("name = \"given\"\naction = \"validate\"\n[gait]\nfile = \"gait\"\n{body}"),
    )
    .unwrap();
    // The same study replaying the base plan (planned in memory with the same defaults).
    std::fs::write(
        dir.join("planned.toml"),
        format!("name = \"planned\"\naction = \"validate\"\n{body}"),
    )
    .unwrap();
    for (f, out) in [("given.toml", "g"), ("planned.toml", "p")] {
        let o = gaitlab(&dir, &["study", f, "-o", out]);
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let read = |d: &str| -> StudyOutput {
        serde_json::from_str(&std::fs::read_to_string(dir.join(d).join("study.json")).unwrap())
            .unwrap()
    };
    let (g, p) = (read("g"), read("p"));
    assert_eq!(g.gait.as_deref(), Some("gait"));
    assert!(
        g.base.is_none() && p.base.is_some(),
        "a given gait is not planned"
    );
    for (a, b) in g.points.iter().zip(&p.points) {
        assert!(a.plan.is_none(), "point {} planned", a.index);
        let (ra, rb) = (a.replay.as_ref().unwrap(), b.replay.as_ref().unwrap());
        assert_eq!(ra.friction, b.values[0].num().unwrap());
        // The file holds the plan the study makes itself: the same replay, to rounding.
        for (k, x) in &ra.metrics {
            let (Some(x), Some(y)) = (x, rb.metrics[k]) else {
                continue;
            };
            assert!(
                (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                "{k}: given {x}, planned {y}"
            );
        }
    }
    // summary.md of a study that does not plan (issue 20): no feasibility count that a "no
    // point is feasible" line then contradicts, and each value listed once.
    let md = std::fs::read_to_string(dir.join("g/summary.md")).unwrap();
    assert!(
        !md.contains("feasible"),
        "a validate study has no plans to call feasible:\n{md}"
    );
    assert!(
        md.contains("2 points (grid, validate): "),
        "no point count:\n{md}"
    );
    let walks = md
        .lines()
        .find(|l| l.starts_with("Smallest that walks every half step"))
        .unwrap_or_else(|| panic!("no smallest walking point:\n{md}"));
    assert_eq!(
        walks.matches("sim.friction = ").count(),
        1,
        "one value listed twice: {walks}"
    );
    // μ = 0.02, a twenty-sixth of the friction ratio the gait needs: the stance foot slides.
    let slip =
        |i: usize| g.points[i].replay.as_ref().unwrap().metrics["stance_slip_max_mm"].unwrap();
    assert!(
        slip(1) > 10.0 * slip(0) && slip(1) > 10.0,
        "slip {} mm at 0.02, {} mm at 0.7",
        slip(1),
        slip(0)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Gait settings are addressed by typed keys: every one of them can be varied, the swing
/// clearance from SPEJBL's zero included (a key the gait file leaves out when it is 0), the
/// constraint set by name; a count must be whole, and a key that is not a setting is named.
#[test]
fn every_gait_setting_can_be_varied_by_its_key() {
    let s = study(
        r#"
name = "keys"
action = "plan"
[[vary]]
path = "gait.swing_clearance"
values = [0.0, 0.004]
[[vary]]
path = "gait.constraints"
values = ["paper"]
[[vary]]
path = "gait.grid"
scale = [0.5]
"#,
    );
    let pts = s.points().unwrap();
    let built: Vec<_> = pts.iter().map(|p| s.build(p).unwrap()).collect();
    let clearance: Vec<f64> = built.iter().map(|b| b.settings.swing_clearance).collect();
    assert!(clearance.contains(&0.004), "{clearance:?}");
    assert!(built
        .iter()
        .any(|b| b.settings.constraints == gaitlab::gait::ConstraintSet::Paper));
    assert!(built.iter().any(|b| b.settings.grid == 12));
    // 24 × 0.3 = 7.2 intervals: not a count.
    // 24 × 0.3 = 7.2 intervals: not a count, refused when the file is read.
    let err = Study::parse(
        "name = \"k\"\naction = \"plan\"\n[[vary]]\npath = \"gait.grid\"\nscale = [0.3]\n",
        Path::new("k.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("gait.grid") && err.contains("whole"), "{err}");
    let unknown = Study::parse(
        "name = \"k\"\naction = \"plan\"\n[[vary]]\npath = \"gait.speedy\"\nvalues = [1.0]\n",
        Path::new("k.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        unknown.contains("gait.speedy") && unknown.contains("swing_clearance"),
        "{unknown}"
    );
}
