//! The gaitlab command line: parses arguments and calls the library (see [`cli`]).

/// Standard error that cannot be written (its reader gone: `gaitlab … 2>&1 | head`) must not
/// end the run: every message and progress line of the command line goes through this macro,
/// which shadows std's `eprintln!` in `cli` and ignores a failed write (std's panics).
macro_rules! eprintln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// Standard output shares standard error's pipe (`2>&1`) and that pipe's reader is gone: the
/// SIGPIPE handler has pointed both at /dev/null and the write that failed is ignored, as
/// [`eprintln!`]'s. (Standard output gone alone never returns here: the handler ends the
/// process quietly first.)
macro_rules! print {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// As [`print!`], with a newline.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

mod cli;

use clap::Parser;
use std::process::ExitCode;

/// SIGPIPE: a write into a pipe whose reader is gone. Standard output gone (`gaitlab … |
/// head`): the process ends quietly like any Unix filter (the default disposition, restored
/// and raised). Standard error gone: it is pointed at /dev/null, and so is standard output
/// when it is the same pipe (`2>&1`), so that the run goes on and writes its outputs; the
/// write that failed returns EPIPE, which [`eprintln!`] ignores.
#[cfg(unix)]
extern "C" fn on_sigpipe(_: libc::c_int) {
    // SAFETY: only async-signal-safe calls (poll, fstat, open, dup2, close, signal, raise) on
    // local values.
    unsafe {
        let broken = |fd: libc::c_int| {
            let mut p = libc::pollfd {
                fd,
                events: libc::POLLOUT,
                revents: 0,
            };
            libc::poll(&mut p, 1, 0) > 0 && p.revents & libc::POLLERR != 0
        };
        let id = |fd: libc::c_int| {
            let mut st: libc::stat = std::mem::zeroed();
            (libc::fstat(fd, &mut st) == 0).then_some((st.st_dev, st.st_ino))
        };
        if broken(2) {
            let same = id(1).is_some() && id(1) == id(2);
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null >= 0 {
                libc::dup2(null, 2);
                if same {
                    libc::dup2(null, 1);
                }
                if null > 2 {
                    libc::close(null);
                }
            }
        } else if broken(1) {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
            libc::raise(libc::SIGPIPE);
        }
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    // SAFETY: installing the handler before any thread starts; the handler only makes
    // async-signal-safe calls.
    unsafe {
        libc::signal(
            libc::SIGPIPE,
            on_sigpipe as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
    match cli::run(cli::Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            cli::report_error(&e);
            ExitCode::from(2)
        }
    }
}
