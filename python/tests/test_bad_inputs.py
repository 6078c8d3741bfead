"""The bad-input corpus (tests/bad_inputs/, see its README) through the Python API: every
class raises the documented exception type with a message naming the file and the problem;
and the panic firewall: a Rust panic (injected with GRASP_RS_INJECT_PANIC) is
``grasp_rs.InternalError`` naming the function and its input, with no file left behind."""

from __future__ import annotations

import os
import pathlib
import re
from collections.abc import Iterator

import numpy as np
import pytest

import grasp_rs
from conftest import ASSETS, COMBINED_URDF, REPO

CORPUS = REPO / "tests" / "bad_inputs"


def _path_re(p: pathlib.Path) -> str:
    return re.escape(str(p))


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("truncated.obj", r"cannot parse .*: invalid polygon"),
        ("nan_vertex.obj", r"vertex 2 \(0\.040000, NaN, 0\.020000\) is not finite"),
        ("directory.obj", r"cannot read .*: Is a directory"),
    ],
)
def test_bad_mesh(name: str, problem: str) -> None:
    path = CORPUS / name
    with pytest.raises(grasp_rs.InvalidInputError, match=problem) as info:
        grasp_rs.Polyhedron.from_mesh(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("name", "repair"),
    [
        ("open_mesh.obj", r"not closed \(\d+ open edges, 0 non-manifold edges\): planned on its convex hull"),
        ("one_flipped_face.obj", r"^flipped 1 triangle$"),
        ("degenerate_face.obj", r"dropped 1 zero-area triangle"),
    ],
)
def test_repaired_mesh(name: str, repair: str) -> None:
    # Open, degenerate and inconsistently wound meshes are repaired and say so.
    poly = grasp_rs.Polyhedron.from_mesh(CORPUS / name)
    assert re.search(repair, poly.repair), poly.repair
    assert poly.volume > 0


def test_inward_mesh_is_fixed_with_outward_normals() -> None:
    # Documented behaviour: a consistently inward-oriented mesh is re-oriented, not rejected.
    poly = grasp_rs.Polyhedron.from_mesh(CORPUS / "flipped_faces.obj")
    assert len(poly) == 6
    assert poly.volume == pytest.approx(1.6e-4)
    n, c = poly.normals, poly.centroids
    # The box is centred at the origin: outward means normal · centroid > 0.
    assert np.all(np.einsum("ij,ij->i", n, c) > 0)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("urdf_cycle.urdf", r"the kinematic graph has a cycle through link `a`"),
        ("urdf_missing_parent.urdf", r"joint `j1`: unknown parent link `upper_arm`"),
        ("urdf_bad_limits.urdf", r"joint `elbow`: lower limit 1\.5 is above upper limit -1\.5"),
        ("urdf_missing_mesh.urdf", r"link `arm`: mesh file `.*no_such_arm\.stl` not found"),
        ("urdf_mimic_cycle.urdf", r"joint `spread1`: <mimic>: mimic cycle spread1 → spread2 → spread1"),
        ("urdf_mimic_unknown.urdf", r"joint `spread2`: <mimic>: unknown joint `finger_spread`"),
        ("urdf_dae_mesh.urdf", r"link `arm`: collision mesh `.*arm\.dae` is COLLADA \(\.dae\)"),
        ("urdf_missing_package.urdf", r"link `arm`: package `no_such_pkg` of `package://no_such_pkg/meshes/arm\.stl` not found \(searched: "),
        ("directory.obj", r"cannot read URDF .*: Is a directory"),
    ],
)
def test_bad_urdf(name: str, problem: str) -> None:
    path = CORPUS / name
    with pytest.raises(grasp_rs.InvalidInputError, match=problem) as info:
        grasp_rs.Robot.from_urdf(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("scene_unknown_key.toml", r"field `object\.colour`, line 9, column 1: unknown field `colour`"),
        ("scene_wrong_type.toml", r"field `object\.mu`, line 8, column 6: invalid type: string \"high\""),
        ("scene_nan_pose.toml", r"scene field `object\.pose`: position \[NaN, 0\.62, 0\.48\] is not finite"),
        ("scene_mu_zero.toml", r"scene field `object\.mu`: 0 must be finite and > 0"),
        ("scene_bad_fingertip.toml", r"scene field `robot\.fingertip_links`: link `finger9_tip` does not exist"),
        ("directory.obj", r"is a directory, expected a file"),
    ],
)
def test_bad_scene(name: str, problem: str) -> None:
    path = CORPUS / name
    with pytest.raises(grasp_rs.InvalidInputError, match=problem) as info:
        grasp_rs.Scene.load(path)
    assert str(path) in str(info.value)
    # Also catchable as ValueError and as the package's base class.
    with pytest.raises(ValueError):
        grasp_rs.Scene.load(path)
    with pytest.raises(grasp_rs.GraspError):
        grasp_rs.Scene.load(path)


def test_unreachable_object_is_an_infeasible_status() -> None:
    p = grasp_rs.plan(grasp_rs.Scene.load(CORPUS / "scene_unreachable.toml"))
    assert p.status == "infeasible"
    reason = p.report["reason"]
    assert reason is not None and "reach" in reason


