//! The suite as `gaitlab validate` runs it (`suite::run_loaded`, no report written) on the
//! nominal scenario: its plan (0.5 s) and its five replays (the run at 1 ms, the floor's dt/2,
//! dt/4 and two contact variants). The worker threads are the machine's cores
//! (`parallel::threads`), as on the command line.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::suite::{run_loaded, SuiteOptions};
use gaitlab::validate::scenario::Scenario;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn bench(c: &mut Criterion) {
    let options = SuiteOptions {
        output: None,
        baselines: Default::default(),
        force: false,
        command: "bench".into(),
    };
    let mut g = c.benchmark_group("suite");
    g.sample_size(10);
    let nominal = Scenario::load_all(&[scenario("nominal.toml")]).unwrap();
    g.bench_function("nominal_with_floors", |b| {
        b.iter(|| {
            let out = run_loaded(nominal.clone(), &options, &mut ()).unwrap();
            assert!(out.succeeded());
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
