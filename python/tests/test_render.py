"""`grasp_rs.render`: the same picture as `grasp render` from a report dict; bad options
raise `InvalidInputError` naming the option."""

from __future__ import annotations

import pathlib
import struct

import pytest

import grasp_rs


@pytest.fixture(scope="module")
def report() -> dict[str, object]:
    return dict(grasp_rs.plan(grasp_rs.Scene.default()).report)


def png_size(path: pathlib.Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    return int(w), int(h)


def test_render_png_and_svg(report: dict[str, object], tmp_path: pathlib.Path) -> None:
    png = tmp_path / "grasp.png"
    grasp_rs.render(report, png, view="top", size=(320, 240))
    assert png_size(png) == (320, 240)
    svg = tmp_path / "grasp.svg"
    grasp_rs.render(report, svg, plot="wrist", size=(300, 200))
    text = svg.read_text()
    assert text.startswith("<svg") and "Fig. 8" in text and "<polyline" in text


@pytest.mark.parametrize(
    ("kwargs", "option"),
    [
        ({"view": "under"}, "view"),
        ({"size": (50, 600)}, "size"),
        ({"size": (-1, 600)}, "size"),
        ({"plot": "all"}, "plot"),
        ({"frame": "object"}, "frame"),
    ],
)
def test_bad_options_name_the_option(
    report: dict[str, object], tmp_path: pathlib.Path, kwargs: dict[str, object], option: str
) -> None:
    out = tmp_path / "bad.png"
    with pytest.raises(grasp_rs.InvalidInputError, match=f"render option `{option}`"):
        grasp_rs.render(report, out, **kwargs)  # type: ignore[arg-type]
    assert not out.exists()


def test_bad_output_name(report: dict[str, object], tmp_path: pathlib.Path) -> None:
    with pytest.raises(grasp_rs.InvalidInputError, match="must end in .png or .svg"):
        grasp_rs.render(report, tmp_path / "grasp.jpg")
