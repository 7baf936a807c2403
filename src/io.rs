//! Outputs are written whole or not at all, and never collide with another run's.
//!
//! * [`write_atomic`] — one file: written to `.NAME.tmp-<pid>-<n>` beside the target, then
//!   renamed over it, so a reader sees the old file or the new one, never half of one.
//! * [`OutputDir`] — a directory of outputs: [`OutputDir::begin`] checks the location (before any
//!   work: an existing file in the way, a parent that is a file, `.`/`..`/a root) and creates a
//!   fresh, empty `.NAME.tmp-<pid>-<n>` beside the target; the run writes its files under
//!   [`OutputDir::path`]; [`OutputDir::commit`] moves the whole directory into place, replacing
//!   an older one whole (no leftovers of an old run, no mix of two runs: whichever run commits
//!   last wins wholly). Dropped without a commit (an error, a panic) the temporary directory is
//!   removed, and so are the parent directories `begin` created.
//! * [`remove_on_interrupt`] — installs a SIGINT/SIGTERM handler (the binary calls it once) that
//!   removes every live temporary file and directory and exits with [`INTERRUPTED`]: an
//!   interrupted run leaves nothing under the final name and no temporary behind.
//! * Temporaries left by processes that no longer run (killed with SIGKILL, power loss) are
//!   removed by the next `begin` or `write_atomic` of the same name (Linux: a process is alive
//!   while `/proc/<pid>` exists; where `/proc` is absent they are left alone).
//!
//! Typical use (every command that writes a directory does this):
//!
//! ```ignore
//! let out = OutputDir::begin(Path::new("gait"))?;   // checks the location, before the work
//! let results = expensive_work()?;                   // an error here leaves nothing behind
//! write_atomic(&out.path().join("gait.json"), json)?;
//! out.commit()?;                                     // gait/ is now wholly this run's
//! ```

use std::ffi::OsString;
use std::io::ErrorKind;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Exit status of a run stopped by SIGINT or SIGTERM (128 + SIGINT, the shell's convention).
pub const INTERRUPTED: u8 = 130;

/// An output file or directory could not be written; `source` says why.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl WriteError {
    fn new(path: &Path, source: std::io::Error) -> Self {
        WriteError {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A location problem found before anything was written.
    fn location(path: &Path, kind: ErrorKind, problem: String) -> Self {
        Self::new(path, std::io::Error::new(kind, problem))
    }
}

/// Temporary files and directories of this process that exist now, with the parent
/// directories created for them (removed, deepest first, if they are left empty).
struct Live {
    path: PathBuf,
    created: Vec<PathBuf>,
}

static LIVE: Mutex<Vec<Live>> = Mutex::new(Vec::new());
static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn live() -> MutexGuard<'static, Vec<Live>> {
    LIVE.lock().unwrap_or_else(|p| p.into_inner())
}

fn unregister(path: &Path) {
    live().retain(|l| l.path != path);
}

fn remove_any(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(path);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

fn remove_live(l: &Live) {
    remove_any(&l.path);
    for d in l.created.iter().rev() {
        let _ = std::fs::remove_dir(d); // only if empty
    }
}

/// Installs the SIGINT/SIGTERM handler: every live temporary file and directory of this process
/// is removed, then the process exits with status [`INTERRUPTED`]. A commit in progress finishes
/// first (the handler waits for it), so the target is then wholly the new run's. Call once, from
/// the binary; a second call (or another handler already installed) returns an error.
pub fn remove_on_interrupt() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| {
        let guard = live();
        for l in guard.iter() {
            remove_live(l);
        }
        eprintln!("\ninterrupted: no output written");
        std::process::exit(INTERRUPTED as i32);
    })
}

/// `.NAME.tmp-` — the prefix of every temporary beside `NAME`.
fn tmp_prefix(name: &std::ffi::OsStr) -> OsString {
    let mut n = OsString::from(".");
    n.push(name);
    n.push(".tmp-");
    n
}

