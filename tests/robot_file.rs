//! Robot-file errors: each bad file is the embedded SPEJBL file with one edit, and each error
//! message must name the file, the field and the problem.

use gaitlab::model::Robot;
use gaitlab::robot_file::{ModelError, SPEJBL_TOML};
use std::path::Path;

const FILE: &str = "bad.toml";

/// Replaces exactly one occurrence of `from` (which must exist) by `to`.
fn edit(from: &str, to: &str) -> String {
    assert!(
        SPEJBL_TOML.contains(from),
        "test setup: {from:?} is not in the embedded robot file"
    );
    SPEJBL_TOML.replacen(from, to, 1)
}

/// Replaces the whole line `key = …` of the table named `block` (the first such line after
/// `name = "block"`; `None` for a top-level key) by `key = value`, whatever its comment.
fn set_key(block: Option<&str>, key: &str, value: &str) -> String {
    let start = match block {
        Some(b) => SPEJBL_TOML
            .find(&format!("name = \"{b}\""))
            .unwrap_or_else(|| panic!("test setup: no table named {b}")),
        None => 0,
    };
    let mut at = start;
    let line_start = loop {
        let i = SPEJBL_TOML[at..]
            .find(&format!("{key} ="))
            .unwrap_or_else(|| panic!("test setup: no key {key} after {block:?}"))
            + at;
        if i == 0 || SPEJBL_TOML.as_bytes()[i - 1] == b'\n' {
            break i;
        }
        at = i + 1;
    };
    let line_end = SPEJBL_TOML[line_start..]
        .find('\n')
        .map_or(SPEJBL_TOML.len(), |e| e + line_start);
    format!(
        "{}{key} = {value}{}",
        &SPEJBL_TOML[..line_start],
        &SPEJBL_TOML[line_end..]
    )
}

/// Loads `text` as `bad.toml`, expects an error, and checks that the message contains the file
/// name and every one of `needles`.
fn expect_error(text: &str, needles: &[&str]) -> ModelError {
    let err = match Robot::from_toml_str(text, FILE) {
        Ok(_) => panic!("expected an error mentioning {needles:?}, but the file loaded"),
        Err(e) => e,
    };
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("{FILE}:")),
        "message does not name the file: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "message does not mention {n:?}:\n{msg}");
    }
    err
}

