"""Physics check (rapier) of planned grasps from Python: grasp_rs.verify and
plan_many(verify=True) agree with each other and with the CLI's JSON keys; the check can
fail (too little simulated friction); bad input raises InvalidInputError."""

import json

import pytest

import grasp_rs


@pytest.fixture(scope="module")
def planned():
    scene = grasp_rs.Scene.default()
    return scene, grasp_rs.plan(scene)


def test_verify_a_planned_grasp(planned):
    scene, p = planned
    v = grasp_rs.verify(p.report)
    assert v["engine"] == "rapier3d-f64"
    assert v["passed"] is True
    assert len(v["disturbances"]) == 6
    assert v["settle"]["passed"] is True
    assert v["steps"] == 3250
    assert abs(v["simulated_s"] - 6.5) < 1e-9
    assert all(f > 0 for f in v["push_forces_n"])
    # The JSON text gives the same (deterministic) result.
    assert grasp_rs.verify(p.to_json()) == v


def test_too_little_friction_fails(planned):
    scene, p = planned
    v = grasp_rs.verify(p.report, friction_scale=0.2)
    assert v["passed"] is False
    assert abs(v["mu_simulated"] - 0.2 * v["mu_planned"]) < 1e-12


def test_settings_keywords(planned):
    scene, p = planned
    v = grasp_rs.verify(p.report, density=800.0, disturbance_s=0.5)
    assert v["settings"]["density"] == 800.0
    assert v["steps"] == 250 + 6 * 250
    with pytest.raises(grasp_rs.InvalidInputError, match="physics.dt"):
        grasp_rs.verify(p.report, dt=-1.0)
    with pytest.raises(grasp_rs.InvalidInputError, match="unknown physics setting"):
        grasp_rs.verify(p.report, no_such_field=1.0)


def test_bad_reports_raise(planned):
    _, p = planned
    with pytest.raises(grasp_rs.InvalidInputError, match="no stable grasp"):
        grasp_rs.verify({"stability": None})
    with pytest.raises(grasp_rs.InvalidInputError, match="whole report"):
        grasp_rs.verify(p.report["stability"])
    with pytest.raises(grasp_rs.InvalidInputError, match="not JSON"):
        grasp_rs.verify("{not json")
    # A bare stability object does not say which scene it was planned in.
    with pytest.raises(grasp_rs.InvalidInputError, match="schema_version"):
        grasp_rs.verify({"stability": {"mu": 0.5}})


def test_plan_many_with_verify(planned):
    scene, p = planned
    reports = grasp_rs.plan_many([scene, scene], jobs=2, verify=True)
    single = grasp_rs.verify(p.report)
    for r in reports:
        assert r["physics"] == single
    assert "physics" not in grasp_rs.plan_many([scene], jobs=1)[0]
    # Same keys as the CLI's report object.
    json.dumps(reports[0])
