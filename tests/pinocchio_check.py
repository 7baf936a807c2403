#!/usr/bin/env python3
"""Cross-check of gaitlab's URDF export against Pinocchio (by hand; NOT run by the test suite).

    pip install pin numpy
    cargo test --release --test urdf -- --ignored write_pinocchio_fixture
    python3 tests/pinocchio_check.py [target/pinocchio-check]

Loads target/pinocchio-check/spejbl.urdf with Pinocchio (fixed base = the stance foot, gravity
(-9.81, 0, 0) in R0) and compares, on the random states of cases.json written by gaitlab:
  * pinocchio.rnea joint torques with gaitlab's inverse_dynamics(..).tau,
  * the stance-foot reaction (ground on foot, R0 axes, moment about the origin of R0) with
    gaitlab's .reaction: the wrench transmitted through joint 1 plus the root link's own
    inertial wrench (Pinocchio keeps the fixed root link's inertia in model.inertias[0]),
  * pinocchio.crba with gaitlab::dynamics::crba.
Prints the largest relative differences; exits non-zero if any exceeds 1e-9.
"""
import json
import sys

import numpy as np
import pinocchio as pin

d = sys.argv[1] if len(sys.argv) > 1 else "target/pinocchio-check"
model = pin.buildModelFromUrdf(f"{d}/spejbl.urdf")
data = model.createData()
doc = json.load(open(f"{d}/cases.json"))
model.gravity = pin.Motion(np.array(doc["gravity"]), np.zeros(3))
names = [model.names[i] for i in range(1, model.njoints)]
assert names == doc["joints"], (names, doc["joints"])
assert model.nq == 12 and model.nv == 12

root = model.inertias[0]
worst = {"tau": 0.0, "force": 0.0, "moment": 0.0, "mass_matrix": 0.0}
for c in doc["cases"]:
    q, dq, ddq = (np.array(c[k]) for k in ("q", "dq", "ddq"))
    tau = pin.rnea(model, data, q, dq, ddq)
    tau_ref = np.array(c["tau"])
    scale = max(1e-3, np.abs(tau_ref).max())
    worst["tau"] = max(worst["tau"], np.abs(tau - tau_ref).max() / scale)
    # Wrench of the root on joint 1's subtree, in the root frame, plus the root link at rest
    # under gravity (spatial acceleration -g).
    f1 = data.liMi[1].act(data.f[1])
    f0 = root * pin.Motion(-model.gravity.linear, np.zeros(3))
    w = f1 + f0
    fr, mr = np.array(c["reaction_force"]), np.array(c["reaction_moment"])
    worst["force"] = max(worst["force"], np.linalg.norm(w.linear - fr) / max(1e-3, np.linalg.norm(fr)))
    worst["moment"] = max(worst["moment"], np.linalg.norm(w.angular - mr) / max(1e-3, np.linalg.norm(mr)))
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    m_ref = np.array(c["mass_matrix"])
    worst["mass_matrix"] = max(worst["mass_matrix"], np.abs(m - m_ref).max() / np.abs(m_ref).max())

print(f"pinocchio {pin.__version__}, {len(doc['cases'])} random states")
for k, v in worst.items():
    print(f"  max relative difference, {k}: {v:.2e}")
sys.exit(0 if max(worst.values()) < 1e-9 else 1)