/// A fresh temporary path beside `path`: `.NAME.tmp-<pid>-<n>`, unique in this process.
fn tmp_path(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default();
    let mut n = tmp_prefix(name);
    n.push(format!(
        "{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    path.with_file_name(n)
}

/// Whether process `pid` runs (`None`: cannot tell on this system).
fn alive(pid: u32) -> Option<bool> {
    let proc = Path::new("/proc");
    proc.join("self")
        .exists()
        .then(|| proc.join(pid.to_string()).exists())
}

/// Removes the temporaries `.NAME.tmp-<pid>-<n>` beside `path` whose process no longer runs.
fn remove_stale(path: &Path) {
    let (Some(name), Some(dir)) = (path.file_name(), path.parent()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let prefix = tmp_prefix(name);
    let prefix = prefix.to_string_lossy();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name();
        let file = file.to_string_lossy();
        let Some(rest) = file.strip_prefix(prefix.as_ref()) else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), true) = (pid.parse::<u32>(), n.bytes().all(|b| b.is_ascii_digit())) else {
            continue;
        };
        if pid != std::process::id() && alive(pid) == Some(false) {
            remove_any(&e.path());
        }
    }
}

/// The problem with `path` as a place for a new file or directory, if any: `.`, `..` or a root
/// as the last component, or an existing ancestor that is not a directory.
fn location_problem(path: &Path) -> Option<String> {
    match path.components().next_back() {
        None | Some(Component::CurDir | Component::ParentDir | Component::RootDir) => {
            return Some(
                "not a name that can be written: give a file or directory name (not `.`, `..` or a root)"
                    .into(),
            )
        }
        Some(Component::Prefix(_)) => return Some("not a file or directory name".into()),
        Some(Component::Normal(_)) => {}
    }
    let mut ancestor = path.parent();
    while let Some(a) = ancestor.filter(|a| !a.as_os_str().is_empty()) {
        if let Ok(m) = std::fs::metadata(a) {
            if !m.is_dir() {
                return Some(format!(
                    "{} is an existing file, not a directory, so nothing can be created under it",
                    a.display()
                ));
            }
            return None;
        }
        ancestor = a.parent();
    }
    None
}

/// Creates the missing ancestors of `path`; returns those it created, outermost first.
fn create_parents(path: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let mut missing = Vec::new();
    let mut a = path.parent();
    while let Some(d) = a.filter(|d| !d.as_os_str().is_empty()) {
        if d.exists() {
            break;
        }
        missing.push(d.to_path_buf());
        a = d.parent();
    }
    missing.reverse();
    for d in &missing {
        match std::fs::create_dir(d) {
            Ok(()) => {}
            Err(e) if e.kind() == ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(e) => return Err(WriteError::new(d, e)),
        }
    }
    Ok(missing)
}

/// Checks, before any work, that a single output file can be written at `path`: not `.`/`..`,
/// not an existing directory, no parent that is a file.
pub fn check_output_file(path: &Path) -> Result<(), WriteError> {
    if let Some(p) = location_problem(path) {
        return Err(WriteError::location(path, ErrorKind::InvalidInput, p));
    }
    if path.is_dir() {
        return Err(WriteError::location(
            path,
            ErrorKind::IsADirectory,
            "is an existing directory; the output is a file".into(),
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: a unique temporary file beside it, then a rename. Missing
/// parent directories are created.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    check_output_file(path)?;
    let created = create_parents(path)?;
    remove_stale(path);
    let tmp = tmp_path(path);
    live().push(Live {
        path: tmp.clone(),
        created: Vec::new(),
    });
    let result = std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| WriteError::new(path, e));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
        for d in created.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
    unregister(&tmp);
    result
}

/// Creates a directory (and parents).
pub fn create_dir(dir: &Path) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError::new(dir, source))
}

