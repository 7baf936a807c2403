#!/usr/bin/env python3
"""Writes the Pinocchio fixtures that `tests/pinocchio_fixtures.rs` compares gaitlab with (in CI,
without Python). Regenerate (from the repository root):

    python3 -m venv /work/venv-refs && /work/venv-refs/bin/pip install pin==4.1.0 example-robot-data==6.0.0 numpy
    cargo build --release
    /work/venv-refs/bin/python tests/pinocchio_fixtures.py

Writes tests/fixtures/pinocchio/{spejbl,humanoid,g1}.json and g1.toml (`gaitlab import` of
example-robot-data's Unitree G1, g1_29dof_rev_1_0.urdf, BSD-3-Clause, with --symmetrize; the URDF
itself is not kept). Not Talos: example-robot-data's talos_*.urdf files carry a Creative Commons
BY-NC-ND 3.0 notice, which does not allow committing a derived robot file.

For each robot, 50 random states (seeded: q ∈ ±0.5 rad, q̇ ∈ ±2 rad/s, q̈ ∈ ±10 rad/s²), and two
independent routes into Pinocchio:

* "export": gaitlab's own URDF of the robot (`gaitlab urdf`, root link = stance foot = R0, x0 up)
  loaded with a free-flyer root at the identity placement. Pinocchio's free-flyer velocity is
  [linear velocity of the root's origin, angular velocity], root axes: exactly gaitlab's
  V = [⁰V₀, ⁰ω₀, q̇] of eq. (4). With the root at rest, pinocchio.rnea's first six entries are the
  wrench the ground exerts on the stance foot (R0 axes, moment about O₀) and the last twelve the
  joint torques (eq. 1). pinocchio.crba is the 18×18 D of eq. (4) (first 10 states). The impact
  map (eq. 11–13) is a KKT solve built from Pinocchio's M and the 6×18 LOCAL Jacobian J of the
  sole13 frame (R13): [M −Jᵀ; J 0] [V⁺; Λ] = [M V⁻; 0], V⁻ = [0, 0, q̇]; Λ (ground on the landing
  foot, R13 axes, about O₁₃) is rotated to R0 axes. It is checked against
  pinocchio.impulseDynamics (restitution 0) here.
* "urdf" (humanoid and G1 only): the robot's original URDF (scenarios/robots/humanoid.urdf;
  g1_29dof_rev_1_0.urdf), as tests/pinocchio_import_check.py does it: free-flyer at the pelvis, every
  joint but the twelve locked at 0, the same symmetrisation as --symmetrize, the right sole held
  at rest, gravity along minus the sole normal; torques and the stance reaction (R0 axes, about
  R0's origin, on the sole below the ankle). This checks `gaitlab import` as well as the dynamics.

Numbers are written in Python's shortest round-trip form (at most 17 significant digits; read
back exactly).
"""
import json
import os
import subprocess
import sys
import tempfile
import tomllib

import numpy as np
import pinocchio as pin

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.normpath(os.path.join(here, ".."))
gaitlab = os.path.join(root, "target", "release", "gaitlab")
out_dir = os.path.join(here, "fixtures", "pinocchio")
os.makedirs(out_dir, exist_ok=True)
tmp = tempfile.mkdtemp()
N_STATES, N_MASS = 50, 10


def erd_dir():
    # example-robot-data installs its robots under the cmeel prefix of site-packages.
    return next(os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
                for p in sys.path
                if os.path.isdir(os.path.join(p, "cmeel.prefix", "share", "example-robot-data")))


def states(seed):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-0.5, 0.5, 12), rng.uniform(-2, 2, 12), rng.uniform(-10, 10, 12))
            for _ in range(N_STATES)]


