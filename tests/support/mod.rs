//! Helpers shared by the integration tests that run the binary: the command, and a fresh
//! scratch directory per test.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// The gaitlab binary under test.
pub fn gaitlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
}

/// An empty directory for one test: `<tmp>/gaitlab-<test file>-<pid>-<name>`, removed first if
/// an earlier run left it.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "gaitlab-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `v` without its `seconds` fields (wall-clock time, the one thing a re-run of a study may
/// change).
pub fn without_seconds(mut v: serde_json::Value) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("seconds");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}
