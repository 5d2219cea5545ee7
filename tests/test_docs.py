"""The documentation builds from the docstrings without a warning (``mkdocs build --strict``), and
the pages hold what they promise: the API from the docstrings, every command's --help."""

from __future__ import annotations

import re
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


# ---- the repository stands alone: no citation of files outside it; the docs name real code ----------

#: what a citation of the reconstruction notes kept outside the repository looks like: their section
#: sign, their folder, their file names, the seed-file numbers of the source texts
_OUTSIDE = re.compile("|".join([
    "\u00a7",
    r"\bshared/spec\b", r"(?<![\w-])spec/",
    r"\b(?:guidance|control_and_radar|reference_values|missions)\.md\b",
    r"\bseeds?/\d", r"\bseed 00\d",
]))
_TEXT = {".py", ".md", ".toml", ".yml", ".yaml", ".txt", ".js", ".cfg", ".ini", ".ipynb"}
EQ = ROOT / "docs" / "equations.md"
PKG = ROOT / "src" / "apollo_descent"


def _repo_texts():
    files = [ROOT / "README.md", ROOT / "mkdocs.yml", ROOT / "pyproject.toml"]
    for top in ("src", "tests", "tools", "benchmarks", "docs", "examples", ".ci"):
        files += [p for p in sorted((ROOT / top).rglob("*")) if p.is_file() and
                  (p.suffix in _TEXT or p.parent.name == ".ci") and "__pycache__" not in p.parts]
    return [p for p in files if p.is_file() and p.resolve() != Path(__file__).resolve()]


def outside_citations(text: str) -> list[str]:
    """The lines of ``text`` that cite the notes outside the repository."""
    return [line.strip() for line in text.splitlines() if _OUTSIDE.search(line)]


def test_outside_citation_pattern():
    for bad in ("(spec \u00a77.8)", "../shared/spec/guidance.md", "see spec/missions.md", "control_and_radar.md",
                "reference_values.md \u00a72", "seed 001"):
        assert outside_citations(bad), bad
    for good in ("docs/equations.md#check-radar", "the dispersion spec", "--spec apollo11", "../shared/rope/padloads",
                 "test_apollo11_load_against_reference_values", "_spec.toml", "docs/nomenclature.md"):
        assert not outside_citations(good), good


def test_no_citation_of_files_outside_the_repository():
    """Comments, docstrings and pages cite docs/equations.md or the primary sources (R-695, the
    Luminary listings, the pad loads), never the reconstruction notes that users do not have."""
    hits = [f"{p.relative_to(ROOT)}: {line[:100]}" for p in _repo_texts()
            for line in outside_citations(p.read_text(encoding="utf-8", errors="replace"))]
    assert not hits, "cite docs/equations.md#<anchor> or the primary source instead:\n" + "\n".join(hits)


def _anchors() -> set[str]:
    return set(re.findall(r"\{#([a-z0-9-]+)\}", EQ.read_text(encoding="utf-8")))


def test_equation_anchors_cited_exist():
    """Every ``equations.md#anchor`` that code, tests or pages cite is a section of the page."""
    anchors = _anchors()
    assert {"fig-6", "fig-11", "fig-12", "fig-13", "fig-15", "fig-18", "fig-21", "fig-22", "r12"} <= anchors
    missing = []
    for p in _repo_texts() + [EQ]:
        for m in re.finditer(r"equations\.md#([A-Za-z0-9_-]+)", p.read_text(encoding="utf-8", errors="replace")):
            if m.group(1) not in anchors:
                missing.append(f"{p.relative_to(ROOT)}: #{m.group(1)}")
    assert not missing, "no such section in docs/equations.md:\n" + "\n".join(missing)


def _module_names(path: Path) -> set[str]:
    """Names defined at the top level of a module (functions, classes, assignments, imports)."""
    import ast

    names = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return names


def _resolve(rel: str) -> Path | None:
    """The file a page means: relative to the package, to the repository, or (a bare file name, as
    prose inside a package's paragraph writes it) the one of that name in the package."""
    for base in (PKG, ROOT):
        if (base / rel).exists():
            return base / rel
    if "/" not in rel:
        found = sorted(PKG.rglob(rel))
        if found:
            return found[0]
    return None


#: a file named in backticks, optionally with a function: `lgc/guidance.py:guidance_pass`
_FILE_TOKEN = re.compile(r"^((?:[\w.-]+/)*[\w-]+\.(?:py|md|toml))(?::(\w+))?$")
#: the text between a named file and a further function of the same file: ", ", " and ", "(with ", ...
_CHAIN = re.compile(r"^\s*(?:,|,?\s*and|\(with|,\s*DAP)\s*$")


