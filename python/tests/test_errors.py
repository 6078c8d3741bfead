"""Errors map to the right exception classes, with the Rust message and the expected shape."""

from __future__ import annotations

import numpy as np
import pytest

import grasp_rs
from conftest import COMBINED_URDF


def test_hierarchy() -> None:
    assert issubclass(grasp_rs.GraspError, Exception)
    assert issubclass(grasp_rs.InvalidInputError, grasp_rs.GraspError)
    assert issubclass(grasp_rs.InvalidInputError, ValueError)
    assert issubclass(grasp_rs.NoGraspError, grasp_rs.GraspError)
    assert not issubclass(grasp_rs.NoGraspError, ValueError)
    assert grasp_rs.InvalidInputError.__module__ == "grasp_rs"


def test_missing_mesh_file_keeps_cause(tmp_path) -> None:
    with pytest.raises(grasp_rs.InvalidInputError, match=r"cannot read .*nope\.obj: No such file"):
        grasp_rs.Polyhedron.from_mesh(tmp_path / "nope.obj")


def test_unsupported_and_unparsable_mesh(tmp_path) -> None:
    with pytest.raises(grasp_rs.InvalidInputError, match="unsupported mesh format"):
        grasp_rs.Polyhedron.from_mesh(tmp_path / "x.ply")
    bad = tmp_path / "open.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    # An open mesh is repaired (planned on its hull), not refused.
    poly = grasp_rs.Polyhedron.from_mesh(bad)
    assert "not closed" in poly.repair and "convex hull" in poly.repair
    assert len(poly) == 4


def test_bad_polyhedron_input() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    tet = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    assert len(grasp_rs.Polyhedron(v, tet)) == 4
    with pytest.raises(grasp_rs.InvalidInputError, match="face 1 refers to vertex 9"):
        grasp_rs.Polyhedron(v, [[0, 2, 1], [0, 1, 9], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(grasp_rs.InvalidInputError, match="not finite"):
        grasp_rs.Polyhedron(np.where(v == 1, np.nan, v), tet)
    with pytest.raises(grasp_rs.InvalidInputError, match="box size y"):
        grasp_rs.Polyhedron.box(1.0, -1.0, 1.0)


def test_wrong_dtype_is_type_error_with_shape() -> None:
    v = np.zeros((4, 3), dtype=np.int64)
    with pytest.raises(TypeError, match=r"vertices must be a float64 array of shape \(n, 3\), got dtype int64"):
        grasp_rs.Polyhedron(v, [[0, 1, 2]])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"shape \(n, 3\)"):
        grasp_rs.Polyhedron("abc", [[0, 1, 2]])  # type: ignore[arg-type]


def test_wrong_shape_is_value_error_with_shape(robot: grasp_rs.Robot) -> None:
    with pytest.raises(ValueError, match=r"vertices must have shape \(n, 3\), got shape \(4, 2\)"):
        grasp_rs.Polyhedron(np.zeros((4, 2)), [[0, 1, 2]])
    with pytest.raises(ValueError, match=r"q must have shape \(15,\), got shape \(6,\)"):
        robot.forward_kinematics(np.zeros(6))
    with pytest.raises(ValueError, match=r"q must have shape \(15,\), got shape \(3, 5\)"):
        robot.jacobian(np.zeros((3, 5)), "palm")
    with pytest.raises(ValueError, match=r"point must have shape \(3,\)"):
        robot.jacobian(np.zeros(15), "palm", np.zeros(4))
    with pytest.raises(TypeError, match=r"q must be a float64 array of shape \(15,\), got dtype float32"):
        robot.forward_kinematics(np.zeros(15, dtype=np.float32))
    with pytest.raises(ValueError, match=r"offsets must have shape \(3, 3\)"):
        robot.fingertip_jacobian(np.zeros(15), offsets=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        robot.set_base_pose(np.eye(3))
    with pytest.raises(ValueError, match="rigid transform"):
        robot.set_base_pose(2 * np.eye(4))


def test_robot_errors_are_invalid_input(robot: grasp_rs.Robot) -> None:
    with pytest.raises(grasp_rs.InvalidInputError, match="unknown link `nope`"):
        robot.jacobian(np.zeros(15), "nope")
    with pytest.raises(grasp_rs.InvalidInputError, match=r"q\[3\] \(puma_joint4\) is not finite"):
        q = np.zeros(15)
        q[3] = np.inf
        robot.forward_kinematics(q)
    with pytest.raises(grasp_rs.InvalidInputError, match="unknown link `x`"):
        robot.fingertip_jacobian(np.zeros(15), tips=["x", "palm", "palm"])
    with pytest.raises(grasp_rs.InvalidInputError, match="cannot read URDF"):
        grasp_rs.Robot.from_urdf(COMBINED_URDF.parent / "missing.urdf")
    with pytest.raises(grasp_rs.InvalidInputError, match="cannot read URDF <string>"):
        grasp_rs.Robot.from_urdf_string("<robot name='r'><link name='a'/>")
    bad = '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>'
    with pytest.raises(grasp_rs.InvalidInputError, match="joint `j`"):
        grasp_rs.Robot.from_urdf_string(bad)
    with pytest.raises(ValueError, match="frame must be"):
        robot.jacobian(np.zeros(15), "palm", frame="tool")  # type: ignore[arg-type]


def test_stability_errors() -> None:
    poly = grasp_rs.Polyhedron.box(0.06, 0.04, 0.08)
    with pytest.raises(grasp_rs.InvalidInputError, match="face index 6"):
        grasp_rs.stable_grasp(poly, (0, 1, 6), 0.5)
    with pytest.raises(grasp_rs.InvalidInputError, match="face index 1"):
        grasp_rs.stable_grasp(poly, (1, 1, 4), 0.5)
    with pytest.raises(grasp_rs.InvalidInputError, match="mu"):
        grasp_rs.stable_grasp(poly, (0, 1, 4), -0.5)
    with pytest.raises(grasp_rs.InvalidInputError, match="mu"):
        grasp_rs.rank_triples(poly, float("nan"), 3)
    with pytest.raises(ValueError, match="method must be"):
        grasp_rs.stable_grasp(poly, (0, 1, 4), 0.5, method="simplex")  # type: ignore[arg-type]
    # Every GraspError is catchable as one class.
    with pytest.raises(grasp_rs.GraspError):
        grasp_rs.stable_grasp(poly, (0, 1, 6), 0.5)


def test_rust_panic_is_a_grasp_error() -> None:
    from grasp_rs import _grasp_rs

    with pytest.raises(grasp_rs.GraspError, match="internal error.*deliberate panic"):
        _grasp_rs._panic_for_tests()
