"""Robot model from Python: FK and Jacobians against roboticstoolbox-python's fixture and
against central finite differences computed here in numpy."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

import grasp_rs
from conftest import COMBINED_URDF, FIXTURES, PUMA_URDF

FIXTURE = json.loads((FIXTURES / "puma560_rtb_fk_jacobian.json").read_text())


def random_q(robot: grasp_rs.Robot, rng: np.random.Generator) -> np.ndarray:
    lim = robot.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -np.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.pi)
    return lo + (hi - lo) * rng.uniform(0.05, 0.95, size=robot.dof)


def rotation_log(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix (small angles are all we need)."""
    w = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    s = np.linalg.norm(w)
    c = 0.5 * (np.trace(r) - 1.0)
    angle = np.arctan2(s, c)
    return w if s < 1e-15 else w * (angle / s)


@pytest.mark.parametrize("urdf", [PUMA_URDF, COMBINED_URDF], ids=["puma560", "combined"])
def test_fk_and_jacobian_match_roboticstoolbox(urdf) -> None:
    robot = grasp_rs.Robot.from_urdf(urdf)
    assert robot.joint_names[:6] == [f"puma_joint{i}" for i in range(1, 7)]
    assert len(FIXTURE["cases"]) == 64
    for n, case in enumerate(FIXTURE["cases"]):
        q = np.full(robot.dof, 0.3)
        q[:6] = case["q"]
        fk = robot.forward_kinematics(q)
        np.testing.assert_allclose(fk["puma_link6"], np.array(case["fkine"]), atol=1e-10, err_msg=f"case {n}")
        j = robot.jacobian(q, "puma_link6")
        assert j.shape == (6, robot.dof)
        np.testing.assert_allclose(j[:, :6], np.array(case["jacob0"]), atol=1e-10, err_msg=f"case {n}")
        assert np.all(j[:, 6:] == 0.0)


def test_limits_match_fixture(puma: grasp_rs.Robot) -> None:
    lim = puma.limits
    assert lim.shape == (6, 2) and lim.dtype == np.float64
    np.testing.assert_allclose(lim, np.array([d["qlim_rad"] for d in FIXTURE["dh"]]), atol=1e-12)


def test_names(robot: grasp_rs.Robot) -> None:
    assert robot.dof == 15 == len(robot.joint_names)
    assert len(set(robot.link_names)) == len(robot.link_names)
    fk = robot.forward_kinematics(np.zeros(15))
    assert list(fk) == robot.link_names
    for t in fk.values():
        assert t.shape == (4, 4)
        np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-12)
        np.testing.assert_array_equal(t[3], [0, 0, 0, 1])


@pytest.mark.parametrize("link", ["puma_link3", "puma_link6", "finger1_tip", "finger2_link2", "thumb_tip"])
def test_jacobian_matches_finite_differences(robot: grasp_rs.Robot, link: str) -> None:
    rng = np.random.default_rng(7)
    h = 1e-6
    offset = np.array([0.01, -0.02, 0.03])  # a point fixed on the link (link frame)
    for _ in range(5):
        q = random_q(robot, rng)
        t0 = robot.forward_kinematics(q)[link]
        j = robot.jacobian(q, link, offset, frame="link")
        # The same point given in world coordinates gives the same Jacobian.
        pw = t0[:3, :3] @ offset + t0[:3, 3]
        np.testing.assert_allclose(robot.jacobian(q, link, pw), j, atol=1e-12)
        fd = np.zeros_like(j)
        for k in range(robot.dof):
            dq = np.zeros(robot.dof)
            dq[k] = h
            tp = robot.forward_kinematics(q + dq)[link]
            tm = robot.forward_kinematics(q - dq)[link]
            pp = tp[:3, :3] @ offset + tp[:3, 3]
            pm = tm[:3, :3] @ offset + tm[:3, 3]
            fd[:3, k] = (pp - pm) / (2 * h)
            fd[3:, k] = rotation_log(tp[:3, :3] @ tm[:3, :3].T) / (2 * h)
        np.testing.assert_allclose(j, fd, atol=1e-7)


