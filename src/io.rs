//! Outputs are written whole or not at all, and never collide with another run's.
//!
//! * [`write_atomic`] — one file: written to `.NAME.tmp-<pid>-<n>` beside the target, then
//!   renamed over it, so a reader sees the old file or the new one, never half of one.
//! * [`OutputDir`] — a directory of outputs: [`OutputDir::begin_as`] checks the location (before
//!   any work: an existing file in the way, a parent that is a file, `.`/`..`/a root, the home
//!   directory, a repository root, a directory holding the current one, and an existing
//!   directory holding anything gaitlab did not write — see [`foreign_entry`]) and creates a
//!   fresh, empty `.NAME.tmp-<pid>-<n>` beside the target; the run writes its files under
//!   [`OutputDir::path`]; [`OutputDir::commit`] marks every directory of the tree (a [`MARK`]
//!   file listing what gaitlab wrote there) and moves the whole directory into place, replacing
//!   an older one whole (no leftovers of an old run, no mix of two runs: whichever run commits
//!   last wins wholly). Dropped without a commit (an error, a panic) the temporary directory is
//!   removed, and so are the parent directories `begin` created.
//! * [`check_shared_files`] / [`mark_shared_files`] — single files gaitlab writes into a
//!   directory it shares with other outputs (`validate`'s `<root>/index.html`): refused where a
//!   file of that name exists that the directory's mark does not list.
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
//! let out = OutputDir::begin_as(Path::new("gait"), "optimize", false)?; // before the work
//! let results = expensive_work()?;                   // an error here leaves nothing behind
//! write_atomic(&out.path().join("gait.json"), json)?;
//! out.commit()?;                                     // gait/ is now wholly this run's
//! ```

use std::ffi::OsString;
use std::fmt::Write as _;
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

/// The mark file gaitlab writes into every output directory: a comment naming gaitlab's version
/// and the command, then the names of the entries gaitlab wrote there, one a line, sorted (no
/// date: outputs stay bit-identical from run to run).
pub const MARK: &str = ".gaitlab";
/// The first line of a mark starts so.
const MARK_HEAD: &str = "# Written by gaitlab";

/// The text of a mark for `entries` written by `command`.
fn mark_text(command: &str, entries: &[String]) -> String {
    let space = if command.is_empty() { "" } else { " " };
    let mut s = format!(
        "{MARK_HEAD} {} (`gaitlab{space}{command}`). gaitlab replaces or overwrites what is\n\
         # listed below (the entries it wrote here) and refuses to, without --force, while\n\
         # anything else is in this directory.\n",
        env!("CARGO_PKG_VERSION")
    );
    for e in entries {
        s.push_str(e);
        s.push('\n');
    }
    s
}

/// The names the mark in `dir` lists (`None`: no mark, or a file of that name that is not one).
fn read_mark(dir: &Path) -> Option<std::collections::BTreeSet<String>> {
    let path = dir.join(MARK);
    if !std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
        return None;
    }
    let text = std::fs::read_to_string(&path).ok()?;
    let mut lines = text.lines();
    if !lines.next()?.starts_with(MARK_HEAD) {
        return None;
    }
    Some(
        lines
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(String::from)
            .collect(),
    )
}

/// The entries of `dir` but its mark, sorted (`Err`: it cannot be read).
fn sorted_entries(dir: &Path) -> std::io::Result<Vec<OsString>> {
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let n = e?.file_name();
        if n != MARK {
            names.push(n);
        }
    }
    names.sort();
    Ok(names)
}

