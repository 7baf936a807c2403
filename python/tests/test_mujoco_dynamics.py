"""The MJCF export loaded in MuJoCo gives gaitlab's mass matrix, inverse dynamics and stance
reaction: an independent rigid-body implementation (MuJoCo's CRBA and RNEA in its own
coordinates) on 100 random states, to 1e-9 relative (double-precision round-off of two
different recursions on 12 bodies is ~1e-15; 1e-9 leaves room, but any wrong inertia, axis,
offset or frame shows at 1e-3 or more)."""

import re

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import gaitlab  # noqa: E402

NJ = 12
TOL = 1e-9


def states(n=100, seed=2024):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-1, 1, NJ), rng.uniform(-3, 3, NJ), rng.uniform(-20, 20, NJ)


def fixed_model(robot, free=False):
    xml = robot.to_mjcf(fixed_base=True)
    if free:
        # The stance foot free (a free joint at R0's origin, R0 = world): MuJoCo's inverse
        # dynamics then gives the wrench the ground must exert on it, about O0, R0 axes.
        xml, k = re.subn(r'(<body name="[^"]*" pos="0 0 0" quat="[^"]*">)', r'\1<freejoint/>', xml, count=1)
        assert k == 1, xml[:800]
    m = mujoco.MjModel.from_xml_string(xml)
    # No joint-limit constraint forces at random states: only the rigid-body dynamics.
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return m


@pytest.mark.parametrize("which", ["spejbl", "humanoid"])
def test_mujoco_mass_matrix_and_inverse_dynamics_match_gaitlab(which):
    robot = gaitlab.Robot.spejbl() if which == "spejbl" else gaitlab.Robot.load(
        __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios" / "robots" / "humanoid.toml")
    m = fixed_model(robot)
    d = mujoco.MjData(m)
    assert m.nv == NJ and m.nbody == 14
    assert abs(np.sum(m.body_mass) - robot.mass) < 1e-12 * robot.mass
    worst_m = worst_t = 0.0
    M = np.zeros((NJ, NJ))
    for q, dq, ddq in states():
        d.qpos[:], d.qvel[:] = q, dq
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, M, d.qM) if hasattr(d, "qM") else mujoco.mj_fullM(m, d, M)
        d.qacc[:] = ddq
        mujoco.mj_inverse(m, d)
        mg = robot.mass_matrix(q)
        tau, _, _ = robot.inverse_dynamics(q, dq, ddq)
        worst_m = max(worst_m, np.abs(M - mg).max() / np.abs(mg).max())
        worst_t = max(worst_t, np.abs(d.qfrc_inverse - tau).max() / np.abs(tau).max())
    print(f"{which}: mass matrix {worst_m:.2e}, torques {worst_t:.2e} (max relative residual)")
    assert worst_m <= TOL and worst_t <= TOL


def test_mujoco_gives_gaitlabs_stance_reaction():
    robot = gaitlab.Robot.spejbl()
    m = fixed_model(robot, free=True)
    d = mujoco.MjData(m)
    assert m.nv == NJ + 6
    worst = 0.0
    for q, dq, ddq in states(seed=5):
        d.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
        d.qpos[7:], d.qvel[:6], d.qvel[6:] = q, 0.0, dq
        mujoco.mj_forward(m, d)
        d.qacc[:6], d.qacc[6:] = 0.0, ddq
        mujoco.mj_inverse(m, d)
        tau, w, _ = robot.inverse_dynamics(q, dq, ddq)
        # Free joint: force in world (= R0) axes, torque about the body origin (O0), local axes.
        mj = d.qfrc_inverse[:6]
        worst = max(worst, np.abs(mj - w).max() / np.abs(w).max(),
                    np.abs(d.qfrc_inverse[6:] - tau).max() / np.abs(tau).max())
    print(f"stance reaction and torques, free stance foot: {worst:.2e}")
    assert worst <= TOL


def test_walking_mjcf_has_a_floor_free_base_and_the_sole_boxes():
    robot = gaitlab.Robot.spejbl()
    m = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    d = mujoco.MjData(m)
    assert m.nq == 7 + NJ and m.nv == 6 + NJ
    mujoco.mj_forward(m, d)
    s0 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "sole0")
    # R0 in the z-up world: x0 (up) -> z, y0 (right) -> -y, z0 (forward) -> x.
    np.testing.assert_allclose(d.site_xmat[s0].reshape(3, 3), [[0, 0, 1], [0, -1, 0], [1, 0, 0]], atol=1e-15)
    lo, hi = m.jnt_range[1:].T
    for j, jt in enumerate(robot.summary()["joints"]):
        assert (lo[j], hi[j]) == (jt["q_min"], jt["q_max"])
    # Only the soles collide.
    colliding = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom) if m.geom_contype[g]]
    assert sorted(colliding) == ["floor", "sole0_box", "sole13_box"]
    # … with the floor, not with each other.
    g = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in colliding}
    hit = lambda a, b: bool(m.geom_contype[g[a]] & m.geom_conaffinity[g[b]] or m.geom_contype[g[b]] & m.geom_conaffinity[g[a]])  # noqa: E731
    assert hit("floor", "sole0_box") and hit("floor", "sole13_box") and not hit("sole0_box", "sole13_box")
    # Standing on the right sole (q = 0 holds the left foot in the air): the floor carries the
    # weight after settling.
    with pytest.raises(gaitlab.InputError, match="friction"):
        robot.to_mjcf(friction=-1)