/// An output directory being written: a fresh temporary directory beside the target, moved into
/// place by [`commit`](OutputDir::commit) (see the module doc). Dropped uncommitted, it is
/// removed with the parents [`begin`](OutputDir::begin) created.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Checks that `target` can become a directory (not an existing file, no parent that is a
    /// file, not `.`/`..`/a root), removes stale temporaries of dead processes beside it, and
    /// creates the empty temporary directory `.NAME.tmp-<pid>-<n>` (and the missing parents).
    /// Call it before the work, so a bad location fails at once.
    pub fn begin(target: &Path) -> Result<OutputDir, WriteError> {
        if let Some(p) = location_problem(target) {
            return Err(WriteError::location(target, ErrorKind::InvalidInput, p));
        }
        if let Ok(m) = std::fs::metadata(target) {
            if !m.is_dir() {
                return Err(WriteError::location(
                    target,
                    ErrorKind::NotADirectory,
                    "is an existing file; the output is a directory (remove the file or choose another name)"
                        .into(),
                ));
            }
        }
        let created = create_parents(target)?;
        remove_stale(target);
        let tmp = tmp_path(target);
        let mut guard = live();
        if let Err(e) = std::fs::create_dir(&tmp) {
            for d in created.iter().rev() {
                let _ = std::fs::remove_dir(d);
            }
            return Err(WriteError::new(target, e));
        }
        guard.push(Live {
            path: tmp.clone(),
            created,
        });
        Ok(OutputDir {
            target: target.to_path_buf(),
            tmp,
            committed: false,
        })
    }

    /// The directory to write into (the temporary one until the commit).
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Where the directory goes at the commit.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the directory into place, replacing an existing directory whole (it is moved aside,
    /// then removed). Concurrent commits to the same target each replace it whole; the last one
    /// stays. Returns the target.
    pub fn commit(mut self) -> Result<PathBuf, WriteError> {
        let guard = live(); // the interrupt handler waits for a commit in progress
        let err = |e| WriteError::new(&self.target, e);
        let mut old = Vec::new();
        let mut result = Err(err(std::io::Error::other(
            "another run kept replacing it (gave up after 100 attempts)",
        )));
        for _ in 0..100 {
            match std::fs::symlink_metadata(&self.target) {
                Ok(m) if m.is_dir() || m.file_type().is_symlink() => {
                    let aside = tmp_path(&self.target);
                    match std::fs::rename(&self.target, &aside) {
                        Ok(()) => old.push(aside),
                        Err(e) if e.kind() == ErrorKind::NotFound => {}
                        Err(e) => {
                            result = Err(err(e));
                            break;
                        }
                    }
                }
                Ok(_) => {
                    result = Err(WriteError::location(
                        &self.target,
                        ErrorKind::NotADirectory,
                        "an existing file appeared in the way; the output is a directory".into(),
                    ));
                    break;
                }
                Err(_) => {}
            }
            match std::fs::rename(&self.tmp, &self.target) {
                Ok(()) => {
                    result = Ok(self.target.clone());
                    break;
                }
                // Another run put its directory there in the meantime: move it aside again.
                Err(_) if std::fs::symlink_metadata(&self.target).is_ok() => continue,
                Err(e) => {
                    result = Err(err(e));
                    break;
                }
            }
        }
        for o in &old {
            remove_any(o);
        }
        if result.is_ok() {
            self.committed = true;
            let mut guard = guard;
            guard.retain(|l| l.path != self.tmp);
        }
        result
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let mut guard = live();
        if let Some(i) = guard.iter().position(|l| l.path == self.tmp) {
            let l = guard.remove(i);
            remove_live(&l);
        } else {
            remove_any(&self.tmp);
        }
    }
}

/// Whether `inner` is `outer` or lies inside it (lexically, after making both absolute and
/// resolving what exists of them).
pub fn is_within(inner: &Path, outer: &Path) -> bool {
    fn absolute(p: &Path) -> PathBuf {
        if let Ok(c) = p.canonicalize() {
            return c;
        }
        let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        // Resolve the longest existing ancestor, keep the rest.
        let mut rest = Vec::new();
        let mut a = abs.as_path();
        while let Some(parent) = a.parent() {
            rest.push(a.file_name().map(|n| n.to_os_string()).unwrap_or_default());
            if let Ok(c) = parent.canonicalize() {
                let mut out = c;
                for r in rest.iter().rev() {
                    out.push(r);
                }
                return out;
            }
            a = parent;
        }
        abs
    }
    absolute(inner).starts_with(absolute(outer))
}

/// Checks that no field of a CSV text (header on line 1) is a non-finite number as Rust prints
/// them (`NaN`, `inf`, `-inf`); empty and non-numeric fields are fine. The error is the
/// (1-based) line and the column's header name.
pub fn check_csv_finite(text: &str) -> Result<(), (usize, String)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    for (n, line) in lines.enumerate() {
        for (c, field) in line.split(',').enumerate() {
            let f = field.trim().trim_start_matches(['+', '-']);
            if f.eq_ignore_ascii_case("nan")
                || f.eq_ignore_ascii_case("inf")
                || f.eq_ignore_ascii_case("infinity")
            {
                let col = header
                    .get(c)
                    .map_or(format!("#{}", c + 1), |h| h.to_string());
                return Err((n + 2, col));
            }
        }
    }
    Ok(())
}