def export_route(robot_toml, sts):
    urdf = os.path.join(tmp, "export.urdf")
    cmd = [gaitlab, "-q", "urdf", "-o", urdf] + (["--robot", robot_toml] if robot_toml else [])
    subprocess.run(cmd, check=True, cwd=root)
    text = open(urdf).read()
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    g = float(text.split("gravity in the root frame is (")[1].split(",")[0])
    model.gravity = pin.Motion(np.array([g, 0.0, 0.0]), np.zeros(3))
    assert model.nq == 19 and model.nv == 18
    joints = [model.names[i] for i in range(2, model.njoints)]
    fid = model.getFrameId("sole13")
    res = {"tau": [], "reaction": [], "mass_matrix": [], "impact": []}
    worst_kkt = 0.0
    for k, (q, dq, ddq) in enumerate(sts):
        qp = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], q])
        v = np.concatenate([np.zeros(6), dq])
        a = np.concatenate([np.zeros(6), ddq])
        t = pin.rnea(model, data, qp, v, a)
        res["tau"].append(t[6:])
        res["reaction"].append(t[:6])
        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        if k < N_MASS:
            res["mass_matrix"].append(m)
        # Impact: KKT of eq. (11)-(12) with Pinocchio's M and the sole13 Jacobian (LOCAL).
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)
        kkt = np.block([[m, -J.T], [J, np.zeros((6, 6))]])
        sol = np.linalg.solve(kkt, np.concatenate([m @ v, np.zeros(6)]))
        vp, lam = sol[:18], sol[18:]
        # Pinocchio's own impulse dynamics as a check of the KKT system.
        vp2 = pin.impulseDynamics(model, data, qp, v, J, 0.0, 0.0)
        worst_kkt = max(worst_kkt, np.abs(vp2 - vp).max() / np.abs(vp).max())
        r = data.oMf[fid].rotation
        res["impact"].append(np.concatenate([vp, r @ lam[:3], r @ lam[3:]]))
    assert worst_kkt < 1e-10, worst_kkt
    return joints, res, g, worst_kkt


def symmetrise(model, data, jid, joints):
    """--symmetrize in Pinocchio (tests/pinocchio_import_check.py): each leg body's spatial
    inertia averaged with the mirror image of its partner's, the pelvis with its own, in the root
    frame whose xz-plane is the sagittal plane, at the zero configuration."""
    pin.forwardKinematics(model, data, pin.neutral(model))
    S = np.diag([1.0, -1.0, 1.0])

    def world(i):
        return data.oMi[i].act(model.inertias[i])

    def mirrored(I):
        return pin.Inertia(I.mass, S @ I.lever, S @ I.inertia @ S)

    def about_origin(I):
        c = I.lever
        return I.inertia + I.mass * (c @ c * np.eye(3) - np.outer(c, c))

    def mean(a, b):
        m = 0.5 * (a.mass + b.mass)
        c = 0.5 * (a.mass * a.lever + b.mass * b.lever) / m
        io_ = 0.5 * (about_origin(a) + about_origin(b))
        return pin.Inertia(m, c, io_ - m * (c @ c * np.eye(3) - np.outer(c, c)))

    new = {}
    for k in range(6):
        a, b = jid[joints[11 - k]], jid[joints[k]]  # left joint, right joint (their child bodies)
        avg = mean(world(a), mirrored(world(b)))
        new[a], new[b] = avg, mirrored(avg)
    new[1] = mean(world(1), mirrored(world(1)))
    for i, I in new.items():
        model.inertias[i] = data.oMi[i].actInv(I)


def urdf_route(urdf, robot_toml, right, sole_offset, sts):
    joints = [j["name"] for j in tomllib.load(open(robot_toml, "rb"))["joint"]]
    full = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    lock = [i for i in range(2, full.njoints) if full.names[i] not in joints]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    jid = {name: model.getJointId(name) for name in joints}
    assert all(model.names[i] in joints for i in range(2, model.njoints)), model.names
    data = model.createData()
    symmetrise(model, data, jid, joints)
    # R0 on the right foot: its origin on the sole below the ankle, the foot's axes.
    parent = model.frames[model.getFrameId(right)]
    model.addFrame(pin.Frame("gaitlab_r0", parent.parentJoint, model.getFrameId(right),
                             parent.placement * pin.SE3(np.eye(3), np.array(sole_offset)),
                             pin.FrameType.OP_FRAME))
    data = model.createData()
    fid = model.getFrameId("gaitlab_r0")
    # R0 axes: x0 = z_sole (up), y0 = -y_sole, z0 = x_sole (forward).
    P = np.array([[0, 0, 1], [0, -1, 0], [1, 0, 0]], dtype=float)
    res = {"tau": [], "reaction": []}
    for q, dq, ddq in sts:
        qp, vp, ap = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)
        for k, name in enumerate(joints):
            j = model.joints[jid[name]]
            qp[j.idx_q], vp[j.idx_v], ap[j.idx_v] = q[k], dq[k], ddq[k]
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)
        # Base velocity keeping the sole at rest, then the base acceleration (drift, a_base = 0).
        vp[:6] = -np.linalg.solve(J[:, :6], J[:, 6:] @ vp[6:])
        pin.forwardKinematics(model, data, qp, vp, ap)
        drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL).vector
        ap[:6] = -np.linalg.solve(J[:, :6], drift)
        model.gravity = pin.Motion(np.concatenate([-9.81 * data.oMf[fid].rotation[:, 2], np.zeros(3)]))
        tau = pin.rnea(model, data, qp, vp, ap)
        lam = np.linalg.solve(J[:, :6].T, tau[:6])  # [force; moment] on the sole, sole frame
        tj = tau[6:] - J[:, 6:].T @ lam
        res["tau"].append(np.array([tj[model.joints[jid[n]].idx_v - 6] for n in joints]))
        res["reaction"].append(np.concatenate([P @ lam[:3], P @ lam[3:]]))
    return joints, res, len(lock)