/// The first entry under `dir` that gaitlab did not write, in sorted depth-first order (so the
/// answer does not depend on the file system's order): an entry its directory's [`MARK`] does
/// not list, or one inside a listed directory that the subdirectory's mark does not list. An
/// unreadable directory counts as foreign itself. `None`: every entry is gaitlab's (an empty
/// directory too), so the directory may be replaced whole.
pub fn foreign_entry(dir: &Path) -> Option<PathBuf> {
    // Another run may move the directory aside and put its own in its place while this one
    // reads it, so the mark and the entries are read until the mark read before the entries
    // is the one read after them: both then come from one directory (a few attempts; without a
    // stable view the directory counts as foreign, and nothing is replaced).
    let mut view = None;
    for _ in 0..20 {
        let before = read_mark(dir);
        let names = match sorted_entries(dir) {
            Ok(names) => names,
            // Gone meanwhile (another run moved it aside): nothing of it is left to lose.
            Err(e) if e.kind() == ErrorKind::NotFound => return None,
            Err(_) => return Some(dir.to_path_buf()),
        };
        if read_mark(dir) == before {
            view = Some((before.unwrap_or_default(), names));
            break;
        }
    }
    let Some((listed, names)) = view else {
        return Some(dir.to_path_buf());
    };
    for n in names {
        let p = dir.join(&n);
        if !n.to_str().is_some_and(|n| listed.contains(n)) {
            return Some(p);
        }
        if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) {
            if let Some(f) = foreign_entry(&p) {
                return Some(f);
            }
        }
    }
    None
}

/// Writes a mark into `dir` and every directory under it, each listing its own entries.
fn write_marks(dir: &Path, command: &str) -> std::io::Result<()> {
    let names = sorted_entries(dir)?;
    let mut listed = Vec::with_capacity(names.len());
    for n in &names {
        let p = dir.join(n);
        if std::fs::symlink_metadata(&p)?.is_dir() {
            write_marks(&p, command)?;
        }
        listed.push(n.to_string_lossy().into_owned());
    }
    std::fs::write(dir.join(MARK), mark_text(command, &listed))
}

/// The refusal of a directory that holds `entry`, which gaitlab did not write.
fn foreign_error(dir: &Path, entry: &Path) -> WriteError {
    WriteError::location(
        dir,
        ErrorKind::AlreadyExists,
        format!(
            "holds {}, which gaitlab did not write (the directory's {MARK} mark does not list \
             it); gaitlab replaces only directories it wrote: move it away, choose another \
             output, or pass --force to replace the directory and everything in it",
            entry.display()
        ),
    )
}

/// Why `dir` may never be replaced, even with `--force`: the home directory, a repository root
/// (it holds `.git`), or a directory holding the current directory.
fn protected(dir: &Path) -> Option<&'static str> {
    let canon = dir.canonicalize().ok()?;
    let home = std::env::var_os("HOME").and_then(|h| Path::new(&h).canonicalize().ok());
    if home.is_some_and(|h| h == canon) {
        return Some("is the home directory");
    }
    if canon.parent().is_none() {
        return Some("is a root directory");
    }
    if std::fs::symlink_metadata(canon.join(".git")).is_ok() {
        return Some("is a repository root (it holds .git)");
    }
    if std::env::current_dir()
        .ok()
        .and_then(|c| c.canonicalize().ok())
        .is_some_and(|c| c.starts_with(&canon))
    {
        return Some("holds the current directory");
    }
    None
}

