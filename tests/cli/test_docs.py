"""The documentation site builds with warnings as errors (`make docs`), and it holds what it promises."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_docs_site_builds_strictly_with_the_cli_and_api_references(tmp_path):
    exe = Path(sys.executable).with_name("mkdocs")
    p = subprocess.run([str(exe), "build", "--strict", "-d", str(tmp_path / "site")], cwd=ROOT, capture_output=True,
                       text=True, timeout=600, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    site = tmp_path / "site"
    cli = (site / "cli" / "index.html").read_text()
    for cmd in ("demo", "render", "camera", "study", "retrieve", "scenes", "examples", "sweep", "bench"):
        assert f"mitsuba-ir {cmd}" in cli, cmd  # every command's help, generated
    assert "integration time tau [s]" in cli  # units survive
    api = (site / "api" / "physics" / "index.html").read_text()
    assert "planck_dT" in api and "hotspot_temperature" in api  # the API reference from the docstrings
    tut = (site / "tutorials" / "own-target" / "index.html").read_text()
    assert "tapered_body" in tut and "scene_with_temperature_map" in tut  # the example, included from its file