def test_fingertip_jacobian_matches_finite_differences(robot: grasp_rs.Robot) -> None:
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(5):
        q = random_q(robot, rng)
        j = robot.fingertip_jacobian(q)
        assert j.shape == (9, 15)
        fd = np.zeros_like(j)
        for k in range(15):
            dq = np.zeros(15)
            dq[k] = h
            fd[:, k] = (robot.fingertip_positions(q + dq) - robot.fingertip_positions(q - dq)).ravel() / (2 * h)
        np.testing.assert_allclose(j, fd, atol=1e-7)
        # Each block equals the positional rows of the point Jacobian of that tip.
        for i, tip in enumerate(["finger1_tip", "finger2_tip", "thumb_tip"]):
            np.testing.assert_allclose(j[3 * i : 3 * i + 3], robot.jacobian(q, tip)[:3], atol=1e-14)
        fk = robot.forward_kinematics(q)
        np.testing.assert_allclose(robot.fingertip_positions(q)[2], fk["thumb_tip"][:3, 3], atol=1e-15)


def test_custom_tips_and_offsets(robot: grasp_rs.Robot) -> None:
    q = np.linspace(-0.3, 0.3, 15)
    tips = ["finger1_link3", "finger2_link3", "thumb_link3"]
    off = np.array([[0.0, 0.0, 0.01], [0.01, 0.0, 0.0], [0.0, 0.01, 0.0]])
    j = robot.fingertip_jacobian(q, tips, off)
    for i in range(3):
        np.testing.assert_allclose(j[3 * i : 3 * i + 3], robot.jacobian(q, tips[i], off[i], frame="link")[:3], atol=1e-14)


def test_base_pose_moves_everything(robot: grasp_rs.Robot) -> None:
    r = grasp_rs.Robot.from_urdf(COMBINED_URDF)
    c, s = np.cos(0.4), np.sin(0.4)
    base = np.array([[c, -s, 0, 0.5], [s, c, 0, -0.2], [0, 0, 1, 0.1], [0, 0, 0, 1.0]])
    r.set_base_pose(base)
    np.testing.assert_allclose(r.base_pose, base, atol=1e-15)
    q = np.full(15, 0.2)
    a, b = robot.forward_kinematics(q), r.forward_kinematics(q)
    for name in a:
        np.testing.assert_allclose(b[name], base @ a[name], atol=1e-12)
    ja, jb = robot.jacobian(q, "thumb_tip"), r.jacobian(q, "thumb_tip")
    np.testing.assert_allclose(jb[:3], base[:3, :3] @ ja[:3], atol=1e-12)
    np.testing.assert_allclose(jb[3:], base[:3, :3] @ ja[3:], atol=1e-12)


def test_from_urdf_string_equals_file() -> None:
    a = grasp_rs.Robot.from_urdf(PUMA_URDF)
    b = grasp_rs.Robot.from_urdf_string(PUMA_URDF.read_text(), mesh_dir=PUMA_URDF.parent)
    q = np.array(FIXTURE["cases"][0]["q"])
    np.testing.assert_array_equal(a.forward_kinematics(q)["puma_link6"], b.forward_kinematics(q)["puma_link6"])
    assert a.joint_names == b.joint_names and a.link_names == b.link_names


def test_accepts_lists_and_non_contiguous_arrays(puma: grasp_rs.Robot) -> None:
    q = np.array(FIXTURE["cases"][3]["q"])
    wide = np.zeros(12)
    wide[::2] = q
    ref = puma.jacobian(q, "puma_link6")
    np.testing.assert_array_equal(puma.jacobian(list(q), "puma_link6"), ref)
    np.testing.assert_array_equal(puma.jacobian(wide[::2], "puma_link6"), ref)


def test_default_fingertips_come_from_the_robot_description(tmp_path: pathlib.Path) -> None:
    robot = grasp_rs.Robot.from_urdf(COMBINED_URDF)
    assert robot.fingertip_links == ["finger1_tip", "finger2_tip", "thumb_tip"]
    q = np.zeros(robot.dof)
    tips = robot.fingertip_links
    np.testing.assert_array_equal(robot.fingertip_positions(q), robot.fingertip_positions(q, tips))
    # No description beside a copied URDF: tips must be given.
    lone = tmp_path / "lone.urdf"
    lone.write_text(COMBINED_URDF.read_text())
    r = grasp_rs.Robot.from_urdf(lone)
    assert r.fingertip_links is None
    with pytest.raises(ValueError, match="no robot description was read: pass tips"):
        r.fingertip_positions(q)
    # An explicit description (here the shipped one) also serves a URDF string.
    d = COMBINED_URDF.with_name("puma560_salisbury.robot.toml")
    s = grasp_rs.Robot.from_urdf_string(COMBINED_URDF.read_text(), description=d)
    assert s.fingertip_links == tips
    with pytest.raises(grasp_rs.InvalidInputError, match="robot.toml"):
        grasp_rs.Robot.from_urdf(PUMA_URDF, description=d)