def code_references(text: str) -> list[tuple[str, str | None]]:
    """(file, name) pairs that backticked tokens of a page name: `file.py:name`, the bare names that
    follow it in a list (`lgc/navigation.py:average_g`, `r12`), and dotted module references
    (`world.radar.antenna_drive`)."""
    refs: list[tuple[str, str | None]] = []
    parts = re.split(r"`([^`\n]+)`", text)
    current = None
    for i in range(1, len(parts), 2):
        token, gap = parts[i], parts[i - 1]
        m = _FILE_TOKEN.match(token)
        if m:
            current = m.group(1)
            refs.append((current, m.group(2)))
        elif current and current.endswith(".py") and re.fullmatch(r"[a-z_]\w*", token) and _CHAIN.match(gap):
            refs.append((current, token))
        else:
            current = None
            d = re.fullmatch(r"(world|lgc|sim|ground|crew|agc|campaign|report)((?:\.[a-z_0-9]+)+)", token)
            if d:
                mod = (d.group(1) + d.group(2)).split(".")
                refs.append(("/".join(mod[:-1]) + ".py", mod[-1]))
    return refs


def _check_refs(refs):
    bad = []
    for rel, name in refs:
        path = _resolve(rel)
        if path is None:
            bad.append(f"{rel}: no such file")
        elif name and path.suffix == ".py" and name not in _module_names(path):
            bad.append(f"{rel}: no {name}")
    return bad


def test_code_reference_parser():
    refs = code_references("`lgc/navigation.py:average_g`, `r12` and `r12_velocity`; then `T`, "
                           "`world.radar.antenna_drive` (`HORIZ_LIMIT`)")
    assert refs == [("lgc/navigation.py", "average_g"), ("lgc/navigation.py", "r12"),
                    ("lgc/navigation.py", "r12_velocity"), ("world/radar.py", "antenna_drive")]
    assert _check_refs(refs) == []
    assert _check_refs([("lgc/navigation.py", "no_such_function"), ("lgc/nowhere.py", None)]) == [
        "lgc/navigation.py: no no_such_function", "lgc/nowhere.py: no such file"]


def test_architecture_figure_table_names_existing_code():
    """Every file and function of docs/architecture.md (its R-695 figure -> file table and the
    description of a tick) exists, and every R-695 figure of the table links to its equations."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = text[text.index("## R-695 figure"):text.index("## Rules a test enforces")]
    rows = [r for r in table.splitlines() if r.startswith("| ") and not r.startswith("| R-695 figure")]
    assert sum(r.startswith("| Fig") for r in rows) >= 9 and len(rows) >= 12
    for r in rows:
        assert "equations.md#" in r, r
    refs = code_references(text)
    assert len(code_references(table)) >= 30
    assert not _check_refs(refs), _check_refs(refs)


def test_equations_page_names_existing_code():
    refs = code_references(EQ.read_text(encoding="utf-8"))
    assert len(refs) >= 80
    assert not _check_refs(refs), _check_refs(refs)


def test_readme_layout_matches_the_tree():
    """The README's layout block names every top-level module and folder of the package, and every
    file it names exists where it says."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    sec = text[text.index("## Layout"):]
    block = sec[sec.index("```\n") + 4:sec.index("\n```", sec.index("```\n") + 4)]
    lines = block.splitlines()
    assert lines[0] == "src/apollo_descent/"
    named: set[str] = set()
    bad = []
    here = None
    for line in lines[1:]:
        m = re.match(r"^( {0,2})(\S+)", line)
        if m:
            base = PKG if m.group(1) else ROOT
            entry = m.group(2).rstrip("/")
            here = base / entry
            if m.group(1):
                named.add(entry)
            if not here.exists():
                bad.append(f"{entry}: not in the tree")
        for f in re.findall(r"\b([a-z_0-9]+\.py)\b", line[18:] if m else line):
            if here is not None and here.is_dir() and not (here / f).exists():
                bad.append(f"{here.relative_to(ROOT)}/{f}: no such file")
    tree = {p.name for p in PKG.iterdir()
            if p.name not in ("__init__.py", "__pycache__", "py.typed") and not p.name.endswith(".pyc")}
    unnamed = sorted(t for t in tree if t not in named)
    assert not bad, bad
    assert not unnamed, f"not in the README layout: {unnamed}"
