"""Shared paths and objects of the Python tests (no test reads outside the repository)."""

from __future__ import annotations

import pathlib

import pytest

import grasp_rs

REPO = pathlib.Path(__file__).resolve().parents[2]
ASSETS = REPO / "assets"
FIXTURES = REPO / "tests" / "fixtures"
COMBINED_URDF = ASSETS / "robots" / "puma560_salisbury.urdf"
PUMA_URDF = ASSETS / "robots" / "puma560.urdf"


@pytest.fixture(scope="session")
def robot() -> grasp_rs.Robot:
    return grasp_rs.Robot.from_urdf(COMBINED_URDF)


@pytest.fixture(scope="session")
def puma() -> grasp_rs.Robot:
    return grasp_rs.Robot.from_urdf(PUMA_URDF)
