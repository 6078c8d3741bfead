"""Stability results from Python, re-checked from scratch in numpy (3-D geometry on the
face normals, not the planner's 2-D numbers), and the Ferrari–Canny ε cross-checked with
qhull (scipy.spatial.ConvexHull) on the same wrenches."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import grasp_rs
from conftest import ASSETS

MU = 0.5
# The paper's point contacts (no edge margin): the geometry these re-checks and the
# LP-vs-regions comparison are about.
PAPER = 0.0


def box() -> grasp_rs.Polyhedron:
    return grasp_rs.Polyhedron.box(0.06, 0.04, 0.08)


def prism() -> grasp_rs.Polyhedron:
    return grasp_rs.Polyhedron.from_mesh(ASSETS / "meshes" / "prism.obj")


def hull20() -> grasp_rs.Polyhedron:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(14, 3)) * np.array([0.04, 0.03, 0.05])
    return grasp_rs.Polyhedron.convex_hull(pts)


def in_cone(d: np.ndarray, n: np.ndarray, mu: float, slack: float = 1e-9) -> bool:
    """Whether direction d lies in the friction cone of a contact with outward normal n."""
    d = d / np.linalg.norm(d)
    normal = -d @ n  # component into the object
    tangential = np.linalg.norm(d + normal * n)
    return bool(normal > 0 and tangential <= mu * normal + slack)


def inside_face(poly: grasp_rs.Polyhedron, face: int, p: np.ndarray, tol: float = 1e-9) -> bool:
    """Point on a convex face polygon (within tol of its plane and inside every edge)."""
    v = poly.vertices[poly.faces[face]]
    n = poly.normals[face]
    if abs(n @ p - poly.offsets[face]) > tol:
        return False
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        if np.cross(b - a, p - a) @ n < -tol:
            return False
    return True


def check_grasp(poly: grasp_rs.Polyhedron, g: Mapping[str, Any], mu: float) -> None:
    assert g["status"] == "stable"
    m, d = g["plane"]["normal"], g["plane"]["offset"]
    assert np.isclose(np.linalg.norm(m), 1.0)
    focus = g["focus"]
    assert abs(m @ focus - d) < 1e-9
    pts = np.array([c["point"] for c in g["contacts"]])
    dirs = np.array([c["force_direction"] for c in g["contacts"]])
    mags = np.array([c["force_magnitude"] for c in g["contacts"]])
    for c, face in zip(g["contacts"], g["faces"]):
        assert c["face"] == face
        p, n = c["point"], c["normal"]
        np.testing.assert_allclose(n, poly.normals[face], atol=1e-12)
        # Contact on its face and in the grasp plane.
        assert inside_face(poly, face, p), (face, p)
        assert abs(m @ p - d) < 1e-9
        # Line contact → focus inside the 3-D friction cone at the contact.
        assert in_cone(focus - p, n, mu), (face, p, focus)
        np.testing.assert_allclose(c["force_direction"], (focus - p) / np.linalg.norm(focus - p), atol=1e-9)
        # Every point of the contact segment sees the focus inside its 3-D cone (the
        # segment is not too long), and the segment lies on the face and in the plane.
        a, b = c["segment"]
        assert np.isclose(np.linalg.norm(b - a), c["segment_length"], atol=1e-9)
        for t in np.linspace(0.0, 1.0, 11):
            s = a + t * (b - a)
            assert inside_face(poly, face, s, 1e-8) and abs(m @ s - d) < 1e-9
            assert in_cone(focus - s, n, mu, 1e-7), (face, t)
        # The point is inside its segment.
        assert np.linalg.norm(p - a) + np.linalg.norm(b - p) <= c["segment_length"] + 1e-9
        # μ' of eq. (1), from the angle between the plane and the face normal.
        sin_t = abs(m @ n)
        tan_t = sin_t / np.sqrt(1 - sin_t**2)
        mu_eff = np.sqrt(1 - sin_t**2) * np.sqrt(max(mu**2 - tan_t**2, 0.0))
        assert np.isclose(c["effective_mu"], mu_eff, atol=1e-9)
    assert g["margin"] == pytest.approx(min(c["segment_length"] for c in g["contacts"]), abs=1e-9)
    # Focus strictly inside the contact triangle (barycentric coordinates in the plane).
    e1, e2 = g["plane"]["e1"], g["plane"]["e2"]
    P = np.array([[p @ e1, p @ e2, 1.0] for p in pts]).T
    bary = np.linalg.solve(P, np.array([focus @ e1, focus @ e2, 1.0]))
    assert np.all(bary > 1e-6), bary
    # Equilibrium: positive forces along the lines through the focus sum to zero; the
    # magnitudes are the null vector of [d₁ d₂ d₃], recomputed here.
    assert np.all(mags > 0) and np.isclose(mags.sum(), 1.0)
    np.testing.assert_allclose(mags @ dirs, np.zeros(3), atol=1e-9)
    _, sv, vt = np.linalg.svd(dirs.T)
    null = vt[-1] * np.sign(vt[-1].sum())
    assert sv[-1] < 1e-9 and np.all(null > 0)
    np.testing.assert_allclose(null / null.sum(), mags, atol=1e-7)
    torque = sum(np.cross(p - focus, f * dd) for p, f, dd in zip(pts, mags, dirs))
    np.testing.assert_allclose(torque, np.zeros(3), atol=1e-12)


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """grasp_core::quality::tangent_basis: t₁ = normalise(e × n) for the axis e least
    aligned with n (ties to the lower axis), t₂ = n × t₁."""
    a = np.abs(n)
    if a[0] <= a[1] and a[0] <= a[2]:
        e = np.array([1.0, 0, 0])
    elif a[1] <= a[2]:
        e = np.array([0, 1.0, 0])
    else:
        e = np.array([0, 0, 1.0])
    t1 = np.cross(e, n)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def wrenches(poly: grasp_rs.Polyhedron, g: Mapping[str, Any], mu: float, edges: int = 8) -> np.ndarray:
    """Primitive wrenches of the L1 grasp wrench space (grasp_core::quality::grasp_wrenches):
    cone edges f = −n + μ(cos a t₁ + sin a t₂), w = [f; (p − c) × f / r], r = max radius."""
    c, r = poly.centroid, poly.max_radius
    out = []
    for k in g["contacts"]:
        n = k["normal"] / np.linalg.norm(k["normal"])
        t1, t2 = tangent_basis(n)
        for j in range(edges):
            a = 2 * np.pi * j / edges
            f = -n + mu * (np.cos(a) * t1 + np.sin(a) * t2)
            out.append(np.concatenate([f, np.cross((k["point"] - c) / r, f)]))
    return np.array(out)


def epsilon_qhull(w: np.ndarray) -> float:
    hull = ConvexHull(w)
    # equations: [unit normal, offset], normal·x + offset ≤ 0 inside; dist(0, facet) = −offset.
    dist = -hull.equations[:, -1]
    return float(max(dist.min(), 0.0))


# (name, object, triple or None = the first stable triples found, μ)
CASES = [
    ("box", box, (0, 1, 4), MU),
    ("box", box, (0, 1, 2), MU),
    ("box", box, (2, 3, 5), 0.3),
    ("box-corner", box, (0, 2, 4), 1.0),
    ("prism", prism, None, MU),
    ("hull", hull20, None, MU),
]
IDS = [f"{c[0]}-{c[2]}-mu{c[3]}" for c in CASES]


def stable_triples(poly: grasp_rs.Polyhedron, mu: float, limit: int = 6) -> list[tuple[int, int, int]]:
    out = []
    for t in itertools.combinations(range(len(poly)), 3):
        if grasp_rs.stable_grasp(poly, t, mu, quality=False, tip_radius=PAPER)["status"] == "stable":
            out.append(t)
        if len(out) == limit:
            break
    return out


@pytest.mark.parametrize("name,make,faces,mu", CASES, ids=IDS)
@pytest.mark.parametrize("method", ["lp", "regions"])
def test_stable_grasp_rechecked_in_numpy(name, make, faces, mu, method) -> None:
    poly = make()
    triples = [faces] if faces is not None else stable_triples(poly, mu)
    assert triples, "the object must have stable triples"
    for t in triples:
        g = grasp_rs.stable_grasp(poly, t, mu, method=method, tip_radius=PAPER)
        assert g["status"] == "stable", g
        assert g["method"] == method and list(g["faces"]) == list(t)
        check_grasp(poly, g, mu)


@pytest.mark.parametrize("name,make,faces,mu", CASES, ids=IDS)
def test_lp_and_regions_agree(name, make, faces, mu) -> None:
    """The single LP and the paper's 64 regions give the same margin, also with the plane
    offset free (the random hull; e.g. its triple (0, 1, 2): 0.01708 m): the LP optimises
    the offset as a variable, the regions method exactly over its breakpoint intervals."""
    poly = make()
    for t in [faces] if faces is not None else stable_triples(poly, mu):
        a = grasp_rs.stable_grasp(poly, t, mu, method="lp", quality=False, tip_radius=PAPER)
        b = grasp_rs.stable_grasp(poly, t, mu, method="regions", quality=False, tip_radius=PAPER)
        assert a["status"] == "stable" and b["status"] == "stable", t
        assert a["margin"] == pytest.approx(b["margin"], rel=1e-7, abs=1e-12), t


@pytest.mark.parametrize("name,make,faces,mu", CASES, ids=IDS)
def test_epsilon_matches_qhull(name, make, faces, mu) -> None:
    poly = make()
    for t in [faces] if faces is not None else stable_triples(poly, mu):
        g = grasp_rs.stable_grasp(poly, t, mu, tip_radius=PAPER)
        assert g["status"] == "stable", t
        q = g["quality"]
        w = wrenches(poly, g, mu)
        assert w.shape == (24, 6)
        eps = epsilon_qhull(w)
        assert q["epsilon_l1"] == pytest.approx(eps, rel=1e-7, abs=1e-12), t
        assert q["force_closure"] == (eps > 1e-9)


def test_dict_types() -> None:
    g = grasp_rs.stable_grasp(box(), (0, 1, 4), MU)
    assert g["status"] == "stable"
    assert g["schema_version"] == 1
    assert g["faces"] == [0, 1, 4] and all(isinstance(f, int) for f in g["faces"])
    for key in ("focus", "effective_mu"):
        assert isinstance(g[key], np.ndarray) and g[key].dtype == np.float64 and g[key].shape == (3,)
    assert g["contacts"][0]["segment"].shape == (2, 3)
    assert g["plane"]["offset_interval"].shape == (2,)
    assert isinstance(g["margin"], float) and isinstance(g["quality"]["force_closure"], bool)


def test_no_stable_grasp_is_a_status_or_raises() -> None:
    # Three faces of one corner of a box: all three cones point away from a common region.
    poly = box()
    r = grasp_rs.stable_grasp(poly, (0, 2, 4), 0.05)
    assert r["status"] == "no_stable_grasp" and r["reason"] and r["reason_code"]
    with pytest.raises(grasp_rs.NoGraspError, match="no stable grasp"):
        grasp_rs.stable_grasp(poly, (0, 2, 4), 0.05, raise_on_failure=True)
    assert not issubclass(grasp_rs.NoGraspError, ValueError)


def test_rank_triples_sorted_and_consistent() -> None:
    poly = prism()
    ranked = grasp_rs.rank_triples(poly, MU, 4)
    assert 1 <= len(ranked) <= 4
    margins = [g["margin"] for g in ranked]
    # Sorted by margin; margins within 1e-9 × max radius are ties (decided by ε).
    tie = 1e-9 * poly.max_radius
    assert all(a >= b - tie for a, b in zip(margins, margins[1:])), margins
    for g in ranked:
        check_grasp(poly, g, MU)
        again = grasp_rs.stable_grasp(poly, (g["faces"][0], g["faces"][1], g["faces"][2]), MU)
        assert again["status"] == "stable"
        assert again["margin"] == pytest.approx(g["margin"], rel=1e-9)
    # The best ranked margin is the best over all triples.
    outcomes = [grasp_rs.stable_grasp(poly, t, MU, quality=False) for t in itertools.combinations(range(len(poly)), 3)]
    best = max(o["margin"] for o in outcomes if o["status"] == "stable")
    assert ranked[0]["margin"] == pytest.approx(best, rel=1e-9)


def test_polyhedron_accessors() -> None:
    poly = box()
    assert len(poly) == 6 and poly.vertices.shape == (8, 3) and poly.normals.shape == (6, 3)
    assert poly.volume == pytest.approx(0.06 * 0.04 * 0.08)
    np.testing.assert_allclose(poly.areas, [0.04 * 0.08] * 2 + [0.06 * 0.08] * 2 + [0.06 * 0.04] * 2)
    np.testing.assert_allclose(poly.centroids, 0.5 * np.array([0.06, 0.04, 0.08])[None, :] * poly.normals, atol=1e-15)
    np.testing.assert_allclose(poly.centroid, 0.0, atol=1e-15)
    assert poly.max_radius == pytest.approx(0.5 * np.linalg.norm([0.06, 0.04, 0.08]))
    # Round trip through the vertices/faces constructor keeps the faces.
    again = grasp_rs.Polyhedron(poly.vertices, poly.faces)
    np.testing.assert_allclose(again.normals, poly.normals)
    # The OBJ and STL box meshes merge to 6 faces.
    for f in ("box.obj", "box.stl"):
        assert len(grasp_rs.Polyhedron.from_mesh(ASSETS / "meshes" / f)) == 6


def test_true_surface_check_and_fingertip_verdict() -> None:
    """Every stable result carries its true-surface check; the default fingertip is the
    default robot's (the planner's verdict), `tip_radius=0` the paper's point contacts,
    whose box segments are longer (no edge margin)."""
    b = box()
    default = grasp_rs.stable_grasp(b, (0, 1, 4), MU)
    assert default["status"] == "stable"
    check = default["surface_check"]
    assert check["passed"] and not check["approximated"]
    assert len(check["contacts"]) == 3
    assert all(c["ok"] and c["triangles_checked"] >= 1 for c in check["contacts"])
    paper = grasp_rs.stable_grasp(b, (0, 1, 4), MU, tip_radius=0.0)
    assert paper["margin"] > default["margin"]
    ranked = grasp_rs.rank_triples(b, MU, 3, tip_radius=0.0)
    assert ranked and all(r["surface_check"]["passed"] for r in ranked)
    with pytest.raises(ValueError, match="tip_radius"):
        grasp_rs.stable_grasp(b, (0, 1, 4), MU, tip_radius=-1.0)
