#!/usr/bin/env python3
"""Cross-check of `gaitlab import` against Pinocchio on a real URDF (by hand; NOT run by CI).

    python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin example-robot-data
    cargo build --release
    /tmp/pin/bin/python tests/pinocchio_import_check.py [URDF RIGHT_SOLE LEFT_SOLE [SOLE]]

Defaults: example-robot-data's Talos (talos_reduced.urdf, 90.3 kg, 32 joints), the sole frame
links right_sole_link / left_sole_link, a 0.13 × 0.21 m sole (--sole 0.13,0.21).

1. gaitlab: `gaitlab import URDF --right-foot RIGHT_SOLE --left-foot LEFT_SOLE --sole SOLE
   --symmetrize`, then `gaitlab dynamics` on random states (q, q̇, q̈ of the twelve leg joints):
   torques and the stance reaction (ground on the right foot, R0 axes, moment about R0).
2. Pinocchio on the same URDF with a free-flyer root: every joint but the twelve locked at 0
   (buildReducedModel), the same symmetrisation (each leg body's spatial inertia averaged with
   the mirror image of its partner's, the pelvis body with its own, in the root frame whose
   xz-plane is the sagittal plane), the right sole frame held at rest (base velocity and
   acceleration from the sole's Jacobian), gravity 9.81 along minus the sole normal. The joint
   torques are RNEA's minus J_soleᵀ λ, with λ the sole wrench that balances the base rows;
   λ (sole frame, about its origin = R0's origin) is the stance reaction.
Prints the largest relative differences; exits non-zero if any exceeds 1e-9.
"""
import csv
import io
import os
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

here = os.path.dirname(os.path.abspath(__file__))
gaitlab = os.path.join(here, "..", "target", "release", "gaitlab")
if len(sys.argv) > 1:
    urdf, right, left = sys.argv[1:4]
    sole = sys.argv[4] if len(sys.argv) > 4 else None
else:
    # example-robot-data installs its robots under the cmeel prefix of site-packages.
    d = next(os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
             for p in sys.path
             if os.path.isdir(os.path.join(p, "cmeel.prefix", "share", "example-robot-data")))
    urdf = os.path.join(d, "talos_data", "robots", "talos_reduced.urdf")
    right, left, sole = "right_sole_link", "left_sole_link", "0.13,0.21"

tmp = tempfile.mkdtemp()
robot_toml = os.path.join(tmp, "robot.toml")
cmd = [gaitlab, "-q", "import", urdf, "--right-foot", right, "--left-foot", left,
       "--symmetrize", "-o", robot_toml]
if sole:
    cmd += ["--sole", sole]
subprocess.run(cmd, check=True)
import tomllib
rf = tomllib.load(open(robot_toml, "rb"))
joints = [j["name"] for j in rf["joint"]]

rng = np.random.default_rng(7)
n = 20
states = [(rng.uniform(-0.5, 0.5, 12), rng.uniform(-2, 2, 12), rng.uniform(-10, 10, 12)) for _ in range(n)]
hdr = [f"{p}{k}" for p in ("q", "dq", "ddq") for k in range(1, 13)]
buf = io.StringIO()
w = csv.writer(buf)
w.writerow(hdr)
for s in states:
    w.writerow([repr(float(x)) for x in np.concatenate(s)])
states_csv = os.path.join(tmp, "states.csv")
open(states_csv, "w").write(buf.getvalue())
out = subprocess.run([gaitlab, "dynamics", "--robot", robot_toml, "--input", states_csv],
                     check=True, capture_output=True, text=True).stdout
rows = list(csv.DictReader(io.StringIO(out)))

# Pinocchio: free-flyer model, everything but the twelve locked at 0.
full = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
lock = [i for i in range(2, full.njoints) if full.names[i] not in joints]
model = pin.buildReducedModel(full, lock, pin.neutral(full))
data = model.createData()
jid = {name: model.getJointId(name) for name in joints}
assert all(model.names[i] in joints for i in range(2, model.njoints)), model.names

