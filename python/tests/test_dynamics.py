"""Robot API: the batched dynamics against single calls, the CLI's `gaitlab dynamics` and
`gaitlab impact` files, and physical identities the Rust tests do not see through the bindings."""

import csv

import numpy as np
import pytest

import gaitlab

NJ = 12


def random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, (n, NJ)), rng.uniform(-3, 3, (n, NJ)), rng.uniform(-20, 20, (n, NJ)))


def test_batched_inverse_dynamics_is_the_single_call_row_by_row(robot):
    q, dq, ddq = random_states(50)
    tau, w, cop = robot.inverse_dynamics(q, dq, ddq)
    assert tau.shape == (50, NJ) and w.shape == (50, 6) and cop.shape == (50, 2)
    for i in range(50):
        t1, w1, c1 = robot.inverse_dynamics(q[i], dq[i], ddq[i])
        assert t1.shape == (NJ,)
        np.testing.assert_array_equal(t1, tau[i])
        np.testing.assert_array_equal(w1, w[i])
        np.testing.assert_array_equal(c1, cop[i])
    # The CoP is the wrench's (y, z) = (-mz/fx, my/fx).
    np.testing.assert_allclose(cop[:, 0], -w[:, 5] / w[:, 0], rtol=1e-15)
    np.testing.assert_allclose(cop[:, 1], w[:, 4] / w[:, 0], rtol=1e-15)


def test_bindings_match_the_cli_dynamics_and_impact_files(robot, cli, tmp_path):
    q, dq, ddq = random_states(20, seed=7)
    src = tmp_path / "states.csv"
    hdr = [f"q{j}" for j in range(1, 13)] + [f"dq{j}" for j in range(1, 13)] + [f"ddq{j}" for j in range(1, 13)]
    with open(src, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(hdr)
        for i in range(20):
            wr.writerow([repr(float(x)) for x in np.concatenate([q[i], dq[i], ddq[i]])])
    cli("dynamics", "--input", src, "-o", tmp_path / "out.csv")
    rows = list(csv.DictReader(open(tmp_path / "out.csv")))
    tau, w, cop = robot.inverse_dynamics(q, dq, ddq)
    for i, r in enumerate(rows):
        np.testing.assert_array_equal([float(r[f"tau{j}"]) for j in range(1, 13)], tau[i])
        np.testing.assert_array_equal([float(r[k]) for k in ("fx", "fy", "fz", "mx", "my", "mz")], w[i])
        np.testing.assert_array_equal([float(r["cop_y"]), float(r["cop_z"])], cop[i])
    # The impact map on the planned touchdown state: the CLI's `gaitlab impact` file.
    pre = tmp_path / "pre.csv"
    rng = np.random.default_rng(3)
    qi, dqi = rng.uniform(-0.3, 0.3, NJ), rng.uniform(-1, 1, NJ)
    with open(pre, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(hdr[:24])
        wr.writerow([repr(float(x)) for x in np.concatenate([qi, dqi])])
    cli("impact", "--input", pre, "-o", tmp_path / "post.csv")
    r = next(csv.DictReader(open(tmp_path / "post.csv")))
    imp = robot.impact(qi, dqi)
    np.testing.assert_array_equal([float(r[f"dq{j}"]) for j in range(1, 13)], imp["dq_plus"])
    np.testing.assert_array_equal([float(r[k]) for k in ("ix", "iy", "iz", "jx", "jy", "jz")], imp["impulse"])
    assert float(r["energy_lost"]) == imp["energy_lost"]


def test_mass_matrix_is_the_acceleration_part_of_newton_euler(robot):
    # Γ(q, q̇, q̈) − Γ(q, q̇, 0) = D_s(q) q̈: the CRBA (mass_matrix) against Newton–Euler
    # (inverse_dynamics), two different algorithms of the library.
    q, dq, ddq = random_states(30, seed=11)
    m = robot.mass_matrix(q)
    assert m.shape == (30, NJ, NJ)
    t1, _, _ = robot.inverse_dynamics(q, dq, ddq)
    t0, _, _ = robot.inverse_dynamics(q, dq, np.zeros_like(ddq))
    pred = np.einsum("nij,nj->ni", m, ddq)
    np.testing.assert_allclose(t1 - t0, pred, rtol=0, atol=1e-12 * np.abs(pred).max())
    np.testing.assert_allclose(m, np.transpose(m, (0, 2, 1)), atol=1e-15)
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_static_reaction_carries_the_weight_and_frames_are_rigid(robot):
    q = np.zeros(NJ)
    tau, w, cop = robot.inverse_dynamics(q, q, q)
    assert abs(w[0] - robot.weight) < 1e-12 * robot.weight
    f = robot.frames(q)
    assert f.shape == (14, 4, 4)
    np.testing.assert_array_equal(f[0], np.eye(4))
    for k in range(14):
        r = f[k, :3, :3]
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    s = robot.summary()
    assert abs(s["mass"] - 2.1385) < 1e-12 and len(s["links"]) == 13 and len(s["joints"]) == 12
    assert "robot SPEJBL" in s["text"] or s["name"] in s["text"]


def test_robot_files_round_trip_and_bad_input_raises_input_error(robot, tmp_path):
    p = tmp_path / "r.toml"
    p.write_text(robot.to_toml())
    assert gaitlab.Robot.load(p) == robot
    assert "<robot" in robot.to_urdf()
    bad = tmp_path / "bad.toml"
    bad.write_text(robot.to_toml().replace("mass = 0.", "mass = -0.", 1))
    with pytest.raises(gaitlab.InputError, match="bad.toml"):
        gaitlab.Robot.load(bad)
    with pytest.raises(ValueError, match=r"q: expected shape \(12,\) or \(N, 12\)"):
        robot.inverse_dynamics(np.zeros(11), np.zeros(11), np.zeros(11))
    with pytest.raises(gaitlab.InputError, match=r"dq: row 1, column 3: not a finite number"):
        z = np.zeros((2, NJ))
        d = z.copy()
        d[1, 3] = np.nan
        robot.inverse_dynamics(z, d, z)
    with pytest.raises(gaitlab.InputError, match="ddq: 3 rows, but q has 2"):
        robot.inverse_dynamics(np.zeros((2, NJ)), np.zeros((2, NJ)), np.zeros((3, NJ)))
