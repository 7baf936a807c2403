"""The nominal scenario three ways: the model (the plan), rapier and MuJoCo, per metric.

Plans the default SPEJBL gait, replays it ten half steps in rapier (gaitlab.replay, dt = 1 ms,
the harness defaults) and in MuJoCo (gaitlab.mujoco.replay, dt = 0.05 ms, the same controller
and passive impact windows), judges both with gaitlab's comparison (gaitlab.compare), and
prints a Markdown table. Where both simulators agree with each other and not with the model,
that is the model's error; where they differ, that is the simulators' floor.

Run: python python/bench/three_way.py [--half-steps 10] [--json out.json]
"""

import argparse
import json
import time

import numpy as np

import gaitlab
import gaitlab.mujoco as gm

ap = argparse.ArgumentParser()
ap.add_argument("--half-steps", type=int, default=10)
ap.add_argument("--mujoco-dt", type=float, default=5e-5)
ap.add_argument("--json")
a = ap.parse_args()

robot = gaitlab.Robot.spejbl()
plan = gaitlab.optimize(robot)
t0 = time.perf_counter()
rap = gaitlab.replay(plan, half_steps=a.half_steps)
t_rap = time.perf_counter() - t0
mj = gm.replay(plan, half_steps=a.half_steps, dt=a.mujoco_dt)

rows = [
    ("half steps walked", "half_steps_completed", "{:.0f}"),
    ("stance normal force, sim vs plan (RMS, fraction of m·g)", "plan_normal_force_rms_frac_weight", "{:.2e}"),
    ("stance normal force, sim vs model on the sim's motion, rigid foot", "normal_force_rms_frac_weight", "{:.2e}"),
    ("… the same, stance foot's measured motion as base", "mb_normal_force_rms_frac_weight", "{:.2e}"),
    ("tangential force vs model (RMS, fraction of m·g)", "tangential_force_rms_frac_weight", "{:.2e}"),
    ("CoP, sim vs plan (RMS, mm)", "plan_cop_rms_mm", "{:.3f}"),
    ("CoP, sim vs model, rigid foot (RMS, mm)", "cop_rms_mm", "{:.2f}"),
    ("CoP, sim vs model, measured base motion (RMS, mm)", "mb_cop_rms_mm", "{:.3f}"),
    ("joint torques vs model, measured base motion (RMS, N·m)", "mb_torque_rms_nm", "{:.2e}"),
    ("impact velocity jump vs impact map (worst relative error)", "impact_velocity_jump_rel_err", "{:.3f}"),
    ("impact impulse vs impact map (worst relative error)", "impact_impulse_rel_err", "{:.3f}"),
    ("impact velocity jump vs the plan's (worst relative error)", "plan_impact_velocity_jump_rel_err", "{:.3f}"),
    ("tracking error (RMS, rad)", "tracking_rms_rad", "{:.2e}"),
    ("stance slip (max, mm)", "stance_slip_max_mm", "{:.2f}"),
    ("stance tilt (max, °)", "stance_tilt_max_deg", "{:.2f}"),
]
fmt = lambda f, v: "—" if v is None else f.format(v)  # noqa: E731
print(f"| metric (nominal gait, {a.half_steps} half steps) | rapier (dt 1 ms) | MuJoCo {gm._mj.__version__} (dt {a.mujoco_dt * 1e3:g} ms) |")
print("|---|---|---|")
for name, key, f in rows:
    print(f"| {name} | {fmt(f, rap.metrics[key])} | {fmt(f, mj.metrics[key])} |")
print(f"\nwall time: rapier {t_rap:.1f} s, MuJoCo (Python loop) {mj.seconds:.1f} s; fell: rapier {rap.fell}, MuJoCo {mj.fell} {mj.fall_reason or ''}")
if a.json:
    json.dump({"rapier": rap.metrics, "mujoco": mj.metrics, "mujoco_seconds": mj.seconds}, open(a.json, "w"), indent=1)
