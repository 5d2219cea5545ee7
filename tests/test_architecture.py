"""Architecture rules of DESIGN.md that a test can enforce."""

from __future__ import annotations

import ast
import pathlib

import apollo_descent

PKG = pathlib.Path(apollo_descent.__file__).parent


def _imports(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:  # relative: resolve against the file's package
                parts = path.relative_to(PKG.parent).with_suffix("").parts[:-node.level]
                mod = ".".join(parts + ((mod,) if mod else ()))
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return found


def test_onboard_code_never_imports_truth():
    """lgc/ and ground/ see navigated state and sensor readings only, never the world."""
    offenders = []
    for sub in ("lgc", "ground"):
        for f in (PKG / sub).rglob("*.py"):
            bad = [m for m in _imports(f) if m.startswith("apollo_descent.world") or m == "world"]
            if bad:
                offenders.append((f.name, bad))
    assert offenders == []
    # and the test does see relative imports (sanity check on a file that has them)
    assert "apollo_descent.world.engine" in _imports(PKG / "sim" / "loop.py") or any(
        m.startswith("apollo_descent.world") for m in _imports(PKG / "sim" / "loop.py"))


def test_package_init_is_light():
    import subprocess
    import sys

    code = ("import sys, apollo_descent; "
            "print(','.join(m for m in ('numba', 'pandas', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
