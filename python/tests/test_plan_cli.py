"""The bindings against the CLI's files: the same J, the same samples.csv, the same replay."""

import json

import numpy as np
import pytest

import gaitlab


def strip_wall_clock(obj):
    """gait.json without its wall-clock fields (the only ones that differ between runs)."""
    if isinstance(obj, dict):
        return {k: strip_wall_clock(v) for k, v in obj.items() if k != "seconds"}
    if isinstance(obj, list):
        return [strip_wall_clock(v) for v in obj]
    return obj


def test_optimize_gives_the_clis_gait_files(plan, cli, tmp_path):
    cli("optimize", "-o", tmp_path / "cli")
    mine = plan.save(tmp_path / "py")
    assert {p.name for p in mine} >= {"gait.json", "samples.csv", "robot.toml"}
    g_cli = json.loads((tmp_path / "cli" / "gait.json").read_text())
    g_py = json.loads((tmp_path / "py" / "gait.json").read_text())
    assert plan.criterion == g_cli["criterion"]
    assert (plan.step_length, plan.speed, plan.ts) == (g_cli["step_length"], g_cli["speed"], g_cli["ts"])
    assert strip_wall_clock(g_py) == strip_wall_clock(g_cli)
    # The very bytes: samples.csv and robot.toml.
    for f in ("samples.csv", "robot.toml"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert plan.status == "optimal" and plan.feasible and plan.exit_code == 0
    assert len(plan.params) == 43 and plan.param_names[0] == "q_int1[1]" or plan.param_names[0].startswith("q_int1")


def test_sample_reproduces_samples_csv_and_load_rebuilds_the_plan(plan, tmp_path):
    plan.save(tmp_path / "g")
    rows = np.loadtxt(tmp_path / "g" / "samples.csv", delimiter=",", skiprows=1)
    s = plan.sample(rows[:, 0])
    got = np.hstack([s["t"][:, None], s["q"], s["dq"], s["ddq"], s["tau"], s["wrench"], s["cop"]])
    # samples.csv is written with 17 significant digits: it parses back to the same doubles.
    np.testing.assert_array_equal(got, rows)
    back = gaitlab.Plan.load(tmp_path / "g")
    assert back.criterion == plan.criterion
    np.testing.assert_array_equal(back.params, plan.params)
    np.testing.assert_array_equal(back.sample(0.3)["tau"], plan.sample(0.3)["tau"])
    dense = plan.dense_check()
    assert dense["feasible"] and dense["max_violation"] <= dense["tolerance"]


def test_replay_gives_the_clis_summary(plan, cli, tmp_path):
    plan.save(tmp_path / "g")
    cli("replay", "--gait", tmp_path / "g", "--steps", 2, "-o", tmp_path / "r")
    summ = json.loads((tmp_path / "r" / "summary.json").read_text())
    rep = gaitlab.replay(plan, half_steps=2)
    assert rep.half_steps_completed == 2 and not rep.fell
    for k, v in summ["metrics"].items():
        assert rep.metrics[k] == v, k
    # The records handed back to gaitlab's comparison give the very same metrics: the path
    # gaitlab.mujoco uses loses nothing.
    assert gaitlab.compare(plan, rep.records(), half_steps=2) == rep.metrics
    rep.save(tmp_path / "r2")
    assert (tmp_path / "r2" / "timeseries.csv").read_bytes() == (tmp_path / "r" / "timeseries.csv").read_bytes()


def test_the_comparison_judges_what_it_is_given(plan):
    # A record set whose stance force is 10 % too large must show as a 10 % normal-force error
    # against the plan: compare() really uses the records it is handed.
    rep = gaitlab.replay(plan, half_steps=2)
    rec = rep.records()
    base = gaitlab.compare(plan, rec, half_steps=2)["plan_normal_force_rms_frac_weight"]
    rec["foot_force"] = rec["foot_force"] * 1.1
    rec["foot_moment"] = rec["foot_moment"] * 1.1
    worse = gaitlab.compare(plan, rec, half_steps=2)["plan_normal_force_rms_frac_weight"]
    assert base < 0.01 and 0.08 < worse < 0.15
    with pytest.raises(gaitlab.InputError, match=r"records\[q\]: expected shape"):
        bad = dict(rec)
        bad["q"] = bad["q"][:, :11]
        gaitlab.compare(plan, bad)
    with pytest.raises(gaitlab.InputError, match="records: missing `touchdowns`"):
        bad = dict(rec)
        del bad["touchdowns"]
        gaitlab.compare(plan, bad)
    with pytest.raises(gaitlab.InputError, match="records: missing `gravity`"):
        bad = dict(rec)
        del bad["gravity"]
        gaitlab.compare(plan, bad)
    with pytest.raises(gaitlab.InputError, match=r"records\[gravity\]: expected 3"):
        bad = dict(rec)
        bad["gravity"] = [0.0, -9.81]
        gaitlab.compare(plan, bad)
    # The moving-base model reads down from the records' own gravity: the same records with
    # their world's gravity turned 90° about z make it see the weight sideways.
    rec = rep.records()
    assert np.allclose(rec["gravity"], [0.0, -9.81, 0.0]) or np.allclose(rec["gravity"], [0.0, 0.0, -9.81])
    turned = dict(rec)
    g = np.asarray(rec["gravity"], dtype=float)
    turned["gravity"] = np.array([-g[1], g[0], g[2]]) if g[1] != 0.0 else np.array([g[2], g[1], 0.0])
    ok = gaitlab.compare(plan, rec, half_steps=2)["mb_normal_force_rms_frac_weight"]
    off = gaitlab.compare(plan, turned, half_steps=2)["mb_normal_force_rms_frac_weight"]
    assert ok < 0.01 and off > 0.5
    # Only the direction is read from the records: the model's |g| is the robot's, so a world
    # whose gravity is twice as strong is the simulator's error, not the model's.
    doubled = dict(rec)
    doubled["gravity"] = 2.0 * g
    assert gaitlab.compare(plan, doubled, half_steps=2)["mb_normal_force_rms_frac_weight"] == ok