@pytest.fixture
def mem_obj(tmp_path: pathlib.Path) -> pathlib.Path:
    # Root reads chmod-000 files; /proc/self/mem exists but fails with EIO when read at
    # offset 0, for root too. The symlink gives it the .obj extension the loader needs.
    if not pathlib.Path("/proc/self/mem").exists():
        pytest.skip("needs Linux /proc")
    link = tmp_path / "mem.obj"
    link.symlink_to("/proc/self/mem")
    return link


def test_unreadable_files(mem_obj: pathlib.Path, tmp_path: pathlib.Path) -> None:
    with pytest.raises(grasp_rs.InvalidInputError, match=rf"cannot read {_path_re(mem_obj)}: Input/output error"):
        grasp_rs.Polyhedron.from_mesh(mem_obj)
    with pytest.raises(grasp_rs.InvalidInputError, match=r"/proc/self/mem: Input/output error"):
        grasp_rs.Robot.from_urdf("/proc/self/mem")
    with pytest.raises(grasp_rs.InvalidInputError, match=r"/proc/self/mem: Input/output error"):
        grasp_rs.Scene.load("/proc/self/mem")
    through = CORPUS / "truncated.obj" / "part.obj"
    with pytest.raises(grasp_rs.InvalidInputError, match=rf"{_path_re(through)}: Not a directory"):
        grasp_rs.Polyhedron.from_mesh(through)
    if os.geteuid() != 0:
        locked = tmp_path / "locked.obj"
        locked.write_bytes((CORPUS / "flipped_faces.obj").read_bytes())
        locked.chmod(0)
        with pytest.raises(grasp_rs.InvalidInputError, match="Permission denied"):
            grasp_rs.Polyhedron.from_mesh(locked)


# ---- panic firewall -------------------------------------------------------------------


@pytest.fixture
def inject(monkeypatch: pytest.MonkeyPatch) -> Iterator[pytest.MonkeyPatch]:
    yield monkeypatch
    monkeypatch.delenv("GRASP_RS_INJECT_PANIC", raising=False)


def test_internal_error_hierarchy() -> None:
    assert issubclass(grasp_rs.InternalError, grasp_rs.GraspError)
    assert not issubclass(grasp_rs.InternalError, ValueError)
    assert grasp_rs.InternalError.__module__ == "grasp_rs"


def test_panic_hook_is_internal_error() -> None:
    from grasp_rs import _grasp_rs

    with pytest.raises(grasp_rs.InternalError, match=r"internal error in grasp_rs\._panic_for_tests\(no input\): deliberate panic"):
        _grasp_rs._panic_for_tests()


def test_injected_panic_names_function_and_input(inject: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str]) -> None:
    box = ASSETS / "meshes" / "box.obj"
    poly = grasp_rs.Polyhedron.box(0.06, 0.04, 0.08)
    robot = grasp_rs.Robot.from_urdf(COMBINED_URDF)
    scene = grasp_rs.Scene.default()
    inject.setenv("GRASP_RS_INJECT_PANIC", "start")
    cases = [
        (lambda: grasp_rs.Polyhedron.from_mesh(box), rf"Polyhedron\.from_mesh\({_path_re(box)}"),
        (lambda: grasp_rs.Polyhedron.box(1.0, 2.0, 3.0), r"Polyhedron\.box\(1, 2, 3"),
        (lambda: grasp_rs.stable_grasp(poly, (0, 1, 4), 0.5), r"stable_grasp\(faces \[0, 1, 4\], mu = 0\.5"),
        (lambda: grasp_rs.rank_triples(poly, 0.5, 3), r"rank_triples\(mu = 0\.5, top = 3"),
        (lambda: grasp_rs.Robot.from_urdf(COMBINED_URDF), rf"Robot\.from_urdf\({_path_re(COMBINED_URDF)}"),
        (lambda: robot.forward_kinematics(np.zeros(15)), r"Robot\.forward_kinematics\(robot `"),
        (lambda: grasp_rs.Scene.load(CORPUS / "scene_unreachable.toml"), r"Scene\.load\(.*scene_unreachable\.toml"),
        (lambda: grasp_rs.plan(scene), r"plan\(builtin:"),
        (lambda: grasp_rs.plan_many([scene]), r"plan_many\(1 items"),
    ]
    for call, where in cases:
        with pytest.raises(grasp_rs.InternalError, match=rf"^internal error in grasp_rs\.{where}.*\): injected panic at stage `start`") as info:
            call()
        assert str(info.value).endswith("(a bug in grasp-rs; please report it)")
    # No Rust panic text on stderr.
    err = capfd.readouterr().err
    assert "panicked" not in err and "RUST_BACKTRACE" not in err


def test_injected_panic_while_writing_leaves_no_file(inject: pytest.MonkeyPatch, tmp_path: pathlib.Path) -> None:
    p = grasp_rs.plan(grasp_rs.Scene.default(), adjustment={"rounds": 0})
    target = tmp_path / "run.mcap"
    inject.setenv("GRASP_RS_INJECT_PANIC", "write")
    with pytest.raises(grasp_rs.InternalError, match=rf"Plan\.write_mcap\({_path_re(target)}\): injected panic at stage `write`"):
        p.write_mcap(target)
    assert list(tmp_path.iterdir()) == []
    inject.delenv("GRASP_RS_INJECT_PANIC")
    # The same call works once the injection is off (the firewall left nothing broken).
    assert p.write_mcap(target)["messages"] > 0
    assert [f.name for f in tmp_path.iterdir()] == ["run.mcap"]
