"""Reports are self-contained (Python side): plan_many over several meshes on one scene
template, then verify() and recheck() of each report — after the scene files are gone —
give exactly the in-process verdicts; a mesh changed since planning raises naming it."""

from __future__ import annotations

import pathlib
import shutil

import pytest

import grasp_rs
from conftest import ASSETS, COMBINED_URDF

TEMPLATE = """
[robot]
urdf = "{urdf}"
[object]
mesh = "{mesh}"
scale = {scale}
pose = {{ position = [0.30, 0.62, 0.48] }}
mu = 0.5
[[obstacles]]
name = "table"
box = [1.0, 0.7, 0.45]
pose = {{ position = [0.30, 0.65, 0.225] }}
[settings.search]
max_candidates = 4
max_triples = 2
max_planes = 2
"""

# (mesh, scale): other shapes and sizes than the tests were tuned on.
OBJECTS = [("box.obj", 1.0), ("prism.obj", 1.0), ("box.obj", 0.8), ("lshape.obj", 1.0)]


def write_scenes(tmp: pathlib.Path) -> list[pathlib.Path]:
    paths = []
    for i, (mesh, scale) in enumerate(OBJECTS):
        local = tmp / f"obj_{i}_{mesh}"
        shutil.copy(ASSETS / "meshes" / mesh, local)
        scene = tmp / f"scene_{i}.toml"
        scene.write_text(TEMPLATE.format(urdf=COMBINED_URDF, mesh=local.name, scale=scale))
        paths.append(scene)
    return paths


def test_verify_and_recheck_from_reports_alone(tmp_path: pathlib.Path) -> None:
    scenes = write_scenes(tmp_path)
    records = grasp_rs.plan_many([str(p) for p in scenes], jobs=2, verify=True)
    assert len(records) == len(scenes)
    for p in scenes:
        p.unlink()  # nothing may be read from the scene files now
    meshes = set()
    checked = 0
    for report in records:  # each a report, with "physics" added
        assert report["schema_version"] == 2
        if report["stability"] is None:
            continue
        meshes.add(report["scene"]["object"]["mesh"])
        assert grasp_rs.verify(report) == report["physics"]
        assert grasp_rs.recheck(report) == report["verification"]
        checked += 1
    assert checked >= 3, f"only {checked} objects had a stable grasp"
    assert len(meshes) == checked


def test_changed_mesh_raises_unless_accepted(tmp_path: pathlib.Path) -> None:
    scene_path = write_scenes(tmp_path)[0]
    p = grasp_rs.plan(grasp_rs.Scene.load(scene_path))
    assert p.report["stability"] is not None
    mesh = pathlib.Path(p.report["scene"]["object"]["mesh"])
    expected = grasp_rs.verify(p.report)
    mesh.write_text(mesh.read_text() + "\n# edited\n")
    with pytest.raises(grasp_rs.InvalidInputError, match="changed since it was planned on") as e:
        grasp_rs.verify(p.report)
    assert mesh.name in str(e.value)
    with pytest.raises(grasp_rs.InvalidInputError, match=mesh.name):
        grasp_rs.recheck(p.report)
    assert grasp_rs.verify(p.report, accept_changed_files=True) == expected


def test_recheck_without_grasp_is_none() -> None:
    scene = grasp_rs.Scene.from_text(
        TEMPLATE.format(urdf=COMBINED_URDF, mesh=ASSETS / "meshes" / "box.obj", scale=1.0)
        + "\n",
    )
    p = grasp_rs.plan(scene)
    report = dict(p.report, stability=None)
    assert grasp_rs.recheck(report) is None