# Symmetrisation in the root frame (sagittal plane y = 0), at the zero configuration.
q0 = pin.neutral(model)
pin.forwardKinematics(model, data, q0)
S = np.diag([1.0, -1.0, 1.0])


def world_inertia(i):
    return data.oMi[i].act(model.inertias[i])


def mirrored(I):
    return pin.Inertia(I.mass, S @ I.lever, S @ I.inertia @ S)


def mean(a, b):
    m = 0.5 * (a.mass + b.mass)
    h = 0.5 * (a.mass * a.lever + b.mass * b.lever)
    # Rotational inertia about the root origin, averaged, then back about the COM.
    def about_origin(I):
        c = I.lever
        return I.inertia + I.mass * (c @ c * np.eye(3) - np.outer(c, c))
    io_ = 0.5 * (about_origin(a) + about_origin(b))
    c = h / m
    return pin.Inertia(m, c, io_ - m * (c @ c * np.eye(3) - np.outer(c, c)))


new = {}
for k in range(6):
    a, b = jid[joints[11 - k]], jid[joints[k]]  # left joint, right joint (their child bodies)
    avg = mean(world_inertia(a), mirrored(world_inertia(b)))
    new[a], new[b] = avg, mirrored(avg)
new[1] = mean(world_inertia(1), mirrored(world_inertia(1)))
for i, I in new.items():
    model.inertias[i] = data.oMi[i].actInv(I)
data = model.createData()

fid = model.getFrameId(right)
worst = {"tau": 0.0, "reaction_force": 0.0, "reaction_moment": 0.0}
for (q, dq, ddq), row in zip(states, rows):
    qp = pin.neutral(model)
    vp = np.zeros(model.nv)
    ap = np.zeros(model.nv)
    for k, name in enumerate(joints):
        j = model.joints[jid[name]]
        qp[j.idx_q], vp[j.idx_v], ap[j.idx_v] = q[k], dq[k], ddq[k]
    pin.forwardKinematics(model, data, qp)
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)
    # Base velocity keeping the sole at rest, then the base acceleration (drift with a_base = 0).
    vp[:6] = -np.linalg.solve(J[:, :6], J[:, 6:] @ vp[6:])
    pin.forwardKinematics(model, data, qp, vp, ap)
    drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL).vector
    ap[:6] = -np.linalg.solve(J[:, :6], drift)
    up = data.oMf[fid].rotation[:, 2]
    model.gravity = pin.Motion(np.concatenate([-9.81 * up, np.zeros(3)]))
    tau = pin.rnea(model, data, qp, vp, ap)
    lam = np.linalg.solve(J[:, :6].T, tau[:6])  # [force; moment] on the sole, sole frame
    tj = tau[6:] - J[:, 6:].T @ lam
    got = np.array([tj[model.joints[jid[name]].idx_v - 6] for name in joints])
    ref = np.array([float(row[f"tau{k}"]) for k in range(1, 13)])
    worst["tau"] = max(worst["tau"], np.abs(got - ref).max() / np.abs(ref).max())
    # R0 axes: x0 = z_sole, y0 = -y_sole, z0 = x_sole; origin at the sole frame's origin.
    P = np.array([[0, 0, 1], [0, -1, 0], [1, 0, 0]], dtype=float)
    f, m = P @ lam[:3], P @ lam[3:]
    fr = np.array([float(row[k]) for k in ("fx", "fy", "fz")])
    mr = np.array([float(row[k]) for k in ("mx", "my", "mz")])
    worst["reaction_force"] = max(worst["reaction_force"], np.linalg.norm(f - fr) / np.linalg.norm(fr))
    worst["reaction_moment"] = max(worst["reaction_moment"], np.linalg.norm(m - mr) / max(1e-3, np.linalg.norm(mr)))

print(f"pinocchio {pin.__version__}, {os.path.basename(urdf)}, {n} random states, "
      f"{len(lock)} joints locked, symmetrised")
for k, v in worst.items():
    print(f"  max relative difference, {k}: {v:.2e}")
sys.exit(0 if max(worst.values()) < 1e-9 else 1)
