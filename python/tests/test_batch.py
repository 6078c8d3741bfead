"""`plan_many` (parallel, GIL released, errors as dicts) and the Ray path
(`grasp_rs.ray_batch`), both against single `plan` calls."""

from __future__ import annotations

import pathlib
import sys
import threading
from collections.abc import Mapping
from typing import Any

import pytest

import grasp_rs

from conftest import COMBINED_URDF

SIZES = [
    (0.05, 0.06, 0.06),
    (0.04, 0.05, 0.06),
    (0.06, 0.045, 0.05),
    (0.05, 0.05, 0.04),
    (0.045, 0.06, 0.055),
    (0.055, 0.04, 0.065),
]


def scene_text(size: tuple[float, float, float], mu: float = 0.5) -> str:
    x, y, z = size
    return f"""
[robot]
urdf = "{COMBINED_URDF.as_posix()}"
[object]
box = [{x}, {y}, {z}]
pose = {{ position = [0.30, 0.62, {0.4505 + z / 2}] }}
mu = {mu}
[[obstacles]]
name = "table"
box = [1.0, 0.7, 0.45]
pose = {{ position = [0.30, 0.65, 0.225] }}
[settings.search]
max_candidates = 4
max_triples = 3
max_planes = 2
[settings.feasibility]
max_iterations = 100
"""


@pytest.fixture
def scene_files(tmp_path: pathlib.Path) -> list[pathlib.Path]:
    paths = []
    for i, size in enumerate(SIZES):
        p = tmp_path / f"scene_{i}.toml"
        p.write_text(scene_text(size))
        paths.append(p)
    return paths


def strip(report: Mapping[str, Any]) -> dict[str, Any]:
    """The report without wall-clock timings."""
    return {k: v for k, v in report.items() if k != "timings"}


def test_plan_many_equals_single_plans_in_order(
    scene_files: list[pathlib.Path], tmp_path: pathlib.Path
) -> None:
    bad_mu = tmp_path / "bad_mu.toml"
    bad_mu.write_text(scene_text(SIZES[0], mu=-1.0))
    missing = tmp_path / "missing.toml"
    loaded = grasp_rs.Scene.load(scene_files[1])
    items: list[grasp_rs.Scene | str | pathlib.Path] = [
        *scene_files,
        str(missing),
        loaded,
        bad_mu,
    ]
    out = grasp_rs.plan_many(items, jobs=2)
    assert len(out) == len(items)
    singles = [grasp_rs.plan(grasp_rs.Scene.load(p)).report for p in scene_files]
    for got, want in zip(out[: len(scene_files)], singles):
        assert "error" not in got
        assert strip(got) == strip(want)
    assert {r["status"] for r in singles} <= {"feasible", "infeasible", "no_stable_grasp"}
    assert any(r["status"] == "feasible" for r in singles)
    # Errors are dicts naming the cause and the scene, not exceptions.
    assert set(out[len(scene_files)]) == {"error", "source"}
    assert "missing.toml" in out[len(scene_files)]["error"]
    assert strip(out[len(scene_files) + 1]) == strip(singles[1])
    # A loaded Scene reports its own load time, like `plan`.
    assert out[len(scene_files) + 1]["timings"]["load_ms"] > 0
    assert "mu" in out[-1]["error"]
    # One thread gives the same content.
    one = grasp_rs.plan_many(items, jobs=1)
    assert [strip(r) if "error" not in r else r for r in one] == [
        strip(r) if "error" not in r else r for r in out
    ]


def test_plan_many_bad_arguments_raise() -> None:
    with pytest.raises(TypeError, match="item 1"):
        grasp_rs.plan_many([grasp_rs.Scene.default(), 3])  # type: ignore[list-item]
    with pytest.raises(grasp_rs.InvalidInputError, match="jobs"):
        grasp_rs.plan_many([], jobs=0)
    assert grasp_rs.plan_many([]) == []


def test_plan_many_releases_the_gil(scene_files: list[pathlib.Path]) -> None:
    """As in test_plan: with a long switch interval another thread only runs when
    `plan_many` releases the GIL."""
    state = {"running": False, "seen": 0, "stop": False}

    def spin() -> None:
        while not state["stop"]:
            if state["running"]:
                state["seen"] += 1
            threading.Event().wait(0)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1.0)
    t = threading.Thread(target=spin)
    t.start()
    try:
        state["running"] = True
        grasp_rs.plan_many(scene_files * 3, jobs=1)
        state["running"] = False
    finally:
        state["stop"] = True
        t.join()
        sys.setswitchinterval(old)
    assert state["seen"] > 10, state


def test_ray_tasks_equal_plan_many(
    scene_files: list[pathlib.Path], tmp_path: pathlib.Path
) -> None:
    ray = pytest.importorskip("ray")
    from grasp_rs.ray_batch import plan_many_ray

    items: list[str | pathlib.Path] = [*scene_files, str(tmp_path / "missing.toml")]
    local = grasp_rs.plan_many(items)
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = plan_many_ray(items, chunk_size=2)
    finally:
        ray.shutdown()
    assert len(remote) == len(items)
    for got, want in zip(remote, local):
        if "error" in want:
            assert got == want
        else:
            assert strip(got) == strip(want)
    with pytest.raises(ValueError, match="chunk_size"):
        plan_many_ray(items, chunk_size=0)
