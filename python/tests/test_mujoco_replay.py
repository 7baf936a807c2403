"""The nominal gait replayed in MuJoCo (dt = 0.05 ms, the harness's controller and passive
impact windows) agrees with the plan, judged by gaitlab's own comparison (gaitlab.compare, the
code path of the rapier replay). Three half steps (about 5 s) hold both stances after an impact:
the left stance, whose foot is the end of MuJoCo's chain, is where MuJoCo's default contact
impedance (solimp d0 = 0.9) let the sole's corners drop in and out (1.2 % of the weight RMS over
these three half steps, 1.4 % over ten); with the MJCF's d0 = 0.85, 0.62 % here and 0.61 % over
the ten half steps of the README's three-way table (python/bench/three_way.py)."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

import gaitlab  # noqa: E402
import gaitlab.mujoco as gm  # noqa: E402

HALF_STEPS = 3


@pytest.fixture(scope="module")
def mj(plan):
    return gm.replay(plan, half_steps=HALF_STEPS, dt=5e-5)


def test_mujoco_walks_the_plan_and_agrees_with_it(mj, robot):
    m = mj.metrics
    print({k: m[k] for k in ("plan_normal_force_rms_frac_weight", "plan_cop_rms_mm", "mb_cop_rms_mm",
                             "mb_momentum_force_rms_frac_weight",
                             "impact_velocity_jump_rel_err", "stance_slip_max_mm")})
    assert not mj.fell and mj.half_steps_completed == HALF_STEPS
    # The tolerances: normal force RMS ≤ 1 % of the weight, CoP ≤ 2 mm (sim vs plan).
    assert m["plan_normal_force_rms_frac_weight"] <= 0.01
    assert m["plan_cop_rms_mm"] <= 2.0
    # The model on MuJoCo's own motion (the stance foot's measured motion as base): the
    # simulator and the Newton–Euler model agree far below the plan tolerance.
    assert m["mb_normal_force_rms_frac_weight"] <= 1e-3 and m["mb_cop_rms_mm"] <= 0.1
    # MuJoCo's own momentum against the model's stance force on its motion (no contact force in
    # it): below what a 1 % error of SPEJBL's lightest link moves it, 0.01 × 0.0558 kg / 2.14 kg
    # = 2.6e-4 of the weight (measured 8.5e-5; rapier 3.9e-5 at this step).
    assert m["mb_momentum_force_rms_frac_weight"] <= 0.01 * 0.0558 / robot.mass
    # Impacts: the issue asks ≤ 10 % against the impact map; with the MJCF's contact (solref
    # 0.5 ms, ζ = 2; solimp 0.85, 0.95, 1 mm) MuJoCo measures 4.0 % over ten half steps (16 % at
    # 2 ms, ζ = 1).
    assert m["impact_velocity_jump_rel_err"] <= 0.10
    # The records are physical: the ground's vertical impulse on the feet less the weight's is
    # the robot's change of vertical momentum (both recorded at the end of each step; measured
    # 2e-5 of W·T, the bound 1e-3 leaves room for the integrator).
    rec = mj.records
    total = rec["foot_force"][:, :, 2].sum(axis=1)
    dt, p = rec["dt"], rec["momentum"][:, 2]
    impulse = ((total[1:] - robot.weight) * dt).sum()
    assert abs(impulse - (p[-1] - p[0])) <= 1e-3 * robot.weight * dt * (len(total) - 1)


def test_mujoco_records_are_judged_like_rapiers(mj, plan):
    # The same metric names, the same comparison: compare() on MuJoCo's records gives the
    # replay's metrics, and a 5 % error injected in the stance force shows as ≈ 5 %.
    assert gaitlab.compare(plan, mj.records, half_steps=HALF_STEPS) == mj.metrics
    rec = dict(mj.records)
    rec["foot_force"] = rec["foot_force"] * 1.05
    rec["foot_moment"] = rec["foot_moment"] * 1.05
    worse = gaitlab.compare(plan, rec, half_steps=HALF_STEPS)["plan_normal_force_rms_frac_weight"]
    assert 0.03 < worse < 0.08
