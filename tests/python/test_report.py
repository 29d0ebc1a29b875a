"""The reproduction's verdict logic on records made to be on either side of
each threshold, and every scenario run end to end (without figures)."""

import os
import re

import numpy as np
import pytest

from qdmp.paper import scenarios
from qdmp.paper.report import claims, write_report


def _verdict(verdict):
    """The verdict without what was left unchecked ("reproduced (on this demo only: ...)")."""
    return verdict.split(" (")[0]


def _verdicts(records):
    return {claim.split(":")[0].split(" (")[0]: _verdict(verdict) for claim, _, verdict in claims(records)}


def _case1(ude_dev, ude_rev, err_dev=0.02, err_rev=0):
    return [{"scenario": "case1", "formulation": "ude", "max_dev_rad": ude_dev, "omega_reversals": ude_rev},
            {"scenario": "case1", "formulation": "error", "max_dev_rad": err_dev, "omega_reversals": err_rev}]


@pytest.mark.parametrize("ude_dev, ude_rev, verdict", [
    (0.5, 4, "reproduced"),       # 25x and oscillating
    (0.5, 0, "partly"),           # deviates, but no extra reversal
    (0.04, 3, "partly"),          # 2x only
    (0.025, 0, "not reproduced"),  # the two agree
])
def test_case1_verdict(ude_dev, ude_rev, verdict):
    assert _verdicts(_case1(ude_dev, ude_rev))["Case 1"] == verdict


@pytest.mark.parametrize("scale, verdict", [([1.806, 0.5, 0.408], "reproduced"), ([1.87, 0.5, 0.4], "partly"),
                                            ([1.2, 0.5, 0.4], "not reproduced")])
def test_fig6_scaling_verdict(scale, verdict):
    rec = {"scenario": "newgoal", "formulation": "error", "component_scale": scale, "expected_scale": scale,
           "max_dev_rad": 0.01, "paper_scale": [1.8, 0.5, 0.4]}
    (claim, measured, got), = [c for c in claims([rec]) if "fig. 6" in c[0]]
    assert _verdict(got) == verdict and str(scale[0]) in measured
    # on a user's demo the goal is not the paper's: the measured scale is held against its S_g
    user = dict(rec, paper_scale=None, expected_scale=[1.2, 0.5, 0.4])
    (claim, measured, got), = [c for c in claims([user]) if "fig. 6" in c[0]]
    assert "by S_g per component" in claim
    assert _verdict(got) == ("reproduced" if abs(scale[0] - 1.2) < 0.05 else "partly" if abs(scale[0] - 1.2) < 0.1
                             else "not reproduced")


@pytest.mark.parametrize("tau_max, final, verdict", [(36.0, 1e-6, "reproduced"), (5.0, 1e-6, "not reproduced"),
                                                     (36.0, 0.1, "not reproduced")])
def test_phase_stop_verdict(tau_max, final, verdict):
    rec = {"scenario": "phase_stop", "formulation": "error", "tau_max": tau_max, "final_error_rad": final,
           "robot_final_error_rad": final}
    assert [v for c, _, v in claims([rec]) if "trapezoidal" in c] == [verdict]  # no check on other demos


def test_the_lwr4p_claim_says_why_it_is_not_reproduced():
    recs = [{"scenario": "lwr4p", "formulation": f, "max_dev_rad": 0.018, "omega_reversals": 0,
             "position_drift_m": 1e-6} for f in ("error", "ude")]
    (claim, measured, verdict), = claims(recs)
    assert verdict == "not reproduced" and "Why not" in measured


def test_no_records_no_claims():
    assert claims([]) == []


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    ctx = scenarios.Context(out=str(tmp_path_factory.mktemp("reproduce")), plots=False)
    # The sensitivity scenario has its own tests (test_sensitivity.py), on fewer LASA shapes.
    return {name: scenarios.run_scenario(name, ctx) for name in scenarios.DEFAULT_SCENARIOS
            if name != "sensitivity"}