/// Checks, before any work, that the single files `names` may be written into `dir`, a
/// directory that other outputs share (`validate`'s report root): each is absent, or listed in
/// the directory's [`MARK`] (gaitlab wrote it), unless `force`.
pub fn check_shared_files(dir: &Path, names: &[&str], force: bool) -> Result<(), WriteError> {
    let listed = read_mark(dir).unwrap_or_default();
    for n in names {
        let p = dir.join(n);
        check_output_file(&p)?;
        if !force && std::fs::symlink_metadata(&p).is_ok() && !listed.contains(*n) {
            return Err(WriteError::location(
                &p,
                ErrorKind::AlreadyExists,
                format!(
                    "exists and gaitlab did not write it ({} has no {MARK} mark listing it): \
                     move it away, choose another output, or pass --force to overwrite it",
                    dir.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Adds `names` (files or directories gaitlab wrote into `dir`) to the directory's [`MARK`],
/// keeping the listed entries that still exist.
pub fn mark_shared_files(dir: &Path, names: &[&str], command: &str) -> Result<(), WriteError> {
    let mut listed = read_mark(dir).unwrap_or_default();
    listed.extend(names.iter().map(|n| n.to_string()));
    let listed: Vec<String> = listed
        .into_iter()
        .filter(|n| std::fs::symlink_metadata(dir.join(n)).is_ok())
        .collect();
    write_atomic(&dir.join(MARK), mark_text(command, &listed).as_bytes())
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

/// Checks a single-file output (`-o FILE`) before any work: [`check_output_file`], and an
/// existing file is refused unless `force`. A lone file carries no mark saying who wrote it, so
/// gaitlab cannot tell its own earlier output from a user's file of the same name and replaces
/// neither without being told.
pub fn check_new_file(path: &Path, force: bool) -> Result<(), WriteError> {
    check_output_file(path)?;
    if !force && std::fs::symlink_metadata(path).is_ok() {
        return Err(WriteError::location(
            path,
            ErrorKind::AlreadyExists,
            "exists; gaitlab does not replace a file it cannot tell it wrote: choose another -o, \
             move the file away, or pass --force to replace it"
                .into(),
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
    /// The command named in the marks.
    command: String,
    /// Replace a directory that holds entries gaitlab did not write.
    force: bool,
}

impl OutputDir {
    /// [`begin_as`](OutputDir::begin_as) without `--force`, for the main job (the command
    /// `gaitlab` alone).
    pub fn begin(target: &Path) -> Result<OutputDir, WriteError> {
        Self::begin_as(target, "", false)
    }

    /// Checks that `target` can become a directory (not an existing file, no parent that is a
    /// file, not `.`/`..`/a root; not the home directory, a repository root or a directory
    /// holding the current one, even with `force`) and, unless `force`, that an existing
    /// directory there holds nothing gaitlab did not write ([`foreign_entry`]); removes stale
    /// temporaries of dead processes beside it, and creates the empty temporary directory
    /// `.NAME.tmp-<pid>-<n>` (and the missing parents). `command` (`optimize`, ...; empty for the main job) is named in the marks. Call
    /// it before the work, so a bad location fails at once.
    pub fn begin_as(target: &Path, command: &str, force: bool) -> Result<OutputDir, WriteError> {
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
            if let Some(why) = protected(target) {
                return Err(WriteError::location(
                    target,
                    ErrorKind::PermissionDenied,
                    format!("{why}; gaitlab never replaces it (not even with --force): choose another output"),
                ));
            }
            if !force {
                if let Some(entry) = foreign_entry(target) {
                    return Err(foreign_error(target, &entry));
                }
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
            command: command.to_string(),
            force,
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

    /// Marks every directory of the tree ([`MARK`]: what gaitlab wrote there) and moves the
    /// directory into place, replacing an existing directory whole (it is moved aside, then
    /// removed) — unless, without `force`, a file gaitlab did not write appeared in it during the
    /// run. Concurrent commits to the same target each replace it whole; the last one stays.
    /// Returns the target.
    pub fn commit(mut self) -> Result<PathBuf, WriteError> {
        let err = |e| WriteError::new(&self.target, e);
        write_marks(&self.tmp, &self.command).map_err(err)?;
        if !self.force && std::fs::metadata(&self.target).is_ok_and(|m| m.is_dir()) {
            if let Some(entry) = foreign_entry(&self.target) {
                return Err(foreign_error(&self.target, &entry));
            }
        }
        let guard = live(); // the interrupt handler waits for a commit in progress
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
                // Another run put its directory there in the meantime (it may be gone again
                // by now): move it aside again.
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::DirectoryNotEmpty | ErrorKind::AlreadyExists
                    ) || std::fs::symlink_metadata(&self.target).is_ok() =>
                {
                    continue
                }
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
    // Every non-finite spelling has an `n` or an `i`; a body without either letter is finite
    // (one pass over the bytes, where splitting into fields is several times slower).
    let body = text.find('\n').map_or("", |k| &text[k..]);
    if !body.bytes().any(|b| matches!(b | 0x20, b'n' | b'i')) {
        return Ok(());
    }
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

/// A CSV text of numbers: the header, then one record per row, every value with 17
/// significant digits in exponent notation (`{:.17e}`: reads back as the same `f64`), written
/// by `csv::Writer`.
pub fn float_csv<R: AsRef<[f64]>>(header: &[String], rows: impl IntoIterator<Item = R>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut field = String::with_capacity(32);
    // Writing into a Vec cannot fail; the fields are numbers and plain names (never quoted).
    let _ = w.write_record(header);
    for row in rows {
        for v in row.as_ref() {
            field.clear();
            let _ = write!(field, "{v:.17e}");
            let _ = w.write_field(&field);
        }
        let _ = w.write_record(None::<&[u8]>);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}
