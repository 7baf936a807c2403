//! What the report site adds to the main job: `report/player_data` builds and serialises the
//! player's motion data of the nominal scenario (plan chained over ten half steps and the
//! simulation, resampled at 100 Hz); `report/write_site` writes the whole site of that run
//! (both stick diagrams as PNG and SVG, the scenario page, `index.html`, `summary.md`).

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::report::player_data::PlayerData;
use gaitlab::report::{write_site, ScenarioRun, Site};
use gaitlab::validate::run::{run_scenario, PlanStore};
use gaitlab::validate::scenario::Scenario;
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/nominal.toml");
    let scn = Scenario::load(&path).expect("nominal scenario");
    let outcome = run_scenario(&scn, &PlanStore::default(), &mut |_| {}).expect("run");
    let gait = outcome.planned.as_ref().expect("planned gait");
    let replay = &outcome.replay.as_ref().expect("replay").replay;
    let root = std::env::temp_dir().join(format!("gaitlab-bench-report-{}", std::process::id()));
    let dir = root.join("nominal");
    std::fs::create_dir_all(&dir).expect("bench directory");
    let mut g = c.benchmark_group("report");
    g.sample_size(10);
    g.bench_function("player_data", |b| {
        b.iter(|| {
            black_box(
                PlayerData::new(gait, Some((&gait.robot, replay)))
                    .to_json()
                    .len(),
            )
        })
    });
    g.bench_function("write_site", |b| {
        b.iter(|| {
            let site = Site {
                command: "bench".into(),
                gait: None,
                scenarios: vec![ScenarioRun {
                    outcome: &outcome,
                    dir: dir.clone(),
                    href: PathBuf::from("nominal"),
                    files: Vec::new(),
                }],
            };
            black_box(write_site(&root, &site).expect("site").len())
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&root);
}

criterion_group!(benches, bench);
criterion_main!(benches);
