//! Named constraint sets (issue 10): `full` has every family, `paper` exactly eq. (16)–(25) and
//! §3.2.3's swing-foot corners as the paper lists them; the row layout and the scenario files
//! follow the set.

use gaitlab::gait::{ConstraintSet, Family, GaitSettings, Layout};
use gaitlab::validate::scenario::Scenario;
use std::collections::BTreeSet;
use std::path::Path;

#[test]
fn the_paper_set_is_the_papers_list() {
    // §3.2: (16) torque, (17) joint velocity, (18) joint position, (19) hip–foot distance,
    // (20) heel and toe beside the other foot, §3.2.3 the swing foot's corners clear of the
    // ground, (21)/(23) stance friction and unilateral, (22)/(24) the same for the impulse,
    // (25) CoP in the support polygon.
    let paper: BTreeSet<Family> = [
        Family::Torque,
        Family::JointVelocity,
        Family::JointPosition,
        Family::HipFootDistance,
        Family::LateralClearance,
        Family::SwingClearance,
        Family::StanceFriction,
        Family::StanceUnilateral,
        Family::ImpactFriction,
        Family::ImpactUnilateral,
        Family::CenterOfPressure,
    ]
    .into_iter()
    .collect();
    let got: BTreeSet<Family> = ConstraintSet::Paper.families().iter().copied().collect();
    assert_eq!(got, paper);
    for f in [
        Family::LegClearance,
        Family::ImpactCop,
        Family::Liftoff,
        Family::Touchdown,
    ] {
        assert!(!ConstraintSet::Paper.contains(f), "{}", f.key());
        assert!(ConstraintSet::Full.contains(f), "{}", f.key());
    }
    assert_eq!(ConstraintSet::Full.families(), &Family::ALL[..]);
    assert_eq!(ConstraintSet::parse("paper"), Ok(ConstraintSet::Paper));
    assert!(ConstraintSet::parse("fmincon").is_err());
}

#[test]
fn the_layout_has_the_rows_of_its_set_only() {
    let full = Layout::new(&GaitSettings::default());
    let paper = Layout::new(&GaitSettings {
        constraints: ConstraintSet::Paper,
        ..GaitSettings::default()
    });
    let families = |l: &Layout| l.rows.iter().map(|r| r.family).collect::<BTreeSet<_>>();
    assert_eq!(families(&full).len(), 15);
    assert_eq!(
        families(&paper),
        ConstraintSet::Paper.families().iter().copied().collect()
    );
    // Leg clearance: 2 rows at each of the 25 grid times; impact CoP 2, lift-off 4, touchdown 4.
    assert_eq!(full.len() - paper.len(), 2 * 25 + 2 + 4 + 4);
}

#[test]
fn a_scenario_chooses_the_set() {
    let path = Path::new("scenarios/x.toml");
    let ok = "name = \"x\"\nexpect = \"report\"\n[gait]\nts = 0.58\nconstraints = \"paper\"\n";
    let s = Scenario::parse(ok, path).unwrap();
    assert_eq!(s.spec.gait.constraints, Some(ConstraintSet::Paper));
    let bad = "name = \"x\"\nexpect = \"report\"\n[gait]\nts = 0.58\nconstraints = \"all\"\n";
    let err = Scenario::parse(bad, path).unwrap_err().to_string();
    assert!(
        err.contains("scenarios/x.toml") && err.contains("all"),
        "{err}"
    );
    let with_file =
        "name = \"x\"\nexpect = \"report\"\n[gait]\nfile = \"g\"\nconstraints = \"paper\"\n";
    let err = Scenario::parse(with_file, path).unwrap_err().to_string();
    assert!(err.contains("gait.constraints"), "{err}");
}
