//! The robot data against the paper: an independent transcription of Table 1 (geometric
//! parameters, modified DH of Khalil–Kleinfinger) and Table 2 (SPEJBL's masses and lengths) of
//! the paper (`/work/shared/paper/000_39459e52bd78fc06.txt`, §2.2 and §4.4), typed here from the
//! paper and not from `src/robot_file/spejbl.toml`, compared with the embedded robot
//! (`Robot::spejbl()`) and with the file `gaitlab model --write` gives a user.
//!
//! What the paper gives, and what is compared:
//! * Table 1, every row j = 1..13: the antecedent a(j) = j − 1 (the loader enforces a serial
//!   chain, so only the count is checked), α_j, the constant part of θ_j (−π/2 in rows 5 and 8),
//!   and r_j, d_j as the symbols l₁, l₄, d₁, d₃, d₄, d₇ or 0, with the table's identities
//!   l₁₀ = l₄, d₁₀ = d₄, d₁₁ = d₃, l₁₃ = −l₁, d₁₃ = d₁ (row 13 is the sole frame R13).
//! * Table 2: d₇ = 0.140, d₄ = 0.120, d₃ = 0.120, d₁ = 0.042 m and the masses torso 0.3967,
//!   hip 0.2604, thigh 0.1224, shin 0.0558, ankle 0.1278, foot 0.3045 kg (right leg; the left is
//!   identical, §2.1 "two identical open chains"). gaitlab splits the hip into two links (hip
//!   pitch–roll, hip roll–yaw), so their sum is compared with the hip mass.
//! * The sole, §5: l_p = 0.11 m, L_p = 0.17 m. Table 2 lists L_p = 0.178 m; the robot file
//!   follows §5 (the text the CoP figure uses), so 0.17 is compared and the table's 0.178 is
//!   noted here only.
//!
//! What the paper does not give, and is therefore not compared: l₁ and l₄ (their values; the
//! robot file sets both to 0, and only the identities above are checked), the centres of mass
//! and inertia tensors (README: chosen by gaitlab from the simplest solids that fit SPEJBL's
//! drawing; the loader checks their mirror symmetry and physical validity), the joint limits.
//!
//! Tolerance: exact equality up to 1e-12 (the paper's values are decimals written in the file;
//! π/2 is `FRAC_PI_2`), so that any mistyped digit fails; `a_mistyped_value_is_caught` shows it.

use gaitlab::model::{Dh, Robot, NJ};
use std::f64::consts::FRAC_PI_2;
use std::process::Command;

/// r_j and d_j of Table 1 as symbols.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Len {
    Zero,
    L1,
    MinusL1,
    L4,
    D1,
    D3,
    D4,
    D7,
}

/// Table 1: (j, a(j), α_j, θ_j − q_j, r_j, d_j), rows 1..13.
const TABLE_1: [(usize, usize, f64, f64, Len, Len); 13] = [
    (1, 0, 0.0, 0.0, Len::L1, Len::D1),
    (2, 1, FRAC_PI_2, 0.0, Len::Zero, Len::Zero),
    (3, 2, 0.0, 0.0, Len::Zero, Len::D3),
    (4, 3, 0.0, 0.0, Len::L4, Len::D4),
    (5, 4, -FRAC_PI_2, -FRAC_PI_2, Len::Zero, Len::Zero),
    (6, 5, -FRAC_PI_2, 0.0, Len::Zero, Len::Zero),
    (7, 6, 0.0, 0.0, Len::Zero, Len::D7),
    (8, 7, FRAC_PI_2, -FRAC_PI_2, Len::Zero, Len::Zero),
    (9, 8, -FRAC_PI_2, 0.0, Len::Zero, Len::Zero),
    (10, 9, 0.0, 0.0, Len::L4, Len::D4),    // l10 = l4, d10 = d4
    (11, 10, 0.0, 0.0, Len::Zero, Len::D3), // d11 = d3
    (12, 11, FRAC_PI_2, 0.0, Len::Zero, Len::Zero),
    (13, 12, 0.0, 0.0, Len::MinusL1, Len::D1), // l13 = −l1, d13 = d1
];

/// Table 2: lengths (m).
const D1: f64 = 0.042;
const D3: f64 = 0.120;
const D4: f64 = 0.120;
const D7: f64 = 0.140;
/// Table 2: masses (kg), right leg and torso.
const TORSO: f64 = 0.3967;
const HIP: f64 = 0.2604;
const THIGH: f64 = 0.1224;
const SHIN: f64 = 0.0558;
const ANKLE: f64 = 0.1278;
const FOOT: f64 = 0.3045;
/// §5: the sole's width l_p and length L_p (m).
const SOLE_WIDTH: f64 = 0.11;
const SOLE_LENGTH: f64 = 0.17;

