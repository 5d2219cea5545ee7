"""The documentation builds from the docstrings without a warning (``mkdocs build --strict``), and
the pages hold what they promise: the API from the docstrings, every command's --help."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_docs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    yaml = pytest.importorskip("yaml")
    docs = tmp_path / "docs"
    shutil.copytree(ROOT / "docs", docs)
    cfg = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    cfg["docs_dir"] = str(docs)
    cfg["hooks"] = [str(docs / "hooks.py")]
    cfg["plugins"][1]["mkdocstrings"]["handlers"]["python"]["paths"] = [str(ROOT / "src")]
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(cfg))
    site = tmp_path / "site"
    p = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(tmp_path / "mkdocs.yml"),
                        "-d", str(site)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    api = (site / "api" / "index.html").read_text()
    # docstrings made it in: the api's functions and the notebook helpers, with their own words
    for name in ("load_scenario", "monte_carlo", "campaign", "compare", "mutual_information"):
        assert name in api, name
    assert "Miller-Madow" in api
    cli = (site / "cli" / "index.html").read_text()
    for command in ("apollo-descent fly", "apollo-descent montecarlo", "apollo-descent report", "apollo-descent dsky",
                    "apollo-descent padload"):
        assert command in cli
    assert "--from-campaign" in cli