def fmt(x):
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, list):
        return "[" + ",".join(fmt(v) for v in x) + "]"
    return repr(float(x))


def write(name, doc):
    lines = ["{"]
    items = list(doc.items())
    for i, (k, v) in enumerate(items):
        end = "," if i + 1 < len(items) else ""
        if isinstance(v, dict):
            lines.append(f'  "{k}": {{')
            sub = list(v.items())
            for j, (kk, vv) in enumerate(sub):
                e2 = "," if j + 1 < len(sub) else ""
                rows = ",\n      ".join(fmt(r) for r in vv)
                lines.append(f'    "{kk}": [\n      {rows}\n    ]{e2}')
            lines.append("  }" + end)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            rows = ",\n    ".join(json.dumps({kk: json.loads(fmt(vv)) for kk, vv in r.items()},
                                             separators=(",", ":")) for r in v)
            lines.append(f'  "{k}": [\n    {rows}\n  ]{end}')
        else:
            lines.append(f'  "{k}": {json.dumps(v)}{end}')
    lines.append("}")
    path = os.path.join(out_dir, f"{name}.json")
    open(path, "w").write("\n".join(lines) + "\n")
    json.load(open(path))  # well-formed
    return path


# Unitree G1: import it with gaitlab (the fixture robot file), through a link to example-robot-data's
# tree so that the file's header names relative paths.
g1_dir = os.path.join(erd_dir(), "g1_description")
g1_urdf = os.path.join(g1_dir, "urdf", "g1_29dof_rev_1_0.urdf")
os.symlink(g1_dir, os.path.join(tmp, "g1_description"))
subprocess.run([gaitlab, "-q", "import", "g1_description/urdf/g1_29dof_rev_1_0.urdf",
                "--right-foot", "right_ankle_roll_link", "--left-foot", "left_ankle_roll_link",
                "--symmetrize", "-o", "g1.toml"],
               check=True, cwd=tmp)
g1_toml = os.path.join(out_dir, "g1.toml")
open(g1_toml, "w").write(open(os.path.join(tmp, "g1.toml")).read())

robots = [
    # name, robot file (None: the embedded SPEJBL), original URDF, right sole frame, R0's origin
    # in that frame: on the sole plane below the ankle (humanoid: the lowest face of r_foot's
    # collision box, centre z -0.09, size z 0.02, so z = -0.10; G1: the lowest points of
    # right_ankle_roll_link's four collision spheres, centres z -0.03, radius 0.005).
    ("spejbl", None, None, None, None),
    ("humanoid", os.path.join(root, "scenarios", "robots", "humanoid.toml"),
     os.path.join(root, "scenarios", "robots", "humanoid.urdf"), "r_foot", [0.0, 0.0, -0.10]),
    ("g1", g1_toml, g1_urdf, "right_ankle_roll_link", [0.0, 0.0, -0.035]),
]
for seed, (name, toml_path, urdf, right, offset) in enumerate(robots, start=2024):
    sts = states(seed)
    joints, exp, g, worst_kkt = export_route(toml_path, sts)
    doc = {
        "pinocchio": pin.__version__,
        "robot": name,
        "robot_file": os.path.relpath(toml_path, root) if toml_path else "(embedded SPEJBL)",
        "gravity_r0": [g, 0.0, 0.0],
        "joints": joints,
        "seed": seed,
        "states": [{"q": q, "dq": dq, "ddq": ddq} for q, dq, ddq in sts],
        "export": {
            "tau": exp["tau"],
            "reaction": exp["reaction"],
            "mass_matrix": exp["mass_matrix"],
            "impact": exp["impact"],
        },
    }
    msg = f"{name}: export route, KKT vs impulseDynamics {worst_kkt:.1e}"
    if urdf:
        j2, res, nlock = urdf_route(urdf, toml_path, right, offset, sts)
        assert j2 == joints, (j2, joints)
        doc["urdf"] = {"tau": res["tau"], "reaction": res["reaction"]}
        msg += f"; URDF route, {nlock} joints locked"
    path = write(name, doc)
    print(f"{msg}; wrote {os.path.relpath(path, root)} ({os.path.getsize(path)} bytes)")
print(f"pinocchio {pin.__version__}")