fn invalid_field(err: &ModelError) -> &str {
    match err {
        ModelError::Invalid { field, .. } => field,
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn embedded_robot_loads() {
    let r = Robot::from_toml_str(SPEJBL_TOML, FILE).unwrap();
    assert_eq!(r.joints.len(), 12);
    assert_eq!(r.links.len(), 13);
}

#[test]
fn malformed_toml() {
    let text = set_key(Some("right_foot"), "mass", "0.3045 0.1");
    let err = expect_error(&text, &["malformed"]);
    assert!(matches!(err, ModelError::Parse { .. }));
    let text = edit("[foot]", "[foot");
    expect_error(&text, &["malformed"]);
}

#[test]
fn unknown_key_at_top_level() {
    let text = set_key(None, "gravity", "9.81\ngravty = 9.81");
    let err = expect_error(
        &text,
        &[
            "malformed",
            "unknown field",
            "`gravty`",
            "line ",
            "`gravity`",
        ],
    );
    assert!(matches!(err, ModelError::Parse { .. }));
}

#[test]
fn unknown_key_inside_a_link() {
    let text = set_key(Some("right_foot"), "mass", "0.3045\ncolour = \"red\"");
    // The TOML error names the key, the line it is on and the keys a [[link]] may have.
    expect_error(
        &text,
        &[
            "unknown field",
            "`colour`",
            "line ",
            "expected one of `name`, `mass`, `com`, `inertia`",
        ],
    );
}

#[test]
fn unknown_key_inside_a_joint() {
    let text = set_key(Some("right_knee"), "tau_max", "2.0\ndamping = 0.1");
    expect_error(
        &text,
        &[
            "unknown field",
            "`damping`",
            "line ",
            "`q_min`",
            "`tau_max`",
        ],
    );
}

#[test]
fn negative_mass() {
    let text = set_key(Some("right_shin"), "mass", "-0.0558");
    let err = expect_error(
        &text,
        &["link[2] (right_shin).mass", "must be positive", "-0.0558"],
    );
    assert_eq!(invalid_field(&err), "link[2] (right_shin).mass");
}

#[test]
fn zero_mass() {
    let text = set_key(Some("right_shin"), "mass", "0.0");
    expect_error(&text, &["link[2] (right_shin).mass", "must be positive"]);
}

#[test]
fn nan_mass() {
    let text = set_key(Some("right_shin"), "mass", "nan");
    expect_error(&text, &["link[2] (right_shin).mass", "finite", "NaN"]);
}

#[test]
fn infinite_values() {
    let text = set_key(Some("right_shin"), "mass", "inf");
    expect_error(&text, &["link[2] (right_shin).mass", "finite", "inf"]);
    let text = set_key(Some("right_knee"), "d", "-inf");
    expect_error(&text, &["joint[2] (right_knee).d", "finite", "inf"]);
    let text = set_key(Some("right_shin"), "com", "[0.060, inf, 0.0]");
    expect_error(&text, &["link[2] (right_shin).com[1]", "finite"]);
    let text = set_key(None, "gravity", "nan");
    expect_error(&text, &["gravity", "finite"]);
}

#[test]
fn non_symmetric_inertia() {
    let text = set_key(
        Some("right_shin"),
        "inertia",
        "[[8.37e-6, 1.0e-6, 0.0], [0.0, 7.1145e-5, 0.0], [0.0, 0.0, 7.1145e-5]]",
    );
    expect_error(
        &text,
        &["link[2] (right_shin).inertia", "not symmetric", "[0][1]"],
    );
}

#[test]
fn non_positive_definite_inertia() {
    let text = set_key(
        Some("right_shin"),
        "inertia",
        "[[8.37e-6, 0.0, 0.0], [0.0, 7.1145e-5, 0.0], [0.0, 0.0, -7.1145e-5]]",
    );
    expect_error(
        &text,
        &["link[2] (right_shin).inertia", "not positive definite"],
    );
    // Positive diagonal, indefinite through the off-diagonal terms.
    let text = set_key(
        Some("right_shin"),
        "inertia",
        "[[1.0e-4, 2.0e-4, 0.0], [2.0e-4, 1.0e-4, 0.0], [0.0, 0.0, 1.0e-4]]",
    );
    expect_error(
        &text,
        &["link[2] (right_shin).inertia", "not positive definite"],
    );
}

#[test]
fn inertia_violating_the_triangle_inequality() {
    let text = set_key(
        Some("right_shin"),
        "inertia",
        "[[1.0e-4, 0.0, 0.0], [0.0, 1.0e-4, 0.0], [0.0, 0.0, 3.0e-4]]",
    );
    expect_error(
        &text,
        &["link[2] (right_shin).inertia", "triangle inequality"],
    );
}

#[test]
fn limits_not_ordered() {
    let text = set_key(Some("right_ankle_roll"), "q_min", "0.6");
    let err = expect_error(
        &text,
        &["joint[0] (right_ankle_roll).q_min", "not ordered", "q_max"],
    );
    assert_eq!(invalid_field(&err), "joint[0] (right_ankle_roll).q_min");
    let text = set_key(Some("right_ankle_roll"), "q_min", "0.7");
    expect_error(&text, &["joint[0] (right_ankle_roll).q_min", "not ordered"]);
}

#[test]
fn negative_velocity_and_torque_limits() {
    let text = set_key(Some("right_ankle_roll"), "dq_max", "-6.0");
    expect_error(
        &text,
        &[
            "joint[0] (right_ankle_roll).dq_max",
            "must be positive",
            "-6",
        ],
    );
    let text = set_key(Some("right_ankle_roll"), "tau_max", "-2.0");
    expect_error(
        &text,
        &[
            "joint[0] (right_ankle_roll).tau_max",
            "must be positive",
            "-2",
        ],
    );
    let text = set_key(Some("right_ankle_roll"), "tau_max", "0.0");
    expect_error(
        &text,
        &["joint[0] (right_ankle_roll).tau_max", "must be positive"],
    );
}

#[test]
fn wrong_number_of_joints() {
    // Drop the last [[joint]] table (everything from its header to the frame-13 comment).
    let start = SPEJBL_TOML
        .find("[[joint]]\nname = \"left_ankle_roll\"")
        .unwrap();
    let end = SPEJBL_TOML.find("# Table 1, row 13").unwrap();
    let text = format!("{}{}", &SPEJBL_TOML[..start], &SPEJBL_TOML[end..]);
    let err = expect_error(&text, &["joint", "expected 12", "found 11"]);
    assert_eq!(invalid_field(&err), "joint");
}

#[test]
fn wrong_number_of_links() {
    let start = SPEJBL_TOML.find("[[link]]\nname = \"left_foot\"").unwrap();
    let text = SPEJBL_TOML[..start].to_string();
    let err = expect_error(&text, &["link", "expected 13", "found 12"]);
    assert_eq!(invalid_field(&err), "link");
    let extra = format!(
        "{SPEJBL_TOML}\n[[link]]\nname = \"extra\"\nmass = 0.1\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[1e-5, 0.0, 0.0], [0.0, 1e-5, 0.0], [0.0, 0.0, 1e-5]]\n"
    );
    expect_error(&extra, &["link", "expected 13", "found 14"]);
}

#[test]
fn non_serial_parent() {
    let text = set_key(Some("right_hip_yaw"), "parent", "3");
    let err = expect_error(
        &text,
        &[
            "joint[5] (right_hip_yaw).parent",
            "serial chain",
            "expected 5, got 3",
        ],
    );
    assert_eq!(invalid_field(&err), "joint[5] (right_hip_yaw).parent");
}

#[test]
fn asymmetric_robot_is_rejected_by_the_mirror_check() {
    // The left thigh heavier than the right one.
    let text = set_key(Some("left_thigh"), "mass", "0.1300");
    expect_error(&text, &["thigh", ".mass", "mirror", "symmetric"]);
    // The left thigh's centre of mass off its axis.
    let text = set_key(Some("left_thigh"), "com", "[0.060, 0.005, 0.0]");
    expect_error(&text, &["thigh", ".com", "mirror", "symmetric"]);
    // A limit that does not mirror.
    let text = set_key(Some("left_knee"), "q_max", "2.0");
    expect_error(&text, &["knee", "limits", "mirror", "symmetric"]);
}

#[test]
fn missing_file_is_an_io_error() {
    let path = Path::new("/nonexistent/gaitlab/robot.toml");
    let err = Robot::load(path).unwrap_err();
    assert!(matches!(err, ModelError::Io { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("/nonexistent/gaitlab/robot.toml"), "{msg}");
    assert!(msg.contains("cannot read"), "{msg}");
}

#[test]
fn spejbl_round_trips_through_to_toml() {
    let robot = Robot::spejbl();
    let text = robot.to_toml();
    let back = Robot::from_toml_str(&text, "round-trip.toml").unwrap();
    assert_eq!(back, robot);
    // And once more: the regenerated file is a fixed point.
    let again = Robot::from_toml_str(&back.to_toml(), "round-trip.toml").unwrap();
    assert_eq!(again, robot);
}

#[test]
fn load_reads_a_file_from_disk() {
    let dir = std::env::temp_dir().join(format!("gaitlab-robot-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.toml");
    std::fs::write(&good, SPEJBL_TOML).unwrap();
    assert_eq!(Robot::load(&good).unwrap(), Robot::spejbl());
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, set_key(Some("right_shin"), "mass", "-1.0")).unwrap();
    let msg = Robot::load(&bad).unwrap_err().to_string();
    assert!(msg.contains(&bad.display().to_string()), "{msg}");
    assert!(msg.contains("link[2] (right_shin).mass"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn duplicate_or_empty_names_are_rejected_naming_both_entries() {
    let text = set_key(Some("left_knee"), "name", "\"right_knee\"");
    let err = expect_error(
        &text,
        &["joint[9].name", "right_knee", "joint[2]", "unique"],
    );
    assert_eq!(invalid_field(&err), "joint[9].name");
    let text = set_key(Some("left_shin"), "name", "\"right_shin\"");
    expect_error(&text, &["link[10].name", "right_shin", "link[2]"]);
    let text = set_key(Some("torso"), "name", "\"  \"");
    expect_error(&text, &["link[6].name", "empty"]);
}

#[test]
fn finite_but_absurd_values_are_rejected_by_the_stated_bounds() {
    use gaitlab::robot_file::file_bounds::*;
    // Each value just beyond its bound (and a 1e300) is refused, naming the field and the bound.
    let cases = [
        (
            Some("right_knee"),
            "d",
            format!("{}", 1.5 * MAX_LENGTH),
            "joint[2] (right_knee).d",
        ),
        (
            Some("right_knee"),
            "d",
            "1e300".to_string(),
            "joint[2] (right_knee).d",
        ),
        (
            Some("right_shin"),
            "mass",
            format!("{}", 2.0 * MAX_MASS),
            "link[2] (right_shin).mass",
        ),
        (
            Some("right_knee"),
            "tau_max",
            format!("{}", 2.0 * MAX_TORQUE),
            "tau_max",
        ),
        (
            Some("right_knee"),
            "dq_max",
            format!("{}", 2.0 * MAX_RATE),
            "dq_max",
        ),
        (
            Some("right_knee"),
            "q_min",
            format!("{}", -2.0 * MAX_ANGLE),
            "q_min",
        ),
        (None, "gravity", format!("{}", 2.0 * MAX_GRAVITY), "gravity"),
    ];
    for (block, key, value, field) in cases {
        let text = set_key(block, key, &value);
        expect_error(&text, &[field, "out of range"]);
    }
}

#[test]
fn spejbl_size_constants_are_its_own_figures_bit_for_bit() {
    // The size-dependent defaults scale by ratios to these constants; for SPEJBL each ratio must
    // be exactly 1.0 so that its results do not change.
    use gaitlab::kinematics::size::{Size, SPEJBL_HIP_WIDTH, SPEJBL_MASS, SPEJBL_REACH};
    let r = Robot::spejbl();
    assert_eq!(gaitlab::kinematics::ik::leg_reach(&r), SPEJBL_REACH);
    assert_eq!(
        gaitlab::kinematics::dh_transform::<f64>(r.dh(6), 0.0)
            .pos
            .norm(),
        SPEJBL_HIP_WIDTH
    );
    assert_eq!(r.total_mass(), SPEJBL_MASS);
    let s = Size::of(&r);
    assert_eq!((s.length, s.width, s.mass), (1.0, 1.0, 1.0));
    assert_eq!((s.time(), s.speed(), s.torque()), (1.0, 1.0, 1.0));
}
