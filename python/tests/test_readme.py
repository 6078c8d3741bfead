"""The README's "Python quick start" runs as written (from the repository root)."""

from __future__ import annotations

import os
import re

import pytest

from conftest import REPO


def quick_start() -> str:
    text = (REPO / "README.md").read_text()
    section = re.search(r"^## Python quick start\n(.*?)(?=^## )", text, re.S | re.M)
    assert section, "README.md has no '## Python quick start' section"
    block = re.search(r"```python\n(.*?)```", section.group(1), re.S)
    assert block, "the quick start has no ```python block"
    return block.group(1)


def test_readme_quick_start_runs(tmp_path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    code = quick_start()
    # Relative asset paths resolve from the repository root; outputs go to a temp dir.
    monkeypatch.chdir(REPO)
    code = code.replace('"grasp.mcap"', repr(os.fspath(tmp_path / "grasp.mcap")))
    namespace: dict[str, object] = {"__name__": "__readme__"}
    exec(compile(code, "README.md (Python quick start)", "exec"), namespace)
    out = capsys.readouterr().out
    assert out.startswith("stable ")
    assert "feasible" in out and "bad input: face index 9" in out
    assert (tmp_path / "grasp.mcap").stat().st_size > 0
    assert len(namespace["best"]) == 3  # type: ignore[arg-type]
