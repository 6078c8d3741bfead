"""The Python results are built straight from the Rust values (a serde serializer, no JSON
detour): they must be exactly what the JSON path gives — `json.loads` of the CLI's JSON
(`serde_json::to_value`: maps are BTreeMaps, so keys sorted), with float vectors as
float64 ndarrays (1-D, or 2-D for equal-length rows of floats), ints and empty arrays as
lists, non-finite floats (JSON null) as None. Same keys, same order, same types, same
values bit for bit."""

from __future__ import annotations

import itertools
import json
import pickle
import subprocess
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

import grasp_rs
from conftest import REPO

GRASP = REPO / "target" / "release" / "grasp"
BOX = (0.06, 0.04, 0.08)


def cli_json(*args: str) -> Any:
    if not GRASP.exists():
        pytest.fail(f"{GRASP} is missing: run `cargo build --release -p grasp-cli` (make py-test does)")
    out = subprocess.run([str(GRASP), *args, "--json", "-"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def json_path(v: Any, numpy_floats: bool = True, sort_keys: bool = False) -> Any:
    """What the JSON path made of `json.loads` output (`sort_keys`: for JSON text written
    from the struct directly, in declaration order, rather than through a BTreeMap)."""
    if isinstance(v, dict):
        items = sorted(v.items()) if sort_keys else v.items()
        return {k: json_path(x, numpy_floats, sort_keys) for k, x in items}
    if isinstance(v, list):
        if numpy_floats and v:
            if all(type(x) is float for x in v):
                return np.array(v, dtype=np.float64)
            if all(isinstance(r, list) and r and all(type(x) is float for x in r) for r in v):
                if len({len(r) for r in v}) == 1:
                    return np.array(v, dtype=np.float64)
        return [json_path(x, numpy_floats, sort_keys) for x in v]
    return v


def assert_identical(got: Any, want: Any, path: str = "") -> None:
    assert type(got) is type(want), (path, type(got), type(want))
    if isinstance(want, dict):
        assert list(got) == list(want), (path, list(got), list(want))
        for k in want:
            assert_identical(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            assert_identical(g, w, f"{path}[{i}]")
    elif isinstance(want, np.ndarray):
        assert got.dtype == want.dtype == np.float64, path
        assert got.shape == want.shape, (path, got.shape, want.shape)
        assert got.flags.c_contiguous, path
        assert got.tobytes() == want.tobytes(), (path, got, want)
    elif isinstance(want, float):
        assert got.hex() == want.hex(), (path, got, want)
    else:
        assert got == want, (path, got, want)


def assert_result_identical(got: Any, want: dict[str, Any], path: str = "") -> None:
    """A `StabilityResult` read entry by entry (each converted on its own, in reverse key
    order), then as a whole: both exactly the JSON path's dict."""
    assert isinstance(got, Mapping), (path, type(got))
    assert isinstance(got, grasp_rs.StabilityResult), (path, type(got))
    assert list(got) == list(want) and list(got.keys()) == list(want) and len(got) == len(want), path
    for k in reversed(list(want)):
        assert k in got, (path, k)
        assert_identical(got[k], want[k], f"{path}.{k}")
        assert got[k] is got[k] and got.get(k) is got[k], (path, k)  # converted once
    assert "no such key" not in got and got.get("no such key", 7) == 7
    with pytest.raises(KeyError):
        got["no such key"]
    whole: Any = got.to_dict()
    assert_identical(whole, want, f"{path} to_dict")
    assert all(whole[k] is got[k] for k in want), path
    assert [k for k, _ in got.items()] == list(want), path


def count_outcomes(outs: list[Any]) -> tuple[int, int]:
    stable = sum(o["status"] == "stable" for o in outs)
    return stable, len(outs) - stable


def check_triple(poly: grasp_rs.Polyhedron, source: list[str], triple: tuple[int, ...], mu: float) -> Any:
    a, b, c = triple
    faces = (a, b, c)
    want = json_path(cli_json("stability", *source, "--faces", ",".join(map(str, faces)), "--mu", repr(mu)))
    got = grasp_rs.stable_grasp(poly, faces, mu)
    assert_result_identical(got, want, str(faces))
    # The whole dict first (no entry read before): the same.
    assert_identical(grasp_rs.stable_grasp(poly, faces, mu).to_dict(), want, f"{faces} fresh to_dict")
    # Without quality: the same dict with the quality's fields null (the JSON path's
    # `QualityRepr` of no quality).
    plain = grasp_rs.stable_grasp(poly, faces, mu, quality=False)
    if want["status"] == "stable":
        want = dict(want, quality={k: None for k in want["quality"]})
    assert_result_identical(plain, want, f"{faces} without quality")
    return got


@pytest.mark.parametrize("mu", [0.5, 0.15])
def test_stable_grasp_identical_to_json_path_on_every_box_triple(mu: float) -> None:
    poly = grasp_rs.Polyhedron.box(*BOX)
    source = ["--box", ",".join(map(repr, BOX))]
    outs = [check_triple(poly, source, t, mu) for t in itertools.combinations(range(6), 3)]
    stable, failed = count_outcomes(outs)
    assert stable > 0 and failed > 0, (stable, failed)


def random_hull_obj(tmp_path, seed: int) -> tuple[grasp_rs.Polyhedron, Any]:
    rng = np.random.default_rng(seed)
    hull = grasp_rs.Polyhedron.convex_hull(rng.normal(size=(14, 3)) * np.array([0.04, 0.03, 0.05]))
    path = tmp_path / f"hull{seed}.obj"
    lines = ["v " + " ".join(repr(float(c)) for c in v) for v in hull.vertices]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in hull.faces]
    path.write_text("\n".join(lines) + "\n")
    return grasp_rs.Polyhedron.from_mesh(path), path


@pytest.mark.parametrize("seed", [3, 11])
def test_stable_grasp_and_rank_identical_to_json_path_on_random_hulls(tmp_path, seed: int) -> None:
    poly, path = random_hull_obj(tmp_path, seed)
    rng = np.random.default_rng(seed + 100)
    triples = list(itertools.combinations(range(len(poly)), 3))
    outs = []
    for mu in (0.3, 0.6, 1.0):
        for i in rng.choice(len(triples), size=20, replace=False):
            outs.append(check_triple(poly, ["--mesh", str(path)], triples[i], mu))
        ranked = grasp_rs.rank_triples(poly, mu, 6)
        want = json_path(cli_json("rank", str(path), "--mu", repr(mu), "--top", "6"))
        assert isinstance(want, list) and len(ranked) == len(want), f"rank mu={mu}"
        for i, (g, w) in enumerate(zip(ranked, want)):
            assert_result_identical(g, w, f"rank mu={mu} [{i}]")
        assert ranked
    stable, failed = count_outcomes(outs)
    assert stable > 0 and failed > 0, (stable, failed)


def test_stability_result_pickles_as_its_dict_and_compares_as_one() -> None:
    poly = grasp_rs.Polyhedron.box(*BOX)
    for faces in [(0, 1, 4), (0, 2, 4)]:
        r = grasp_rs.stable_grasp(poly, faces, 0.5 if faces == (0, 1, 4) else 0.05)
        back = pickle.loads(pickle.dumps(r))
        assert type(back) is dict
        assert_identical(back, r.to_dict(), f"{faces} pickled")
        assert repr(r).startswith(f"StabilityResult(status='{r['status']}', faces=[{faces[0]}, {faces[1]}, {faces[2]}]")
        assert dict(r).keys() == r.to_dict().keys()
    fail = grasp_rs.stable_grasp(poly, (0, 2, 4), 0.05)
    assert fail == fail.to_dict() and fail == grasp_rs.stable_grasp(poly, (0, 2, 4), 0.05)
    assert fail != {"status": "stable"} and fail != 3
    with pytest.raises(TypeError):
        hash(fail)


def assert_keys_sorted(v: Any, path: str = "") -> None:
    if isinstance(v, dict):
        assert list(v) == sorted(v), path
        for k, x in v.items():
            assert_keys_sorted(x, f"{path}.{k}")
    elif isinstance(v, list):
        for i, x in enumerate(v):
            assert_keys_sorted(x, f"{path}[{i}]")


def test_plan_results_identical_to_json_path() -> None:
    scene = grasp_rs.Scene.default()
    p = grasp_rs.plan(scene)
    text = json.loads(p.to_json())  # the report struct written directly: declaration order
    assert_identical(p.report, json_path(text, numpy_floats=False, sort_keys=True), "report")
    assert_identical(p.grasp, json_path(text["stability"], sort_keys=True), "grasp")
    # No JSON text of these: BTreeMap order at every level, and the same values.
    assert_keys_sorted(scene.settings)
    assert_keys_sorted(p.trace["rounds"])
    [batch] = grasp_rs.plan_many([scene], verify=True)
    assert_keys_sorted(batch)
    assert batch.pop("physics") == grasp_rs.verify(p.report)
    batch["timings"] = p.report["timings"]
    assert_identical(batch, p.report, "plan_many report")
