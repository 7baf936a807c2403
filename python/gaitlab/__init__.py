"""gaitlab from Python: optimal cyclic gaits for a 3D flat-footed biped and their validation.

Thin bindings of the Rust library (no second implementation): every array is a float64
NumPy array, batched where it matters, and long calls release the GIL.

>>> import gaitlab
>>> robot = gaitlab.Robot.spejbl()
>>> tau, wrench, cop = robot.inverse_dynamics(q, dq, ddq)      # N×12 in, N×12 / N×6 / N×2 out
>>> plan = gaitlab.optimize(robot)                             # gaitlab optimize
>>> plan.criterion, plan.step_length, plan.speed
>>> rep = gaitlab.replay(plan, half_steps=10)                  # gaitlab replay (rapier)
>>> rep.metrics["normal_force_rms_frac_weight"]

`gaitlab.mujoco` (needs `pip install mujoco`) replays a plan in MuJoCo with the same
controller and judges it with `gaitlab.compare`, the comparison the rapier replay uses.

Errors: `InputError` (a ValueError: bad input, the CLI's exit 2, naming the file or argument,
the field and the problem) and `SolverError` (the planner's status, `.status`, `.exit_code`,
`.plan`). Ctrl-C stops a long call with KeyboardInterrupt, writing nothing.
"""

from ._gaitlab import (  # noqa: F401
    InputError,
    Plan,
    Replay,
    Robot,
    SolverError,
    __version__,
    compare,
    optimize,
    replay,
    run_point,
    study_merge,
    study_points,
    sweep,
)
from ._gaitlab import harness_settings, metric_table  # noqa: F401
from . import _gaitlab


def validate(paths, out=None, progress=None, engines=("rapier",)):
    """Validation scenarios (gaitlab validate): one dict per scenario, with its verdicts and
    metrics; `out` writes the report there as the CLI writes it (a directory per scenario,
    `index.html`, `summary.md`; the same library call, `gaitlab::suite::run_loaded`). `engines=("rapier", "mujoco")` also
    replays each scenario's plan in MuJoCo and judges it with the same comparison (see
    `gaitlab.mujoco.validate`; needs `pip install mujoco`): each dict gains `engines`, and
    `gaitlab.mujoco.three_way_table(result)` sets the model against both simulators."""
    engines = tuple(engines)
    unknown = [e for e in engines if e not in ("rapier", "mujoco")]
    if unknown or "rapier" not in engines:
        raise InputError(f"engines: expected ('rapier',) or ('rapier', 'mujoco'), got {engines!r}")
    paths = list(paths)
    if "mujoco" in engines:
        from . import mujoco

        return mujoco.validate(paths, out=out, progress=progress)
    return _gaitlab.validate(paths, out, progress)


__all__ = [
    "InputError",
    "Plan",
    "Replay",
    "Robot",
    "SolverError",
    "compare",
    "harness_settings",
    "metric_table",
    "optimize",
    "replay",
    "run_point",
    "study_merge",
    "study_points",
    "sweep",
    "validate",
]
