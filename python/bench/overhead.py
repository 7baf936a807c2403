"""Python overhead of the bindings (a plain timed script, not a test; numbers go to the README).

1. Batched inverse dynamics on 10^5 states: Robot.inverse_dynamics (array checks, copies, the
   NumPy outputs) against the same Rust loop timed inside the extension on the same arrays
   (gaitlab._gaitlab.rust_loop_seconds: outputs preallocated, no Python in between).
2. One state per call: Robot.inverse_dynamics against Pinocchio's Python rnea on the URDF
   gaitlab exports (the same robot, fixed stance foot), on this machine.

Run: python python/bench/overhead.py [--n 100000] [--repeats 7]
Each figure is the fastest of `repeats` runs (the least disturbed by other jobs).
"""

import argparse
import time

import numpy as np

import gaitlab
from gaitlab import _gaitlab

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=100_000)
ap.add_argument("--repeats", type=int, default=7)
ap.add_argument("--single", type=int, default=20_000, help="single-state calls per run")
a = ap.parse_args()

robot = gaitlab.Robot.spejbl()
rng = np.random.default_rng(0)
q, dq, ddq = (rng.uniform(-1, 1, (a.n, 12)), rng.uniform(-3, 3, (a.n, 12)), rng.uniform(-20, 20, (a.n, 12)))


def best(f, repeats):
    t = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - t0)
    return t


robot.inverse_dynamics(q[:100], dq[:100], ddq[:100])
t_py = best(lambda: robot.inverse_dynamics(q, dq, ddq), a.repeats)
t_rs = _gaitlab.rust_loop_seconds(robot, q, dq, ddq, a.repeats)
print(f"batched inverse dynamics, {a.n} states: Python {t_py * 1e3:.2f} ms, Rust loop {t_rs * 1e3:.2f} ms, "
      f"overhead {100 * (t_py / t_rs - 1):+.1f} % ({t_py / a.n * 1e9:.0f} vs {t_rs / a.n * 1e9:.0f} ns/state)")

k = a.single
q1, dq1, ddq1 = q[0].copy(), dq[0].copy(), ddq[0].copy()


def gl_single():
    for _ in range(k):
        robot.inverse_dynamics(q1, dq1, ddq1)


t_gl = best(gl_single, a.repeats) / k
line = f"single state per call: gaitlab {t_gl * 1e6:.2f} µs (the Rust call alone {t_rs / a.n * 1e6:.2f} µs)"
try:
    import pinocchio as pin

    model = pin.buildModelFromXML(robot.to_urdf())
    model.gravity.linear = np.array([-robot.summary()["gravity"], 0.0, 0.0])
    data = model.createData()
    tau_pin = pin.rnea(model, data, q1, dq1, ddq1)
    tau_gl, _, _ = robot.inverse_dynamics(q1, dq1, ddq1)
    assert np.abs(tau_pin - tau_gl).max() < 1e-9 * np.abs(tau_gl).max(), (tau_pin, tau_gl)

    def pin_single():
        for _ in range(k):
            pin.rnea(model, data, q1, dq1, ddq1)

    t_pin = best(pin_single, a.repeats) / k
    line += f"; Pinocchio {pin.__version__} rnea {t_pin * 1e6:.2f} µs (same torques to {np.abs(tau_pin - tau_gl).max():.1e} N·m)"
except ImportError:
    line += "; Pinocchio not installed (pip install pin)"
print(line)
