//! Python bindings of gaitlab (module `gaitlab._gaitlab`; the package `gaitlab` re-exports it).
//!
//! Thin: every computation is the Rust library's. Arrays are float64 NumPy arrays; long calls
//! release the GIL, the calling thread checks for signals while they run, and they call their
//! progress callback with the GIL re-acquired (a KeyboardInterrupt stops the call at its next
//! callback: the library is unwound out of, nothing is written).

mod arrays;
mod plan;
mod records;
mod robot;
mod study;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    gaitlab,
    InputError,
    PyValueError,
    "Bad input: the message names the file or argument, the field and the problem (the CLI's exit 2)."
);
create_exception!(
    gaitlab,
    SolverError,
    PyRuntimeError,
    "The planner did not reach a feasible optimum. Attributes: `status` (the CLI's status name), `exit_code` (the CLI's 3–7) and `plan` (the Plan at the solver's last point, or None)."
);

/// An InputError carrying a message.
pub(crate) fn input_err(msg: impl std::fmt::Display) -> PyErr {
    InputError::new_err(msg.to_string())
}

/// The error chain of a library error, as the CLI prints it ("a: b: c").
pub(crate) fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        src = c.source();
    }
    s
}

/// The payload a progress callback unwinds with when Python raised (KeyboardInterrupt, or an
/// exception of the callback itself); the exception waits in [`PENDING`] (a library worker
/// thread may be the one that unwinds, and `std::thread::scope` replaces its payload).
pub(crate) struct Raised;

/// The exception raised inside a detached computation, for [`detached`] to return.
static PENDING: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);

fn pending() -> std::sync::MutexGuard<'static, Option<PyErr>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// How often the calling thread looks for a signal while a detached computation runs.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// Runs `f` with the GIL released; an unwind from inside after a Python exception (see
/// [`callback`]) becomes that exception.
///
/// `f` runs on a thread of its own while the calling thread waits for it, looking for signals
/// every [`SIGNAL_POLL`]: Python handles signals on the main thread only, and the library may
/// compute on worker threads alone (a sweep's chains), whose callbacks could never see a
/// Ctrl-C. A signal's exception waits in [`PENDING`], and the computation unwinds at its next
/// [`callback`].
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let r = py.detach(|| {
        std::thread::scope(|s| {
            let (done, finished) = std::sync::mpsc::channel::<()>();
            let worker = s.spawn(move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
                let _ = done.send(());
                r
            });
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                finished.recv_timeout(SIGNAL_POLL)
            {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    pending().get_or_insert(e);
                }
            }
            worker.join().unwrap_or_else(Err)
        })
    });
    match r {
        // A signal seen after the computation's last callback still stops the call.
        Ok(v) => pending().take().map_or(Ok(v), Err),
        Err(payload) => match pending().take() {
            Some(e) => Err(e),
            None => std::panic::resume_unwind(payload),
        },
    }
}

/// Called from inside a detached computation: takes the GIL, checks for signals (Ctrl-C) and
/// calls the user's callback with the arguments `make` builds. If either raises (or another
/// thread of the computation already did), the computation is unwound out of — without the
/// panic hook's message on this thread — and [`detached`] returns the exception.
pub(crate) fn callback<A>(cb: Option<&Py<PyAny>>, make: impl FnOnce(Python<'_>) -> PyResult<A>)
where
    A: for<'py> pyo3::call::PyCallArgs<'py>,
{
    if pending().is_some() {
        std::panic::resume_unwind(Box::new(Raised));
    }
    let r = Python::attach(|py| -> PyResult<()> {
        py.check_signals()?;
        if let Some(cb) = cb {
            let args = make(py)?;
            cb.call1(py, args)?;
        }
        Ok(())
    });
    if let Err(e) = r {
        pending().get_or_insert(e);
        std::panic::resume_unwind(Box::new(Raised));
    }
}

#[pymodule]
fn _gaitlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<plan::PyReplay>()?;
    m.add_function(wrap_pyfunction!(plan::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(plan::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(plan::replay, m)?)?;
    m.add_function(wrap_pyfunction!(plan::validate, m)?)?;
    m.add_function(wrap_pyfunction!(plan::metric_table, m)?)?;
    m.add_function(wrap_pyfunction!(plan::harness_settings, m)?)?;
    m.add_function(wrap_pyfunction!(records::compare, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_points, m)?)?;
    m.add_function(wrap_pyfunction!(study::run_point, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_merge, m)?)?;
    m.add_function(wrap_pyfunction!(robot::rust_loop_seconds, m)?)?;
    Ok(())
}
