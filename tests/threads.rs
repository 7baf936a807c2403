//! Same input, same output with any number of threads: `gaitlab validate` at `--threads 1` and
//! `--threads 2` on two quick scenarios whose replays run in parallel (a convergence study, a
//! detection study and a detection table in one; a drop test in the other) must write the very
//! same files, byte for byte, and print the same standard output.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const STUDIES: &str = r#"
name = "quick_studies"
description = "Two half steps, a two-step convergence study, a two-factor detection study and a one-error detection table"
expect = "fail"
convergence = [0.002, 0.001]
[gait]
ts = 0.58
[sim]
half_steps = 2
[mismatch]
side = "model"
link = "torso"
mass = 1.05
detect = [1.02, 1.10]
[sensitivity]
mass = [0.1]
com_mm = [5.0]
[tolerances]
normal_force_rms_frac_weight = 0.019
mb_normal_force_rms_frac_weight = 0.0026
impact_velocity_jump_rel_err = 0.43
tracking_rms_rad = 0.00086
"#;

const DROP: &str = r#"
name = "quick_drop"
description = "Drop test with four seeded states"
expect = "pass"
[gait]
ts = 0.58
[sim]
dt = 0.0005
[drop]
states = 4
seed = 9
approach_speed = [0.1, 0.4]
tangential_speed = 0.1
rise_speed = [0.2, 0.5]
joint_rate = 0.5
posture_spread = 0.02
flight = 0.012
[tolerances]
drop_velocity_jump_rel_err = 10.0
"#;

/// Every file under `dir`, relative path → bytes.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn validate_outputs_do_not_depend_on_the_thread_count() {
    let root = std::env::temp_dir().join(format!("gaitlab-threads-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let a = root.join("quick_studies.toml");
    let b = root.join("quick_drop.toml");
    std::fs::write(&a, STUDIES).unwrap();
    std::fs::write(&b, DROP).unwrap();
    let run = |threads: &str| {
        let out = root.join(format!("out{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .arg("-q")
            .arg("validate")
            .arg(&a)
            .arg(&b)
            .arg("-o")
            .arg(&out)
            .args(["--threads", threads])
            .output()
            .unwrap();
        // quick_studies expects its (failing) mismatch verdict: exit 0 when both are as expected.
        assert!(
            o.status.code() == Some(0),
            "threads {threads}: {:?}\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        let stdout = String::from_utf8(o.stdout)
            .unwrap()
            .replace(&out.display().to_string(), "OUT");
        (files(&out), stdout)
    };
    let (one, out1) = run("1");
    let (two, out2) = run("2");
    // The studies ran: the detection table and the drop rows are in the report.
    let summary = String::from_utf8_lossy(&one[Path::new("quick_studies/summary.md")]).to_string();
    assert!(summary.contains("torso"), "{summary}");
    assert!(one.len() > 6, "{:?}", one.keys().collect::<Vec<_>>());
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    for (k, v) in &one {
        assert!(
            two[k] == *v,
            "{} differs between --threads 1 and 2",
            k.display()
        );
    }
    assert_eq!(out1, out2);
    let _ = std::fs::remove_dir_all(&root);
}

/// `push_f64` (timeseries.csv's float text) writes what `{}` writes: special values, the edges
/// of ryu's plain and exponent notations, and a million random bit patterns and a million
/// ordinary magnitudes (a fixed-seed xorshift stream).
#[test]
fn float_text_is_display_identical() {
    use gaitlab::validate::output::push_f64;
    let check = |x: f64| {
        let mut s = String::new();
        push_f64(&mut s, x);
        assert_eq!(s, format!("{x}"), "bits {:#x}", x.to_bits());
    };
    for x in [
        0.0,
        -0.0,
        1.0,
        -1.0,
        100.0,
        0.1,
        1e-5,
        1e-6,
        1e-7,
        1.5e-7,
        1e15,
        1e16,
        1e17,
        1.2345e16,
        123456789012345680.0,
        f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.58,
        1e-3,
        2.5e-4,
        9.81,
        1658206780088562.25,
        0.125,
        2.5,
    ] {
        check(x);
    }
    let mut z: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        z ^= z << 13;
        z ^= z >> 7;
        z ^= z << 17;
        z
    };
    for _ in 0..1_000_000 {
        check(f64::from_bits(next()));
    }
    for _ in 0..1_000_000 {
        let u = next();
        let m = (u >> 11) as f64 / (1u64 << 53) as f64;
        let e = (u % 40) as i32 - 20;
        check((m - 0.5) * 10f64.powi(e));
    }
}

#[derive(Debug, PartialEq)]
struct Ev(usize, u32);
impl gaitlab::parallel::Coalesce for Ev {
    fn replaced_by(&self, _: &Self) -> bool {
        false
    }
}

/// The ordered map gives the results in input order and the sequential event stream at 3
/// threads, with task lengths decreasing so that later tasks finish first.
#[test]
fn ordered_map_keeps_input_order() {
    use gaitlab::parallel::{ordered_map, set_threads};
    let items: Vec<u64> = (0..9).collect();
    let work = |i: usize, x: &u64, emit: &mut dyn FnMut(Ev)| {
        emit(Ev(i, 0));
        std::thread::sleep(std::time::Duration::from_millis((9 - x) * 3));
        emit(Ev(i, 1));
        x * x
    };
    let mut seq = Vec::new();
    set_threads(1);
    let r1 = ordered_map(&items, work, &mut |e| seq.push(e));
    let mut par = Vec::new();
    set_threads(3);
    let r3 = ordered_map(&items, work, &mut |e| par.push(e));
    set_threads(0);
    assert_eq!(r1, (0..9).map(|x| x * x).collect::<Vec<_>>());
    assert_eq!(r1, r3);
    assert_eq!(seq, par);
}
