"""Errors as Python exceptions with the CLI's messages; progress callbacks; Ctrl-C."""

import _thread
import signal
import threading
import time

import numpy as np
import pytest

import gaitlab


def test_input_errors_carry_the_clis_messages(robot, cli, tmp_path):
    with pytest.raises(gaitlab.InputError) as e:
        gaitlab.optimize(robot, constraints="nope")
    r = cli("optimize", "--constraints", "nope", "-o", tmp_path / "x", check=False)
    assert r.returncode == 2
    assert str(e.value).split(": ", 1)[1] in r.stderr
    with pytest.raises(gaitlab.InputError, match="speed"):
        gaitlab.optimize(robot, speed=-1.0)
    with pytest.raises(gaitlab.InputError, match="ts_bounds: only with ts=\"free\""):
        gaitlab.optimize(robot, ts=0.58, ts_bounds=(0.3, 1.0))
    with pytest.raises(gaitlab.InputError, match="start: expected shape"):
        gaitlab.optimize(robot, start=np.zeros(42))
    with pytest.raises(gaitlab.InputError, match="nothing.toml: cannot read"):
        gaitlab.Robot.load(tmp_path / "nothing.toml")
    assert issubclass(gaitlab.InputError, ValueError)


def test_solver_error_carries_the_status_and_the_plan(robot):
    # One SQP round on the grid only: the dense check still finds violations (the CLI's exit 7).
    with pytest.raises(gaitlab.SolverError) as e:
        gaitlab.optimize(robot, refinement_rounds=0)
    assert e.value.exit_code == 7 and "between the grid points" in e.value.status
    assert e.value.plan.criterion > 0 and not e.value.plan.feasible
    p = gaitlab.optimize(robot, refinement_rounds=0, check=False)
    assert p.exit_code == 7


def test_progress_is_called_and_its_exception_stops_the_solve(robot):
    seen = []
    gaitlab.optimize(robot, progress=lambda *a: seen.append(a))
    assert len(seen) > 10 and all(len(a) == 4 for a in seen)
    assert [a[0] for a in seen[:3]] == [0, 1, 2] or seen[0][0] in (0, 1)

    class Stop(Exception):
        pass

    def stop(it, *_):
        if it >= 3:
            raise Stop()

    with pytest.raises(Stop):
        gaitlab.optimize(robot, progress=stop)


@pytest.fixture
def sigint_handled():
    # A process started in the background of a non-interactive shell (a CI job) inherits
    # SIGINT ignored, and `_thread.interrupt_main` then does nothing: put Python's own handler
    # back for the test.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


@pytest.mark.usefixtures("sigint_handled")
def test_keyboard_interrupt_stops_a_long_call(robot):
    # Ctrl-C while the solve runs without the GIL: the signal is seen at the next iteration.
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            gaitlab.sweep(robot, [0.3, 0.35, 0.4, 0.45, 0.5])
    finally:
        timer.cancel()
    # The extension is still usable afterwards.
    assert gaitlab.optimize(robot).status == "optimal"


@pytest.mark.usefixtures("sigint_handled")
def test_keyboard_interrupt_reaches_a_sweeps_worker_threads(robot):
    # Ctrl-C part way through a sweep (5–7 s here), while it plans on worker threads
    # and the calling thread only waits: Python sees signals on the main thread alone, so the
    # call must look for them there, not only in the workers' callbacks.
    timer = threading.Timer(2.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            gaitlab.sweep(robot, [0.3, 0.35, 0.4, 0.45, 0.5])
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 4.5, "the interrupt waited for the sweep to end"
    assert gaitlab.optimize(robot).status == "optimal"