const TOL: f64 = 1e-12;

/// Every difference between the robot and the paper, one line each (empty: they agree).
fn differences(robot: &Robot) -> Vec<String> {
    let mut out = vec![];
    let mut cmp = |what: String, got: f64, want: f64| {
        if (got - want).abs() > TOL {
            out.push(format!("{what}: robot {got}, paper {want}"));
        }
    };
    // l1 and l4 are not given: take the robot's, then check every row against them.
    let l1 = robot.dh(0).r;
    let l4 = robot.dh(3).r;
    let len = |s: Len| match s {
        Len::Zero => 0.0,
        Len::L1 => l1,
        Len::MinusL1 => -l1,
        Len::L4 => l4,
        Len::D1 => D1,
        Len::D3 => D3,
        Len::D4 => D4,
        Len::D7 => D7,
    };
    assert_eq!(robot.joints.len() + 1, TABLE_1.len(), "12 joints and R13");
    for &(j, a, alpha, theta, r, d) in &TABLE_1 {
        assert_eq!(a, j - 1, "Table 1 is serial");
        let dh: &Dh = if j <= NJ {
            &robot.joints[j - 1].dh
        } else {
            &robot.frame13
        };
        cmp(format!("Table 1 row {j} alpha"), dh.alpha(), alpha);
        cmp(
            format!("Table 1 row {j} theta offset"),
            dh.theta_offset,
            theta,
        );
        cmp(format!("Table 1 row {j} r"), dh.r, len(r));
        cmp(format!("Table 1 row {j} d"), dh.d, len(d));
    }
    // Links 0..12: right foot, ankle, shin, thigh, hip (two links), torso, then the mirror.
    let m = |k: usize| robot.links[k].mass;
    for (side, k) in [
        ("right", [0, 1, 2, 3, 4, 5]),
        ("left", [12, 11, 10, 9, 8, 7]),
    ] {
        cmp(format!("Table 2 {side} foot mass"), m(k[0]), FOOT);
        cmp(format!("Table 2 {side} ankle mass"), m(k[1]), ANKLE);
        cmp(format!("Table 2 {side} shin mass"), m(k[2]), SHIN);
        cmp(format!("Table 2 {side} thigh mass"), m(k[3]), THIGH);
        cmp(
            format!("Table 2 {side} hip mass (two links)"),
            m(k[4]) + m(k[5]),
            HIP,
        );
    }
    cmp("Table 2 torso mass".into(), m(6), TORSO);
    cmp(
        "Table 2 total mass".into(),
        robot.total_mass(),
        TORSO + 2.0 * (HIP + THIGH + SHIN + ANKLE + FOOT),
    );
    cmp("§5 sole width l_p".into(), robot.foot.width, SOLE_WIDTH);
    cmp("§5 sole length L_p".into(), robot.foot.length, SOLE_LENGTH);
    out
}

#[test]
fn embedded_robot_matches_tables_1_and_2() {
    let d = differences(&Robot::spejbl());
    assert!(d.is_empty(), "{}", d.join("\n"));
}

#[test]
fn the_file_model_write_gives_matches_tables_1_and_2() {
    let dir = std::env::temp_dir().join(format!("gaitlab-paper-tables-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("spejbl.toml");
    let _ = std::fs::remove_file(&path);
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["-q", "model", "--write"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let robot = Robot::load(&path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let d = differences(&robot);
    assert!(d.is_empty(), "{}", d.join("\n"));
}

/// The check catches a mistyped digit (shin 0.0558 → 0.0585, both legs, as the mirror check
/// demands), a wrong sign of α and a swapped length (d3 ↔ d7 in row 3).
#[test]
fn a_mistyped_value_is_caught() {
    let mut r = Robot::spejbl();
    r.links[2].mass = 0.0585;
    r.links[10].mass = 0.0585;
    let d = differences(&r);
    assert_eq!(d.len(), 3, "{d:?}"); // right shin, left shin, total
    assert!(d[0].contains("right shin mass"), "{d:?}");

    let mut r = Robot::spejbl();
    r.joints[4].dh = Dh::new(FRAC_PI_2, r.joints[4].dh.theta_offset, 0.0, 0.0);
    let d = differences(&r);
    assert_eq!(
        d,
        ["Table 1 row 5 alpha: robot 1.5707963267948966, paper -1.5707963267948966"]
    );

    let mut r = Robot::spejbl();
    r.joints[2].dh = Dh::new(0.0, 0.0, 0.0, D7);
    let d = differences(&r);
    assert_eq!(d, ["Table 1 row 3 d: robot 0.14, paper 0.12"]);
}
