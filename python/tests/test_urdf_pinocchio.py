"""Every shipped URDF (assets/robots/*.urdf) read by an independent parser, Pinocchio
(urdfdom-based, the `pin` wheel), and compared with grasp_rs: the actuated joints, the
world pose of every link frame at random configurations, and the number of collision
geometries per link (urdfdom skips elements it does not know, such as `<capsule>` in a
URDF 1.0 file, so a non-standard element shows up as a missing geometry)."""

from __future__ import annotations

import pathlib
from collections import Counter
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import grasp_rs
from conftest import ASSETS

URDFS = sorted((ASSETS / "robots").glob("*.urdf"))
CONFIGURATIONS = 24


def test_every_shipped_robot_is_compared() -> None:
    names = {p.name for p in URDFS}
    assert {"puma560.urdf", "salisbury_hand.urdf", "puma560_salisbury.urdf"} <= names


def load_pinocchio(path: pathlib.Path) -> tuple[Any, Any]:
    model, collision, _visual = pin.buildModelsFromUrdf(
        str(path), package_dirs=[str(path.parent)]
    )
    return model, collision


def pinocchio_q(model: Any, robot: grasp_rs.Robot, q: np.ndarray) -> np.ndarray:
    """grasp_rs `q` (joint_names order) as Pinocchio's configuration vector: one entry per
    revolute/prismatic joint, (cos θ, sin θ) for a continuous (unbounded revolute) one."""
    index = {name: k for k, name in enumerate(robot.joint_names)}
    out = pin.neutral(model)
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        value = q[index[model.names[jid]]]
        if joint.nq == 1:
            out[joint.idx_q] = value
        elif joint.nq == 2 and joint.nv == 1:
            out[joint.idx_q : joint.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            raise AssertionError(f"joint {model.names[jid]}: nq {joint.nq} not expected")
    return np.asarray(out)


def random_q(robot: grasp_rs.Robot, rng: np.random.Generator) -> np.ndarray:
    lim = robot.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -np.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.pi)
    return np.asarray(lo + (hi - lo) * rng.uniform(0.0, 1.0, size=robot.dof))


@pytest.mark.parametrize("path", URDFS, ids=[p.name for p in URDFS])
def test_joints_match(path: pathlib.Path) -> None:
    robot = grasp_rs.Robot.from_urdf(path)
    model, _ = load_pinocchio(path)
    names = list(model.names)[1:]  # 0 is "universe"
    assert sorted(names) == sorted(robot.joint_names)
    assert model.nv == robot.dof == len(names)


@pytest.mark.parametrize("path", URDFS, ids=[p.name for p in URDFS])
def test_link_frames_match(path: pathlib.Path) -> None:
    robot = grasp_rs.Robot.from_urdf(path)
    model, _ = load_pinocchio(path)
    data = model.createData()
    body_frames = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    assert set(robot.link_names) <= body_frames | {model.frames[0].name}
    rng = np.random.default_rng(14)
    configurations = [np.zeros(robot.dof)] + [random_q(robot, rng) for _ in range(CONFIGURATIONS)]
    for q in configurations:
        ours = robot.forward_kinematics(q)
        pin.framesForwardKinematics(model, data, pinocchio_q(model, robot, q))
        for link, pose in ours.items():
            fid = model.getFrameId(link, pin.FrameType.BODY)
            theirs = data.oMf[fid].homogeneous
            err = np.abs(pose - theirs).max()
            assert err < 1e-9, f"{path.name} link {link} at q = {q.tolist()}: {err:.3e}"


@pytest.mark.parametrize("path", URDFS, ids=[p.name for p in URDFS])
def test_collision_geometry_counts_match(path: pathlib.Path) -> None:
    robot = grasp_rs.Robot.from_urdf(path)
    model, collision = load_pinocchio(path)
    theirs = Counter(model.frames[g.parentFrame].name for g in collision.geometryObjects)
    ours = {link: n for link, n in robot.collision_counts.items() if n > 0}
    assert dict(theirs) == ours
    assert sum(ours.values()) == len(collision.geometryObjects) > 0
