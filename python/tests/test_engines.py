"""A scenario judged in two simulators by one comparison: gaitlab.validate(..., engines=("rapier",
"mujoco")) runs the scenario in rapier (its verdicts) and replays the same plan in MuJoCo, and the
three-way table sets the model against both. Two half steps keep it within CI's budget."""

import pytest

pytest.importorskip("mujoco")

import gaitlab  # noqa: E402
import gaitlab.mujoco as gm  # noqa: E402


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    d = tmp_path_factory.mktemp("engines")
    p = d / "two.toml"
    p.write_text('name = "two"\nexpect = "pass"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 2\n'
                 "[tolerances]\ntracking_rms_rad = 1.0\n")
    (r,) = gaitlab.validate([p], engines=("rapier", "mujoco"))
    return r


def test_both_simulators_are_judged_by_the_same_comparison(result, plan):
    rap, mj = result["engines"]["rapier"], result["engines"]["mujoco"]
    assert rap == result["metrics"]
    assert set(rap) == set(mj) == {m["name"] for m in gaitlab.metric_table()}
    assert not result["mujoco_fell"] and mj["half_steps_completed"] == 2
    # Both simulators walk the plan: their normal force against it within 2 % of the weight.
    for m in (rap, mj):
        assert m["plan_normal_force_rms_frac_weight"] <= 0.02


def test_the_three_way_table_has_a_row_per_metric_and_reads_it(result):
    table = gm.three_way_table(result)
    rows = [line for line in table.splitlines()[2:] if line.startswith("| ")]
    assert len(rows) == len(gm.THREE_WAY_METRICS)
    labels = {m["name"]: m["label"] for m in gaitlab.metric_table()}
    for key, row in zip(gm.THREE_WAY_METRICS, rows):
        assert row.startswith(f"| {labels[key]} |"), row
    # A reading follows from the numbers: an error much larger than the two simulators' spread
    # is the model's (or the plan's); recomputed here from the result.
    rap, mj = result["engines"]["rapier"], result["engines"]["mujoco"]
    groups = {m["name"]: m["group"] for m in gaitlab.metric_table()}
    for key, row in zip(gm.THREE_WAY_METRICS, rows):
        a, b = rap[key], mj[key]
        if a is None or b is None or groups[key] in ("count", "behaviour"):
            assert "both simulators see it" not in row, row
            continue
        seen = min(a, b) > 2 * abs(a - b)
        assert ("both simulators see it" in row) == seen, row


def test_unknown_engines_are_refused():
    with pytest.raises(gaitlab.InputError, match="engines"):
        gaitlab.validate([], engines=("rapier", "drake"))


def test_plan_for_scenario_is_the_planned_gait(tmp_path, plan):
    p = tmp_path / "s.toml"
    p.write_text('name = "s"\nexpect = "pass"\n[gait]\nts = 0.58\n[tolerances]\ntracking_rms_rad = 1.0\n')
    q = gaitlab.Plan.for_scenario(p)
    assert abs(q.criterion - plan.criterion) <= 1e-9 * plan.criterion