def test_every_scenario_runs_and_writes_records(outcomes):
    for name, outcome in outcomes.items():
        assert outcome.records, name
        assert outcome.figures == []  # plots=False
        if name in ("rhythmic", "shaping"):  # not the paper's: their measures are checked in their own tests
            continue
        for r in outcome.records:
            assert r["scenario"] == name and r["formulation"] in ("error", "ude")
            numbers = [v for k, v in r.items() if k.endswith("_rad")]
            assert numbers and all(np.isfinite(numbers)), (name, r)


def test_scenario_records_have_their_fields(outcomes):
    case2 = outcomes["case2"].records
    assert {(r["formulation"], r["target"]) for r in case2} == {(f, t) for f in ("error", "ude")
                                                               for t in ("original goal", "new goal")}
    (ps,) = outcomes["phase_stop"].records
    assert ps["tau_max"] > 1.0 and ps["stop"] == "tau"
    for r in outcomes["lwr4p"].records:
        assert r["position_drift_m"] < 1e-3 and r["limit_flags"] == 0 and r["cycle_median_us"] > 0
    starts = {(r["formulation"], r["start"]): r for r in outcomes["start_velocity"].records}
    assert set(starts) == {(f, s) for f in ("error", "ude") for s in ("at rest", "demo velocity")}
    for f in ("error", "ude"):  # the embedded demo starts moving: starting with its velocity follows it closer
        assert starts[(f, "demo velocity")]["max_dev_rad"] < starts[(f, "at rest")]["max_dev_rad"]
        assert starts[(f, "at rest")]["omega0_norm"] == 0.0 < starts[(f, "demo velocity")]["omega0_norm"]
    lasa = outcomes["lasa"].records
    assert {r["demos"] for r in lasa} == {30}
    assert {(r["scale"], r["goal"]) for r in lasa} == {(s, g) for s in (1, 2, 3) for g in ("original", "rotated")}
    for r in lasa:
        assert r["median_max_dev_rad"] <= r["worst_max_dev_rad"]


def test_the_claims_table_covers_every_scenario_and_the_report_is_written(outcomes, tmp_path):
    records = [r for o in outcomes.values() for r in o.records]
    table = claims(records)
    assert len(table) == 8
    assert all(_verdict(v) in ("reproduced", "partly", "not reproduced") for _, _, v in table)
    # without the sensitivity scenario, every claim it checks on other demos says it was not checked there
    for claim, _, verdict in table:
        if "trapezoidal" not in claim and "Experiment" not in claim:
            assert "on this demo only: not checked on the control demo and the LASA shapes" in verdict, claim
    path = tmp_path / "report.md"
    write_report(str(path), [(name, name, o, 0.1) for name, o in outcomes.items()], "the embedded demo")
    text = path.read_text()
    assert "## Claims of the paper" in text
    assert sum(text.count(f"| **{v}") for v in ("reproduced", "partly", "not reproduced")) == len(table)
    assert os.path.getsize(path) > 1000


def test_the_shaping_showcase_meets_its_targets(outcomes):
    """qdmp reproduce's shaping showcase (not a claim of the paper): its measures, against their targets."""
    values = {r["measure"]: r["value"] for r in outcomes["shaping"].records}
    targets = {r["measure"]: r["target"] for r in outcomes["shaping"].records}
    cone = float(re.search(r"cone ([0-9.]+) deg", targets["cone: the demo's tool axis leaves it by"]).group(1))
    assert values["sphere: closest approach outside its margin"] > 0
    assert values["superquadric: closest approach outside its margin"] > 0
    assert values["sphere on the path: the demo's run enters it by"] > 0
    assert values["obstacles: goal reached within"] <= 1.0
    assert values["cone: the demo's tool axis leaves it by"] == pytest.approx(30.0, abs=0.5)
    assert values["cone: the run's widest tool-axis angle"] < cone
    assert values["via-point: position missed by"] <= 0.1
    assert values["via-point: orientation missed by"] <= 1.0
    assert values["speed limit: peak speed / limit"] <= 1.01
    assert values["speed limit: farthest from the unlimited path"] <= 1.0
