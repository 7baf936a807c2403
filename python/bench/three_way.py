"""Scenarios three ways: the model (or the plan), rapier and MuJoCo, per metric.

Runs each scenario with gaitlab.validate(..., engines=("rapier", "mujoco")): the scenario as
`gaitlab validate` runs it in rapier, and its plan replayed in MuJoCo (gaitlab.mujoco.replay,
dt = 0.05 ms by default, the same controller and passive impact windows), both judged by
gaitlab's comparison (gaitlab.compare). Prints gaitlab.mujoco.three_way_table for each: where
both simulators agree with each other and not with the model, that is the model's error; where
they differ, that is the simulators' floor.

Run: python python/bench/three_way.py [SCENARIO.toml ...] [--mujoco-dt 5e-5] [--json out.json]
(default: scenarios/nominal.toml of this checkout)
"""

import argparse
import json
import pathlib
import time

import gaitlab
import gaitlab.mujoco as gm

ROOT = pathlib.Path(__file__).resolve().parents[2]

ap = argparse.ArgumentParser()
ap.add_argument("scenarios", nargs="*", type=pathlib.Path, default=[ROOT / "scenarios" / "nominal.toml"])
ap.add_argument("--mujoco-dt", type=float, default=5e-5)
ap.add_argument("--json")
a = ap.parse_args()

t0 = time.perf_counter()
results = gm.validate(a.scenarios, dt=a.mujoco_dt)
for r in results:
    if "engines" not in r:
        print(f"{r['name']}: could not run: {r.get('error')}\n")
        continue
    print(gm.three_way_table(r))
    print(f"MuJoCo {gm._mj.__version__}; MuJoCo fell: {r['mujoco_fell']}\n")
print(f"wall time {time.perf_counter() - t0:.1f} s")
if a.json:
    json.dump([{k: r.get(k) for k in ("name", "engines", "mujoco_fell")} for r in results], open(a.json, "w"), indent=1)
